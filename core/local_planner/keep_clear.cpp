#include "core/local_planner/keep_clear.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/arrival.h"

namespace incline::core {

Expected<void> KeepClear::init(const KeepClearOptions& o) {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!pos(o.robot_radius_m)) return Error{"keep_clear: robot_radius_m must be > 0"};
  if (!pos(o.watch_gap_m)) return Error{"keep_clear: watch_gap_m must be > 0"};
  if (!pos(o.approach_speed_mps)) return Error{"keep_clear: approach_speed_mps must be > 0"};
  if (!pos(o.rate_window_s)) return Error{"keep_clear: rate_window_s must be > 0"};
  if (!pos(o.yield_time_s)) return Error{"keep_clear: yield_time_s must be > 0"};
  if (!(std::isfinite(o.back_off_gap_m) && o.back_off_gap_m >= 0.0 &&
        o.back_off_gap_m < o.watch_gap_m)) {
    return Error{"keep_clear: back_off_gap_m must be in [0, watch_gap_m)"};
  }
  if (!pos(o.back_off_speed_mps)) return Error{"keep_clear: back_off_speed_mps must be > 0"};
  if (!(std::isfinite(o.hold_s) && o.hold_s >= 0.0)) {
    return Error{"keep_clear: hold_s must be >= 0"};
  }
  if (!(std::isfinite(o.min_alignment) && o.min_alignment >= 0.0 && o.min_alignment <= 1.0)) {
    return Error{"keep_clear: min_alignment must be in [0, 1]"};
  }
  if (!(std::isfinite(o.escape_gap_m) && o.escape_gap_m < o.back_off_gap_m)) {
    return Error{"keep_clear: escape_gap_m must be finite and below back_off_gap_m"};
  }
  if (!pos(o.escape_speed_mps) || !pos(o.escape_turn_rate_radps)) {
    return Error{"keep_clear: escape_speed_mps and escape_turn_rate_radps must be > 0"};
  }
  if (!pos(o.back_off_time_s) || !(std::isfinite(o.stop_path_gap_m) && o.stop_path_gap_m >= 0.0)) {
    return Error{"keep_clear: back_off_time_s must be > 0 and stop_path_gap_m >= 0"};
  }
  if (!pos(o.brake_decel_mps2) || !pos(o.reaction_s) ||
      !(std::isfinite(o.emergency_margin_m) && o.emergency_margin_m >= 0.0)) {
    return Error{
        "keep_clear: brake_decel_mps2 and reaction_s must be > 0, emergency_margin_m >= 0"};
  }
  if (!pos(o.room_m) || !pos(o.accel_mps2) || !pos(o.decel_mps2) || !pos(o.gradient_step_m)) {
    return Error{"keep_clear: room_m, accel_mps2, decel_mps2 and gradient_step_m must be > 0"};
  }
  if (o.watch_path) {
    if (!pos(o.path_watch_m) || !pos(o.path_step_m)) {
      return Error{"keep_clear: path_watch_m and path_step_m must be > 0"};
    }
    if (!(std::isfinite(o.conflict_gap_m) && o.conflict_gap_m >= 0.0) ||
        !(std::isfinite(o.standoff_m) && o.standoff_m >= 0.0) ||
        !(std::isfinite(o.reaction_s) && o.reaction_s >= 0.0)) {
      return Error{"keep_clear: conflict_gap_m, standoff_m and reaction_s must be >= 0"};
    }
    if (!pos(o.prediction_horizon_s) || !pos(o.stop_decel_mps2) || !pos(o.min_arrival_speed_mps) ||
        !pos(o.max_obstacle_speed_mps)) {
      return Error{
          "keep_clear: prediction_horizon_s, stop_decel_mps2, min_arrival_speed_mps and "
          "max_obstacle_speed_mps must be > 0"};
    }
    if (!(std::isfinite(o.commit_margin_mps) && o.commit_margin_mps >= 0.0) ||
        !(std::isfinite(o.max_oncoming_fraction) && o.max_oncoming_fraction >= -1.0 &&
          o.max_oncoming_fraction <= 1.0)) {
      return Error{
          "keep_clear: commit_margin_mps must be >= 0 and max_oncoming_fraction in [-1, 1]"};
    }
    if (o.path_watch_m / o.path_step_m > static_cast<double>(kMaxProbes) + 1e-9) {
      return Error{"keep_clear: path_watch_m / path_step_m must be at most 32 points"};
    }
  }
  if (o.watch_movers) {
    if (!pos(o.mover_watch_m) || !pos(o.path_step_m) || !pos(o.mover_horizon_s) ||
        !pos(o.min_arrival_speed_mps) || !pos(o.stop_decel_mps2)) {
      return Error{
          "keep_clear: mover_watch_m, path_step_m, mover_horizon_s, min_arrival_speed_mps and "
          "stop_decel_mps2 must be > 0"};
    }
    if (o.mover_watch_m / o.path_step_m > static_cast<double>(kMaxMoverProbes) + 1e-9) {
      return Error{"keep_clear: mover_watch_m / path_step_m must be at most 64 points"};
    }
    if (!(std::isfinite(o.mover_margin_m) && o.mover_margin_m >= 0.0) ||
        !(std::isfinite(o.mover_time_margin_s) && o.mover_time_margin_s >= 0.0) ||
        !(std::isfinite(o.standoff_m) && o.standoff_m >= 0.0)) {
      return Error{"keep_clear: mover_margin_m, mover_time_margin_s and standoff_m must be >= 0"};
    }
  }
  if (!(std::isfinite(o.mover_memory_s) && o.mover_memory_s >= 0.0) ||
      !(std::isfinite(o.mover_reacquire_m) && o.mover_reacquire_m >= 0.0)) {
    return Error{"keep_clear: mover_memory_s and mover_reacquire_m must be >= 0"};
  }
  if (o.leave_mover_paths) {
    if (!pos(o.mover_path_horizon_s) || !pos(o.leave_speed_mps) ||
        !pos(o.leave_reverse_speed_mps) || !pos(o.leave_check_max_m) ||
        !(std::isfinite(o.leave_turn_rate_radps) && o.leave_turn_rate_radps >= 0.0)) {
      return Error{
          "keep_clear: mover_path_horizon_s, leave_speed_mps, leave_reverse_speed_mps and "
          "leave_check_max_m must be > 0, leave_turn_rate_radps >= 0"};
    }
    if (!(std::isfinite(o.mover_path_margin_m) && o.mover_path_margin_m >= 0.0) ||
        !(std::isfinite(o.leave_standoff_m) && o.leave_standoff_m >= 0.0) ||
        !(std::isfinite(o.mover_time_margin_s) && o.mover_time_margin_s >= 0.0) ||
        !pos(o.stop_decel_mps2) ||
        !(std::isfinite(o.commit_margin_mps) && o.commit_margin_mps >= 0.0)) {
      return Error{
          "keep_clear: mover_path_margin_m, leave_standoff_m, mover_time_margin_s and "
          "commit_margin_mps must be >= 0, stop_decel_mps2 > 0"};
    }
  }
  o_ = o;
  reset();
  return {};
}

