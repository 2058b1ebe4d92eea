#pragma once
// The clearance the elastic band is sized on while people walk nearby: the costmap's, with
// the way each tracked mover walks in the next few seconds added as an obstacle. A band sized
// on the costmap alone bends away from where a person is, which for a person walking towards
// it is into their way, and the keep-clear filter then holds the robot there; with the way
// swept the band keeps out of where the person will be: it bends behind them, or round the
// swept way's far end where that is nearer. Real-time safe.

#include <algorithm>
#include <cmath>
#include <span>

#include "core/local_planner/clearance.h"
#include "core/local_planner/obstacle_tracker.h"

namespace incline::core {

/// `base` with each mover's disc swept along its velocity for `horizon_s`, from where it was
/// last seen (a constant-velocity prediction, as the keep-clear filter makes). Borrows `base`
/// and `movers`; `horizon_s` <= 0 leaves each mover its disc only. Real-time safe.
class SweptMoverClearance final : public ClearanceMap {
 public:
  SweptMoverClearance(const ClearanceMap& base, std::span<const TrackedObstacle> movers,
                      double horizon_s) noexcept
      : base_(&base), movers_(movers), horizon_s_(std::max(0.0, horizon_s)) {}

  [[nodiscard]] double clearance_m(double x_m, double y_m) const noexcept override {
    double d = base_->clearance_m(x_m, y_m);
    for (const TrackedObstacle& m : movers_) {
      // Distance to the segment from the position to the position + velocity · horizon.
      const double ex = m.velocity.x_m * horizon_s_;
      const double ey = m.velocity.y_m * horizon_s_;
      const double qx = x_m - m.position.x_m;
      const double qy = y_m - m.position.y_m;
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
};

}  // namespace incline::core
