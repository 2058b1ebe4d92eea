// Unit tests of core/planning/route_time: the least time to drive a route under the robot's
// limits. Straight lines against the closed-form triangle and trapezoid profiles (both sides
// of the length where the top speed is reached), turns of both sides of the curvature where
// the caps start to bind, ramps on both sides of the saturating slope, turns in place on both
// sides of the rate limit and of the goal tolerance, and every bad input.

#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "core/planning/route_time.h"

namespace incline::core::planning {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// Limits as config/incline.yaml: 1.0 m/s, 0.5 / 1.0 m/s², 1.0 rad/s, 1.5 rad/s².
RouteTimeOptions rmp100() {
  return RouteTimeOptions{};
}

/// A straight route from (x0, y0) heading `dir`, `len` long, as `pieces` collinear segments.
std::vector<RoutePoint> line(double len, double dir = 0.0, int pieces = 1, double x0 = 0.0,
                             double y0 = 0.0, double slope_rad = 0.0) {
  std::vector<RoutePoint> r;
  for (int i = 0; i <= pieces; ++i) {
    const double s = len * i / pieces;
    r.push_back({x0 + s * std::cos(dir), y0 + s * std::sin(dir), s * std::tan(slope_rad)});
  }
  return r;
}

/// Straight `lead` m along +x, a left arc of radius `radius` through `angle`, `lead` m on.
std::vector<RoutePoint> bend(double lead, double radius, double angle) {
  std::vector<RoutePoint> r = line(lead, 0.0, 10);
  const int n = std::max(2, static_cast<int>(radius * angle / 0.001));
  for (int i = 1; i <= n; ++i) {
    const double a = angle * i / n;
    r.push_back({lead + radius * std::sin(a), radius * (1.0 - std::cos(a)), 0.0});
  }
  const RoutePoint e = r.back();
  for (int i = 1; i <= 10; ++i) {
    const double s = lead * i / 10;
    r.push_back({e.x_m + s * std::cos(angle), e.y_m + s * std::sin(angle), 0.0});
  }
  return r;
}

// Rest to rest on a straight line: a triangle below vmax²/2a + vmax²/2d = 1.5 m, else a
// trapezoid. Closed forms: triangle peak² = 2 a d L / (a + d), time = peak (1/a + 1/d);
// trapezoid time = vmax/a + vmax/d + (L - 1.5) / vmax.
TEST(RouteTime, StraightLineTriangleAndTrapezoidExact) {
  const RouteTimeOptions o = rmp100();
  const RouteEnds ends{0.7, std::nullopt, 0.0};  // facing the route: no turns
  struct Case {
    double len;
    double time;
  };
  const double tri14 = std::sqrt(2.0 * 0.5 * 1.0 * 1.4 / 1.5) * 3.0;
  const double tri05 = std::sqrt(2.0 * 0.5 * 1.0 * 0.5 / 1.5) * 3.0;
  for (const Case c :
       {Case{0.5, tri05}, Case{1.4, tri14}, Case{1.5, 3.0}, Case{1.6, 3.1}, Case{10.0, 11.5}}) {
    for (const int pieces : {1, 7}) {
      for (const double step : {0.05, 0.07, 0.3}) {
        RouteTimeOptions os = o;
        os.step_m = step;
        const auto r = route_time(line(c.len, 0.7, pieces, 2.0, -1.0), ends, os);
        ASSERT_TRUE(r.ok()) << to_string(r.status);
        EXPECT_NEAR(r.length_m, c.len, 1e-9);
        EXPECT_NEAR(r.drive_s, c.time, 1e-9) << "L " << c.len << " step " << step;
        EXPECT_NEAR(r.start_turn_s, 0.0, 1e-6);
      }
    }
  }
}

TEST(RouteTime, StraightLineFacingTheRouteHasNoTurnsAndBoundsAreLengthOverTime) {
  const auto r = route_time(line(10.0), RouteEnds{0.0, 0.0, 0.3}, rmp100());
  ASSERT_TRUE(r.ok());
  EXPECT_DOUBLE_EQ(r.start_turn_s, 0.0);
  EXPECT_DOUBLE_EQ(r.goal_turn_s, 0.0);
  EXPECT_NEAR(r.total_s, 11.5, 1e-9);
  EXPECT_NEAR(r.bound_mps, 10.0 / 11.5, 1e-9);
  EXPECT_NEAR(r.bound_noturn_mps, 10.0 / 11.5, 1e-9);
  EXPECT_DOUBLE_EQ(r.min_cap_mps, 1.0);
}

TEST(RouteTime, TopSpeedAndAccelerationScaleTheTime) {
  RouteTimeOptions o = rmp100();
  o.max_speed_mps = 0.5;
  // Knee at 0.25 + 0.125 m; 10 m: 1 + 0.5 + (10 - 0.375) / 0.5.
  auto r = route_time(line(10.0), RouteEnds{}, o);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.drive_s, 1.5 + 9.625 / 0.5, 1e-9);
  o = rmp100();
  o.max_accel_mps2 = 1.0;  // knee 1.0 m; 10 m: 1 + 1 + 9
  r = route_time(line(10.0), RouteEnds{}, o);
  EXPECT_NEAR(r.drive_s, 11.0, 1e-9);
}