double KeepClear::stopping_speed(double d) const noexcept {
  // v·t_r + v²/(2a) = d  ⇒  v = −a·t_r + √((a·t_r)² + 2·a·d).
  const double a = o_.stop_decel_mps2;
  const double at = a * o_.reaction_s;
  return std::max(0.0, -at + std::sqrt(at * at + 2.0 * a * std::max(0.0, d)));
}

double KeepClear::watch_path(double now_s, const Pose2D& robot, const VelocityCommand& req,
                             const ClearanceMap& c, std::span<const Bubble> band,
                             double& conflict_m, Point2D& obstacle_v) noexcept {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  conflict_m = kInf;
  obstacle_v = {};
  if (probe_count_ > 0 && now_s < probes_[(probe_head_ + kProbeHistory - 1) % kProbeHistory].t_s) {
    probe_count_ = 0;  // time jump
  }
  // The set from about one window ago (the oldest inside it, at least half a window old).
  const ProbeSet* old = nullptr;
  for (std::size_t k = probe_count_; k >= 1; --k) {  // oldest first
    const ProbeSet& s = probes_[(probe_head_ + kProbeHistory - k) % kProbeHistory];
    if (now_s - s.t_s <= o_.rate_window_s + 1e-9) {
      if (now_s - s.t_s >= 0.5 * o_.rate_window_s) old = &s;
      break;
    }
  }
  const double hx = std::cos(robot.yaw_rad);
  const double hy = std::sin(robot.yaw_rad);
  if (old != nullptr && req.linear_mps > 0.0) {
    const double span = now_s - old->t_s;
    // The band slows near the obstacle: count on its slowest speed, not on this one.
    const double v_ref = o_.min_arrival_speed_mps;
    // The obstacles' velocity, least squares over the approached points: at a point the
    // clearance falls at v·u, u the clearance gradient there (away from the obstacle).
    double axx = 0.0, axy = 0.0, ayy = 0.0, bx = 0.0, by = 0.0;
    const double h = o_.gradient_step_m;
    for (int k = 0; k < old->count; ++k) {
      const auto ku = static_cast<std::size_t>(k);
      const Point2D p = old->point[ku];
      const double dx = p.x_m - robot.x_m;
      const double dy = p.y_m - robot.y_m;
      if (dx * hx + dy * hy <= 0.0)
        continue;  // passed already (the robot's own spot is the
                   // nearest-gap rule's)
      const double now_c = c.clearance_m(p.x_m, p.y_m);
      const double rate =
          std::min((old->clearance_m[ku] - now_c) / span, o_.max_obstacle_speed_mps);
      if (!(rate > o_.approach_speed_mps)) continue;
      const double gx = c.clearance_m(p.x_m + h, p.y_m) - c.clearance_m(p.x_m - h, p.y_m);
      const double gy = c.clearance_m(p.x_m, p.y_m + h) - c.clearance_m(p.x_m, p.y_m - h);
      const double gn = std::hypot(gx, gy);
      if (gn > 1e-9) {
        const double ux = gx / gn;
        const double uy = gy / gn;
        axx += ux * ux;
        axy += ux * uy;
        ayy += uy * uy;
        bx += rate * ux;
        by += rate * uy;
      }
      const double d = std::hypot(dx, dy);
      if (d >= conflict_m) continue;
      // Until the footprint has passed the point (arrival + its diameter), at most the horizon.
      const double t_pass =
          std::min((d + 2.0 * o_.robot_radius_m) / v_ref, o_.prediction_horizon_s);
      const double predicted_gap = now_c - o_.robot_radius_m - rate * t_pass;
      if (predicted_gap < o_.conflict_gap_m) conflict_m = d;
    }
    const double det = axx * ayy - axy * axy;
    const double tr = axx + ayy;
    if (det > 0.05 * tr * tr) {
      obstacle_v = {(ayy * bx - axy * by) / det, (axx * by - axy * bx) / det};
    } else if (tr > 0.0) {
      // All gradients alike (an obstacle straight ahead or behind): along them.
      obstacle_v = {bx / tr, by / tr};
    }
  }
  // This cycle's probes, world-fixed: along the band (or the heading) from the robot.
  ProbeSet& s = probes_[probe_head_];
  s.t_s = now_s;
  s.count = 0;
  const double step = o_.path_step_m;
  const int n = std::min(static_cast<int>(kMaxProbes), static_cast<int>(o_.path_watch_m / step));
  for (int k = 1; k <= n; ++k) {
    const double along = static_cast<double>(k) * step;
    Point2D p{robot.x_m + along * hx, robot.y_m + along * hy};
    if (band.size() >= 2) p = BandController::point_along(band, along);
    const auto i = static_cast<std::size_t>(s.count);
    s.point[i] = p;
    s.clearance_m[i] = c.clearance_m(p.x_m, p.y_m);
    ++s.count;
  }
  probe_head_ = (probe_head_ + 1) % kProbeHistory;
  probe_count_ = std::min(probe_count_ + 1, kProbeHistory);
  if (!(conflict_m < kInf)) return kInf;
  return stopping_speed(conflict_m - o_.standoff_m);
}

