#pragma once
// Euclidean distance transform of a grid (Felzenszwalb & Huttenlocher, 2012: exact, O(cells)).
// The distance of a cell is the distance between its centre and the centre of the nearest
// obstacle cell, in metres; obstacle cells read 0. Used for footprint collision checks
// (planning), the likelihood field (AMCL), bubble sizes (Elastic Band) and inflation (costmap).

#include <cstdint>
#include <limits>
#include <vector>

#include "maps/grid/occupancy_grid.h"

namespace incline::maps {

struct DistanceFieldOptions {
  bool unknown_is_obstacle = true;  ///< planning treats unknown as blocked; AMCL does not
  std::int8_t occupied_min = 50;    ///< cells with value >= this are obstacles
};

class DistanceField {
 public:
  DistanceField() = default;
  /// Sizes every buffer for grids of `geometry`. Not real-time safe (allocates).
  explicit DistanceField(const GridGeometry& geometry) { reset(geometry); }
  /// Re-sizes for a new geometry. Not real-time safe.
  void reset(const GridGeometry& geometry);

  /// Recomputes from a grid with the geometry given at construction. Real-time safe (no
  /// allocation); returns false and leaves the field unchanged if the geometry differs.
  bool compute(const OccupancyGrid& grid, const DistanceFieldOptions& options = {}) noexcept;
  /// Recomputes from a mask of obstacle cells (non-zero = obstacle), row-major in this field's
  /// geometry. Real-time safe. The mask must hold geometry().size() bytes.
  void compute_from_mask(const std::uint8_t* obstacle_mask) noexcept;

  [[nodiscard]] const GridGeometry& geometry() const noexcept { return geometry_; }
  /// Distance in metres at a cell; 0 outside the map (the outside counts as an obstacle).
  /// Real-time safe.
  [[nodiscard]] float distance_m(CellIndex c) const noexcept {
    return geometry_.contains(c) ? distance_m_[geometry_.index(c)] : 0.0f;
  }
  /// Distance at the cell holding a world point. Real-time safe.
  [[nodiscard]] float distance_at_world(double x_m, double y_m) const noexcept {
    return distance_m(geometry_.world_to_cell(x_m, y_m));
  }
  /// Value when no obstacle exists anywhere in the grid.
  static constexpr float kInfinity = std::numeric_limits<float>::infinity();
  [[nodiscard]] const std::vector<float>& data() const noexcept { return distance_m_; }

 private:
  void transform() noexcept;

  GridGeometry geometry_;
  std::vector<float> distance_m_;  // per cell, metres
  std::vector<float> sq_;          // squared distance in cells², working buffer
  std::vector<float> f_;           // 1-D input
  std::vector<float> d_;           // 1-D output
  std::vector<int> v_;             // parabola locations
  std::vector<float> z_;           // envelope boundaries
};

}  // namespace incline::maps
