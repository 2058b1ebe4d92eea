#pragma once
// Fast insertion of one depth cloud into an OctoMap OcTree, with the voxel updates of OctoMap's
// insertPointCloud(cloud, origin, max_range, lazy_eval = false, discretize = true):
//   1. endpoints are discretised to voxel centres and de-duplicated;
//   2. a ray is cast (3D DDA, OctoMap's computeRayKeys arithmetic) from the origin to each
//      distinct endpoint; the voxels it crosses are misses, the endpoint voxel a hit; a ray
//      longer than max range is cut there and only clears;
//   3. a voxel that is both hit and crossed counts as a hit, each voxel is updated once.
// What differs is how: the frame's voxels are marked in a dense byte grid over the frame's
// bounding box (sized once from the max range, so no hashing and no allocation per frame), the
// touched voxels are radix-sorted in octree (Morton) order, and the tree is updated in one
// depth-first descent that visits every inner node once per frame instead of once per voxel,
// re-pruning and refreshing inner occupancy on the way back up. The result equals OctoMap's
// per-voxel updateNode() calls (same log-odds, same clamping, same pruning); a pruned node whose
// updates would all be no-ops (already clamped in their direction) is left unexpanded, as
// OctoMap's early abort does.
//
// Not real-time safe (the tree allocates nodes); no allocation of its own after construction
// unless a frame touches more voxels than the reserve (then the touched list grows once).

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "maps/octree/octree_map.h"

namespace incline::maps {

class ScanIntegrator {
 public:
  /// Sizes the scratch for `options` (max range and points per frame).
  explicit ScanIntegrator(const OctreeMapOptions& options);

  /// Integrates `points` (map frame) seen from `origin` into `tree`. The tree's resolution must
  /// be options.resolution_m and its probabilities set (OctreeMap does both).
  InsertStats integrate(octomap::OcTree& tree, std::span<const CloudPoint> points,
                        const Eigen::Vector3f& origin);

 private:
  struct Box {
    int min[3] = {0, 0, 0};
    int size[3] = {0, 0, 0};
  };
  void cast_ray(const double origin[3], const int origin_local[3], const double end[3],
                const int end_local[3], bool end_occupied);
  void mark(std::size_t index, std::uint8_t bit);
  void sort_touched();
  void apply(octomap::OcTree& tree, InsertStats& stats);

  OctreeMapOptions options_;
  double resolution_ = 0.05;
  int half_extent_ = 0;                 // voxels from the origin voxel to the box edge
  std::vector<std::uint8_t> grid_;      // per voxel of the frame box: kFree | kOccupied | kEnd
  Box box_;
  std::vector<std::uint32_t> touched_;  // local indices of voxels marked this frame
  std::vector<std::uint64_t> codes_;    // Morton code << 1 | occupied, sorted
  std::vector<std::uint64_t> codes_tmp_;
  std::vector<std::uint32_t> histogram_;
  std::uint64_t ray_steps_ = 0;
};

}  // namespace incline::maps
