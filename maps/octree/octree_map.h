#pragma once
// The 3D occupancy map of the paper's Sec. IV-A: an OctoMap OcTree (resolution 0.05 m and
// occupancy threshold 0.7 by default, as in the paper) that depth clouds are inserted into from
// a sensor pose, with free space by ray casting and a maximum range. Insertion goes through
// ScanIntegrator (same voxel updates as OctoMap's insertPointCloud(..., discretize = true), done
// with a dense per-frame voxel scratch and one batched descent of the tree instead of one
// descent per voxel).
//
// Runs in the map/plan thread. Not real-time safe (the tree allocates nodes as it grows).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include <Eigen/Geometry>

#include "core/common/expected.h"

namespace octomap {
class OcTree;
}

namespace incline::maps {

/// A point of a depth cloud, metres.
struct CloudPoint {
  float x = 0.0f;
  float y = 0.0f;
  float z = 0.0f;
};

struct OctreeMapOptions {
  double resolution_m = 0.05;        ///< voxel edge (the paper: 0.05 m)
  double occupancy_threshold = 0.7;  ///< a voxel is occupied at or above this (the paper)
  double prob_hit = 0.7;             ///< inverse sensor model, endpoint voxel
  double prob_miss = 0.4;            ///< inverse sensor model, voxels the ray crossed
  double clamp_min = 0.1192;         ///< clamping of the occupancy probability (OctoMap's
  double clamp_max = 0.971;          ///< defaults), keeps the map able to change
  double max_range_m = 4.0;          ///< rays are cut here; longer ones clear free space only
  /// Where rays end. kVoxelCentre: endpoints snapped to voxel centres and de-duplicated
  /// (OctoMap's discretize = true); kPoint: one ray per point, to the point (discretize = false);
  /// kPointOncePerVoxel: one ray per endpoint voxel, to the first point that fell in it (the
  /// ray count of kVoxelCentre, the geometry of kPoint: no ray is bent into the surface's voxel
  /// row as a snap to the centre does).
  enum class Endpoints : std::uint8_t { kVoxelCentre, kPoint, kPointOncePerVoxel };
  Endpoints endpoints = Endpoints::kPointOncePerVoxel;
  /// Misses are not applied to voxels the ray enters within this distance of its endpoint.
  /// 0 = OctoMap's model. A ray that meets a thin horizontal surface at a grazing angle (a
  /// table top seen from below at 5°) runs inside that surface's voxel row for r / tan(5°) before
  /// its endpoint and would clear it; a margin keeps such surfaces.
  double free_space_margin_m = 0.3;
  /// ... widened to the length the ray runs within one voxel row of height before its endpoint,
  /// resolution / |sin(elevation)|, capped at this: a ray rising at 5° to a table's underside
  /// runs 0.57 m inside the row below it; flatter rays (3.6° and less) keep the last 0.8 m, so
  /// a table top 3 cm into its voxel row seen from 2.5 m keeps its near half (a fallback to the
  /// fixed margin for them cleared it). 0 = the fixed margin only.
  double grazing_margin_max_m = 0.8;
  std::size_t max_points_per_frame = 320 * 240;  ///< scratch sizing (points after decimation)

  /// Empty when valid, otherwise the first bad field and why.
  [[nodiscard]] std::string validate() const;

