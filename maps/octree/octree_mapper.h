#pragma once
// The map/plan thread's side of 3D mapping: drains a CloudQueue into an OctreeMap, keeps the
// keyframes (a cloud every so many centimetres or degrees of sensor motion) that the octree can
// be rebuilt from after a SLAM loop closure moves the poses, and counts what happened.
//
// Not real-time safe (octree insertion allocates tree nodes; keyframes copy clouds). The only
// calls the producer makes are CloudQueue's, which are real-time safe.

#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "maps/octree/cloud_queue.h"
#include "maps/octree/octree_map.h"

namespace incline::maps {

struct OctreeMapperOptions {
  OctreeMapOptions map;
  std::uint32_t max_frames_per_poll = 2;   ///< bounds the time one poll() takes
  bool keep_keyframes = true;
  double keyframe_min_translation_m = 0.25;  ///< a new keyframe after this much sensor motion
  double keyframe_min_rotation_rad = 0.26;   ///< ... or this much rotation (15°)
  std::uint32_t max_keyframes = 4000;        ///< oldest are not dropped: further ones are skipped
};

/// A stored cloud (sensor frame) and the pose it was inserted with.
struct Keyframe {
  std::uint64_t sequence = 0;
  double stamp_s = 0.0;
  Eigen::Isometry3f sensor_in_map = Eigen::Isometry3f::Identity();
  std::vector<CloudPoint> cloud;
};

struct MapperCounters {
  std::uint64_t frames_integrated = 0;
  std::uint64_t frames_rejected = 0;     ///< insert() returned a failure status
  std::uint64_t frames_dropped = 0;      ///< the queue's drop count (producer found no slot)
  std::uint64_t points_invalid = 0;
  std::uint64_t keyframes = 0;
  std::uint64_t keyframes_skipped = 0;   ///< over max_keyframes
  InsertStatus last_failure = InsertStatus::kOk;
};

class OctreeMapper {
 public:
  /// Throws std::invalid_argument on invalid options (start-up configuration error).
  explicit OctreeMapper(const OctreeMapperOptions& options = {});

  /// Integrates up to max_frames_per_poll frames from `queue` and returns how many. Call from
  /// the map/plan thread only. Not real-time safe.
  std::uint32_t poll(CloudQueue& queue);

  /// Integrates one frame directly (offline tools, tests). Not real-time safe.
  InsertStats integrate(const CloudFrame& frame);

  /// Corrected pose for a keyframe, or nullopt to drop it from the rebuild.
  using PoseCorrection = std::function<std::optional<Eigen::Isometry3f>(const Keyframe&)>;
  /// After a loop closure: clears the octree and re-inserts every keyframe at its corrected
  /// pose (stored for the next rebuild). Returns the number of keyframes inserted.
  std::size_t rebuild(const PoseCorrection& corrected_pose);

  [[nodiscard]] const OctreeMap& map() const noexcept { return map_; }
  [[nodiscard]] OctreeMap& map() noexcept { return map_; }
  [[nodiscard]] const MapperCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] std::span<const Keyframe> keyframes() const noexcept { return keyframes_; }

 private:
  void maybe_keep(const CloudFrame& frame);

  OctreeMapperOptions options_;
  OctreeMap map_;
  MapperCounters counters_;
  std::vector<Keyframe> keyframes_;
};

}  // namespace incline::maps
