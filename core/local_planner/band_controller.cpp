#include "core/local_planner/band_controller.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace incline::core {
namespace {

double dist(Point2D a, Point2D b) noexcept {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

}  // namespace

Point2D BandController::point_along(std::span<const Bubble> band, double distance_m) noexcept {
  if (band.empty()) return {};
  double left = distance_m;
  for (std::size_t i = 1; i < band.size(); ++i) {
    const Point2D a = band[i - 1].center;
    const Point2D b = band[i].center;
    const double l = dist(a, b);
    if (l >= left && l > 0.0) {
      const double t = left / l;
      return {a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m)};
    }
    left -= l;
  }
  return band.back().center;
}

double BandController::clearance_slope_limit(double r, double pitch,
                                             double free_way_m) const noexcept {
  const double p = std::fabs(pitch);
  const bool sloped = on_slope(pitch);
  if (o_.slope_edge_clearance_m > 0.0 && sloped) r += o_.slope_edge_clearance_m;
  double v = o_.max_speed_mps;
  if (r < o_.slow_clearance_m) {
    const double s = std::clamp(
        (r - o_.stop_clearance_m) / (o_.slow_clearance_m - o_.stop_clearance_m), 0.0, 1.0);
    v = std::min(v, o_.min_speed_near_obstacles_mps +
                        s * (o_.max_speed_mps - o_.min_speed_near_obstacles_mps));
  }
  if (sloped && o_.slope_free_way_lag_s >= 0.0 && free_way_m > 0.0 && std::isfinite(free_way_m)) {
    // The largest v with v·lag + v²/(2a) ≤ free way.
    const double a = o_.max_decel_mps2;
    const double al = a * o_.slope_free_way_lag_s;
    const double way = -al + std::sqrt(al * al + 2.0 * a * free_way_m);
    v = std::min(o_.max_speed_mps, std::max(v, way));
  }
  const double slope = std::min(1.0, p / o_.max_slope_rad);
  return std::min(v, o_.max_speed_mps * (1.0 - (1.0 - o_.slope_speed_factor) * slope));
}

double BandController::turn_in_place(double e) const noexcept {
  // The fastest turn that can still stop on the target: ω = √(2 α |e|), capped.
  const double w =
      std::min(o_.max_turn_rate_radps, std::sqrt(2.0 * o_.max_turn_accel_radps2 * std::fabs(e)));
  return e >= 0.0 ? w : -w;
}

VelocityCommand BandController::limit(const VelocityCommand& want, const VelocityCommand& cur,
                                      double dt, double decel) const noexcept {
  VelocityCommand out;
  const double v = std::clamp(want.linear_mps, -o_.max_speed_mps, o_.max_speed_mps);
  const double w = std::clamp(want.angular_radps, -o_.max_turn_rate_radps, o_.max_turn_rate_radps);
  // Speeding up (in magnitude) is limited by the acceleration, slowing down by `decel`.
  const bool slowing = std::fabs(v) < std::fabs(cur.linear_mps) || v * cur.linear_mps < 0.0;
  const double dv = (slowing ? decel : o_.max_accel_mps2) * dt;
  out.linear_mps = std::clamp(v, cur.linear_mps - dv, cur.linear_mps + dv);
  const double dw = o_.max_turn_accel_radps2 * dt;
  out.angular_radps = std::clamp(w, cur.angular_radps - dw, cur.angular_radps + dw);
  return out;
}

bool BandController::early_goal_turn(const Pose2D& robot, std::span<const Bubble> band,
                                     std::optional<double> goal_yaw, double v) const noexcept {
  if (o_.early_goal_turn_lag_s < 0.0 || !goal_yaw || state_ != ControlState::kFollowing ||
      !(v > 0.0)) {
    return false;
  }
  if (std::fabs(angle_diff(*goal_yaw, robot.yaw_rad)) <= o_.yaw_goal_tolerance_rad) return false;
  const Point2D end = band.back().center;
  if (dist(point_along(band, o_.lookahead_m), end) > 1e-9) return false;  // not the last stretch
  // The stop must end inside the tolerance whether the base lags the command or follows it at
  // once: the roll is v²/(2a), plus up to v·lag.
  const double a = o_.max_decel_mps2;
  const double bend_m = o_.max_turn_accel_radps2 * v * v * v * v / (24.0 * a * a * a);
  auto stop_ok = [&](double roll_m) {
    const Point2D stop{robot.x_m + roll_m * std::cos(robot.yaw_rad),
                       robot.y_m + roll_m * std::sin(robot.yaw_rad)};
    return dist(stop, end) + bend_m <= o_.xy_goal_tolerance_m;
  };
  const double roll_m = v * v / (2.0 * a);
  return stop_ok(roll_m) && stop_ok(roll_m + v * o_.early_goal_turn_lag_s);
}