bool KeepClear::mover_conflict(double now_s, const Pose2D& robot, const VelocityCommand& req,
                               const VelocityCommand& cur, std::span<const Bubble> band,
                               std::span<const TrackedObstacle> movers, double& conflict_m,
                               bool& clears, std::uint32_t& id) const noexcept {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  conflict_m = kInf;
  clears = false;
  id = 0;
  const double hx = std::cos(robot.yaw_rad);
  const double hy = std::sin(robot.yaw_rad);
  const double step = o_.path_step_m;
  const int n = std::min(kMaxMoverProbes, static_cast<int>(o_.mover_watch_m / step + 1e-9));
  const double v_slow = o_.min_arrival_speed_mps;
  const double v_now = std::max(0.0, cur.linear_mps);
  const double v_fast = std::max({v_now, req.linear_mps, v_slow});
  const double H = o_.mover_horizon_s;
  // The band's points once per cycle, shared by every mover (each point_along() walks the band
  // from its start).
  std::array<Point2D, kMaxMoverProbes + 1> pts;
  bool have_pts = false;
  for (const TrackedObstacle& m : movers) {
    if (!m.moving) continue;
    if (!have_pts) {
      for (int k = 0; k <= n; ++k) {
        const double along = static_cast<double>(k) * step;
        Point2D p{robot.x_m + along * hx, robot.y_m + along * hy};
        if (band.size() >= 2) p = BandController::point_along(band, along);
        pts[static_cast<std::size_t>(k)] = p;
      }
      have_pts = true;
    }
    // Where the mover is now (the track is as of its last scan).
    const double lag = std::clamp(now_s - m.last_seen_s, 0.0, 0.5);
    const double mx = m.position.x_m + m.velocity.x_m * lag;
    const double my = m.position.y_m + m.velocity.y_m * lag;
    const double vx = m.velocity.x_m;
    const double vy = m.velocity.y_m;
    const double R = o_.robot_radius_m + m.radius_m + o_.mover_margin_m;
    const double a = vx * vx + vy * vy;
    // The first stretch of the path the mover's disc sweeps within the horizon.
    double s_in = kInf;
    double s_out = kInf;
    double m_in = kInf;
    double m_out = -kInf;
    for (int k = 0; k <= n; ++k) {
      const double along = static_cast<double>(k) * step;
      const Point2D& p = pts[static_cast<std::size_t>(k)];
      const double dx = mx - p.x_m;
      const double dy = my - p.y_m;
      const double c = dx * dx + dy * dy - R * R;
      double t1 = 0.0;
      double t2 = 0.0;
      bool hit = false;
      if (a < 1e-12) {
        hit = c < 0.0;
        t2 = H;
      } else {
        const double b = 2.0 * (dx * vx + dy * vy);
        const double disc = b * b - 4.0 * a * c;
        if (disc >= 0.0) {
          const double sq = std::sqrt(disc);
          t1 = std::max(0.0, (-b - sq) / (2.0 * a));
          t2 = std::min(H, (-b + sq) / (2.0 * a));
          hit = t1 <= t2;
        }
      }
      if (hit) {
        if (!(s_in < kInf)) s_in = along;
        s_out = along;
        m_in = std::min(m_in, t1);
        m_out = std::max(m_out, t2);
      } else if (s_in < kInf) {
        break;  // the first stretch ends
      }
    }
    if (!(s_in < kInf)) continue;
    // The stretch starts somewhere after the last point outside it.
    s_in = std::max(0.0, s_in - step);
    // The robot's passage through the stretch: entering at its fastest, leaving at its
    // slowest; a conflict when that overlaps the mover's passage (with the time margin).
    const double r_in = s_in / v_fast;
    const double r_out = s_out / v_slow;
    const double tm = o_.mover_time_margin_s;
    if (r_in > m_out + tm || r_out < m_in - tm) continue;
    if (s_in < conflict_m) {
      conflict_m = s_in;
      id = m.id;
      // At the speed the band asks for (reached at accel_mps2), not slower than now.
      const double v_go = std::max(v_now, req.linear_mps);
      double t_clear = kInf;
      if (v_go > 1e-3) {
        const double s_acc = (v_go * v_go - v_now * v_now) / (2.0 * o_.accel_mps2);
        t_clear =
            s_out <= s_acc
                ? (-v_now + std::sqrt(v_now * v_now + 2.0 * o_.accel_mps2 * s_out)) / o_.accel_mps2
                : (v_go - v_now) / o_.accel_mps2 + (s_out - s_acc) / v_go;
      }
      // Too late to stop standoff_m short (at the base's braking limit): crossing ahead of
      // the mover without the margin beats standing in its way.
      const bool late = normal_stop_m(v_now) > s_in - o_.standoff_m;
      clears = t_clear + (late ? 0.0 : tm) < m_in;
    }
  }
  return conflict_m < kInf;
}

bool KeepClear::mover_path(double now_s, const Pose2D& robot, const TrackedObstacle& m,
                           MoverPath& p) const noexcept {
  const double speed = std::hypot(m.velocity.x_m, m.velocity.y_m);
  if (!m.moving || !(speed > 1e-3) || !std::isfinite(speed)) return false;
  const double lag = std::clamp(now_s - m.last_seen_s, 0.0, 0.5);
  p.id = m.id;
  p.mover = {m.position.x_m + m.velocity.x_m * lag, m.position.y_m + m.velocity.y_m * lag};
  p.speed_mps = speed;
  p.u = {m.velocity.x_m / speed, m.velocity.y_m / speed};
  p.n = {-p.u.y_m, p.u.x_m};
  const double rx = robot.x_m - p.mover.x_m;
  const double ry = robot.y_m - p.mover.y_m;
  p.along_m = rx * p.u.x_m + ry * p.u.y_m;
  p.lat_m = rx * p.n.x_m + ry * p.n.y_m;
  p.mover_radius_m = m.radius_m;
  p.half_m = o_.robot_radius_m + m.radius_m + o_.mover_path_margin_m;
  return true;
}

double KeepClear::arrival_s(const MoverPath& p, double along) const noexcept {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  if (along < -p.half_m) return kInf;  // behind it: it walks away
  const double t = std::max(0.0, along - p.half_m) / p.speed_mps;
  return t > o_.mover_path_horizon_s ? kInf : t;
}

double KeepClear::crossing_arrival_s(const MoverPath& p, double along_a,
                                     double along_b) const noexcept {
  // Behind the mover all the way: it walks away. Else from where it is nearest ahead.
  if (std::max(along_a, along_b) < -p.half_m) return std::numeric_limits<double>::infinity();
  return arrival_s(p, std::max(-p.half_m, std::min(along_a, along_b)));
}

double KeepClear::accelerated_m(double t_s, double v0, double v) const noexcept {
  const double a = o_.accel_mps2;
  const double t_acc = (v - v0) / a;
  if (t_s <= t_acc) return v0 * t_s + 0.5 * a * t_s * t_s;
  return v0 * t_acc + 0.5 * a * t_acc * t_acc + v * (t_s - t_acc);
}

double KeepClear::travel_s(double s, double v0, double v) const noexcept {
  v = std::max(v, v0);
  if (!(v > 1e-3)) return std::numeric_limits<double>::infinity();
  return earliest_arrival_s(s, v0, v, o_.accel_mps2);
}