TEST(RouteTime, CornerIsSlowerThanTheStraightLine) {
  const RouteTimeOptions o = rmp100();
  const std::vector<RoutePoint> corner = {{0, 0, 0}, {5, 0, 0}, {5, 5, 0}};
  const auto c = route_time(corner, RouteEnds{}, o);
  const auto s = route_time(line(10.0), RouteEnds{}, o);
  ASSERT_TRUE(c.ok());
  ASSERT_TRUE(s.ok());
  EXPECT_NEAR(c.length_m, 10.0, 1e-9);
  EXPECT_GT(c.drive_s, s.drive_s + 1.0);
  // At the corner the heading turns π/2 over half the 0.6 m window: κ = (π/2) / 0.3, and the
  // turn rate binds first: 0.8 · 1.0 / κ.
  EXPECT_NEAR(c.min_cap_mps, 0.8 / (kPi / 2.0 / 0.3), 1e-9);
  // Braking into the corner and accelerating out of it costs at least the two half routes'
  // acceleration to and from that cap.
  const double v = c.min_cap_mps;
  const double half = segment_time(5.0, 0.0, v, 1.0, 0.5, 1.0);
  EXPECT_GT(c.drive_s, 2.0 * half - 1e-9);
}

TEST(RouteTime, ArcCapsOnBothSidesOfTheBindingRadius) {
  const RouteTimeOptions o = rmp100();
  // cap(R) = min(1, √R, 0.8 R): binding below R = 1.25 m.
  const auto wide = route_time(bend(3.0, 1.3, kPi / 2), RouteEnds{}, o);
  const auto tight = route_time(bend(3.0, 1.2, kPi / 2), RouteEnds{}, o);
  ASSERT_TRUE(wide.ok());
  ASSERT_TRUE(tight.ok());
  EXPECT_NEAR(wide.min_cap_mps, 1.0, 1e-12);
  EXPECT_NEAR(tight.min_cap_mps, 0.8 * 1.2, 2e-3);
  // The wide bend drives as a straight line of its length (chords between samples: 1e-4).
  const double straight = segment_time(wide.length_m, 0, 0, 1.0, 0.5, 1.0);
  EXPECT_NEAR(wide.drive_s, straight, 1e-3 * straight);
  EXPECT_GT(tight.drive_s, segment_time(tight.length_m, 0, 0, 1.0, 0.5, 1.0) + 0.01);
  // Lateral acceleration binds below R = 1/0.64 when the turn rate is not the limit.
  RouteTimeOptions lat = o;
  lat.turn_rate_fraction = 1.0;
  lat.max_lateral_accel_mps2 = 0.5;  // cap √(0.5 R): 0.775 at R = 1.2
  const auto l = route_time(bend(3.0, 1.2, kPi / 2), RouteEnds{}, lat);
  EXPECT_NEAR(l.min_cap_mps, std::sqrt(0.5 * 1.2), 2e-3);
}

