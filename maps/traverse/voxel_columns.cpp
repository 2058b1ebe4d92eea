#include "maps/traverse/voxel_columns.h"

#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

namespace incline::maps {

int VoxelColumns::row_of(double z_m) const noexcept {
  return static_cast<int>(std::floor((z_m - z_bottom_m_) / geometry_.resolution_m));
}

core::Expected<VoxelColumns> VoxelColumns::extract(const octomap::OcTree& tree, double min_z_m,
                                                   double max_z_m, std::size_t max_voxels) {
  if (tree.getRoot() == nullptr || tree.size() == 0) {
    return core::Error{"empty octree (no voxels)"};
  }
  const double res = tree.getResolution();
  double x0 = 0;
  double y0 = 0;
  double z0 = 0;
  double x1 = 0;
  double y1 = 0;
  double z1 = 0;
  tree.getMetricMin(x0, y0, z0);
  tree.getMetricMax(x1, y1, z1);
  z0 = std::max(z0, min_z_m);
  z1 = std::min(z1, max_z_m);
  if (!(x1 > x0) || !(y1 > y0) || !(z1 > z0)) {
    return core::Error{"octree has no voxels between z = " + std::to_string(min_z_m) + " and " +
                       std::to_string(max_z_m) + " m"};
  }
  // Keys of the first and last voxel of the region (bounds sit on voxel edges).
  const octomap::OcTreeKey kmin = tree.coordToKey(x0 + 0.5 * res, y0 + 0.5 * res, z0 + 0.5 * res);
  const octomap::OcTreeKey kmax = tree.coordToKey(x1 - 0.5 * res, y1 - 0.5 * res, z1 - 0.5 * res);
  const int nx = static_cast<int>(kmax[0]) - static_cast<int>(kmin[0]) + 1;
  const int ny = static_cast<int>(kmax[1]) - static_cast<int>(kmin[1]) + 1;
  const int nz = static_cast<int>(kmax[2]) - static_cast<int>(kmin[2]) + 1;
  if (nx <= 0 || ny <= 0 || nz <= 0) return core::Error{"octree region is empty"};
  const std::size_t total =
      static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) * static_cast<std::size_t>(nz);
  if (total > max_voxels) {
    return core::Error{"octree region of " + std::to_string(nx) + " x " + std::to_string(ny) +
                       " x " + std::to_string(nz) + " voxels is too large to analyse"};
  }
  VoxelColumns c;
  c.geometry_.width = nx;
  c.geometry_.height = ny;
  c.geometry_.resolution_m = res;
  c.geometry_.origin = {tree.keyToCoord(kmin[0]) - 0.5 * res, tree.keyToCoord(kmin[1]) - 0.5 * res,
                        0.0};
  c.rows_ = nz;
  c.z_bottom_m_ = tree.keyToCoord(kmin[2]) - 0.5 * res;
  c.states_.assign(total, voxel::kUnknown);

  const int bx = kmin[0];
  const int by = kmin[1];
  const int bz = kmin[2];
  for (auto it = tree.begin_leafs_bbx(kmin, kmax), end = tree.end_leafs_bbx(); it != end; ++it) {
    // A leaf at depth d spans 2^(16-d) voxels per axis; its key is the block's centre key
    // (the lower voxel of the middle pair), so the block starts half a span below it.
    const int span = 1 << (16 - static_cast<int>(it.getDepth()));
    const octomap::OcTreeKey k = it.getKey();
    const std::uint8_t state = tree.isNodeOccupied(*it) ? voxel::kOccupied : voxel::kFree;
    int lo[3];
    int hi[3];
    const int base[3] = {bx, by, bz};
    const int n[3] = {nx, ny, nz};
    bool empty = false;
    for (int a = 0; a < 3; ++a) {
      const int start = span == 1 ? static_cast<int>(k[static_cast<unsigned>(a)])
                                  : static_cast<int>(k[static_cast<unsigned>(a)]) - span / 2;
      lo[a] = std::max(start - base[a], 0);
      hi[a] = std::min(start + span - base[a], n[a]);
      empty = empty || lo[a] >= hi[a];
    }
    if (empty) continue;
    for (int y = lo[1]; y < hi[1]; ++y) {
      for (int x = lo[0]; x < hi[0]; ++x) {
        std::uint8_t* col =
            c.states_.data() + (static_cast<std::size_t>(y) * static_cast<std::size_t>(nx) +
                                static_cast<std::size_t>(x)) *
                                   static_cast<std::size_t>(nz);
        std::memset(col + lo[2], state, static_cast<std::size_t>(hi[2] - lo[2]));
      }
    }
    c.known_ += static_cast<std::size_t>(hi[0] - lo[0]) * static_cast<std::size_t>(hi[1] - lo[1]) *
                static_cast<std::size_t>(hi[2] - lo[2]);
  }
  return c;
}

}  // namespace incline::maps