bool KeepClear::way_out_free(const ClearanceMap& c, const Pose2D& robot, double dir, double s,
                             const MoverPath& p) const noexcept {
  const double hx = dir * std::cos(robot.yaw_rad);
  const double hy = dir * std::sin(robot.yaw_rad);
  const double step = std::max(0.01, o_.gradient_step_m);
  const double d = std::min(s, o_.leave_check_max_m);
  if (!(d >= 0.0)) return false;
  const int n = static_cast<int>(std::ceil(d / step));
  for (int k = 1; k <= n; ++k) {
    const double t = std::min(static_cast<double>(k) * step, d);
    const double px = robot.x_m + t * hx;
    const double py = robot.y_m + t * hy;
    // Beyond the rolling costmap nothing is known (its clearance reads 0): the way is checked
    // as far as the window reaches, and again every cycle as it rolls with the robot.
    if (!c.covers(px, py)) break;
    const double cl = c.clearance_m(px, py);
    if (cl - o_.robot_radius_m > o_.stop_path_gap_m) continue;
    // The nearest obstacle there is the mover itself (its marks on the costmap): the way out
    // leads away from it, the strip's geometry says how far.
    const double dm = std::hypot(px - p.mover.x_m, py - p.mover.y_m) - p.mover_radius_m;
    if (dm <= cl + 0.15) continue;
    return false;
  }
  return true;
}

KeepClear::MoverPaths KeepClear::mover_paths(double now_s, const Pose2D& robot,
                                             const VelocityCommand& req, const VelocityCommand& cur,
                                             const ClearanceMap& c,
                                             std::span<const TrackedObstacle> movers,
                                             double prev_dir) const noexcept {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr double kMinLateral = 0.05;  // |sin| below this: driving straight never leaves
  constexpr double kMinCrossing = 0.5;  // |sin| from this: driving straight on crosses the line
  MoverPaths r;
  double best_t = kInf;
  const double hx = std::cos(robot.yaw_rad);
  const double hy = std::sin(robot.yaw_rad);
  const double v_now = cur.linear_mps;
  const double tm = o_.mover_time_margin_s;
  const double dir_r = req.linear_mps >= 0.0 ? 1.0 : -1.0;
  const double v_req = std::fabs(req.linear_mps);
  for (const TrackedObstacle& m : movers) {
    MoverPath p;
    if (!mover_path(now_s, robot, m, p)) continue;
    const double l = hx * p.n.x_m + hy * p.n.y_m;   // heading across the line
    const double cl = hx * p.u.x_m + hy * p.u.y_m;  // heading along it
    const bool inside = std::fabs(p.lat_m) < p.half_m && p.along_m >= -p.half_m;
    // The strip's half-width less the distance between the robot's centre and the mover's —
    // of where it is and where it will be `margin_s` later — at its worst while the robot
    // moves along its heading as `s_at(t)` (metres driven by time t) until `s_at` reaches
    // `s_out`: 0 when the footprint stays the half-width clear all along (or the horizon
    // ends), negative by how deep the mover would come in.
    auto worst_along = [&](auto&& s_at, double dir, double s_out, double margin_s) {
      const double ahead = p.speed_mps * margin_s;
      constexpr double kStep = 0.05;
      const int steps = static_cast<int>(o_.mover_path_horizon_s / kStep + 1e-9);
      double worst = 0.0;
      for (int k = 0; k <= steps; ++k) {
        const double t = k * kStep;
        const double s_t = s_at(t);
        if (s_t >= s_out) break;  // out of the strip
        const double along = p.along_m + dir * cl * s_t - p.speed_mps * t;
        const double lat = p.lat_m + dir * l * s_t;
        const double da = along - std::clamp(along, 0.0, ahead);
        worst = std::min(worst, std::hypot(da, lat) - p.half_m);
      }
      return worst;
    };
    // Driving `dir` at up to `v` (from the present speed, braking first if that is the other
    // way) out of (or across) the strip, `s_out` ahead.
    auto drive_worst = [&](double dir, double v, double s_out, double margin_s) {
      const double v0 = dir * v_now;
      const double t_brake = v0 < 0.0 ? -v0 / o_.brake_decel_mps2 : 0.0;
      const double u0 = std::max(0.0, v0);
      const double vm = std::max(v, u0);
      return worst_along(
          [&](double t) { return accelerated_m(std::max(0.0, t - t_brake), u0, vm); }, dir, s_out,
          margin_s);
    };
    // Whether that keeps the footprint the strip's half-width clear of the mover all along
    // (crossing ahead of it with `margin_s` to spare).
    auto in_time = [&](double dir, double v, double s_out, double margin_s) {
      return drive_worst(dir, v, s_out, margin_s) >= 0.0;
    };
    // Braking now from the present forward speed (the reaction, then brake_decel_mps2) and
    // then leaving the strip the better way — back out of it in reverse, or on across it
    // forwards (from standing: the leave speeds at accel_mps2) — `s_out` ahead: worst_along().
    auto stop_worst = [&](double s_out) {
      const double v0 = std::max(0.0, v_now);
      const double b = o_.brake_decel_mps2;
      const double t_stop = o_.reaction_s + v0 / b;
      const double s_stop = normal_stop_m(v0);
      auto leave_from_stop = [&](double sgn, double v_leave) {
        return worst_along(
            [&](double t) {
              if (t <= o_.reaction_s) return v0 * t;
              if (t <= t_stop) {
                const double tb = t - o_.reaction_s;
                return v0 * o_.reaction_s + v0 * tb - 0.5 * b * tb * tb;
              }
              return s_stop + sgn * accelerated_m(t - t_stop, 0.0, v_leave);
            },
            1.0, s_out, 0.0);
      };
      return std::max(leave_from_stop(-1.0, o_.leave_reverse_speed_mps),
                      leave_from_stop(1.0, o_.leave_speed_mps));
    };
    if (inside) {
      const double t_here = arrival_s(p, p.along_m);
      if (!(t_here < kInf)) continue;
      if (v_req > 1e-3 && std::fabs(l) >= kMinLateral) {
        const double side = dir_r * l > 0.0 ? 1.0 : -1.0;
        const double s_out = (p.half_m - side * p.lat_m) / std::fabs(l);
        // Crossing under way (the decision to cross was taken outside, perhaps too late to
        // stop): it only has to stay clear; starting from a stop needs the time margin.
        const bool under_way = dir_r * v_now > std::max(0.1, 0.5 * v_req);
        // (in_time() counts on the present speed where it is the higher: step_filter() keeps
        // it on the way out.)
        if (in_time(dir_r, v_req, s_out, under_way ? 0.0 : tm)) {
          r.driving_out = true;
          if (r.id == 0) r.id = p.id;
          continue;  // the band drives out of it in time
        }
      }
      // Under way forwards across it (a crossing decided on outside, or under a stop asked
      // for): on at the present speed where the way out below would brake (turning back is
      // not free), if that keeps nearer clear of the mover than braking and leaving from
      // where the brakes end (stop_worst()) and is predicted to pass it without contact.
      double v_on = 0.0;
      if (v_now > 0.1 && std::fabs(l) >= kMinCrossing && (v_req <= 1e-3 || dir_r > 0.0)) {
        const double side = l > 0.0 ? 1.0 : -1.0;
        const double s_out = (p.half_m - side * p.lat_m) / std::fabs(l);
        const double v = std::max(v_now, v_req);
        const double on = drive_worst(1.0, v, s_out, 0.0);
        // (A stop asked for is kept where stopping is no worse.)
        const bool better =
            on > -o_.mover_path_margin_m && ((v_req > 1e-3 && on >= 0.0) || on > stop_worst(s_out));
        if (better && way_out_free(c, robot, 1.0, s_out + normal_stop_m(v), p)) {
          v_on = v;
        }
      }
      if (t_here >= best_t && !(v_on > 0.0)) continue;
      // Forwards or in reverse, whichever leaves with more time to spare through free space.
      double best_score = -kInf;
      bool found = false;
      VelocityCommand way;
      for (const double dir : {1.0, -1.0}) {
        const double v_leave = dir > 0.0 ? o_.leave_speed_mps : o_.leave_reverse_speed_mps;
        // Already driving out this way faster: not slower (slower is longer in the mover's
        // way), while that speed's stop stays free; else at the leave speed.
        double v = std::max(v_leave, dir * v_now);
        double side = 0.0;
        double s_out = 0.0;
        if (std::fabs(l) >= kMinLateral) {
          side = dir * l > 0.0 ? 1.0 : -1.0;
          s_out = (p.half_m - side * p.lat_m) / std::fabs(l);
        } else {
          side = p.lat_m >= 0.0 ? 1.0 : -1.0;  // the nearer edge, turning on the way
          s_out = (p.half_m - std::fabs(p.lat_m)) / kMinLateral;
        }
        const double s_check = std::min(s_out, o_.leave_check_max_m);
        if (v > v_leave && !way_out_free(c, robot, dir, s_check + normal_stop_m(v), p)) {
          v = v_leave;
        }
        if (!way_out_free(c, robot, dir, s_check + normal_stop_m(v), p)) continue;
        const double along_b = p.along_m + dir * cl * s_out;
        const double t_arr = crossing_arrival_s(p, p.along_m, along_b);
        const double v0 = dir * v_now;
        const double t_need =
            (v0 < 0.0 ? -v0 / o_.brake_decel_mps2 : 0.0) + travel_s(s_out, std::max(0.0, v0), v);
        // The way chosen last cycle keeps its lead unless the other is clearly better
        // (switching ways costs a brake and a start).
        const double keep = dir == prev_dir ? o_.leave_switch_s : 0.0;
        const double score = (t_arr < kInf ? t_arr : 1e6) - t_need + keep;
        if (score <= best_score) continue;
        best_score = score;
        found = true;
        double w = 0.0;
        if (std::fabs(l) < 0.7 && std::fabs(cl) > 1e-6) {
          // d(dir·l)/dt = dir·cl·w: turn so that the heading crosses the line faster.
          w = side * dir * (cl > 0.0 ? 1.0 : -1.0) * o_.leave_turn_rate_radps;
        }
        way = {dir * v, w};
      }
      if (v_on > 0.0 && (!found || way.linear_mps < v_now)) {
        r.driving_out = true;
        r.keep_mps = std::max(r.keep_mps, v_on);
        if (r.id == 0) r.id = p.id;
        continue;
      }
      if (found && t_here < best_t) {
        r.leave = way;
        r.leaving = true;
        best_t = t_here;
        r.id = p.id;
      }
      continue;
    }
    // Outside: does the requested motion enter the strip, and cross it in time? A stop asked
    // for under way (the navigator's, replanning when the band breaks on the mover) is a
    // motion too: it may end inside the strip.
    const bool asked = v_req > 1e-3;
    if (!(asked || v_now > o_.commit_margin_mps)) continue;
    if (std::fabs(l) < kMinLateral || dir_r < 0.0) continue;
    if (!(std::fabs(p.lat_m) >= p.half_m) || dir_r * l * p.lat_m >= 0.0) continue;
    const double s_in = (std::fabs(p.lat_m) - p.half_m) / std::fabs(l);
    const double s_out = (std::fabs(p.lat_m) + p.half_m) / std::fabs(l);
    if (asked && in_time(dir_r, v_req, s_out, tm)) {
      r.cross_s_in_m = std::min(r.cross_s_in_m, s_in);
      continue;
    }
    double c_in = stopping_speed(s_in - o_.leave_standoff_m);
    // Too late to stop short of it: drive on if that crosses it clear of the mover (without
    // the time margin, at least at leave_speed_mps) — or nearer clear than stopping and
    // leaving it from where the brakes end, standing in its way — else stop as short as the
    // brakes allow (and leave it from there).
    // Under a stop asked for, only at the present speed and only where stopping is worse.
    if (c_in < std::max(0.0, v_now) - o_.commit_margin_mps) {
      const double v_on = asked ? std::max({v_now, v_req, o_.leave_speed_mps}) : v_now;
      const double cross = drive_worst(dir_r, v_on, s_out, 0.0);
      const bool on =
          (asked && cross >= 0.0) || (cross > -o_.mover_path_margin_m && cross > stop_worst(s_out));
      if (on && way_out_free(c, robot, 1.0, s_out + normal_stop_m(v_on), p)) {
        r.driving_out = true;  // committed: no stop (the mover's, the watch's) may hold it in
        r.keep_mps = std::max(r.keep_mps, v_on);
        if (r.id == 0) r.id = p.id;
        continue;
      }
      c_in = 0.0;
    }
    if (!asked) continue;  // stopping already
    if (c_in < r.cap_mps) {
      r.cap_mps = c_in;
      if (!r.leaving) r.id = p.id;
    }
  }
  return r;
}