TEST(RouteTime, LongArcDrivesAtTheCurvatureCap) {
  // A 3/4 circle of radius 1 m: cap 0.8 m/s all along but the unmeasured half windows at
  // the ends, where the robot is slower anyway.
  std::vector<RoutePoint> r;
  const int n = 5000;
  for (int i = 0; i <= n; ++i) {
    const double a = 1.5 * kPi * i / n;
    r.push_back({std::sin(a), 1.0 - std::cos(a), 0.0});
  }
  const auto t = route_time(r, RouteEnds{}, rmp100());
  ASSERT_TRUE(t.ok());
  const double expect = segment_time(t.length_m, 0, 0, 0.8, 0.5, 1.0);
  EXPECT_NEAR(t.drive_s, expect, 1e-3 * expect);
  EXPECT_NEAR(t.min_cap_mps, 0.8, 1e-3);
}

TEST(RouteTime, RampIsSlowerThanFlatByTheSlopeFactor) {
  const RouteTimeOptions o = rmp100();
  const double deg = kPi / 180.0;
  const auto flat = route_time(line(10.0), RouteEnds{}, o);
  for (const double slope_deg : {4.76, 9.0, 10.0, 12.0}) {
    const double th = slope_deg * deg;
    const auto up = route_time(line(10.0, 0.0, 3, 0.0, 0.0, th), RouteEnds{}, o);
    const auto down = route_time(line(10.0, 0.0, 3, 0.0, 0.0, -th), RouteEnds{}, o);
    ASSERT_TRUE(up.ok());
    // The band controller's law: 1 − (1 − 0.5) · min(1, θ / 10°).
    const double cap = 1.0 - 0.5 * std::min(1.0, slope_deg / 10.0);
    EXPECT_NEAR(up.min_cap_mps, cap, 1e-9) << slope_deg;
    EXPECT_NEAR(up.length_m, 10.0, 1e-9);  // horizontal, as the run report's distance
    const double expect = segment_time(10.0 / std::cos(th), 0, 0, cap, 0.5, 1.0);
    EXPECT_NEAR(up.drive_s, expect, 1e-9) << slope_deg;
    EXPECT_NEAR(down.drive_s, up.drive_s, 1e-9);
    EXPECT_GT(up.drive_s, flat.drive_s);
  }
  // Steeper than 10° is no slower than 10° (per ground metre).
  const auto at10 = route_time(line(10.0, 0.0, 1, 0, 0, 10 * deg), RouteEnds{}, o);
  const auto at12 = route_time(line(10.0, 0.0, 1, 0, 0, 12 * deg), RouteEnds{}, o);
  EXPECT_DOUBLE_EQ(at10.min_cap_mps, at12.min_cap_mps);
  // A flat run onto a ramp: slower than flat, faster than all ramp.
  std::vector<RoutePoint> mixed = line(5.0);
  for (const auto& p : line(5.0, 0.0, 1, 5.0, 0.0, 4.76 * deg)) {
    if (p.x_m > 5.0) mixed.push_back(p);
  }
  const auto m = route_time(mixed, RouteEnds{}, o);
  const auto all = route_time(line(10.0, 0.0, 1, 0, 0, 4.76 * deg), RouteEnds{}, o);
  EXPECT_GT(m.drive_s, flat.drive_s + 0.1);
  EXPECT_LT(m.drive_s, all.drive_s - 0.1);
}

