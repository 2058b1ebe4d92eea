#pragma once
// A 2D occupancy grid in the ROS convention: row-major, cell (0,0) at `origin`, +x along
// columns, +y along rows (row 0 is the lowest y), values 0 free, 100 occupied, -1 unknown
// (values in between are occupancy percentages). Accessors are real-time safe; construction
// and resize allocate.

#include <cmath>
#include <cstdint>
#include <vector>

#include "core/common/pose2d.h"

namespace incline::maps {

namespace cell {
inline constexpr std::int8_t kFree = 0;
inline constexpr std::int8_t kOccupied = 100;
inline constexpr std::int8_t kUnknown = -1;
}  // namespace cell

/// Integer cell index. Signed so that out-of-map neighbours can be represented.
struct CellIndex {
  int x = 0;
  int y = 0;
  friend bool operator==(const CellIndex&, const CellIndex&) = default;
};

/// Where a grid sits in the world and how fine it is.
struct GridGeometry {
  int width = 0;               ///< cells along x
  int height = 0;              ///< cells along y
  double resolution_m = 0.05;  ///< edge length of one cell
  core::Pose2D origin;         ///< world pose of the lower-left corner of cell (0,0)

  [[nodiscard]] bool contains(CellIndex c) const noexcept {
    return c.x >= 0 && c.y >= 0 && c.x < width && c.y < height;
  }
  [[nodiscard]] std::size_t index(CellIndex c) const noexcept {
    return static_cast<std::size_t>(c.y) * static_cast<std::size_t>(width) +
           static_cast<std::size_t>(c.x);
  }
  [[nodiscard]] std::size_t size() const noexcept {
    return static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  }
  /// World point → cell (floor). Ignores origin yaw when it is 0 (the common case) cheaply.
  [[nodiscard]] CellIndex world_to_cell(double wx, double wy) const noexcept {
    double lx = wx - origin.x_m;
    double ly = wy - origin.y_m;
    if (origin.yaw_rad != 0.0) {
      const double c = std::cos(origin.yaw_rad);
      const double s = std::sin(origin.yaw_rad);
      const double rx = c * lx + s * ly;
      ly = -s * lx + c * ly;
      lx = rx;
    }
    return {static_cast<int>(std::floor(lx / resolution_m)),
            static_cast<int>(std::floor(ly / resolution_m))};
  }
  /// Centre of a cell in world coordinates.
  void cell_to_world(CellIndex c, double& wx, double& wy) const noexcept {
    const double lx = (c.x + 0.5) * resolution_m;
    const double ly = (c.y + 0.5) * resolution_m;
    core::transform_point(origin, lx, ly, wx, wy);
  }
  friend bool operator==(const GridGeometry&, const GridGeometry&) = default;
};

/// A grid of int8 cells with its geometry.
class OccupancyGrid {
 public:
  OccupancyGrid() = default;
  explicit OccupancyGrid(const GridGeometry& g, std::int8_t fill = cell::kUnknown)
      : geometry_(g), cells_(g.size(), fill) {}

  [[nodiscard]] const GridGeometry& geometry() const noexcept { return geometry_; }
  [[nodiscard]] int width() const noexcept { return geometry_.width; }
  [[nodiscard]] int height() const noexcept { return geometry_.height; }
  [[nodiscard]] double resolution() const noexcept { return geometry_.resolution_m; }

  [[nodiscard]] std::int8_t at(CellIndex c) const noexcept { return cells_[geometry_.index(c)]; }
  [[nodiscard]] std::int8_t at(int x, int y) const noexcept { return at(CellIndex{x, y}); }
  /// Value of a cell, or `outside` when the index is off the map.
  [[nodiscard]] std::int8_t get(CellIndex c, std::int8_t outside = cell::kUnknown) const noexcept {
    return geometry_.contains(c) ? at(c) : outside;
  }
  void set(CellIndex c, std::int8_t v) noexcept { cells_[geometry_.index(c)] = v; }
  void set(int x, int y, std::int8_t v) noexcept { set(CellIndex{x, y}, v); }

  [[nodiscard]] bool is_free(CellIndex c) const noexcept {
    const auto v = get(c);
    return v >= 0 && v < 50;
  }
  [[nodiscard]] bool is_occupied(CellIndex c) const noexcept { return get(c) >= 50; }
  [[nodiscard]] bool is_unknown(CellIndex c) const noexcept { return get(c) < 0; }

  [[nodiscard]] const std::vector<std::int8_t>& data() const noexcept { return cells_; }
  [[nodiscard]] std::vector<std::int8_t>& data() noexcept { return cells_; }

 private:
  GridGeometry geometry_;
  std::vector<std::int8_t> cells_;
};

}  // namespace incline::maps
