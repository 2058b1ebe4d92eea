#include "core/localization/likelihood_field.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "maps/distance/distance_field.h"

namespace incline::core {

Expected<void> LikelihoodField::build(const maps::OccupancyGrid& map,
                                      const LikelihoodFieldOptions& o) {
  auto bad = [](const std::string& what) { return Error{"likelihood field: " + what}; };
  if (!(o.z_hit >= 0.0 && o.z_hit <= 1.0)) return bad("z_hit must be in [0, 1]");
  if (!(o.z_rand >= 0.0 && o.z_rand <= 1.0)) return bad("z_rand must be in [0, 1]");
  if (!(o.z_hit + o.z_rand > 0.0)) return bad("z_hit + z_rand must be positive");
  if (!(o.sigma_hit_m > 0.0) || !std::isfinite(o.sigma_hit_m)) {
    return bad("sigma_hit_m must be positive");
  }
  if (!(o.max_occ_dist_m > 0.0) || !std::isfinite(o.max_occ_dist_m)) {
    return bad("max_occ_dist_m must be positive");
  }
  if (!(o.range_max_m > 0.0) || !std::isfinite(o.range_max_m)) {
    return bad("range_max_m must be positive");
  }
  if (o.table == LikelihoodTable::kLog && !(o.z_rand > 0.0) &&
      !(o.z_hit *
            std::exp(-0.5 * o.max_occ_dist_m * o.max_occ_dist_m / (o.sigma_hit_m * o.sigma_hit_m)) >
        1e-300)) {
    return bad("z_rand must be positive for a log table (ln 0 far from the map)");
  }
  const auto& g = map.geometry();
  if (g.width <= 0 || g.height <= 0 || !(g.resolution_m > 0.0)) return bad("the map is empty");
  if (g.size() >= (std::size_t{1} << 31)) return bad("the map has too many cells");

  maps::DistanceField df(g);
  maps::DistanceFieldOptions dfo;
  dfo.unknown_is_obstacle = false;
  dfo.occupied_min = o.occupied_min;
  df.compute(map, dfo);

  geometry_ = g;
  o_ = o;
  far_ = value_for_distance(o.max_occ_dist_m);
  table_.assign(g.size() + 1, far_);  // one past the map: the far value, for off-map reads
  free_cells_.clear();
  const auto& d = df.data();
  const auto& cells = map.data();
  for (std::size_t i = 0; i < d.size(); ++i) {
    table_[i] = value_for_distance(static_cast<double>(d[i]));
    if (cells[i] >= 0 && cells[i] < o.occupied_min) {
      free_cells_.push_back(static_cast<std::uint32_t>(i));
    }
  }
  if (free_cells_.empty()) return bad("the map has no free cell");
  return {};
}

double LikelihoodField::likelihood_for_distance(double distance_m) const noexcept {
  const double dd = std::min(distance_m, o_.max_occ_dist_m);
  return o_.z_hit * std::exp(-dd * dd / (2.0 * o_.sigma_hit_m * o_.sigma_hit_m)) +
         o_.z_rand / o_.range_max_m;
}

float LikelihoodField::value_for_distance(double distance_m) const noexcept {
  const double p = likelihood_for_distance(distance_m);
  return static_cast<float>(o_.table == LikelihoodTable::kLog ? std::log(p) : p);
}

float LikelihoodField::value_at_world(double x_m, double y_m) const noexcept {
  const auto c = geometry_.world_to_cell(x_m, y_m);
  return geometry_.contains(c) ? table_[geometry_.index(c)] : far_;
}

double LikelihoodField::beam_likelihood(double x_m, double y_m) const noexcept {
  const auto v = static_cast<double>(value_at_world(x_m, y_m));
  return o_.table == LikelihoodTable::kLog ? std::exp(v) : v;
}

Pose2D LikelihoodField::random_free_pose(Rng& rng) const noexcept {
  const auto k = free_cells_[rng.below(static_cast<std::uint32_t>(free_cells_.size()))];
  const auto w = static_cast<std::uint32_t>(geometry_.width);
  const double lx = (static_cast<double>(k % w) + rng.uniform()) * geometry_.resolution_m;
  const double ly = (static_cast<double>(k / w) + rng.uniform()) * geometry_.resolution_m;
  Pose2D p;
  transform_point(geometry_.origin, lx, ly, p.x_m, p.y_m);
  p.yaw_rad = rng.uniform(-3.141592653589793, 3.141592653589793);
  return p;
}

void LikelihoodField::swap(LikelihoodField& other) noexcept {
  std::swap(geometry_, other.geometry_);
  std::swap(o_, other.o_);
  table_.swap(other.table_);
  free_cells_.swap(other.free_cells_);
  std::swap(far_, other.far_);
}

}  // namespace incline::core