TEST(RouteTime, TurnInPlaceBangBangOnBothSidesOfTheRateLimit) {
  // ω² / α = 1 / 1.5 rad: below, a triangle 2√(θ/α); above, θ/ω + ω/α.
  const double knee = 1.0 / 1.5;
  EXPECT_NEAR(turn_in_place_time(0.5, 1.0, 1.5), 2.0 * std::sqrt(0.5 / 1.5), 1e-12);
  EXPECT_NEAR(turn_in_place_time(kPi / 2, 1.0, 1.5), kPi / 2 + knee, 1e-12);
  EXPECT_NEAR(turn_in_place_time(-kPi / 2, 1.0, 1.5), kPi / 2 + knee, 1e-12);
  EXPECT_NEAR(turn_in_place_time(knee - 1e-9, 1.0, 1.5), 2.0 * knee, 1e-8);
  EXPECT_NEAR(turn_in_place_time(knee + 1e-9, 1.0, 1.5), 2.0 * knee, 1e-8);
  EXPECT_DOUBLE_EQ(turn_in_place_time(0.0, 1.0, 1.5), 0.0);
  EXPECT_DOUBLE_EQ(turn_in_place_time(1.0, 0.0, 1.5), 0.0);
  EXPECT_DOUBLE_EQ(turn_in_place_time(kNan, 1.0, 1.5), 0.0);
}

TEST(RouteTime, StartAndGoalTurnsAnalytic) {
  const RouteTimeOptions o = rmp100();
  const double knee = 1.0 / 1.5;
  // Route along +x; the robot faces +y (a quarter turn), the goal faces −x less 0.3 rad.
  const auto r = route_time(line(10.0, 0.0, 4), RouteEnds{kPi / 2, kPi, 0.3}, o);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.start_turn_rad, kPi / 2, 1e-12);
  EXPECT_NEAR(r.start_turn_s, kPi / 2 + knee, 1e-12);
  EXPECT_NEAR(r.goal_turn_rad, kPi - 0.3, 1e-12);
  EXPECT_NEAR(r.goal_turn_s, kPi - 0.3 + knee, 1e-12);
  EXPECT_NEAR(r.total_s, r.start_turn_s + 11.5 + r.goal_turn_s, 1e-9);
  EXPECT_NEAR(r.bound_mps, 10.0 / r.total_s, 1e-12);
  EXPECT_NEAR(r.bound_noturn_mps, 10.0 / 11.5, 1e-9);
  EXPECT_LT(r.bound_mps, r.bound_noturn_mps);
  // Both sides of the goal tolerance: 0.2 rad off within 0.3 is free; 0.4 rad pays 0.1.
  const auto in = route_time(line(10.0), RouteEnds{0.0, 0.2, 0.3}, o);
  const auto out = route_time(line(10.0), RouteEnds{0.0, 0.4, 0.3}, o);
  EXPECT_DOUBLE_EQ(in.goal_turn_s, 0.0);
  EXPECT_NEAR(out.goal_turn_rad, 0.1, 1e-12);
  EXPECT_NEAR(out.goal_turn_s, 2.0 * std::sqrt(0.1 / 1.5), 1e-12);
  // No goal heading: no goal turn. The start turn takes the shorter way round.
  const auto none = route_time(line(10.0), RouteEnds{-3.0, std::nullopt, 0.0}, o);
  EXPECT_DOUBLE_EQ(none.goal_turn_s, 0.0);
  EXPECT_NEAR(none.start_turn_rad, 3.0, 1e-12);
  const auto wrap = route_time(line(1.0, kPi - 0.1), RouteEnds{-kPi + 0.1, std::nullopt, 0}, o);
  EXPECT_NEAR(wrap.start_turn_rad, 0.2, 1e-9);
  // The last direction is the route's, not the first: an L ends facing +y.
  const std::vector<RoutePoint> ell = {{0, 0, 0}, {3, 0, 0}, {3, 3, 0}};
  const auto e = route_time(ell, RouteEnds{0.0, kPi / 2, 0.0}, o);
  EXPECT_NEAR(e.goal_turn_rad, 0.0, 1e-9);
}

