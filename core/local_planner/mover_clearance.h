#pragma once
// The clearance the elastic band is sized on while people walk nearby: the costmap's, with
// the way each tracked mover walks in the next few seconds added as an obstacle. A band sized
// on the costmap alone bends away from where a person is, which for a person walking towards
// it is into their way, and the keep-clear filter then holds the robot there; with the way
// swept the band keeps out of where the person will be: it bends behind them, or round the
// swept way's far end where that is nearer. With the robot's arrival given, each point sees
// only the part of the way the person walks after the robot could first be there (less a time
// margin): the stretch a person walks past before the robot can arrive is no obstacle to a band
// that crosses behind them (a reroute's path, core/planning/mover_way.h). Real-time safe.

#include <algorithm>
#include <cmath>
#include <span>

#include "core/common/arrival.h"
#include "core/common/pose2d.h"
#include "core/local_planner/clearance.h"
#include "core/local_planner/obstacle_tracker.h"

namespace incline::core {

/// Where the robot is and how soon it can be anywhere (see earliest_arrival_s()).
struct RobotArrival {
  Point2D position;
  double speed_mps = 0.0;      ///< forward speed now
  double top_speed_mps = 1.0;  ///< > 0
  double accel_mps2 = 0.5;     ///< > 0
  double margin_s = 0.6;       ///< the way is kept from this long before the robot's arrival
};

/// `base` with each mover's disc swept along its velocity for `horizon_s`, from where it was
/// last seen (a constant-velocity prediction, as the keep-clear filter makes) — with `arrival`,
/// from where the mover is margin_s before the robot could first reach the point asked about
/// (nothing where that is past the horizon: the costmap still has the mover where it is).
/// Borrows `base`, `movers` and `arrival`; `horizon_s` <= 0 leaves each mover its disc only.
/// Real-time safe.
class SweptMoverClearance final : public ClearanceMap {
 public:
  SweptMoverClearance(const ClearanceMap& base, std::span<const TrackedObstacle> movers,
                      double horizon_s, const RobotArrival* arrival = nullptr) noexcept
      : base_(&base), movers_(movers), horizon_s_(std::max(0.0, horizon_s)), arrival_(arrival) {}

  [[nodiscard]] double clearance_m(double x_m, double y_m) const noexcept override {
    double d = base_->clearance_m(x_m, y_m);
    double from_s = 0.0;
    if (arrival_ != nullptr && !movers_.empty()) {
      const RobotArrival& a = *arrival_;
      const double reach_s =
          earliest_arrival_s(std::hypot(x_m - a.position.x_m, y_m - a.position.y_m), a.speed_mps,
                             a.top_speed_mps, a.accel_mps2);
      from_s = std::max(0.0, reach_s - a.margin_s);
      if (from_s > horizon_s_) return d;
    }
    for (const TrackedObstacle& m : movers_) {
      // Distance to the segment from the position + velocity · from_s to the position +
      // velocity · horizon.
      const double ex = m.velocity.x_m * (horizon_s_ - from_s);
      const double ey = m.velocity.y_m * (horizon_s_ - from_s);
      const double qx = x_m - (m.position.x_m + m.velocity.x_m * from_s);
      const double qy = y_m - (m.position.y_m + m.velocity.y_m * from_s);
      const double ee = ex * ex + ey * ey;
      const double t = ee > 1e-12 ? std::clamp((qx * ex + qy * ey) / ee, 0.0, 1.0) : 0.0;
      d = std::min(d, std::max(0.0, std::hypot(qx - t * ex, qy - t * ey) - m.radius_m));
    }
    return d;
  }
  [[nodiscard]] bool covers(double x_m, double y_m) const noexcept override {
    return base_->covers(x_m, y_m);
  }

 private:
  const ClearanceMap* base_;
  std::span<const TrackedObstacle> movers_;
  double horizon_s_;
  const RobotArrival* arrival_;
};

}  // namespace incline::core
