#include "maps/octree/octree_mapper.h"

#include <cmath>

namespace incline::maps {

OctreeMapper::OctreeMapper(const OctreeMapperOptions& options)
    : options_(options), map_(options.map) {}

InsertStats OctreeMapper::integrate(const CloudFrame& frame) {
  const InsertStats s = map_.insert(frame.cloud(), frame.sensor_in_map);
  counters_.points_invalid += s.invalid_points;
  if (s.status == InsertStatus::kOk) {
    ++counters_.frames_integrated;
    maybe_keep(frame);
  } else {
    ++counters_.frames_rejected;
    counters_.last_failure = s.status;
  }
  return s;
}

std::uint32_t OctreeMapper::poll(CloudQueue& queue) {
  std::uint32_t n = 0;
  while (n < options_.max_frames_per_poll) {
    CloudFrame* f = queue.try_pop();
    if (f == nullptr) break;
    integrate(*f);
    queue.release(f);
    ++n;
  }
  counters_.frames_dropped = queue.dropped();
  return n;
}

void OctreeMapper::maybe_keep(const CloudFrame& frame) {
  if (!options_.keep_keyframes) return;
  if (!keyframes_.empty()) {
    const Eigen::Isometry3f& last = keyframes_.back().sensor_in_map;
    const Eigen::Isometry3f delta = last.inverse() * frame.sensor_in_map;
    const double moved = static_cast<double>(delta.translation().norm());
    const double turned =
        static_cast<double>(Eigen::AngleAxisf(delta.linear()).angle());
    if (moved < options_.keyframe_min_translation_m &&
        turned < options_.keyframe_min_rotation_rad) {
      return;
    }
  }
  if (keyframes_.size() >= options_.max_keyframes) {
    ++counters_.keyframes_skipped;
    return;
  }
  Keyframe k;
  k.sequence = frame.sequence;
  k.stamp_s = frame.stamp_s;
  k.sensor_in_map = frame.sensor_in_map;
  const auto c = frame.cloud();
  k.cloud.assign(c.begin(), c.end());
  keyframes_.push_back(std::move(k));
  ++counters_.keyframes;
}

std::size_t OctreeMapper::rebuild(const PoseCorrection& corrected_pose) {
  map_.clear();
  std::size_t n = 0;
  std::vector<Keyframe> kept;
  kept.reserve(keyframes_.size());
  for (Keyframe& k : keyframes_) {
    const auto pose = corrected_pose(k);
    if (!pose) continue;
    k.sensor_in_map = *pose;
    if (map_.insert(k.cloud, k.sensor_in_map).status == InsertStatus::kOk) ++n;
    kept.push_back(std::move(k));
  }
  keyframes_ = std::move(kept);
  return n;
}

}  // namespace incline::maps