TEST(RouteTime, ShortRoutesBelowOneStep) {
  RouteTimeOptions o = rmp100();
  o.step_m = 0.05;
  const auto r = route_time(line(0.03, 1.0), RouteEnds{1.0, 1.0, 0.0}, o);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r.drive_s, std::sqrt(2.0 * 0.5 * 1.0 * 0.03 / 1.5) * 3.0, 1e-12);
  EXPECT_NEAR(r.start_turn_rad, 0.0, 1e-12);
  EXPECT_NEAR(r.goal_turn_rad, 0.0, 1e-12);
}

TEST(RouteTime, RepeatedPointsAndTurnsInPlaceAlongTheRoute) {
  // The true trajectory repeats points while the robot turns in place: no effect on length,
  // direction or time.
  std::vector<RoutePoint> r = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {2, 0, 0},
                               {2, 0, 0}, {4, 0, 0}, {4, 0, 0}};
  const auto t = route_time(r, RouteEnds{}, rmp100());
  ASSERT_TRUE(t.ok());
  EXPECT_NEAR(t.length_m, 4.0, 1e-12);
  EXPECT_NEAR(t.drive_s, 3.0 + 2.5, 1e-9);  // trapezoid: knee 1.5 m
  // Doubling back is the sharpest turn the caps know: much slower than going on.
  const std::vector<RoutePoint> back = {{0, 0, 0}, {2, 0, 0}, {0, 0, 0}};
  const auto b = route_time(back, RouteEnds{}, rmp100());
  ASSERT_TRUE(b.ok());
  EXPECT_NEAR(b.min_cap_mps, 0.8 / (kPi / 0.3), 1e-9);
  EXPECT_GT(b.drive_s, t.drive_s);
}

