#pragma once
// The ways people walk, as obstacles for a global path that must cross them (a reroute round a
// person instead of a stop in front of them). A static overlay cannot hold a moving person, so
// the way is laid only where it matters: each tracked mover is moved along its velocity for
// horizon_s, and a stretch of its way is marked where the mover is still there (within
// time_margin_s) when the robot could first reach it — driving the straight line there from its
// present speed, accelerating at accel_mps2 up to cruise_speed_mps. Where the mover has left
// before the robot can arrive (behind a person walking across the robot's way) nothing is
// marked, so the planner's shortest path crosses there: behind the person. Every stretch the
// person reaches after the robot could be there is marked, so within the horizon the path never
// crosses in front of them. The marks are the mover's disc (its radius plus margin_m) at each
// step along its way; the planner stamps its footprint round each as for any obstacle point.
// The robot may drive slower or farther than the straight line: it then arrives later still,
// which keeps a path behind the person behind them. What the person actually does is watched
// by the keep-clear filter (core/local_planner/keep_clear.h) all the same.

#include <cstddef>
#include <span>

#include "core/common/expected.h"
#include "core/common/pose2d.h"

namespace incline::core::planning {

/// A person seen moving (the local planner's tracks), map frame.
struct MovingObstacle {
  Point2D position;
  Point2D velocity;  ///< m/s
  double radius_m = 0.25;
};

struct MoverWayOptions {
  double horizon_s = 4.0;            ///< the mover's way reaches this far ahead in time
  double time_margin_s = 0.6;        ///< kept between the mover's passage and the robot's
  double margin_m = 0.1;             ///< clearance kept beyond the mover's radius
  double robot_radius_m = 0.32;      ///< the footprint (contact is centre distance below both)
  double cruise_speed_mps = 1.0;     ///< the robot's arrival times assume this top speed ...
  double accel_mps2 = 0.5;           ///< ... reached from its present one at this
  double min_mover_speed_mps = 0.2;  ///< slower movers are left to the costmap (where they are)
  double step_m = 0.1;               ///< marks this far apart along the way (<= robot_radius_m)
};

/// Checks the options; the error names the field. Not real-time safe (the error text).
[[nodiscard]] Expected<void> validate(const MoverWayOptions& o);

/// Marks per mover at most: three lines along the way (the disc's sides and centre line).
[[nodiscard]] std::size_t max_mover_way_points(const MoverWayOptions& o) noexcept;

/// Writes the marks of every mover's way (see the file comment) into `out`, as many as fit,
/// and returns how many it wrote. `robot` is where the robot is, `robot_speed_mps` its
/// forward speed now (negative counts as 0). Movers or inputs that are not finite are skipped.
/// Real-time safe (no allocation).
std::size_t mover_way_points(const MoverWayOptions& o, const Point2D& robot, double robot_speed_mps,
                             std::span<const MovingObstacle> movers,
                             std::span<Point2D> out) noexcept;

}  // namespace incline::core::planning
