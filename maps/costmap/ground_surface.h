#pragma once
// Per-cell ground information that the local costmap needs to tell a ramp from an obstacle:
// the height of the surface the robot drives on and what kind of surface it is. The
// traversable-map module (maps/ layers) produces it alongside the traversable map; tests build
// it by hand. A non-owning view: the caller keeps the arrays alive while the costmap uses
// them (swap views between cycles, never the arrays under a running update).

#include <cmath>
#include <cstdint>
#include <limits>
#include <span>

#include "maps/grid/occupancy_grid.h"

namespace incline::maps {

/// What a cell of the ground surface is.
enum class GroundKind : std::uint8_t {
  kUnknown = 0,  ///< no ground information: laser hits there are treated as obstacles
  kFloor = 1,    ///< level drivable floor (of any storey)
  kRamp = 2,     ///< drivable slope (the traversable map's "slope" cells)
  kBlocked = 3,  ///< stairs, drops, slope edges: never ground for the laser test
};

/// Ground surface over a grid in the map frame (row-major like OccupancyGrid).
struct GroundSurface {
  GridGeometry geometry;
  std::span<const float> height_m;     ///< surface height per cell, NaN where unknown
  std::span<const std::uint8_t> kind;  ///< GroundKind per cell

  /// True when the arrays match the geometry. Real-time safe.
  [[nodiscard]] bool valid() const noexcept {
    return geometry.width > 0 && geometry.height > 0 && height_m.size() == geometry.size() &&
           kind.size() == geometry.size();
  }
  /// Kind of the cell holding a world point (kUnknown off the grid). Real-time safe.
  [[nodiscard]] GroundKind kind_at(double x_m, double y_m) const noexcept {
    const auto c = geometry.world_to_cell(x_m, y_m);
    if (!geometry.contains(c)) return GroundKind::kUnknown;
    return static_cast<GroundKind>(kind[geometry.index(c)]);
  }
  /// Surface height at a world point (NaN off the grid or unknown). Real-time safe.
  [[nodiscard]] float height_at(double x_m, double y_m) const noexcept {
    const auto c = geometry.world_to_cell(x_m, y_m);
    if (!geometry.contains(c)) return std::numeric_limits<float>::quiet_NaN();
    return height_m[geometry.index(c)];
  }
};

}  // namespace incline::maps