TEST(RouteTime, SegmentTimeProfiles) {
  // Cruise at the cap between two capped ends.
  EXPECT_NEAR(segment_time(2.0, 1.0, 1.0, 1.0, 0.5, 1.0), 2.0, 1e-12);
  // Accelerate only: from 0 to √(2 a L).
  EXPECT_NEAR(segment_time(1.0, 0.0, 1.0, 1.0, 0.5, 1.0), 2.0, 1e-12);
  // Ends the limits cannot join: constant acceleration between them, finite.
  EXPECT_NEAR(segment_time(0.1, 0.0, 1.0, 1.0, 0.5, 1.0), 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(segment_time(0.0, 0.5, 0.5, 1.0, 0.5, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(segment_time(1.0, 0.0, 0.0, 0.0, 0.5, 1.0), 0.0);
}

TEST(RouteTime, BadInputGetsItsOwnStatus) {
  const RouteTimeOptions o = rmp100();
  const RouteEnds ends{};
  EXPECT_EQ(route_time({}, ends, o).status, RouteTimeStatus::kTooFewPoints);
  const std::vector<RoutePoint> one = {{1, 1, 0}};
  EXPECT_EQ(route_time(one, ends, o).status, RouteTimeStatus::kTooFewPoints);

  std::vector<RoutePoint> r = line(3.0, 0.0, 4);
  r[2].y_m = kNan;
  auto t = route_time(r, ends, o);
  EXPECT_EQ(t.status, RouteTimeStatus::kNonFinitePoint);
  EXPECT_EQ(t.bad_index, 2);
  EXPECT_DOUBLE_EQ(t.total_s, 0.0);
  r = line(3.0, 0.0, 4);
  r[4].z_m = kInf;
  t = route_time(r, ends, o);
  EXPECT_EQ(t.status, RouteTimeStatus::kNonFinitePoint);
  EXPECT_EQ(t.bad_index, 4);

  const auto good = line(3.0);
  EXPECT_EQ(route_time(good, RouteEnds{kNan, std::nullopt, 0}, o).status, RouteTimeStatus::kBadYaw);
  EXPECT_EQ(route_time(good, RouteEnds{0, kInf, 0}, o).status, RouteTimeStatus::kBadYaw);
  EXPECT_EQ(route_time(good, RouteEnds{0, 0.0, -0.01}, o).status, RouteTimeStatus::kBadYaw);
  EXPECT_EQ(route_time(good, RouteEnds{0, 0.0, kPi + 0.01}, o).status, RouteTimeStatus::kBadYaw);
  EXPECT_TRUE(route_time(good, RouteEnds{0, 0.0, kPi}, o).ok());
  EXPECT_TRUE(route_time(good, RouteEnds{0, 0.0, 0.0}, o).ok());

  const std::vector<RoutePoint> still = {{1, 1, 0}, {1, 1, 0}};
  EXPECT_EQ(route_time(still, ends, o).status, RouteTimeStatus::kZeroLength);
  const std::vector<RoutePoint> vertical = {{1, 1, 0}, {1, 1, 2}};
  EXPECT_EQ(route_time(vertical, ends, o).status, RouteTimeStatus::kZeroLength);

  RouteTimeOptions tiny = o;
  tiny.step_m = 1e-5;  // 300 000 samples on 3 m
  EXPECT_EQ(route_time(good, ends, tiny).status, RouteTimeStatus::kTooLong);
  tiny.step_m = 3.0 / 150'000;
  EXPECT_TRUE(route_time(good, ends, tiny).ok());

  auto bad = [&](auto set) {
    RouteTimeOptions b = o;
    set(b);
    return route_time(good, ends, b).status;
  };
  EXPECT_EQ(bad([](auto& b) { b.max_speed_mps = 0.0; }), RouteTimeStatus::kBadOptions);
  EXPECT_EQ(bad([](auto& b) { b.max_accel_mps2 = -1.0; }), RouteTimeStatus::kBadOptions);
  EXPECT_EQ(bad([](auto& b) { b.max_decel_mps2 = kNan; }), RouteTimeStatus::kBadOptions);
  EXPECT_EQ(bad([](auto& b) { b.max_yaw_rate_radps = 0.0; }), RouteTimeStatus::kBadOptions);
  EXPECT_EQ(bad([](auto& b) { b.max_yaw_accel_radps2 = kInf; }), RouteTimeStatus::kBadOptions);
  EXPECT_EQ(bad([](auto& b) { b.max_lateral_accel_mps2 = 0.0; }), RouteTimeStatus::kBadOptions);
  EXPECT_EQ(bad([](auto& b) { b.turn_rate_fraction = 1.01; }), RouteTimeStatus::kBadOptions);
  EXPECT_EQ(bad([](auto& b) { b.turn_rate_fraction = 1.0; }), RouteTimeStatus::kOk);
  EXPECT_EQ(bad([](auto& b) { b.slope_speed_factor = 1.01; }), RouteTimeStatus::kBadOptions);
  EXPECT_EQ(bad([](auto& b) { b.slope_speed_factor = 1.0; }), RouteTimeStatus::kOk);
  EXPECT_EQ(bad([](auto& b) { b.max_slope_rad = 0.0; }), RouteTimeStatus::kBadOptions);
  EXPECT_EQ(bad([](auto& b) { b.step_m = kNan; }), RouteTimeStatus::kBadOptions);
  EXPECT_EQ(bad([](auto& b) { b.curvature_window_m = 0.0; }), RouteTimeStatus::kBadOptions);
  for (RouteTimeStatus s :
       {RouteTimeStatus::kOk, RouteTimeStatus::kTooFewPoints, RouteTimeStatus::kNonFinitePoint,
        RouteTimeStatus::kBadYaw, RouteTimeStatus::kBadOptions, RouteTimeStatus::kZeroLength,
        RouteTimeStatus::kTooLong}) {
    EXPECT_STRNE(to_string(s), "unknown");
  }
}

}  // namespace
}  // namespace incline::core::planning
