#include "core/local_planner/free_way.h"

#include <algorithm>
#include <cmath>

namespace incline::core {

double free_way_m(const ClearanceMap& clearance, const Pose2D& robot, double curvature_per_m,
                  const FreeWayOptions& o) noexcept {
  if (!(o.step_m > 0.0) || !(o.max_m >= 0.0) || !std::isfinite(o.max_m) ||
      !(o.robot_radius_m >= 0.0) || !(o.stop_clearance_m >= 0.0) ||
      !std::isfinite(curvature_per_m) || !std::isfinite(robot.x_m) || !std::isfinite(robot.y_m) ||
      !std::isfinite(robot.yaw_rad)) {
    return 0.0;
  }
  if (!clearance.covers(robot.x_m, robot.y_m)) return 0.0;
  const double k = std::clamp(curvature_per_m, -o.max_curvature_per_m, o.max_curvature_per_m);
  // Where the robot is already nearer than the stop clearance it may still drive on, as long
  // as it does not come nearer (1 mm: the lookup's own noise along a wall).
  const double here = clearance.clearance_m(robot.x_m, robot.y_m);
  if (!(here > o.robot_radius_m)) return 0.0;  // the footprint already touches an obstacle
  const double need = std::min(o.robot_radius_m + o.stop_clearance_m, here - 1e-3);
  const int n = static_cast<int>(std::floor(o.max_m / o.step_m + 1e-9));
  const double c0 = std::cos(robot.yaw_rad);
  const double s0 = std::sin(robot.yaw_rad);
  for (int i = 1; i <= n; ++i) {
    const double s = i * o.step_m;
    // The arc's point at length s, exact for any curvature (the straight line as k → 0).
    double fwd = s;
    double left = 0.0;
    if (std::fabs(k) > 1e-9) {
      fwd = std::sin(k * s) / k;
      left = (1.0 - std::cos(k * s)) / k;
    }
    const double x = robot.x_m + fwd * c0 - left * s0;
    const double y = robot.y_m + fwd * s0 + left * c0;
    if (!clearance.covers(x, y) || clearance.clearance_m(x, y) < need) {
      return (i - 1) * o.step_m;
    }
  }
  return n * o.step_m;
}

}  // namespace incline::core