ControlOutput BandController::compute(const Pose2D& robot, std::span<const Bubble> band,
                                      bool band_ok, bool band_ends_at_goal,
                                      std::optional<double> goal_yaw, const VelocityCommand& cur,
                                      double pitch, double dt, double free_way_m) noexcept {
  ControlOutput out;
  if (!(dt > 0.0) || !std::isfinite(dt)) dt = 0.0;
  if (!band_ok || band.empty()) {
    // Stop as fast as allowed, never by a jump the base cannot follow.
    const bool moving = cur.linear_mps != 0.0 || cur.angular_radps != 0.0;
    state_ = band.empty() && !moving ? ControlState::kIdle : ControlState::kStopping;
    out.cmd = limit({0.0, 0.0}, cur, dt, o_.emergency_decel_mps2);
    const double dw = std::max(o_.max_turn_accel_radps2, o_.emergency_decel_mps2) * dt;
    out.cmd.angular_radps = std::clamp(0.0, cur.angular_radps - dw, cur.angular_radps + dw);
    out.state = state_;
    return out;
  }
  if (state_ == ControlState::kIdle || state_ == ControlState::kStopping) {
    state_ = ControlState::kTurningAtStart;
  }
  const Point2D here{robot.x_m, robot.y_m};
  const Point2D end = band.back().center;
  const double to_end = dist(here, end);

  // Goal region: once inside, stay (no chasing the tolerance as the robot turns).
  if (band_ends_at_goal &&
      (to_end <= o_.xy_goal_tolerance_m || state_ == ControlState::kTurningAtGoal ||
       state_ == ControlState::kGoalReached ||
       early_goal_turn(robot, band, goal_yaw, cur.linear_mps))) {
    const double e = goal_yaw ? angle_diff(*goal_yaw, robot.yaw_rad) : 0.0;
    out.heading_error_rad = e;
    // Turned early (still rolling towards the goal): reached once inside the xy tolerance or
    // stopped, not while still outside it and moving.
    const bool arrived = to_end <= o_.xy_goal_tolerance_m || cur.linear_mps == 0.0;
    if (state_ == ControlState::kGoalReached ||
        (std::fabs(e) <= o_.yaw_goal_tolerance_rad && arrived)) {
      state_ = ControlState::kGoalReached;
      out.cmd = limit({0.0, 0.0}, cur, dt, o_.max_decel_mps2);
      const double dw = o_.max_turn_accel_radps2 * dt;
      out.cmd.angular_radps = std::clamp(0.0, cur.angular_radps - dw, cur.angular_radps + dw);
    } else {
      state_ = ControlState::kTurningAtGoal;
      out.cmd = limit({0.0, turn_in_place(e)}, cur, dt, o_.max_decel_mps2);
    }
    out.state = state_;
    return out;
  }

  // Steer for the carrot on the band.
  const Point2D carrot = point_along(band, o_.lookahead_m);
  const double bearing = std::atan2(carrot.y_m - robot.y_m, carrot.x_m - robot.x_m);
  const double e = dist(carrot, here) > 1e-6 ? angle_diff(bearing, robot.yaw_rad) : 0.0;
  out.heading_error_rad = e;
  if (state_ == ControlState::kFollowing && std::fabs(e) > o_.rotate_in_place_above_rad) {
    state_ = ControlState::kTurningAtStart;  // the band turned sharply: turn in place again
  }
  if (state_ == ControlState::kTurningAtStart) {
    const bool aligned = std::fabs(e) <= o_.rotate_in_place_until_rad;
    // Already rolling and roughly aligned: just steer.
    const bool rolling =
        std::fabs(e) <= o_.rotate_in_place_above_rad && std::fabs(cur.linear_mps) > 0.05;
    // Room around: roll off on the turn's last part.
    const bool roll_off =
        std::fabs(e) <= o_.roll_off_heading_rad && band.front().radius_m >= o_.roll_off_clearance_m;
    if (!aligned && !rolling && !roll_off) {
      out.cmd = limit({0.0, turn_in_place(e)}, cur, dt, o_.max_decel_mps2);
      out.state = state_;
      return out;
    }
    state_ = ControlState::kFollowing;
  }

  // Speed limit: obstacles (the robot's own bubble), slope, and stopping at the band's end.
  double vmax = clearance_slope_limit(band.front().radius_m, pitch, free_way_m);
  // Reach the end of the band (the goal, or a temporary end) at zero speed.
  const double short_m = band_ends_at_goal ? o_.goal_stop_short_m : 0.0;
  vmax = std::min(vmax, std::sqrt(2.0 * o_.max_decel_mps2 * std::max(0.0, to_end - short_m)));
  out.speed_limit_mps = vmax;
  // Forward speed falls with the heading error beyond the dead band; the turn follows the error.
  const double d = o_.heading_slow_deadband_rad;
  const double beyond = std::max(0.0, std::fabs(e) - d) / (o_.rotate_in_place_above_rad - d);
  const double v = vmax * std::max(0.0, std::cos(e)) * std::max(0.0, 1.0 - 0.5 * beyond);
  double w = o_.heading_gain * e;
  if (band_ends_at_goal && goal_yaw && o_.goal_approach_miss_fraction > 0.0 &&
      dist(carrot, end) <= 1e-9) {
    // Straight on from here passes the goal at to_end·|sin e| (ahead only: |e| < π/2).
    const double turn_to_goal = angle_diff(*goal_yaw, robot.yaw_rad);
    const double miss_m = to_end * std::fabs(std::sin(e));
    if (w * turn_to_goal < 0.0 && std::fabs(e) < 0.5 * std::numbers::pi &&
        miss_m <= o_.goal_approach_miss_fraction * o_.xy_goal_tolerance_m) {
      w = 0.0;
    }
  }
  out.cmd = limit({v, w}, cur, dt, o_.max_decel_mps2);
  out.state = state_;
  return out;
}

}  // namespace incline::core
