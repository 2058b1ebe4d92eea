#include "core/local_planner/band_controller.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace incline::core {
namespace {

double dist(Point2D a, Point2D b) noexcept {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

double sq(double x) noexcept {
  return x * x;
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

double BandController::clearance_speed(double r) const noexcept {
  const double s =
      std::clamp((r - o_.stop_clearance_m) / (o_.slow_clearance_m - o_.stop_clearance_m), 0.0, 1.0);
  const double lo = std::min(o_.min_speed_near_obstacles_mps, o_.max_speed_mps);
  return lo + s * (o_.max_speed_mps - lo);
}

double BandController::curvature_speed(double k) const noexcept {
  k = std::fabs(k);
  if (!(k > 1e-9)) return o_.max_speed_mps;
  return std::min({o_.max_speed_mps, std::sqrt(o_.max_lateral_accel_mps2 / k),
                   o_.turn_rate_fraction * o_.max_turn_rate_radps / k});
}

SpeedLimit BandController::speed_limit(std::span<const Bubble> band, double to_end,
                                       double pitch) const noexcept {
  SpeedLimit out;
  const double slope = std::min(1.0, std::fabs(pitch) / o_.max_slope_rad);
  out.slope_mps = o_.max_speed_mps * (1.0 - (1.0 - o_.slope_speed_factor) * slope);
  // At the profile's deceleration too: braking at the base's limit, its lag overshoots the end.
  out.band_end_mps = std::sqrt(2.0 * o_.profile_decel_mps2 * std::max(0.0, to_end));
  out.clearance_mps = band.empty() ? 0.0 : clearance_speed(band.front().radius_m);
  out.curvature_mps = o_.max_speed_mps;
  if (band.size() >= 2) {
    // Resample the band every `step` metres (points and interpolated free radii), one pass.
    const double step = std::max(0.01, o_.profile_step_m);
    const int n_max = std::min(kMaxProfilePoints,
                               static_cast<int>(std::max(0.0, o_.profile_length_m) / step) + 2);
    std::array<Point2D, kMaxProfilePoints> pts;
    std::array<double, kMaxProfilePoints> rad;
    int n = 0;
    double seg_start = 0.0;  // arc length at band[i - 1]
    for (std::size_t i = 1; i < band.size() && n < n_max; ++i) {
      const Point2D a = band[i - 1].center;
      const Point2D b = band[i].center;
      const double l = dist(a, b);
      while (n < n_max && static_cast<double>(n) * step <= seg_start + l) {
        const double t = l > 0.0 ? (static_cast<double>(n) * step - seg_start) / l : 0.0;
        pts[static_cast<std::size_t>(n)] = {a.x_m + t * (b.x_m - a.x_m),
                                            a.y_m + t * (b.y_m - a.y_m)};
        rad[static_cast<std::size_t>(n)] =
            band[i - 1].radius_m + t * (band[i].radius_m - band[i - 1].radius_m);
        ++n;
      }
      seg_start += l;
    }
    const double a2 = 2.0 * o_.profile_decel_mps2;
    const int half = std::max(1, static_cast<int>(std::lround(0.5 * o_.curvature_window_m / step)));
    for (int k = 0; k < n; ++k) {
      const double s = static_cast<double>(k) * step;
      const auto ku = static_cast<std::size_t>(k);
      out.clearance_mps =
          std::min(out.clearance_mps, std::sqrt(sq(clearance_speed(rad[ku])) + a2 * s));
      if (k - half < 0 || k + half >= n) continue;
      const Point2D p0 = pts[static_cast<std::size_t>(k - half)];
      const Point2D p1 = pts[ku];
      const Point2D p2 = pts[static_cast<std::size_t>(k + half)];
      const double h0 = std::atan2(p1.y_m - p0.y_m, p1.x_m - p0.x_m);
      const double h1 = std::atan2(p2.y_m - p1.y_m, p2.x_m - p1.x_m);
      // The two chords' headings are the tangents at their midpoints, half·step apart.
      const double kappa = std::fabs(angle_diff(h1, h0)) / (static_cast<double>(half) * step);
      out.curvature_mps =
          std::min(out.curvature_mps, std::sqrt(sq(curvature_speed(kappa)) + a2 * s));
    }
  }
  out.limit_mps = std::min({out.slope_mps, out.clearance_mps, out.curvature_mps, out.band_end_mps});
  return out;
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

ControlOutput BandController::compute(const Pose2D& robot, std::span<const Bubble> band,
                                      bool band_ok, bool band_ends_at_goal,
                                      std::optional<double> goal_yaw, const VelocityCommand& cur,
                                      double pitch, double dt) noexcept {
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
       state_ == ControlState::kGoalReached)) {
    const double e = goal_yaw ? angle_diff(*goal_yaw, robot.yaw_rad) : 0.0;
    out.heading_error_rad = e;
    if (state_ == ControlState::kGoalReached || std::fabs(e) <= o_.yaw_goal_tolerance_rad) {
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
    if (std::fabs(e) <= o_.rotate_in_place_until_rad) {
      state_ = ControlState::kFollowing;
    } else if (std::fabs(e) <= o_.rotate_in_place_above_rad && std::fabs(cur.linear_mps) > 0.05) {
      state_ = ControlState::kFollowing;  // already rolling and roughly aligned: just steer
    } else {
      out.cmd = limit({0.0, turn_in_place(e)}, cur, dt, o_.max_decel_mps2);
      out.state = state_;
      return out;
    }
  }

  // Speed limit: slope, the band ahead (clearance, turns), stopping at the band's end.
  const SpeedLimit sl = speed_limit(band, to_end, pitch);
  double vmax = sl.limit_mps;
  // The arc to the carrot (pure pursuit): curvature 2 sin(e) / distance.
  const double d_carrot = dist(carrot, here);
  const double k_arc = d_carrot > 1e-6 ? 2.0 * std::sin(e) / d_carrot : 0.0;
  vmax = std::min(vmax, curvature_speed(k_arc));
  out.speed_limit_mps = vmax;
  const double v_want = vmax * std::max(0.0, std::cos(e));
  // The turn: on the arc at the speed the base will have next cycle, and at least the
  // proportional correction (which dominates at low speed, where the arc asks for little).
  const double dv_up = o_.max_accel_mps2 * dt;
  const double dv_down = o_.max_decel_mps2 * dt;
  const double v_next = std::clamp(v_want, cur.linear_mps - dv_down, cur.linear_mps + dv_up);
  const double w_arc = std::max(0.0, v_next) * k_arc;
  const double w_p = o_.heading_gain * e;
  const double w = std::fabs(w_arc) > std::fabs(w_p) ? w_arc : w_p;
  out.cmd = limit({v_want, w}, cur, dt, o_.max_decel_mps2);
  out.state = state_;
  return out;
}

}  // namespace incline::core
