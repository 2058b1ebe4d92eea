#include "maps/traverse/traverse_score.h"

#include <cmath>
#include <limits>
#include <vector>

#include "maps/distance/distance_field.h"

namespace incline::maps {

double ClassScore::fraction() const noexcept {
  return observed == 0 ? std::numeric_limits<double>::quiet_NaN()
                       : static_cast<double>(right) / static_cast<double>(observed);
}

TraverseScore score_traversable_map(const OccupancyGrid& map, const drivers::sim::World& world,
                                    double theta_rad, const ScoreOptions& options) {
  using drivers::sim::TruthClass;
  drivers::sim::TruthOptions to = options.truth;
  to.resolution_m = map.resolution();
  to.theta_rad = theta_rad;
  const drivers::sim::TruthMap truth = drivers::sim::rasterize_truth(world, to);
  const GridGeometry& tg = truth.geometry;

  // Distance of every cell to the nearest cell that is neither floor nor platform.
  std::vector<std::uint8_t> other(tg.size(), 0);
  for (std::size_t i = 0; i < tg.size(); ++i) {
    const TruthClass c = truth.classes[i];
    other[i] = (c == TruthClass::kFloor || c == TruthClass::kPlatform) ? 0 : 1;
  }
  DistanceField df(tg);
  df.compute_from_mask(other.data());

  TraverseScore s;
  for (int y = 0; y < tg.height; ++y) {
    for (int x = 0; x < tg.width; ++x) {
      const std::size_t i = tg.index({x, y});
      const TruthClass c = truth.classes[i];
      double wx = 0;
      double wy = 0;
      tg.cell_to_world({x, y}, wx, wy);
      const std::int8_t v = map.get(map.geometry().world_to_cell(wx, wy), cell::kUnknown);
      const bool known = v >= 0;
      const bool occupied = v >= 50;
      if (c != TruthClass::kObstacle) {
        ++s.floor_area_cells;
        if (known) ++s.floor_area_observed;
      }
      bool interior = true;
      for (int dy = -1; dy <= 1 && interior; ++dy) {
        for (int dx = -1; dx <= 1 && interior; ++dx) {
          const CellIndex n{x + dx, y + dy};
          interior = !tg.contains(n) || truth.classes[tg.index(n)] == c;
        }
      }
      ClassScore* cs = nullptr;
      bool want_occupied = true;
      switch (c) {
        case TruthClass::kStairs:
          if (interior) cs = &s.stairs_untraversable;
          break;
        case TruthClass::kRamp:
          if (interior) cs = &s.ramp_traversable;
          want_occupied = false;
          break;
        case TruthClass::kRampEdge:
          cs = &s.ramp_edges_occupied;
          break;
        case TruthClass::kSteepRamp:
          if (interior) cs = &s.steep_untraversable;
          break;
        case TruthClass::kObstacle:
          if (interior) cs = &s.obstacles_occupied;
          break;
        case TruthClass::kFloor:
        case TruthClass::kPlatform:
          if (static_cast<double>(df.data()[i]) > options.floor_margin_m) cs = &s.floor_free;
          want_occupied = false;
          break;
        case TruthClass::kDropOff:
          break;
      }
      if (cs == nullptr) continue;
      ++cs->cells;
      if (!known) continue;
      ++cs->observed;
      if (occupied == want_occupied) ++cs->right;
    }
  }
  s.observed = s.floor_area_cells == 0 ? 0.0
                                       : static_cast<double>(s.floor_area_observed) /
                                             static_cast<double>(s.floor_area_cells);
  return s;
}

}  // namespace incline::maps
