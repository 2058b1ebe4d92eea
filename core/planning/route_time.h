#pragma once
// The least time a differential-drive robot with given limits needs to drive a route, for
// judging a run's average speed against what the route allows (issue 9: "≥ 0.6 m/s where the
// route allows"): a route that starts facing away, climbs a ramp and turns tightly cannot be
// driven at the top speed, and this says how fast it could be driven at best.
//
// The route is a polyline of 3D points (z only gives the slope; distances along it are
// horizontal, as the run report's distance_m). It is resampled every step_m, and each sample
// gets a speed cap: the top speed scaled on slopes exactly as the band controller does
// (linear in |pitch| to slope_speed_factor at max_slope_rad), and in turns √(a_lat / κ) and
// turn_rate_fraction · yaw_rate / κ, with κ the heading change over curvature_window_m as the
// band controller's speed profile measures it. The classic forward (acceleration) and
// backward (deceleration) passes give the time-optimal profile from rest to rest under the
// caps, timed exactly between samples (v² linear in distance, capped). Turns in place at the
// start (start yaw to the route's first direction) and at the goal (the last direction to the
// goal yaw, less the goal's yaw tolerance) are timed bang-bang within the yaw acceleration and
// rate limits.
//
// What it leaves out, on the optimistic side, so the time is a bound rather than a prediction:
// clearance slow-downs near obstacles, the controller's lag and margins, yaw acceleration along
// curves, and turns in place in the middle of the route (a cusp counts as a tight curve).
// Not real-time safe (allocates the resampled route; bench and report code).

#include <cstdint>
#include <optional>
#include <span>

namespace incline::core::planning {

/// A point of a route, in metres (map frame; z the height of the ground under the robot).
struct RoutePoint {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
};

struct RouteTimeOptions {
  double max_speed_mps = 1.0;         ///< RMP100 (config limits.max_speed_mps)
  double max_accel_mps2 = 0.5;        ///< limits.max_accel_mps2
  double max_decel_mps2 = 1.0;        ///< limits.max_decel_mps2
  double max_yaw_rate_radps = 1.0;    ///< limits.max_yaw_rate_radps
  double max_yaw_accel_radps2 = 1.5;  ///< limits.max_yaw_accel_radps2
  /// Turns: v ≤ √(max_lateral_accel_mps2 / κ) and v ≤ turn_rate_fraction · yaw rate / κ.
  double max_lateral_accel_mps2 = 1.0;
  double turn_rate_fraction = 0.8;
  /// Slopes: the top speed falls linearly with |pitch| to slope_speed_factor × at
  /// max_slope_rad (10°, the climbable limit) and stays there beyond.
  double max_slope_rad = 0.17453292519943295;
  double slope_speed_factor = 0.5;
  double step_m = 0.05;  ///< resampling step along the route
  /// The curvature at a sample is the heading change between the chords half this window
  /// before and after it, over half the window (the band controller's measure).
  double curvature_window_m = 0.6;
};

enum class RouteTimeStatus : std::uint8_t {
  kOk,
  kTooFewPoints,    ///< fewer than 2 route points
  kNonFinitePoint,  ///< a route coordinate is NaN or infinite (bad_index names it)
  kBadYaw,          ///< the start or goal yaw not finite, or the yaw tolerance not in [0, π]
  kBadOptions,      ///< an option is not finite, or a limit not positive (see to_string)
  kZeroLength,      ///< the route does not move horizontally: it has no direction
  kTooLong,         ///< the route has more than kMaxRouteSamples samples at step_m
};
[[nodiscard]] const char* to_string(RouteTimeStatus s) noexcept;

/// Most resampled points one route may have (10 km at the 5 cm default step).
inline constexpr std::int64_t kMaxRouteSamples = 200'000;

struct RouteTime {
  RouteTimeStatus status = RouteTimeStatus::kOk;
  std::int64_t bad_index = -1;    ///< kNonFinitePoint: the first bad route point
  double length_m = 0.0;          ///< horizontal length of the route
  double drive_s = 0.0;           ///< the time-optimal drive from rest to rest
  double start_turn_s = 0.0;      ///< turn in place from the start yaw to the first direction
  double goal_turn_s = 0.0;       ///< turn in place from the last direction to the goal yaw
  double total_s = 0.0;           ///< start turn + drive + goal turn
  double start_turn_rad = 0.0;    ///< |angle| of the start turn
  double goal_turn_rad = 0.0;     ///< |angle| of the goal turn (after the tolerance)
  double bound_mps = 0.0;         ///< length_m / total_s: the best average speed of the route
  double bound_noturn_mps = 0.0;  ///< length_m / drive_s: the same if the end turns were free
  double min_cap_mps = 0.0;       ///< the smallest speed cap met along the route
  [[nodiscard]] bool ok() const noexcept { return status == RouteTimeStatus::kOk; }
};

/// The route's end headings: where the robot faces before it drives, and, if the goal has a
/// heading, the heading to end in (within the tolerance, which the goal turn does not pay).
struct RouteEnds {
  double start_yaw_rad = 0.0;
  std::optional<double> goal_yaw_rad;
  double goal_yaw_tolerance_rad = 0.0;
};

/// The least time to drive `route` under `options` (see the file comment). Bad input gives a
/// status other than kOk and zero times, never a crash. Not real-time safe (allocates
/// O(length / step_m)).
[[nodiscard]] RouteTime route_time(std::span<const RoutePoint> route, const RouteEnds& ends,
                                   const RouteTimeOptions& options);

/// Time of a turn in place by `angle_rad` (its magnitude) from rest to rest with the yaw
/// acceleration and rate limits: 2√(θ/α) while the rate limit is not reached, else
/// θ/ω + ω/α. 0 for bad input (non-finite, or limits not positive). Real-time safe.
[[nodiscard]] double turn_in_place_time(double angle_rad, double max_yaw_rate_radps,
                                        double max_yaw_accel_radps2) noexcept;

/// Time to drive `length_m` from speed `v0_mps` to `v1_mps` under the cap `cap_mps`,
/// accelerating at `accel_mps2` and braking at `decel_mps2` (the fastest profile: accelerate,
/// cruise at the cap if it is reached, brake). The ends must be reachable from each other
/// within the length (the passes ensure it; otherwise the time of the closest feasible
/// profile). Real-time safe.
[[nodiscard]] double segment_time(double length_m, double v0_mps, double v1_mps, double cap_mps,
                                  double accel_mps2, double decel_mps2) noexcept;

}  // namespace incline::core::planning
