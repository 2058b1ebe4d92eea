#pragma once
// Dense voxel columns of an octree region: the state (unknown / free / occupied) of every voxel
// in an x-y rectangle and a z range, stored column by column (z fastest) so that per-column
// analysis (ground, obstacles above it, layer slabs) reads contiguous bytes. Built from the
// octree's leaves in one pass (a pruned leaf fills its whole block). Not real-time safe.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/common/expected.h"
#include "maps/grid/occupancy_grid.h"

namespace octomap {
class OcTree;
}

namespace incline::maps {

namespace voxel {
inline constexpr std::uint8_t kUnknown = 0;
inline constexpr std::uint8_t kFree = 1;
inline constexpr std::uint8_t kOccupied = 2;
}  // namespace voxel

class VoxelColumns {
 public:
  /// Extracts every voxel of `tree` with z in [min_z_m, max_z_m] over the x-y extent of the
  /// tree's known voxels. Fails on an empty tree or a region above max_voxels.
  static core::Expected<VoxelColumns> extract(const octomap::OcTree& tree, double min_z_m,
                                              double max_z_m,
                                              std::size_t max_voxels = 256u << 20);

  /// The x-y grid (resolution = the octree's, cell edges on voxel edges).
  [[nodiscard]] const GridGeometry& geometry() const noexcept { return geometry_; }
  [[nodiscard]] int rows() const noexcept { return rows_; }
  [[nodiscard]] double resolution() const noexcept { return geometry_.resolution_m; }
  /// Height of the bottom of row z, metres.
  [[nodiscard]] double row_bottom_m(int z) const noexcept {
    return z_bottom_m_ + z * geometry_.resolution_m;
  }
  [[nodiscard]] double row_centre_m(int z) const noexcept {
    return row_bottom_m(z) + 0.5 * geometry_.resolution_m;
  }
  /// Row holding height z_m (may be outside [0, rows)).
  [[nodiscard]] int row_of(double z_m) const noexcept;

  [[nodiscard]] const std::uint8_t* column(std::size_t cell) const noexcept {
    return states_.data() + cell * static_cast<std::size_t>(rows_);
  }
  [[nodiscard]] std::uint8_t at(int x, int y, int z) const noexcept {
    return column(geometry_.index({x, y}))[z];
  }
  [[nodiscard]] std::size_t known_voxels() const noexcept { return known_; }

 private:
  GridGeometry geometry_;
  int rows_ = 0;
  double z_bottom_m_ = 0.0;
  std::vector<std::uint8_t> states_;
  std::size_t known_ = 0;
};

}  // namespace incline::maps
