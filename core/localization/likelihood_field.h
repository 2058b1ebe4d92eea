#pragma once
// The likelihood-field laser model of ROS amcl (Thrun et al., "Probabilistic Robotics" §6.4)
// on a precomputed distance field of the map: a beam whose end point lies at distance d from
// the nearest obstacle has likelihood
//   p(z) = z_hit · exp(−d² / (2 σ_hit²)) + z_rand / range_max,
// with d clipped at max_occ_dist_m (beyond it a beam is as unlikely as one ending far from
// everything) and end points off the map treated as d = max_occ_dist_m. The table holds p(z)
// per cell — or ln p(z), for the product of beams — so one beam costs a transform and a load.
// Unknown cells are not obstacles (ROS amcl).

#include <cstdint>
#include <vector>

#include "core/common/expected.h"
#include "core/common/pose2d.h"
#include "core/localization/rng.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::core {

/// What the per-cell table holds.
enum class LikelihoodTable {
  kLinear,  ///< p(z)
  kLog,     ///< ln p(z): a product of beams becomes a sum of loads
};

struct LikelihoodFieldOptions {
  double z_hit = 0.95;            ///< weight of the hit (Gaussian) term, 0..1
  double z_rand = 0.05;           ///< weight of the uniform term, 0..1
  double sigma_hit_m = 0.2;       ///< spread of the hit term
  double max_occ_dist_m = 2.0;    ///< distances are clipped here (ROS laser_likelihood_max_dist)
  double range_max_m = 30.0;      ///< sensor range of the z_rand term (UTM-30LX: 30 m)
  std::int8_t occupied_min = 50;  ///< map cells with value >= this are obstacles
  LikelihoodTable table = LikelihoodTable::kLinear;
};

class LikelihoodField {
 public:
  /// Computes the distance field and the per-cell hit term, and lists the free cells (for
  /// global localization and random particles). Not real-time safe (allocates). Errors name
  /// the bad option or say why the map cannot be used.
  Expected<void> build(const maps::OccupancyGrid& map, const LikelihoodFieldOptions& options);

  [[nodiscard]] bool empty() const noexcept { return table_.empty(); }
  [[nodiscard]] const maps::GridGeometry& geometry() const noexcept { return geometry_; }
  [[nodiscard]] const LikelihoodFieldOptions& options() const noexcept { return o_; }

  /// The table value (p(z) or ln p(z), see options().table) at a row-major cell index of the
  /// map. Real-time safe.
  [[nodiscard]] float value(std::size_t index) const noexcept { return table_[index]; }
  /// The table value for an end point off the map or farther than max_occ_dist_m.
  [[nodiscard]] float far_value() const noexcept { return far_; }
  /// The table value at a world point. Real-time safe.
  [[nodiscard]] float value_at_world(double x_m, double y_m) const noexcept;
  /// The table value of an end point at `distance_m` from the nearest obstacle. Real-time safe.
  [[nodiscard]] float value_for_distance(double distance_m) const noexcept;
  /// p(z) of one beam ending at a world point. Real-time safe.
  [[nodiscard]] double beam_likelihood(double x_m, double y_m) const noexcept;
  /// p(z) of a beam ending `distance_m` from the nearest obstacle. Real-time safe.
  [[nodiscard]] double likelihood_for_distance(double distance_m) const noexcept;
  /// Raw table, row-major over geometry(), plus one entry at index geometry().size() that
  /// holds far_value() (so that off-map end points read it without a branch).
  [[nodiscard]] const float* data() const noexcept { return table_.data(); }

  /// Number of free cells (value 0..occupied_min-1; unknown excluded).
  [[nodiscard]] std::size_t free_cell_count() const noexcept { return free_cells_.size(); }
  /// A pose uniform over the free cells (position uniform inside the cell, yaw uniform).
  /// Real-time safe. The field must have at least one free cell.
  [[nodiscard]] Pose2D random_free_pose(Rng& rng) const noexcept;

  /// Exchanges contents with another field (O(1), no allocation): hands a field built off the
  /// control thread to the filter. Real-time safe.
  void swap(LikelihoodField& other) noexcept;

 private:
  maps::GridGeometry geometry_;
  LikelihoodFieldOptions o_;
  std::vector<float> table_;
  std::vector<std::uint32_t> free_cells_;
  float far_ = 0.0f;
};

}  // namespace incline::core
