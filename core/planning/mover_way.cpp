#include "core/planning/mover_way.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/common/arrival.h"

namespace incline::core::planning {
namespace {

bool finite(const Point2D& p) noexcept {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m);
}

// Writes `p` when there is room; false once `out` is full.
bool put(std::span<Point2D> out, std::size_t& n, const Point2D& p) noexcept {
  if (n >= out.size()) return false;
  out[n++] = p;
  return true;
}

}  // namespace

Expected<void> validate(const MoverWayOptions& o) {
  const auto bad = [](const char* field, const char* rule) {
    return Error{std::string("mover way: ") + field + " must be " + rule};
  };
  if (!(std::isfinite(o.horizon_s) && o.horizon_s > 0.0 && o.horizon_s <= 30.0)) {
    return bad("horizon_s", "in (0, 30]");
  }
  if (!(std::isfinite(o.time_margin_s) && o.time_margin_s >= 0.0 && o.time_margin_s <= 10.0)) {
    return bad("time_margin_s", "in [0, 10]");
  }
  if (!(std::isfinite(o.margin_m) && o.margin_m >= 0.0 && o.margin_m <= 2.0)) {
    return bad("margin_m", "in [0, 2]");
  }
  if (!(std::isfinite(o.robot_radius_m) && o.robot_radius_m > 0.0)) {
    return bad("robot_radius_m", "finite and > 0");
  }
  if (!(std::isfinite(o.cruise_speed_mps) && o.cruise_speed_mps > 0.0)) {
    return bad("cruise_speed_mps", "finite and > 0");
  }
  if (!(std::isfinite(o.accel_mps2) && o.accel_mps2 > 0.0)) {
    return bad("accel_mps2", "finite and > 0");
  }
  if (!(std::isfinite(o.min_mover_speed_mps) && o.min_mover_speed_mps > 0.0)) {
    return bad("min_mover_speed_mps", "finite and > 0");
  }
  // Marks farther apart than the footprint would leave gaps in the stamped way.
  if (!(std::isfinite(o.step_m) && o.step_m >= 0.01 && o.step_m <= o.robot_radius_m)) {
    return bad("step_m", "in [0.01, robot_radius_m]");
  }
  return {};
}

std::size_t max_mover_way_points(const MoverWayOptions& o) noexcept {
  // A mover at 2.5 m/s (a run) over the horizon; three lines, and a cap at each end of a run
  // of marks (at most one run per two steps).
  const double steps = std::ceil(2.5 * o.horizon_s / o.step_m) + 1.0;
  return static_cast<std::size_t>(steps) * 4 + 2;
}

std::size_t mover_way_points(const MoverWayOptions& o, const Point2D& robot, double robot_speed_mps,
                             std::span<const MovingObstacle> movers,
                             std::span<Point2D> out) noexcept {
  std::size_t n = 0;
  if (!finite(robot)) return 0;
  for (const MovingObstacle& m : movers) {
    if (!finite(m.position) || !finite(m.velocity) || !std::isfinite(m.radius_m) ||
        m.radius_m < 0.0) {
      continue;
    }
    const double s = std::hypot(m.velocity.x_m, m.velocity.y_m);
    if (!(s >= o.min_mover_speed_mps) || !std::isfinite(s)) continue;
    const Point2D u{m.velocity.x_m / s, m.velocity.y_m / s};
    const Point2D nrm{-u.y_m, u.x_m};
    const double w = m.radius_m + o.margin_m;
    const double reach_m = w + o.robot_radius_m;  // centre distance of contact
    const int steps = static_cast<int>(std::floor(s * o.horizon_s / o.step_m));
    bool in_run = false;
    Point2D last{};
    for (int k = 0; k <= steps; ++k) {
      const double a = k * o.step_m;
      const Point2D c{m.position.x_m + a * u.x_m, m.position.y_m + a * u.y_m};
      const double t_mover_s = a / s;
      const double gap_m = std::hypot(c.x_m - robot.x_m, c.y_m - robot.y_m) - reach_m;
      // Marked where the mover is still here when the robot could first arrive.
      const bool marked =
          t_mover_s + o.time_margin_s >=
          earliest_arrival_s(gap_m, robot_speed_mps, o.cruise_speed_mps, o.accel_mps2);
      if (marked) {
        if (!in_run && !put(out, n, {c.x_m - w * u.x_m, c.y_m - w * u.y_m})) return n;
        if (!put(out, n, c) || !put(out, n, {c.x_m + w * nrm.x_m, c.y_m + w * nrm.y_m}) ||
            !put(out, n, {c.x_m - w * nrm.x_m, c.y_m - w * nrm.y_m})) {
          return n;
        }
        last = c;
      } else if (in_run && !put(out, n, {last.x_m + w * u.x_m, last.y_m + w * u.y_m})) {
        return n;
      }
      in_run = marked;
    }
    if (in_run && !put(out, n, {last.x_m + w * u.x_m, last.y_m + w * u.y_m})) return n;
  }
  return n;
}

}  // namespace incline::core::planning