std::span<const TrackedObstacle> KeepClear::watched_movers(
    double now_s, std::span<const TrackedObstacle> movers,
    std::span<const TrackedObstacle> tracks) noexcept {
  std::size_t n = 0;
  for (const TrackedObstacle& m : movers) {
    if (n == kMaxMovers) break;
    merged_[n++] = m;
  }
  const std::size_t live = n;
  // Lost movers, moved on at their last velocity while they are remembered.
  for (std::size_t i = 0; i < memory_count_ && n < kMaxMovers; ++i) {
    const TrackedObstacle& r = memory_[i];
    const double dt = now_s - r.last_seen_s;
    if (!(dt >= 0.0 && dt <= o_.mover_memory_s)) continue;
    const Point2D p{r.position.x_m + r.velocity.x_m * dt, r.position.y_m + r.velocity.y_m * dt};
    // Found again: a live track where it was last seen or is predicted (its own, or a new
    // one after the tracker lost it). A moving one is among `movers` already; one that does
    // not move (a person turning round at the end of its walk, or stopping) may walk on
    // either way along its line: watched both ways at once, from where the track is.
    const TrackedObstacle* again = nullptr;
    for (const TrackedObstacle& t : tracks) {
      const bool near =
          t.id == r.id ||
          std::hypot(t.position.x_m - p.x_m, t.position.y_m - p.y_m) < o_.mover_reacquire_m ||
          std::hypot(t.position.x_m - r.position.x_m, t.position.y_m - r.position.y_m) <
              o_.mover_reacquire_m;
      if (near && (again == nullptr || t.moving)) again = &t;
    }
    for (std::size_t k = 0; k < live && again == nullptr; ++k) {
      const TrackedObstacle& m = merged_[k];
      if (std::hypot(m.position.x_m - p.x_m, m.position.y_m - p.y_m) < o_.mover_reacquire_m) {
        again = &m;
      }
    }
    if (again != nullptr && again->moving) continue;
    if (again != nullptr) {
      for (const double sgn : {1.0, -1.0}) {
        if (n == kMaxMovers) break;
        TrackedObstacle g = r;
        g.position = again->position;
        g.velocity = {sgn * r.velocity.x_m, sgn * r.velocity.y_m};
        g.last_seen_s = now_s;
        merged_[n++] = g;
      }
      continue;
    }
    TrackedObstacle g = r;
    g.position = p;
    g.last_seen_s = now_s;
    merged_[n++] = g;
  }
  // The memory: the live movers as seen, then the lost ones kept above (as last seen).
  std::array<TrackedObstacle, kMaxMovers> next{};
  std::size_t m = 0;
  for (std::size_t k = 0; k < live; ++k) next[m++] = merged_[k];
  for (std::size_t i = 0; i < memory_count_ && m < kMaxMovers; ++i) {
    for (std::size_t k = live; k < n; ++k) {
      if (merged_[k].id == memory_[i].id) {
        next[m++] = memory_[i];
        break;
      }
    }
  }
  memory_ = next;
  memory_count_ = m;
  return {merged_.data(), n};
}

