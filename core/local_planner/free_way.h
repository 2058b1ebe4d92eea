#pragma once
// How far the robot can drive on along its present arc before its footprint comes closer to
// an obstacle than the near-obstacle rule's stop clearance — or closer than it is now, where
// it is already nearer than that. The band controller's slope rule uses it: the speed is
// admissible when the robot can stop within that distance (the dynamic window's admissible
// velocities, Fox, Burgard and Thrun 1997), so a ramp's side edges, which the robot drives
// along and does not approach, do not slow it the way an obstacle ahead does. Pure; real-time
// safe.

#include "core/common/pose2d.h"
#include "core/local_planner/clearance.h"

namespace incline::core {

struct FreeWayOptions {
  double robot_radius_m = 0.32;      ///< circular footprint
  double stop_clearance_m = 0.05;    ///< the footprint keeps at least this from obstacles
  double step_m = 0.05;              ///< sampling along the arc (one costmap cell)
  double max_m = 1.0;                ///< the search ends here: the result is at most this
  double max_curvature_per_m = 2.0;  ///< arcs are not read tighter than this
};

/// Distance along the arc from `robot` with curvature `curvature_per_m` (> 0 turns left) to
/// the first sample where the footprint's clearance falls below the threshold (robot radius +
/// stop clearance, or the clearance at the robot less 1 mm where that is lower) or that the
/// map does not cover; `max_m` when none does within it; 0 where the footprint already
/// touches an obstacle, and for invalid options or input.
/// At most max_m / step_m + 1 clearance lookups. Real-time safe.
[[nodiscard]] double free_way_m(const ClearanceMap& clearance, const Pose2D& robot,
                                double curvature_per_m, const FreeWayOptions& o) noexcept;

}  // namespace incline::core
