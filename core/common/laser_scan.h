#pragma once
// A planar laser scan of fixed capacity, so it can travel through rt/ queues and live in
// preallocated buffers. Produced by drivers/hokuyo (and the simulator through it) and by log
// readers; consumed by SLAM, AMCL and the costmap. All members are real-time safe.

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

namespace incline::core {

struct LaserScan {
  /// UTM-30LX: 1081 beams; room for 0.25° over a full turn.
  static constexpr int kMaxBeams = 1440;

  std::int64_t stamp_ns = 0;   ///< time of the first beam (monotonic or log clock)
  float angle_min_rad = 0.0f;  ///< angle of beam 0 in the sensor frame, CCW from +x
  float angle_increment_rad = 0.0f;
  float range_min_m = 0.0f;
  float range_max_m = 30.0f;
  int count = 0;  ///< beams in use, 0..kMaxBeams
  /// Range per beam in metres; NaN marks an invalid reading (sensor error code, no return).
  std::array<float, kMaxBeams> ranges_m{};

  static constexpr float kInvalid = std::numeric_limits<float>::quiet_NaN();

  [[nodiscard]] float angle(int i) const noexcept {
    return angle_min_rad + static_cast<float>(i) * angle_increment_rad;
  }
  /// A reading is usable when it is finite and inside [range_min_m, range_max_m].
  [[nodiscard]] bool valid(int i) const noexcept {
    const float r = ranges_m[static_cast<std::size_t>(i)];
    return std::isfinite(r) && r >= range_min_m && r <= range_max_m;
  }
};

}  // namespace incline::core
