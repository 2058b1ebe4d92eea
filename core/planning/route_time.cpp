#include "core/planning/route_time.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/common/pose2d.h"

namespace incline::core::planning {
namespace {

bool positive(double v) noexcept {
  return std::isfinite(v) && v > 0.0;
}

bool options_ok(const RouteTimeOptions& o) noexcept {
  return positive(o.max_speed_mps) && positive(o.max_accel_mps2) && positive(o.max_decel_mps2) &&
         positive(o.max_yaw_rate_radps) && positive(o.max_yaw_accel_radps2) &&
         positive(o.max_lateral_accel_mps2) && positive(o.turn_rate_fraction) &&
         o.turn_rate_fraction <= 1.0 && positive(o.max_slope_rad) &&
         positive(o.slope_speed_factor) && o.slope_speed_factor <= 1.0 && positive(o.step_m) &&
         positive(o.curvature_window_m);
}

struct Sample {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
  double cap_mps = 0.0;
  double v_mps = 0.0;
};

double heading(const Sample& a, const Sample& b) noexcept {
  return std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
}

}  // namespace

const char* to_string(RouteTimeStatus s) noexcept {
  switch (s) {
    case RouteTimeStatus::kOk:
      return "ok";
    case RouteTimeStatus::kTooFewPoints:
      return "route has fewer than 2 points";
    case RouteTimeStatus::kNonFinitePoint:
      return "route point not finite";
    case RouteTimeStatus::kBadYaw:
      return "start/goal yaw not finite or goal yaw tolerance not in [0, pi]";
    case RouteTimeStatus::kBadOptions:
      return "route time options: a limit, step or window not finite and positive, or "
             "turn_rate_fraction / slope_speed_factor above 1";
    case RouteTimeStatus::kZeroLength:
      return "route has no horizontal length";
    case RouteTimeStatus::kTooLong:
      return "route has too many samples at step_m";
  }
  return "unknown";
}

double turn_in_place_time(double angle_rad, double w_max, double alpha) noexcept {
  const double th = std::fabs(angle_rad);
  if (!std::isfinite(th) || !positive(w_max) || !positive(alpha)) return 0.0;
  // Bang-bang: accelerate to the middle and brake, unless the rate limit comes first.
  if (th <= w_max * w_max / alpha) return 2.0 * std::sqrt(th / alpha);
  return th / w_max + w_max / alpha;
}

double segment_time(double len, double u, double w, double cap, double a, double d) noexcept {
  if (!(len > 0.0) || !positive(a) || !positive(d) || !positive(cap)) return 0.0;
  u = std::clamp(u, 0.0, cap);
  w = std::clamp(w, 0.0, cap);
  if (w * w > u * u + 2.0 * a * len + 1e-12 || u * u > w * w + 2.0 * d * len + 1e-12) {
    // The ends cannot be joined within the limits: constant acceleration between them.
    return u + w > 0.0 ? 2.0 * len / (u + w) : 0.0;
  }
  // Where the acceleration from u meets the braking to w (v² is linear in distance on each).
  const double peak2 = (d * u * u + a * w * w + 2.0 * a * d * len) / (a + d);
  if (peak2 <= cap * cap) {
    const double peak = std::max({std::sqrt(peak2), u, w});
    return (peak - u) / a + (peak - w) / d;
  }
  const double accel_len = (cap * cap - u * u) / (2.0 * a);
  const double brake_len = (cap * cap - w * w) / (2.0 * d);
  return (cap - u) / a + (cap - w) / d + std::max(0.0, len - accel_len - brake_len) / cap;
}

RouteTime route_time(std::span<const RoutePoint> route, const RouteEnds& ends,
                     const RouteTimeOptions& o) {
  RouteTime out;
  auto fail = [&out](RouteTimeStatus s) {
    out.status = s;
    return out;
  };
  if (!options_ok(o)) return fail(RouteTimeStatus::kBadOptions);
  if (route.size() < 2) return fail(RouteTimeStatus::kTooFewPoints);
  if (!std::isfinite(ends.start_yaw_rad) ||
      (ends.goal_yaw_rad.has_value() && !std::isfinite(*ends.goal_yaw_rad)) ||
      !std::isfinite(ends.goal_yaw_tolerance_rad) || ends.goal_yaw_tolerance_rad < 0.0 ||
      ends.goal_yaw_tolerance_rad > std::numbers::pi) {
    return fail(RouteTimeStatus::kBadYaw);
  }
  double length = 0.0;
  for (std::size_t i = 0; i < route.size(); ++i) {
    const RoutePoint& p = route[i];
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.z_m)) {
      out.bad_index = static_cast<std::int64_t>(i);
      return fail(RouteTimeStatus::kNonFinitePoint);
    }
    if (i > 0) length += std::hypot(p.x_m - route[i - 1].x_m, p.y_m - route[i - 1].y_m);
  }
  // A route that only turns in place (or moves by less than a micrometre) has no direction.
  if (!(length > 1e-6)) return fail(RouteTimeStatus::kZeroLength);
  const double step = o.step_m;
  const double full_steps = std::floor(length / step);
  if (full_steps + 2.0 > static_cast<double>(kMaxRouteSamples)) {
    return fail(RouteTimeStatus::kTooLong);
  }

  // Samples every step along the horizontal arc length, and the end (unless it is one).
  const auto n_full = static_cast<std::size_t>(full_steps) + 1;
  const bool tail = length - full_steps * step > 1e-9;
  std::vector<Sample> s;
  s.reserve(n_full + (tail ? 1 : 0));
  {
    double seg_start = 0.0;  // arc length at route[i - 1]
    std::size_t i = 1;
    for (std::size_t k = 0; k < n_full; ++k) {
      const double at = static_cast<double>(k) * step;
      double l = std::hypot(route[i].x_m - route[i - 1].x_m, route[i].y_m - route[i - 1].y_m);
      while (i + 1 < route.size() && seg_start + l < at) {
        seg_start += l;
        ++i;
        l = std::hypot(route[i].x_m - route[i - 1].x_m, route[i].y_m - route[i - 1].y_m);
      }
      const RoutePoint& a = route[i - 1];
      const RoutePoint& b = route[i];
      const double t = l > 0.0 ? std::clamp((at - seg_start) / l, 0.0, 1.0) : 0.0;
      s.push_back({a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m),
                   a.z_m + t * (b.z_m - a.z_m), 0.0, 0.0});
    }
    if (tail) s.push_back({route.back().x_m, route.back().y_m, route.back().z_m, 0.0, 0.0});
  }
  const std::size_t n = s.size();  // ≥ 2: the length is positive
  auto horiz = [&s](std::size_t a, std::size_t b) {
    return std::hypot(s[b].x_m - s[a].x_m, s[b].y_m - s[a].y_m);
  };

  // Speed caps: slope (the band controller's linear law), then curvature.
  const auto half =
      static_cast<std::size_t>(std::max(1L, std::lround(0.5 * o.curvature_window_m / step)));
  const double kappa_arc = static_cast<double>(half) * step;
  out.min_cap_mps = o.max_speed_mps;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t k0 = k > 0 ? k - 1 : k;
    const std::size_t k1 = k + 1 < n ? k + 1 : k;
    const double run = horiz(k0, k1);
    const double pitch = run > 0.0 ? std::atan(std::fabs(s[k1].z_m - s[k0].z_m) / run) : 0.0;
    const double slope = std::min(1.0, pitch / o.max_slope_rad);
    double cap = o.max_speed_mps * (1.0 - (1.0 - o.slope_speed_factor) * slope);
    // No curvature within half a window of an end (as the band controller's profile): the
    // robot is slow there anyway, starting and ending at rest.
    if (k >= half && k + half < n) {
      const double c0 = horiz(k - half, k);
      const double c1 = horiz(k, k + half);
      // A chord that folds onto a point (the route doubling back) is the sharpest turn.
      const double turn =
          c0 > 1e-6 * step && c1 > 1e-6 * step
              ? std::fabs(angle_diff(heading(s[k], s[k + half]), heading(s[k - half], s[k])))
              : std::numbers::pi;
      const double kappa = turn / kappa_arc;
      if (kappa > 1e-9) {
        cap = std::min({cap, std::sqrt(o.max_lateral_accel_mps2 / kappa),
                        o.turn_rate_fraction * o.max_yaw_rate_radps / kappa});
      }
    }
    s[k].cap_mps = cap;
    out.min_cap_mps = std::min(out.min_cap_mps, cap);
  }

  // Forward (acceleration) and backward (braking) passes from rest to rest; distances along
  // the ground (3D) for the dynamics.
  auto ground = [&s, &horiz](std::size_t a, std::size_t b) {
    return std::hypot(horiz(a, b), s[b].z_m - s[a].z_m);
  };
  s[0].v_mps = 0.0;
  for (std::size_t k = 1; k < n; ++k) {
    const double v_prev = s[k - 1].v_mps;
    s[k].v_mps = std::min(s[k].cap_mps,
                          std::sqrt(v_prev * v_prev + 2.0 * o.max_accel_mps2 * ground(k - 1, k)));
  }
  s[n - 1].v_mps = 0.0;
  for (std::size_t k = n - 1; k-- > 0;) {
    const double v_next = s[k + 1].v_mps;
    s[k].v_mps = std::min(s[k].v_mps,
                          std::sqrt(v_next * v_next + 2.0 * o.max_decel_mps2 * ground(k, k + 1)));
  }
  double drive = 0.0;
  for (std::size_t k = 1; k < n; ++k) {
    // Between samples the larger cap holds (the optimistic side: the time stays a bound).
    drive +=
        segment_time(ground(k - 1, k), s[k - 1].v_mps, s[k].v_mps,
                     std::max(s[k - 1].cap_mps, s[k].cap_mps), o.max_accel_mps2, o.max_decel_mps2);
  }

  // End directions over one step (the last sample may be closer than a step to the one before).
  // point_at() interpolates between the samples a whole number of steps on.
  auto point_at = [&](double at) {
    const double f = std::clamp(at / step, 0.0, static_cast<double>(n_full - 1));
    const auto k = std::min(static_cast<std::size_t>(f), n_full - 1);
    if (k + 1 >= n_full) return s[n_full - 1];
    const double t = f - static_cast<double>(k);
    Sample p = s[k];
    p.x_m += t * (s[k + 1].x_m - s[k].x_m);
    p.y_m += t * (s[k + 1].y_m - s[k].y_m);
    return p;
  };
  const double first_dir = heading(s[0], s[1]);  // s[1] is a step on, or the end
  const double last_dir = heading(point_at(std::max(0.0, length - step)), s[n - 1]);
  out.start_turn_rad = std::fabs(angle_diff(first_dir, ends.start_yaw_rad));
  if (ends.goal_yaw_rad) {
    out.goal_turn_rad = std::max(
        0.0, std::fabs(angle_diff(*ends.goal_yaw_rad, last_dir)) - ends.goal_yaw_tolerance_rad);
  }
  out.start_turn_s =
      turn_in_place_time(out.start_turn_rad, o.max_yaw_rate_radps, o.max_yaw_accel_radps2);
  out.goal_turn_s =
      turn_in_place_time(out.goal_turn_rad, o.max_yaw_rate_radps, o.max_yaw_accel_radps2);
  out.length_m = length;
  out.drive_s = drive;
  out.total_s = out.start_turn_s + drive + out.goal_turn_s;
  out.bound_mps = length / out.total_s;
  out.bound_noturn_mps = length / drive;
  return out;
}

}  // namespace incline::core::planning
