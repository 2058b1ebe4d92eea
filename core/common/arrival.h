#pragma once
// When a robot can be somewhere at the earliest: the straight line there from its present
// speed, accelerating up to a top speed. Used to put a person's predicted way where the robot
// would meet them (the band's clearance, a reroute's overlay). Real-time safe.

#include <algorithm>
#include <cmath>

namespace incline::core {

/// Time to drive `distance_m` (< 0 counts as 0) from `speed_mps` (< 0 or not finite counts as
/// 0) accelerating at `accel_mps2` (> 0) up to `top_speed_mps` (> 0; a faster start keeps its
/// speed). Real-time safe.
[[nodiscard]] inline double earliest_arrival_s(double distance_m, double speed_mps,
                                               double top_speed_mps, double accel_mps2) noexcept {
  const double d = std::max(0.0, distance_m);
  const double v0 = std::isfinite(speed_mps) ? std::max(0.0, speed_mps) : 0.0;
  const double vt = std::max(v0, top_speed_mps);
  const double accel_m = (vt * vt - v0 * v0) / (2.0 * accel_mps2);
  if (d <= accel_m) return (std::sqrt(v0 * v0 + 2.0 * accel_mps2 * d) - v0) / accel_mps2;
  return (vt - v0) / accel_mps2 + (d - accel_m) / vt;
}

}  // namespace incline::core