void KeepClear::reset() noexcept {
  head_ = 0;
  count_ = 0;
  own_closed_m_ = 0.0;
  approached_ = false;
  last_approach_s_ = 0.0;
  probe_head_ = 0;
  probe_count_ = 0;
  path_mode_ = PathMode::kNone;
  last_conflict_s_ = 0.0;
  mover_mode_ = PathMode::kNone;
  last_mover_conflict_s_ = 0.0;
  mover_conflict_m_ = 0.0;
  mover_travel_m_ = 0.0;
  memory_count_ = 0;
  leave_dir_ = 0.0;
}

namespace {

/// Wanting `v` from `current`: no forward speed, or speed the other way.
bool stops_or_reverses(double v, double current) noexcept {
  return v == 0.0 || v * current < 0.0;
}
}  // namespace

double KeepClear::normal_stop_m(double v) const noexcept {
  return v * o_.reaction_s + v * v / (2.0 * o_.brake_decel_mps2);
}

bool KeepClear::emergency_brake(double gap, const VelocityCommand& cur,
                                const VelocityCommand& cmd) const noexcept {
  const double v = std::fabs(cur.linear_mps);
  const bool braking = std::fabs(cmd.linear_mps) < v && cmd.linear_mps * cur.linear_mps >= 0.0;
  if (!braking || !std::isfinite(gap)) return false;
  return gap < normal_stop_m(v) + o_.emergency_margin_m;
}

bool KeepClear::stop_path_free(const ClearanceMap& c, const Pose2D& robot, double dir,
                               double v) const noexcept {
  const double d = normal_stop_m(v);
  const double hx = dir * std::cos(robot.yaw_rad);
  const double hy = dir * std::sin(robot.yaw_rad);
  const double step = std::max(0.01, o_.gradient_step_m);
  if (!(d >= 0.0 && d < 10.0)) return false;  // not a speed this base can have
  const int n = static_cast<int>(std::ceil(d / step));
  for (int k = 1; k <= n; ++k) {
    const double t = std::min(static_cast<double>(k) * step, d);
    if (c.clearance_m(robot.x_m + t * hx, robot.y_m + t * hy) - o_.robot_radius_m <=
        o_.stop_path_gap_m) {
      return false;
    }
  }
  return true;
}

bool KeepClear::speed_holds(const ClearanceMap& c, const Pose2D& robot, double dir, double v,
                            std::span<const Bubble> path_ahead) const noexcept {
  return stop_path_free(c, robot, dir, v) &&
         (dir < 0.0 || path_ahead.empty() || normal_stop_m(v) <= band_length_m(path_ahead));
}

KeepClearOutput KeepClear::step(double now_s, const Pose2D& robot, const VelocityCommand& req,
                                const VelocityCommand& cur, const ClearanceMap& c, double dt_s,
                                std::span<const Bubble> path_ahead,
                                std::span<const TrackedObstacle> movers,
                                std::span<const TrackedObstacle> tracks) noexcept {
  bool want_stop = false;
  KeepClearOutput out =
      step_filter(now_s, robot, req, cur, c, dt_s, path_ahead, movers, tracks, want_stop);
  out.emergency_brake = o_.enabled && emergency_brake(out.gap_m, cur, out.cmd);
  // A stop (asked for, the yield's hold, or a back-off the other way) inside the stopping
  // distance: zero at once, so the base brakes at its own limit from this cycle on instead
  // of following a ramp.
  if (out.emergency_brake && want_stop) out.cmd.linear_mps = 0.0;
  return out;
}