  /// OctoMap's own insertion model: insertPointCloud(cloud, origin, max_range, false,
  /// discretize = true) gives the same tree (the speed reference of the benchmark). The
  /// defaults differ in two places on purpose, for the café's thin table tops and treads seen at
  /// grazing angles: rays end at the points, not at voxel centres, and the last 0.3 m of a ray
  /// clears nothing (see free_space_margin_m).
  [[nodiscard]] static OctreeMapOptions octomap_reference() {
    OctreeMapOptions o;
    o.endpoints = Endpoints::kVoxelCentre;
    o.free_space_margin_m = 0.0;
    o.grazing_margin_max_m = 0.0;
    return o;
  }
};

/// What one insertion did. Counts are of voxels of this frame.
enum class InsertStatus : std::uint8_t {
  kOk,
  kOriginOutOfMap,  ///< the sensor origin is outside the octree's addressable cube
  kTooManyPoints,   ///< more points than max_points_per_frame; nothing inserted
  kBadPose,         ///< non-finite pose
};
[[nodiscard]] const char* to_string(InsertStatus s) noexcept;

struct InsertStats {
  InsertStatus status = InsertStatus::kOk;
  std::uint32_t points = 0;           ///< points given
  std::uint32_t invalid_points = 0;   ///< non-finite or outside the addressable cube, skipped
  std::uint32_t endpoints = 0;        ///< distinct endpoint voxels (rays cast)
  std::uint32_t occupied_voxels = 0;  ///< voxels updated as hits
  std::uint32_t free_voxels = 0;      ///< voxels updated as misses
  std::uint64_t ray_steps = 0;        ///< voxel steps of all rays
};

class ScanIntegrator;

/// The octree and its insertion path. Move-only.
class OctreeMap {
 public:
  /// Throws std::invalid_argument on invalid options (a start-up configuration error).
  explicit OctreeMap(const OctreeMapOptions& options = {});
  ~OctreeMap();
  OctreeMap(OctreeMap&&) noexcept;
  OctreeMap& operator=(OctreeMap&&) noexcept;
  OctreeMap(const OctreeMap&) = delete;
  OctreeMap& operator=(const OctreeMap&) = delete;

  /// Inserts points given in the map frame, seen from `origin` (map frame). Not real-time safe.
  InsertStats insert(std::span<const CloudPoint> points_map, const Eigen::Vector3f& origin);
  /// Inserts points given in the sensor frame; `sensor_in_map` places the sensor (its
  /// translation is the ray origin). Not real-time safe.
  InsertStats insert(std::span<const CloudPoint> points_sensor,
                     const Eigen::Isometry3f& sensor_in_map);

  /// Drops every voxel (e.g. before rebuilding from keyframes after a loop closure).
  void clear();

  [[nodiscard]] const octomap::OcTree& tree() const noexcept { return *tree_; }
  [[nodiscard]] octomap::OcTree& tree() noexcept { return *tree_; }
  [[nodiscard]] const OctreeMapOptions& options() const noexcept { return options_; }
  /// Bytes held by the tree's nodes (OctoMap's own accounting).
  [[nodiscard]] std::size_t memory_bytes() const;
  [[nodiscard]] std::size_t num_nodes() const;
  [[nodiscard]] std::size_t num_leaves() const;

  /// Writes an OctoMap .bt file (readable by octovis and by load_octree). Errors name the file.
  [[nodiscard]] core::Expected<void> save_bt(const std::string& path) const;

  /// Wraps an already built tree (e.g. read from a file); the options' probabilities are
  /// applied to it, its resolution is kept.
  OctreeMap(std::unique_ptr<octomap::OcTree> tree, const OctreeMapOptions& options);

 private:
  OctreeMapOptions options_;
  std::unique_ptr<octomap::OcTree> tree_;
  std::unique_ptr<ScanIntegrator> integrator_;
  std::unique_ptr<CloudPoint[]> transformed_;  // scratch for sensor-frame insertion
};

struct OctreeLoadOptions {
  double min_resolution_m = 0.01;         ///< a finer octree is not an RGB-D map
  double max_resolution_m = 0.5;          ///< a coarser one cannot tell a step from a ramp
  double expected_resolution_m = 0.0;     ///< > 0: the file must have exactly this resolution
  std::uint64_t max_nodes = 200'000'000;  ///< refuse absurd trees before allocating them
};

/// Reads an OctoMap .bt file and validates it before OctoMap sees its bytes: the header, the
/// resolution, the node stream (a truncated or corrupt stream, a tree deeper than 16 levels, a
/// node count that disagrees with the header, trailing bytes) and emptiness. Errors are one
/// line naming the file and what is wrong. Not real-time safe.
core::Expected<OctreeMap> load_octree(const std::string& path,
                                      const OctreeMapOptions& map_options = {},
                                      const OctreeLoadOptions& load_options = {});

}  // namespace incline::maps