KeepClearOutput KeepClear::step_filter(double now_s, const Pose2D& robot,
                                       const VelocityCommand& req, const VelocityCommand& cur,
                                       const ClearanceMap& c, double dt_s,
                                       std::span<const Bubble> path_ahead,
                                       std::span<const TrackedObstacle> movers,
                                       std::span<const TrackedObstacle> tracks,
                                       bool& want_stop) noexcept {
  want_stop = stops_or_reverses(req.linear_mps, cur.linear_mps);
  KeepClearOutput out;
  out.cmd = req;
  out.time_to_contact_s = std::numeric_limits<double>::infinity();
  out.path_speed_cap_mps = std::numeric_limits<double>::infinity();
  out.conflict_distance_m = std::numeric_limits<double>::infinity();
  out.mover_conflict_m = std::numeric_limits<double>::infinity();
  if (!o_.enabled || !std::isfinite(now_s) || !std::isfinite(robot.x_m) ||
      !std::isfinite(robot.y_m) || !std::isfinite(robot.yaw_rad)) {
    return out;
  }
  if (!(dt_s > 0.0) || !std::isfinite(dt_s)) dt_s = 0.0;
  const double x = robot.x_m;
  const double y = robot.y_m;
  const double gap = c.clearance_m(x, y) - o_.robot_radius_m;
  out.gap_m = gap;
  if (o_.watch_movers || o_.leave_mover_paths) movers = watched_movers(now_s, movers, tracks);
  bool crossing = false;
  if (o_.watch_path) {
    const double cap = watch_path(now_s, robot, req, c, path_ahead, out.conflict_distance_m,
                                  out.obstacle_velocity);
    if (cap < std::numeric_limits<double>::infinity()) {
      if (path_mode_ == PathMode::kNone) {
        // Too late to stop short: cross, unless the obstacle comes the other way (driving on
        // would close in on it).
        const Point2D v = out.obstacle_velocity;
        const double oncoming =
            -(v.x_m * std::cos(robot.yaw_rad) + v.y_m * std::sin(robot.yaw_rad));
        const bool late = cap < cur.linear_mps - o_.commit_margin_mps;
        path_mode_ = late && oncoming <= o_.max_oncoming_fraction * std::hypot(v.x_m, v.y_m)
                         ? PathMode::kCrossing
                         : PathMode::kStopping;
      }
      last_conflict_s_ = now_s;
    } else if (path_mode_ != PathMode::kNone && now_s - last_conflict_s_ > o_.hold_s) {
      path_mode_ = PathMode::kNone;
    }
    crossing = path_mode_ == PathMode::kCrossing;
    if (path_mode_ == PathMode::kStopping) out.path_speed_cap_mps = cap;
  }
  // The clearance watch's part, for a mover's path that overrides the mover's decision.
  const double watch_cap = out.path_speed_cap_mps;
  const double watch_conflict = out.conflict_distance_m;
  if (o_.watch_movers) {
    double d = 0.0;
    bool clears = false;
    std::uint32_t id = 0;
    mover_travel_m_ += std::max(0.0, cur.linear_mps) * dt_s;
    if (mover_conflict(now_s, robot, req, cur, path_ahead, movers, d, clears, id)) {
      if (mover_mode_ == PathMode::kNone) {
        mover_mode_ = clears ? PathMode::kCrossing : PathMode::kStopping;
      }
      last_mover_conflict_s_ = now_s;
      mover_conflict_m_ = d;
      mover_travel_m_ = 0.0;
      out.mover_conflict_m = d;
      out.mover_id = id;
    } else if (mover_mode_ != PathMode::kNone && now_s - last_mover_conflict_s_ > o_.hold_s) {
      mover_mode_ = PathMode::kNone;
    }
    if (mover_mode_ == PathMode::kStopping) {
      // Held for hold_s after the last sight: the conflict stays where it was.
      const double cap = stopping_speed(mover_conflict_m_ - mover_travel_m_ - o_.standoff_m);
      out.path_speed_cap_mps = std::min(out.path_speed_cap_mps, cap);
      out.conflict_distance_m =
          std::min(out.conflict_distance_m, mover_conflict_m_ - mover_travel_m_);
      crossing = false;  // the mover's arrival is known: stop short, not through
    } else if (mover_mode_ == PathMode::kCrossing) {
      out.path_speed_cap_mps = std::numeric_limits<double>::infinity();
      crossing = true;
    }
  }
  // The request as the movers' paths leave it (see driving_out below).
  VelocityCommand rq = req;
  if (o_.leave_mover_paths && !movers.empty()) {
    const MoverPaths mp = mover_paths(now_s, robot, req, cur, c, movers, leave_dir_);
    const VelocityCommand& leave = mp.leave;
    out.path_mover_id = mp.id;
    leave_dir_ = mp.leaving ? (leave.linear_mps >= 0.0 ? 1.0 : -1.0) : 0.0;
    if (mp.leaving) {
      // Standing in a mover's way: out of it sideways, within the base's limits.
      out.state = KeepClearState::kLeavingPath;
      const bool slowing = std::fabs(leave.linear_mps) < std::fabs(cur.linear_mps) ||
                           leave.linear_mps * cur.linear_mps < 0.0;
      const double dv = (slowing ? o_.brake_decel_mps2 : o_.accel_mps2) * dt_s;
      out.cmd.linear_mps = std::clamp(leave.linear_mps, cur.linear_mps - dv, cur.linear_mps + dv);
      out.cmd.angular_radps = leave.angular_radps;
      out.path_speed_cap_mps = std::numeric_limits<double>::infinity();
      want_stop = stops_or_reverses(leave.linear_mps, cur.linear_mps);
      return out;
    }
    // Driving out of a mover's path in time, or crossing it in time where the mover's stop
    // would be inside it: the path's decision holds (stopping there is standing in its way).
    const bool stop_inside = mover_mode_ == PathMode::kStopping &&
                             mover_conflict_m_ - mover_travel_m_ - o_.standoff_m > mp.cross_s_in_m;
    if (mp.driving_out) {
      out.path_speed_cap_mps = std::numeric_limits<double>::infinity();
      out.conflict_distance_m = std::numeric_limits<double>::infinity();
      crossing = true;
      // Not slower than now on the way out: the band slows for the clearance the mover
      // leaves, and slower, the robot stays longer in its way (the decision to drive out
      // counted on this speed). Only while a stop from it straight on stays in free space
      // and, forwards, within the band ahead (its end is the goal).
      const double dir = rq.linear_mps >= 0.0 ? 1.0 : -1.0;
      const double keep = dir * cur.linear_mps;
      if (keep > dir * rq.linear_mps && speed_holds(c, robot, dir, keep, path_ahead)) {
        rq.linear_mps = dir * keep;
        out.cmd.linear_mps = rq.linear_mps;
      }
      // Committed to crossing at a speed (its way checked free of all but the mover, whose
      // marks a stop straight on would count): that speed, whatever the band or the
      // navigator (replanning around the mover) asks, within the base's acceleration.
      if (mp.keep_mps > rq.linear_mps) {
        rq.linear_mps = std::min(mp.keep_mps, std::max(0.0, cur.linear_mps) + o_.accel_mps2 * dt_s);
        out.cmd.linear_mps = rq.linear_mps;
      }
    } else if (stop_inside) {
      out.path_speed_cap_mps = watch_cap;
      out.conflict_distance_m = watch_conflict;
      crossing = true;
    }
    // Kept out of the strip only where the mover's own check stops the robot anyway (its
    // stop is then at the strip's edge, not inside): crossings it lets through stay.
    if (mover_mode_ == PathMode::kStopping) {
      out.path_speed_cap_mps = std::min(out.path_speed_cap_mps, mp.cap_mps);
    }
  }

  // Escape direction: the clearance gradient (towards more free space).
  const double h = o_.gradient_step_m;
  const double gx = c.clearance_m(x + h, y) - c.clearance_m(x - h, y);
  const double gy = c.clearance_m(x, y + h) - c.clearance_m(x, y - h);
  const double gn = std::hypot(gx, gy);
  const double hx = std::cos(robot.yaw_rad);
  const double hy = std::sin(robot.yaw_rad);
  // cos(heading, escape): > 0 driving forwards opens the gap.
  const double along = gn > 1e-9 ? (gx * hx + gy * hy) / gn : 0.0;
  // The part of the gap's change the robot's own motion explains (closing > 0).
  own_closed_m_ += -cur.linear_mps * along * dt_s;

  // A new sample; the oldest one inside the window gives the closing speed.
  if (count_ > 0 && now_s < hist_[(head_ + kHistory - 1) % kHistory].t_s) reset();  // time jump
  hist_[head_] = {now_s, gap, own_closed_m_};
  head_ = (head_ + 1) % kHistory;
  count_ = std::min(count_ + 1, kHistory);
  const Sample* old = nullptr;
  for (std::size_t k = count_; k > 1; --k) {  // oldest first
    const Sample& s = hist_[(head_ + kHistory - k) % kHistory];
    if (now_s - s.t_s <= o_.rate_window_s + 1e-9) {
      old = &s;
      break;
    }
  }
  double closing = 0.0;
  double total = 0.0;
  if (old != nullptr && now_s - old->t_s >= 0.5 * o_.rate_window_s) {
    const double span = now_s - old->t_s;
    total = (old->gap_m - gap) / span;
    closing = total - (own_closed_m_ - old->own_closed_m) / span;
  }
  out.closing_speed_mps = closing;
  if (total > 1e-6) out.time_to_contact_s = std::max(0.0, gap) / total;

  if (gap < o_.watch_gap_m && closing > o_.approach_speed_mps) {
    approached_ = true;
    last_approach_s_ = now_s;
  }
  const double dir = along >= 0.0 ? 1.0 : -1.0;  // forwards or in reverse opens the gap
  auto room = [&]() {
    const double ahead =
        c.clearance_m(x + dir * o_.room_m * hx, y + dir * o_.room_m * hy) - o_.robot_radius_m;
    return std::fabs(along) >= o_.min_alignment && ahead > gap;
  };
  const bool yielding = approached_ && now_s - last_approach_s_ <= o_.hold_s;
  const bool held = rq.linear_mps == 0.0 && rq.angular_radps == 0.0;
  VelocityCommand want = rq;
  bool backing = false;
  if (yielding) {
    // Whatever was asked, do not close in on the obstacle; back away when close.
    out.state = KeepClearState::kYielding;
    const bool way_out = room();
    // Crossing a conflict seen too late, the robot drives on: the time rule does not apply.
    if (way_out &&
        (gap < o_.back_off_gap_m || (!crossing && out.time_to_contact_s < o_.back_off_time_s))) {
      out.state = KeepClearState::kBackingOff;
      // Already driving away faster than the back-off would: keep the band's command.
      if (!(rq.linear_mps * dir > o_.back_off_speed_mps)) {
        want = {dir * o_.back_off_speed_mps, 0.0};
        backing = true;
      }
    }
    // Driving the way out already: not slower than now. The band slows for the clearance the
    // obstacle leaves, and slowing lets a person walking along the robot's side catch up
    // with it. Only while a stop from this speed straight on stays in free space — and,
    // forwards, within the band ahead: its end is the goal (or where the plan stops), and
    // braking for it is not slowing for the obstacle (held on, the robot overshot the goal).
    const double away_mps = dir * cur.linear_mps;
    if (way_out && away_mps > 0.0 && dir * want.linear_mps < away_mps &&
        speed_holds(c, robot, dir, away_mps, path_ahead)) {
      want.linear_mps = dir * away_mps;
      out.state = KeepClearState::kBackingOff;
    }
  } else if (held && gap < o_.escape_gap_m && gn > 1e-9) {
    out.state = KeepClearState::kEscaping;
    if (room()) {
      want = {dir * o_.escape_speed_mps, 0.0};
      backing = true;
    } else {
      // Turn the heading (or its reverse, whichever is nearer) towards the way out.
      const double out_yaw = std::atan2(gy, gx);
      const double e_fwd = angle_diff(out_yaw, robot.yaw_rad);
      const double e_rev = angle_diff(out_yaw + 3.141592653589793, robot.yaw_rad);
      const double e = std::fabs(e_fwd) <= std::fabs(e_rev) ? e_fwd : e_rev;
      want = {0.0, e >= 0.0 ? o_.escape_turn_rate_radps : -o_.escape_turn_rate_radps};
    }
  } else {
    apply_path_cap(out, cur, dt_s);
    if (crossing) out.state = KeepClearState::kCrossing;
    return out;
  }
  if (!backing && !crossing && yielding &&
      (out.time_to_contact_s < o_.yield_time_s || gap < o_.back_off_gap_m) &&
      want.linear_mps * along < 0.0) {
    want.linear_mps = 0.0;  // the requested motion closes the gap: hold
  }
  want_stop = stops_or_reverses(want.linear_mps, cur.linear_mps);
  // Within the base's acceleration limits.
  const bool slowing = std::fabs(want.linear_mps) < std::fabs(cur.linear_mps) ||
                       want.linear_mps * cur.linear_mps < 0.0;
  const double dv = (slowing ? o_.decel_mps2 : o_.accel_mps2) * dt_s;
  out.cmd.linear_mps = std::clamp(want.linear_mps, cur.linear_mps - dv, cur.linear_mps + dv);
  out.cmd.angular_radps = want.angular_radps;
  if (backing) {
    const double dw = o_.decel_mps2 * dt_s;
    out.cmd.angular_radps = std::clamp(0.0, cur.angular_radps - dw, cur.angular_radps + dw);
  } else {
    apply_path_cap(out, cur, dt_s);
  }
  return out;
}

void KeepClear::apply_path_cap(KeepClearOutput& out, const VelocityCommand& cur,
                               double dt_s) const noexcept {
  if (!(out.cmd.linear_mps > out.path_speed_cap_mps)) return;
  // Slow to the cap at the braking limit; a forward command only (the cap is for the path).
  const double dv = o_.decel_mps2 * dt_s;
  out.cmd.linear_mps =
      std::min(out.cmd.linear_mps, std::max(out.path_speed_cap_mps, cur.linear_mps - dv));
  if (out.state == KeepClearState::kClear) out.state = KeepClearState::kYielding;
}

const char* to_string(KeepClearState s) noexcept {
  switch (s) {
    case KeepClearState::kClear:
      return "clear";
    case KeepClearState::kYielding:
      return "yielding";
    case KeepClearState::kBackingOff:
      return "backing_off";
    case KeepClearState::kEscaping:
      return "escaping";
    case KeepClearState::kCrossing:
      return "crossing";
    case KeepClearState::kLeavingPath:
      return "leaving_path";
  }
  return "unknown";
}

}  // namespace incline::core
