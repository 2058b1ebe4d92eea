// Unit tests of core/local_planner: bubbles against analytic clearances, the band's forces
// and refinement, its connection to the global path, breaking and blocking; the velocity
// controller on both sides of each threshold; the rotation recovery's bounds; and closed-loop
// drives of a simulated differential-drive base through corridors.

#include "core/local_planner/local_planner.h"

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <numbers>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/local_planner/band_controller.h"
#include "core/local_planner/clearance.h"
#include "core/local_planner/elastic_band.h"
#include "core/local_planner/free_way.h"
#include "core/local_planner/keep_clear.h"
#include "core/local_planner/mover_clearance.h"
#include "core/local_planner/rotation_recovery.h"
#include "maps/distance/distance_field.h"

namespace incline::core {
namespace {

using std::numbers::pi;

// A grid world with a distance field, rebuilt after edits.
struct World {
  maps::OccupancyGrid grid;
  maps::DistanceField field;
  explicit World(double w_m = 10.0, double h_m = 6.0)
      : grid(
            maps::GridGeometry{
                static_cast<int>(w_m / 0.05), static_cast<int>(h_m / 0.05), 0.05, {}},
            maps::cell::kFree),
        field(grid.geometry()) {
    update();
  }
  void box(double x0, double y0, double x1, double y1) {
    const auto a = grid.geometry().world_to_cell(x0, y0);
    const auto b = grid.geometry().world_to_cell(x1, y1);
    for (int y = std::max(0, a.y); y <= std::min(grid.height() - 1, b.y); ++y) {
      for (int x = std::max(0, a.x); x <= std::min(grid.width() - 1, b.x); ++x) {
        grid.set(x, y, maps::cell::kOccupied);
      }
    }
  }
  void update() { field.compute(grid); }
};

// A corridor along x between walls up to y = below_m and from y = above_m (by default 2 m
// wide at y in [2, 4]).
World corridor(double below_m = 1.95, double above_m = 4.05) {
  World w;
  w.box(0.0, 0.0, 10.0, below_m);
  w.box(0.0, above_m, 10.0, 6.0);
  w.update();
  return w;
}

std::vector<Point2D> line(Point2D a, Point2D b, double step = 0.1) {
  std::vector<Point2D> out;
  const double l = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
  const int n = std::max(1, static_cast<int>(std::ceil(l / step)));
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    out.push_back({a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m)});
  }
  return out;
}

bool connected(const ElasticBand& band) {
  const auto b = band.bubbles();
  for (std::size_t i = 1; i < b.size(); ++i) {
    const double d =
        std::hypot(b[i].center.x_m - b[i - 1].center.x_m, b[i].center.y_m - b[i - 1].center.y_m);
    if (d > b[i].radius_m + b[i - 1].radius_m) return false;
  }
  return true;
}

ElasticBand make_band(ElasticBandOptions o = {}) {
  ElasticBand b;
  EXPECT_TRUE(b.init(o).ok());
  return b;
}

// ---------------------------------------------------------------------------------------------
// Elastic band

TEST(LocalPlannerBand, BubbleRadiusIsClearanceMinusRobotRadiusCapped) {
  const auto w = corridor();
  const DistanceFieldClearance c(w.field);
  const auto band = make_band();
  // Cell (100, 50) is centred 0.55 m above the lower wall's top cell centre (y = 1.975):
  // clearance to that cell's edge 0.525, minus the robot's 0.32.
  EXPECT_NEAR(band.bubble_radius(c, {5.02, 2.52}), 0.525 - 0.32, 1e-6);
  // Centre line: the upper wall starts at cell 80 (4.025), 1.0 away: 1.0 − 0.025 − 0.32.
  EXPECT_NEAR(band.bubble_radius(c, {5.02, 3.02}), 0.975 - 0.32, 1e-6);
  ElasticBandOptions o;
  o.max_bubble_radius_m = 0.3;
  const auto capped = make_band(o);
  EXPECT_DOUBLE_EQ(capped.bubble_radius(c, {5.02, 3.02}), 0.3);
}

TEST(LocalPlannerBand, BuildsAConnectedBandUpToTheLookahead) {
  const auto w = corridor();
  const DistanceFieldClearance c(w.field);
  auto band = make_band();
  const auto path = line({1.0, 3.0}, {9.0, 3.0});
  ASSERT_EQ(band.set_path(path, {1.0, 3.0, 0.0}, c), BandStatus::kOk);
  EXPECT_TRUE(connected(band));
  EXPECT_NEAR(band.length_m(), 3.0, 0.11);
  EXPECT_FALSE(band.reaches_path_end());
  // Bubbles are far fewer than the 81 path points: refinement removed the redundant ones.
  EXPECT_LT(band.size(), 12);
  EXPECT_GE(band.size(), 3);
}

TEST(LocalPlannerBand, InsertsBubblesIntoGapsAndRemovesRedundantOnes) {
  const auto w = corridor();
  const DistanceFieldClearance c(w.field);
  auto band = make_band();
  // Two points 2.5 m apart: bubbles of ~0.68 m cannot span it: bubbles are inserted.
  const std::vector<Point2D> sparse{{1.0, 3.0}, {3.5, 3.0}};
  ASSERT_EQ(band.set_path(sparse, {1.0, 3.0, 0.0}, c), BandStatus::kOk);
  EXPECT_TRUE(connected(band));
  EXPECT_GE(band.size(), 4);
  EXPECT_TRUE(band.reaches_path_end());
  // The same segment in 1 cm steps: most points are dropped.
  auto dense_band = make_band();
  ASSERT_EQ(dense_band.set_path(line({1.0, 3.0}, {3.5, 3.0}, 0.01), {1.0, 3.0, 0.0}, c),
            BandStatus::kOk);
  EXPECT_TRUE(connected(dense_band));
  EXPECT_LT(dense_band.size(), 10);
}

TEST(LocalPlannerBand, ContractionStraightensAZigZag) {
  World w(10.0, 6.0);  // open space
  w.box(0.0, 0.0, 0.05, 0.05);
  w.update();
  const DistanceFieldClearance c(w.field);
  ElasticBandOptions o;
  o.lookahead_m = 10.0;  // the whole zig-zag in the band: both ends fixed on the line y = 3
  o.max_bubble_radius_m = 0.3;
  auto band = make_band(o);
  std::vector<Point2D> zig{{2.0, 3.0}};
  for (int i = 1; i < 6; ++i) zig.push_back({2.0 + 0.5 * i, 3.0 + ((i % 2) != 0 ? 0.4 : -0.4)});
  zig.push_back({5.0, 3.0});
  auto max_dev = [&] {
    double m = 0.0;
    for (const auto& b : band.bubbles()) m = std::max(m, std::fabs(b.center.y_m - 3.0));
    return m;
  };
  ASSERT_EQ(band.set_path(zig, {2.0, 3.0, 0.0}, c), BandStatus::kOk);
  ASSERT_TRUE(band.reaches_path_end());
  const double before = max_dev();
  for (int i = 0; i < 30; ++i) ASSERT_EQ(band.update({2.0, 3.0, 0.0}, c), BandStatus::kOk);
  EXPECT_GT(before, 0.35);
  EXPECT_LT(max_dev(), 0.1);
  EXPECT_NEAR(band.length_m(), 3.0, 0.05);
  EXPECT_TRUE(connected(band));
  // Without contraction the zig-zag stays.
  o.contraction_gain = 0.0;
  auto slack = make_band(o);
  ASSERT_EQ(slack.set_path(zig, {2.0, 3.0, 0.0}, c), BandStatus::kOk);
  for (int i = 0; i < 30; ++i) slack.update({2.0, 3.0, 0.0}, c);
  double dev = 0.0;
  for (const auto& b : slack.bubbles()) dev = std::max(dev, std::fabs(b.center.y_m - 3.0));
  EXPECT_GT(dev, 0.35);
}

TEST(LocalPlannerBand, RepulsionPushesTheBandAwayFromAnObstacle) {
  World w(10.0, 6.0);
  w.box(4.0, 2.0, 5.0, 2.55);  // a box whose top face is 0.45 m below the path
  w.update();
  const DistanceFieldClearance c(w.field);
  auto band = make_band();
  ASSERT_EQ(band.set_path(line({2.5, 3.0}, {5.5, 3.0}), {2.5, 3.0, 0.0}, c), BandStatus::kOk);
  auto clearance_over_box = [&] {
    double m = 1e9;
    for (const auto& b : band.bubbles()) {
      if (b.center.x_m > 4.1 && b.center.x_m < 4.9)
        m = std::min(m, c.clearance_m(b.center.x_m, b.center.y_m));
    }
    return m;
  };
  const double before = clearance_over_box();
  for (int i = 0; i < 20; ++i) ASSERT_EQ(band.update({2.5, 3.0, 0.0}, c), BandStatus::kOk);
  EXPECT_LT(before, 0.5);
  EXPECT_GT(clearance_over_box(), before + 0.05);
  EXPECT_TRUE(connected(band));
  // With no repulsion the band stays where contraction holds it.
  ElasticBandOptions o;
  o.repulsion_gain = 0.0;
  auto stiff = make_band(o);
  ASSERT_EQ(stiff.set_path(line({2.5, 3.0}, {5.5, 3.0}), {2.5, 3.0, 0.0}, c), BandStatus::kOk);
  for (int i = 0; i < 20; ++i) stiff.update({2.5, 3.0, 0.0}, c);
  for (const auto& b : stiff.bubbles()) EXPECT_NEAR(b.center.y_m, 3.0, 0.02);
}

TEST(LocalPlannerBand, FollowsTheRobotAndConnectsTheNextPathSegment) {
  const auto w = corridor();
  const DistanceFieldClearance c(w.field);
  auto band = make_band();
  const auto path = line({1.0, 3.0}, {9.0, 3.0});
  ASSERT_EQ(band.set_path(path, {1.0, 3.0, 0.0}, c), BandStatus::kOk);
  for (int k = 0; k <= 100; ++k) {
    const double x = 1.0 + 0.05 * k;
    ASSERT_EQ(band.update({x, 3.0, 0.0}, c), BandStatus::kOk) << x;
    ASSERT_TRUE(connected(band));
    ASSERT_NEAR(band.bubbles().front().center.x_m, x, 1e-9);
    ASSERT_NEAR(band.length_m(), 3.0, 0.15) << x;
  }
  for (int k = 0; k <= 60; ++k) band.update({6.0 + 0.05 * k, 3.0, 0.0}, c);
  EXPECT_TRUE(band.reaches_path_end());
  EXPECT_LT(band.size(), 4);
}

TEST(LocalPlannerBand, StopsAtTheEdgeOfTheClearanceMap) {
  World w(4.0, 6.0);  // the map ends at x = 4
  w.box(0.0, 0.0, 4.0, 1.95);
  w.box(0.0, 4.05, 4.0, 6.0);
  w.update();
  const DistanceFieldClearance c(w.field);
  auto band = make_band();
  ASSERT_EQ(band.set_path(line({2.0, 3.0}, {9.0, 3.0}), {2.0, 3.0, 0.0}, c), BandStatus::kOk);
  EXPECT_LT(band.bubbles().back().center.x_m, 4.0);
  EXPECT_GT(band.bubbles().back().center.x_m, 3.8);
  EXPECT_FALSE(band.path_blocked());
}

TEST(LocalPlannerBand, AnObstacleOnThePathAheadBlocksIt) {
  auto w = corridor();
  const DistanceFieldClearance c(w.field);
  auto band = make_band();
  ASSERT_EQ(band.set_path(line({1.0, 3.0}, {9.0, 3.0}), {1.0, 3.0, 0.0}, c), BandStatus::kOk);
  EXPECT_FALSE(band.path_blocked());
  w.box(3.0, 2.0, 3.2, 4.0);  // a wall across the corridor 2 m ahead, onto the band
  w.update();
  // The band is laid anew: it ends before the wall and says the path is blocked there.
  EXPECT_EQ(band.update({1.0, 3.0, 0.0}, c), BandStatus::kOk);
  EXPECT_TRUE(band.path_blocked());
  EXPECT_LT(band.bubbles().back().center.x_m, 3.0 - 0.32);
  for (const auto& b : band.bubbles()) EXPECT_GE(b.radius_m, band.options().min_bubble_radius_m);
  EXPECT_TRUE(connected(band));
  // Gone again: the band reaches past it.
  w.grid = corridor().grid;
  w.update();
  EXPECT_EQ(band.update({1.0, 3.0, 0.0}, c), BandStatus::kOk);
  EXPECT_FALSE(band.path_blocked());
  EXPECT_GT(band.bubbles().back().center.x_m, 3.5);
}

// A band trapped by a new obstacle is laid anew from the robot along the path, joining it
// where the band can have been, not at an earlier vertex that is nearer as the crow flies: the
// path doubles back (P0 → P1 west, then P1 → P2 east), and on P1 → P2 the robot is nearer P0
// (1.78 m) than P2 (2.10 m). Joined by the nearest vertex (before), the band ran back to P1.
TEST(LocalPlannerBand, ATrappedBandRejoinsThePathAheadWhereThePathDoublesBack) {
  const std::vector<Point2D> path{{7.5, 2.0}, {4.0, 2.8}, {8.5, 4.0}, {8.5, 5.5}};
  World w;
  const DistanceFieldClearance c(w.field);
  auto band = make_band();
  ASSERT_EQ(band.set_path(path, {7.5, 2.0, 2.92}, c), BandStatus::kOk);
  // Drive along the path to 0.55 of P1 → P2.
  auto along = [&](int seg, double u) {
    const Point2D a = path[static_cast<std::size_t>(seg)];
    const Point2D b = path[static_cast<std::size_t>(seg) + 1];
    return Pose2D{a.x_m + u * (b.x_m - a.x_m), a.y_m + u * (b.y_m - a.y_m),
                  std::atan2(b.y_m - a.y_m, b.x_m - a.x_m)};
  };
  for (int k = 0; k <= 50; ++k) ASSERT_EQ(band.update(along(0, 0.02 * k), c), BandStatus::kOk);
  for (int k = 0; k <= 27; ++k) {
    const double u = 0.02 * k;
    ASSERT_EQ(band.update(along(1, u), c), BandStatus::kOk);
  }
  const Pose2D r = along(1, 0.55);
  const double hx = std::cos(r.yaw_rad);
  const double hy = std::sin(r.yaw_rad);
  // A wall lands across the band 0.8 m ahead: the band cannot deform through it.
  const Point2D wall{r.x_m + 0.8 * hx, r.y_m + 0.8 * hy};
  w.box(wall.x_m - 0.1, wall.y_m - 0.6, wall.x_m + 0.1, wall.y_m + 0.6);
  w.update();
  band.update(r, c);
  EXPECT_GE(band.next_path_index(), 2);
  // Every bubble lies ahead of the robot along its segment: none runs back towards P1.
  for (const auto& bb : band.bubbles()) {
    EXPECT_GE((bb.center.x_m - r.x_m) * hx + (bb.center.y_m - r.y_m) * hy, -0.05);
  }
}

TEST(LocalPlannerBand, ABandAroundAPartialObstacleDeformsInsteadOfBreaking) {
  auto w = corridor();
  const DistanceFieldClearance c(w.field);
  auto band = make_band();
  ASSERT_EQ(band.set_path(line({1.0, 3.0}, {9.0, 3.0}), {1.0, 3.0, 0.0}, c), BandStatus::kOk);
  // A box intruding 0.3 m from the lower wall under the band: room above it.
  w.box(2.5, 2.0, 2.8, 2.7);
  w.update();
  BandStatus s = BandStatus::kOk;
  for (int i = 0; i < 10; ++i) s = band.update({1.0, 3.0, 0.0}, c);
  EXPECT_EQ(s, BandStatus::kOk);
  EXPECT_TRUE(connected(band));
}

TEST(LocalPlannerBand, FixedCapacityAndBadInput) {
  auto w = corridor();
  const DistanceFieldClearance c(w.field);
  ElasticBandOptions o;
  o.max_bubbles = 3;
  auto small = make_band(o);
  EXPECT_EQ(small.set_path(line({1.0, 3.0}, {9.0, 3.0}), {1.0, 3.0, 0.0}, c), BandStatus::kFull);
  auto band = make_band();
  EXPECT_EQ(band.set_path({}, {1.0, 3.0, 0.0}, c), BandStatus::kNoPath);
  std::vector<Point2D> bad{{1.0, 3.0}, {std::nan(""), 3.0}};
  EXPECT_EQ(band.set_path(bad, {1.0, 3.0, 0.0}, c), BandStatus::kInvalidInput);
  std::vector<Point2D> huge(9000, Point2D{1.0, 3.0});
  EXPECT_EQ(band.set_path(huge, {1.0, 3.0, 0.0}, c), BandStatus::kPathTooLong);
  EXPECT_EQ(band.set_path(line({1.0, 3.0}, {9.0, 3.0}), {1.0, 2.05, 0.0}, c),
            BandStatus::kStartInCollision);
  auto fresh = make_band();
  EXPECT_EQ(fresh.update({1.0, 3.0, 0.0}, c), BandStatus::kNoPath);
  ElasticBandOptions b;
  b.remove_overlap = 0.9;  // must be below overlap
  ElasticBand e;
  EXPECT_FALSE(e.init(b).ok());
}

// ---------------------------------------------------------------------------------------------
// Controller

std::vector<Bubble> straight_band(double x0, double x1, double y, double r = 0.68) {
  std::vector<Bubble> b;
  if (x0 >= x1) return {{{x0, y}, r}, {{x1, y}, r}};  // overshot: the band leads back
  for (int k = 0; x0 + 0.5 * k <= x1 + 1e-9; ++k) b.push_back({{x0 + 0.5 * k, y}, r});
  if (b.back().center.x_m < x1 - 1e-9) b.push_back({{x1, y}, r});
  return b;
}

TEST(LocalPlannerControl, TurnsInPlaceAtTheStartThenDrives) {
  BandController ctl;
  const auto band = straight_band(0.0, 3.0, 0.0);
  // Facing back: turn on the spot, no forward speed.
  auto out = ctl.compute({0.0, 0.0, pi * 0.9}, band, true, false, std::nullopt, {}, 0.0, 0.01);
  EXPECT_EQ(out.state, ControlState::kTurningAtStart);
  EXPECT_EQ(out.cmd.linear_mps, 0.0);
  EXPECT_LT(out.cmd.angular_radps, 0.0);  // the short way round
  // Both sides of rotate_in_place_until_rad (0.15) at the start.
  ctl.reset();
  out = ctl.compute({0.0, 0.0, 0.17}, band, true, false, std::nullopt, {}, 0.0, 0.01);
  EXPECT_EQ(out.state, ControlState::kTurningAtStart);
  ctl.reset();
  out = ctl.compute({0.0, 0.0, 0.13}, band, true, false, std::nullopt, {}, 0.0, 0.01);
  EXPECT_EQ(out.state, ControlState::kFollowing);
  EXPECT_GT(out.cmd.linear_mps, 0.0);
}

TEST(LocalPlannerControl, ASharpTurnInTheBandTurnsInPlaceAgain) {
  BandController ctl;
  const auto band = straight_band(0.0, 3.0, 0.0);
  ctl.compute({0.0, 0.0, 0.0}, band, true, false, std::nullopt, {}, 0.0, 0.01);
  ASSERT_EQ(ctl.state(), ControlState::kFollowing);
  // Heading error just below / above rotate_in_place_above_rad (0.8) while following.
  auto out = ctl.compute({0.0, 0.0, -0.78}, band, true, false, std::nullopt, {0.3, 0.0}, 0.0, 0.01);
  EXPECT_EQ(out.state, ControlState::kFollowing);
  out = ctl.compute({0.0, 0.0, -0.82}, band, true, false, std::nullopt, {0.3, 0.0}, 0.0, 0.01);
  EXPECT_EQ(out.state, ControlState::kTurningAtStart);
}

// Drives the controller along a long straight band with dt = 10 ms and returns the speeds.
std::vector<VelocityCommand> drive_straight(BandController& ctl, double pitch, double radius,
                                            int steps) {
  std::vector<VelocityCommand> out;
  VelocityCommand cur;
  Pose2D p{0.0, 0.0, 0.0};
  for (int i = 0; i < steps; ++i) {
    const auto band = straight_band(p.x_m, p.x_m + 3.0, 0.0, radius);
    cur = ctl.compute(p, band, true, false, std::nullopt, cur, pitch, 0.01).cmd;
    p.x_m += cur.linear_mps * 0.01;
    out.push_back(cur);
  }
  return out;
}

TEST(LocalPlannerControl, AcceleratesWithinLimitsUpToTheTopSpeed) {
  BandController ctl;
  const auto v = drive_straight(ctl, 0.0, 0.68, 400);
  double prev = 0.0;
  for (const auto& c : v) {
    ASSERT_LE(c.linear_mps - prev, 0.5 * 0.01 + 1e-9);  // 0.5 m/s²
    ASSERT_LE(c.linear_mps, 1.0 + 1e-9);
    ASSERT_LE(std::fabs(c.angular_radps), 1.0 + 1e-9);
    prev = c.linear_mps;
  }
  EXPECT_NEAR(v.back().linear_mps, 1.0, 1e-6);
  EXPECT_NEAR(v[99].linear_mps, 0.5, 0.011);  // after 1 s at 0.5 m/s²
}

TEST(LocalPlannerControl, SlowerOnSlopes) {
  for (const auto& [pitch_deg, expect] :
       {std::pair{0.0, 1.0}, {5.0, 0.75}, {-10.0, 0.5}, {15.0, 0.5}}) {
    BandController ctl;
    const auto v = drive_straight(ctl, pitch_deg * pi / 180.0, 0.68, 400);
    EXPECT_NEAR(v.back().linear_mps, expect, 1e-6) << pitch_deg;
  }
}

TEST(LocalPlannerControl, SlowerNearObstacles) {
  // Free radius above slow_clearance_m (0.6): full speed; at 0.325 (half way from 0.05):
  // 0.15 + 0.5 · 0.85; at the stop clearance: the minimum.
  for (const auto& [r, expect] :
       {std::pair{0.61, 1.0}, {0.325, 0.575}, {0.05, 0.15}, {0.02, 0.15}}) {
    BandController ctl;
    const auto v = drive_straight(ctl, 0.0, r, 400);
    EXPECT_NEAR(v.back().linear_mps, expect, 1e-6) << r;
  }
}

TEST(LocalPlannerControl, GoalToleranceAndTheFinalTurn) {
  BandControllerOptions o;
  const auto band = straight_band(0.0, 2.0, 0.0);
  // Just outside the xy tolerance: still following; just inside: turns to the goal heading.
  BandController a(o);
  auto out = a.compute({2.0 - 0.11, 0.0, 0.0}, band, true, true, pi / 2, {}, 0.0, 0.01);
  EXPECT_EQ(out.state, ControlState::kTurningAtStart);  // a fresh band starts with the check
  out = a.compute({2.0 - 0.11, 0.0, 0.0}, band, true, true, pi / 2, {}, 0.0, 0.01);
  EXPECT_NE(out.state, ControlState::kTurningAtGoal);
  BandController b(o);
  out = b.compute({2.0 - 0.09, 0.0, 0.0}, band, true, true, pi / 2, {}, 0.0, 0.01);
  EXPECT_EQ(out.state, ControlState::kTurningAtGoal);
  EXPECT_EQ(out.cmd.linear_mps, 0.0);
  EXPECT_GT(out.cmd.angular_radps, 0.0);
  // Yaw tolerance on both sides.
  BandController c(o);
  out = c.compute({2.0 - 0.05, 0.0, pi / 2 - 0.11}, band, true, true, pi / 2, {}, 0.0, 0.01);
  EXPECT_EQ(out.state, ControlState::kTurningAtGoal);
  BandController d(o);
  out = d.compute({2.0 - 0.05, 0.0, pi / 2 - 0.09}, band, true, true, pi / 2, {}, 0.0, 0.01);
  EXPECT_EQ(out.state, ControlState::kGoalReached);
  EXPECT_EQ(out.cmd, VelocityCommand{});
  // Without a goal heading the goal is reached on arrival.
  BandController e(o);
  out = e.compute({2.0 - 0.05, 0.0, 1.0}, band, true, true, std::nullopt, {}, 0.0, 0.01);
  EXPECT_EQ(out.state, ControlState::kGoalReached);
}

TEST(LocalPlannerControl, DeceleratesToStopAtTheGoal) {
  BandController ctl;
  VelocityCommand cur;
  Pose2D p{0.0, 0.0, 0.0};
  double vmax = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const auto band = straight_band(p.x_m, 4.0, 0.0);
    const auto out = ctl.compute(p, band, true, true, std::nullopt, cur, 0.0, 0.01);
    ASSERT_GE(cur.linear_mps - out.cmd.linear_mps, -0.5 * 0.01 - 1e-9);
    ASSERT_LE(cur.linear_mps - out.cmd.linear_mps, 1.0 * 0.01 + 1e-9);  // max_decel_mps2
    cur = out.cmd;
    vmax = std::max(vmax, cur.linear_mps);
    p.x_m += cur.linear_mps * 0.01;
    if (ctl.state() == ControlState::kGoalReached && cur.linear_mps == 0.0) break;
  }
  EXPECT_EQ(ctl.state(), ControlState::kGoalReached);
  EXPECT_EQ(cur.linear_mps, 0.0);
  EXPECT_NEAR(p.x_m, 4.0, 0.1);
  EXPECT_NEAR(vmax, 1.0, 1e-6);
}

TEST(LocalPlannerControl, StopsAtTheEmergencyDecelerationWhenTheBandBreaks) {
  BandController ctl;
  const auto band = straight_band(0.0, 3.0, 0.0);
  ctl.compute({0.0, 0.0, 0.0}, band, true, false, std::nullopt, {}, 0.0, 0.01);
  VelocityCommand cur{1.0, 0.4};
  for (int i = 0; i < 10; ++i) {
    cur = ctl.compute({0.0, 0.0, 0.0}, band, false, false, std::nullopt, cur, 0.0, 0.01).cmd;
  }
  EXPECT_EQ(ctl.state(), ControlState::kStopping);
  EXPECT_NEAR(cur.linear_mps, 1.0 - 2.0 * 0.1, 1e-9);
  EXPECT_NEAR(cur.angular_radps, 0.4 - 2.0 * 0.1, 1e-9);
  for (int i = 0; i < 100; ++i) {
    cur = ctl.compute({0.0, 0.0, 0.0}, band, false, false, std::nullopt, cur, 0.0, 0.01).cmd;
  }
  EXPECT_EQ(cur, VelocityCommand{});
}

// ---------------------------------------------------------------------------------------------
// Turns and the ramp (turns): slope and clearance by the smaller, the slope-edge credit, rolling
// off a start turn, the goal heading tolerance, the goal approach aimed short of the goal.

TEST(LocalPlannerTurns, SlopeAndClearanceCombineByTheSmaller) {
  BandControllerOptions o;  // slow 0.6 m, stop 0.05 m, min 0.15 m/s; slope factor 0.5 at 10°
  BandController ctl(o);
  const double p5 = 5.0 * pi / 180.0;  // slope rule: 1 − 0.5 · 0.5 = 0.75
  // Clearance rule at r = 0.325: 0.575 < 0.75: the clearance decides, not 0.575 · 0.75.
  EXPECT_NEAR(ctl.clearance_slope_limit(0.325, p5), 0.575, 1e-9);
  // Wide open on the slope: the slope decides.
  EXPECT_NEAR(ctl.clearance_slope_limit(0.7, p5), 0.75, 1e-9);
  // Flat: the clearance rule alone, as before.
  EXPECT_NEAR(ctl.clearance_slope_limit(0.325, 0.0), 0.575, 1e-9);
  EXPECT_NEAR(ctl.clearance_slope_limit(0.7, 0.0), 1.0, 1e-9);
  // Both sides of the crossing of the two rules (clearance 0.75 at r = 0.05 + 0.6/0.85 · 0.55).
  const double r_eq = 0.05 + (0.75 - 0.15) / 0.85 * 0.55;
  EXPECT_LT(ctl.clearance_slope_limit(r_eq - 0.01, p5), 0.75 - 1e-6);
  EXPECT_NEAR(ctl.clearance_slope_limit(r_eq + 0.01, p5), 0.75, 1e-9);
  // Driven: on the slope at r = 0.325 the robot settles at 0.575 (the product gave 0.43).
  const auto v = drive_straight(ctl, p5, 0.325, 400);
  EXPECT_NEAR(v.back().linear_mps, 0.575, 1e-6);
}

TEST(LocalPlannerTurns, SlopeEdgeCreditOnBothSidesOfItsPitch) {
  BandControllerOptions o;
  o.slope_edge_clearance_m = 0.1;
  o.slope_edge_min_pitch_rad = 2.0 * pi / 180.0;
  BandController ctl(o);
  const double r = 0.155;  // the ramp's free radius on the café's true map
  const double plain = 0.15 + (r - 0.05) / 0.55 * 0.85;
  const double credited = 0.15 + (r + 0.1 - 0.05) / 0.55 * 0.85;
  EXPECT_NEAR(ctl.clearance_slope_limit(r, 2.1 * pi / 180.0), credited, 1e-9);
  EXPECT_NEAR(ctl.clearance_slope_limit(r, -2.1 * pi / 180.0), credited, 1e-9);  // downhill
  EXPECT_NEAR(ctl.clearance_slope_limit(r, 1.9 * pi / 180.0), plain, 1e-9);
  EXPECT_NEAR(ctl.clearance_slope_limit(r, 0.0), plain, 1e-9);
  // Off (0 m): no credit on the slope either.
  o.slope_edge_clearance_m = 0.0;
  ctl.set_options(o);
  EXPECT_NEAR(ctl.clearance_slope_limit(r, 5.0 * pi / 180.0), plain, 1e-9);
  // The slope rule still caps the credited one: a wide credit cannot exceed it.
  o.slope_edge_clearance_m = 1.0;
  ctl.set_options(o);
  EXPECT_NEAR(ctl.clearance_slope_limit(r, 5.0 * pi / 180.0), 0.75, 1e-9);
}

// ---------------------------------------------------------------------------------------------
// The free way on slopes: how far the robot drives on along its arc before its footprint comes
// within the stop clearance of an obstacle (or nearer than it is), and the speed that admits.

// A ramp-like corridor 1.2 m wide along x at y in [2.4, 3.6] (its edges marked as walls).
World ramp_corridor() {
  return corridor(2.375, 3.625);
}

TEST(FreeWay, AlongTheEdgesItIsFreeAndAWallAheadEndsIt) {
  auto w = ramp_corridor();
  const DistanceFieldClearance c(w.field);
  FreeWayOptions o;  // footprint 0.32 m + stop clearance 0.05 m; read up to 1 m
  // On the centre line, heading along the corridor: its edges are 0.6 m away (0.28 m from
  // the footprint) and never approached.
  EXPECT_NEAR(free_way_m(c, {1.0, 3.0, 0.0}, 0.0, o), 1.0, 1e-9);
  // A wall across the corridor, its face at x = 2.0: the footprint plus 0.05 m reaches it
  // 0.63 m ahead (the last free sample: within a step and the grid's cell of it).
  w.box(2.0, 2.4, 2.2, 3.6);
  w.update();
  const double d = free_way_m(c, {1.0, 3.0, 0.0}, 0.0, o);
  EXPECT_GE(d, 0.55);
  EXPECT_LE(d, 0.68 + 1e-9);
  // Facing away from it: free again.
  EXPECT_NEAR(free_way_m(c, {1.5, 3.0, pi}, 0.0, o), 1.0, 1e-9);
}

TEST(FreeWay, AHeadingOrAnArcTowardsAnEdgeShortensItOnBothSidesOfTheMargin) {
  const auto w = ramp_corridor();
  const DistanceFieldClearance c(w.field);
  FreeWayOptions o;
  // Straight at 0.3 rad to the corridor: 0.23 m to give up sideways, reached after ~0.77 m.
  const double steep = free_way_m(c, {1.0, 3.0, 0.3}, 0.0, o);
  EXPECT_GT(steep, 0.6);
  EXPECT_LT(steep, 0.85);
  // At 0.15 rad the same 0.23 m takes 1.5 m: free within the metre read.
  EXPECT_NEAR(free_way_m(c, {1.0, 3.0, 0.15}, 0.0, o), 1.0, 1e-9);
  // A left arc of 1 m radius from the centre line: 1 − cos s = 0.23 at s ≈ 0.69 m.
  const double arc = free_way_m(c, {1.0, 3.0, 0.0}, 1.0, o);
  EXPECT_GT(arc, 0.55);
  EXPECT_LT(arc, 0.75);
  // The same arc to the right is the mirror image.
  EXPECT_NEAR(free_way_m(c, {1.0, 3.0, 0.0}, -1.0, o), arc, 1e-9);
  // Curvature beyond max_curvature_per_m is read at it.
  EXPECT_NEAR(free_way_m(c, {1.0, 3.0, 0.0}, 50.0, o),
              free_way_m(c, {1.0, 3.0, 0.0}, o.max_curvature_per_m, o), 1e-9);
}

TEST(FreeWay, NearerThanTheMarginItMayDriveOnButNotCloser) {
  const auto w = ramp_corridor();
  const DistanceFieldClearance c(w.field);
  FreeWayOptions o;
  // 0.33 m from the lower edge (below the 0.37 m threshold): along the edge it is free ...
  const Pose2D near{1.0, 2.4 + 0.33, 0.0};
  ASSERT_LT(c.clearance_m(near.x_m, near.y_m), o.robot_radius_m + o.stop_clearance_m);
  EXPECT_NEAR(free_way_m(c, near, 0.0, o), 1.0, 1e-9);
  // ... towards it the way ends within the first cell it gets nearer by.
  EXPECT_LT(free_way_m(c, {1.0, 2.4 + 0.33, -0.3}, 0.0, o), 0.3);
  // Away from it: free.
  EXPECT_NEAR(free_way_m(c, {1.0, 2.4 + 0.33, 0.3}, 0.0, o), 1.0, 1e-9);
  // The footprint on the edge already (clearance at most its radius): no free way at all,
  // even along it; just clear of it, along it is free again.
  const Pose2D on{1.0, 2.67, 0.0};
  ASSERT_LE(c.clearance_m(on.x_m, on.y_m), o.robot_radius_m);
  EXPECT_EQ(free_way_m(c, on, 0.0, o), 0.0);
  const Pose2D off{1.0, 2.73, 0.0};
  ASSERT_GT(c.clearance_m(off.x_m, off.y_m), o.robot_radius_m);
  EXPECT_NEAR(free_way_m(c, off, 0.0, o), 1.0, 1e-9);
}

TEST(FreeWay, TheMapsEdgeEndsItAndBadInputGivesNone) {
  World w(3.0, 3.0);  // open: the only limit is the map's edge at x = 3
  const DistanceFieldClearance c(w.field);
  FreeWayOptions o;
  const double d = free_way_m(c, {2.5, 1.5, 0.0}, 0.0, o);
  EXPECT_GE(d, 0.45);
  EXPECT_LE(d, 0.5 + 1e-9);
  EXPECT_EQ(free_way_m(c, {-1.0, 1.5, 0.0}, 0.0, o), 0.0);  // outside the map
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(free_way_m(c, {1.0, 1.5, nan}, 0.0, o), 0.0);
  EXPECT_EQ(free_way_m(c, {1.0, 1.5, 0.0}, nan, o), 0.0);
  FreeWayOptions bad = o;
  bad.step_m = 0.0;
  EXPECT_EQ(free_way_m(c, {1.0, 1.5, 0.0}, 0.0, bad), 0.0);
}

TEST(LocalPlannerTurns, SlopeFreeWayRaisesTheLimitOnlyOnASlopeAndNeverLowersIt) {
  BandControllerOptions o;  // slow 0.6 m, stop 0.05 m, min 0.15 m/s, decel 1 m/s²
  o.slope_edge_min_pitch_rad = 2.0 * pi / 180.0;
  o.slope_free_way_lag_s = 0.1;
  BandController ctl(o);
  const double r = 0.155;  // the café ramp's free radius
  const double plain = 0.15 + (r - 0.05) / 0.55 * 0.85;
  const double p5 = 5.0 * pi / 180.0;  // slope rule 0.75
  // A free metre ahead on the slope: the slope's limit, not the free radius's.
  EXPECT_NEAR(ctl.clearance_slope_limit(r, p5, 1.0), 0.75, 1e-9);
  EXPECT_NEAR(ctl.clearance_slope_limit(r, -p5, 1.0), 0.75, 1e-9);  // downhill
  // Flat, or below the slope's pitch: the free-radius rule alone.
  EXPECT_NEAR(ctl.clearance_slope_limit(r, 1.9 * pi / 180.0, 1.0), plain, 1e-9);
  EXPECT_NEAR(ctl.clearance_slope_limit(r, 0.0, 1.0), plain, 1e-9);
  // Unknown free way (0), or the rule off: the free-radius rule.
  EXPECT_NEAR(ctl.clearance_slope_limit(r, p5, 0.0), plain, 1e-9);
  o.slope_free_way_lag_s = -1.0;
  ctl.set_options(o);
  EXPECT_NEAR(ctl.clearance_slope_limit(r, p5, 1.0), plain, 1e-9);
  o.slope_free_way_lag_s = 0.1;
  ctl.set_options(o);
  // Both sides of 0.75: a stop from 0.75 after 0.1 s needs 0.075 + 0.28125 m.
  const double need = 0.075 + 0.75 * 0.75 / 2.0;
  EXPECT_NEAR(ctl.clearance_slope_limit(r, p5, need + 0.01), 0.75, 1e-9);
  const double below = ctl.clearance_slope_limit(r, p5, need - 0.01);
  EXPECT_LT(below, 0.75 - 1e-3);
  EXPECT_NEAR(below * 0.1 + below * below / 2.0, need - 0.01, 1e-9);  // stops within it
  // A short free way never lowers the limit under the free-radius rule: the floor holds.
  EXPECT_NEAR(ctl.clearance_slope_limit(r, p5, 0.05), plain, 1e-9);
  const double way_01 = -0.1 + std::sqrt(0.01 + 0.2);  // 0.1 m: just above the floor
  ASSERT_GT(way_01, plain);
  EXPECT_NEAR(ctl.clearance_slope_limit(r, p5, 0.1), way_01, 1e-9);
}

TEST(LocalPlannerTurns, RollsOffAStartTurnOnBothSidesOfItsAngleAndClearance) {
  BandControllerOptions o;
  o.rotate_in_place_above_rad = 0.6;
  o.roll_off_heading_rad = 0.5;
  o.roll_off_clearance_m = 0.15;
  for (const auto& [yaw, radius, expect] :
       {std::tuple{0.48, 0.16, ControlState::kFollowing},
        {0.52, 0.16, ControlState::kTurningAtStart},  // error above the roll-off angle
        {0.48, 0.14, ControlState::kTurningAtStart},  // own bubble too small
        {0.13, 0.14, ControlState::kFollowing}}) {    // aligned: drives in any case
    BandController ctl(o);
    const auto band = straight_band(0.0, 3.0, 0.0, radius);
    const auto out = ctl.compute({0.0, 0.0, yaw}, band, true, false, std::nullopt, {}, 0.0, 0.01);
    EXPECT_EQ(out.state, expect) << yaw << " " << radius;
    if (expect == ControlState::kFollowing) {
      EXPECT_GT(out.cmd.linear_mps, 0.0);
      EXPECT_LT(out.cmd.angular_radps, 0.0);  // still turning towards the band
    } else {
      EXPECT_EQ(out.cmd.linear_mps, 0.0);
    }
  }
  // Off: roll_off_heading_rad at rotate_in_place_until_rad turns until 0.15 as before.
  o.roll_off_heading_rad = o.rotate_in_place_until_rad;
  BandController off(o);
  const auto band = straight_band(0.0, 3.0, 0.0, 0.5);
  EXPECT_EQ(off.compute({0.0, 0.0, 0.3}, band, true, false, std::nullopt, {}, 0.0, 0.01).state,
            ControlState::kTurningAtStart);
}

// The speed's heading factor: none inside the dead band, cos(e) · (1 − 0.5 · beyond) outside it,
// 0.5 · cos(e) at the turn-in-place angle; the dead band at 0 is the rule without it.
TEST(LocalPlannerTurns, HeadingSlowsTheSpeedOnlyBeyondItsDeadBand) {
  BandControllerOptions o;
  o.rotate_in_place_above_rad = 0.6;
  o.heading_slow_deadband_rad = 0.1;
  const auto band = straight_band(0.0, 3.0, 0.0, 0.7);  // wide open: the limit is 1 m/s
  // Already rolling (no turn in place) and a long step, so that the acceleration does not bind:
  // the command is the controller's wanted speed.
  auto wanted = [&](const BandControllerOptions& opt, double e) {
    BandController ctl(opt);
    const auto out =
        ctl.compute({0.0, 0.0, -e}, band, true, false, std::nullopt, {0.5, 0.0}, 0.0, 10.0);
    EXPECT_EQ(out.state, ControlState::kFollowing) << e;
    EXPECT_NEAR(out.heading_error_rad, e, 1e-12);
    return out.cmd.linear_mps;
  };
  EXPECT_NEAR(wanted(o, 0.099), std::cos(0.099), 1e-12);
  EXPECT_NEAR(wanted(o, -0.099), std::cos(0.099), 1e-12);
  EXPECT_NEAR(wanted(o, 0.101), std::cos(0.101) * (1.0 - 0.5 * 0.001 / 0.5), 1e-12);
  EXPECT_LT(wanted(o, 0.101), std::cos(0.101) - 1e-6);
  EXPECT_NEAR(wanted(o, 0.35), std::cos(0.35) * 0.75, 1e-12);
  EXPECT_NEAR(wanted(o, 0.59), std::cos(0.59) * (1.0 - 0.5 * 0.49 / 0.5), 1e-12);
  BandControllerOptions off = o;
  off.heading_slow_deadband_rad = 0.0;
  EXPECT_NEAR(wanted(off, 0.099), std::cos(0.099) * (1.0 - 0.5 * 0.099 / 0.6), 1e-12);
  EXPECT_NEAR(wanted(off, 0.35), std::cos(0.35) * (1.0 - 0.5 * 0.35 / 0.6), 1e-12);
}

TEST(LocalPlannerTurns, HeadingDeadBandMustStayBelowTheTurnInPlaceAngle) {
  LocalPlannerOptions lo;
  lo.control.rotate_in_place_above_rad = 0.6;
  for (const auto& [d, ok] : {std::pair{0.0, true}, {0.599, true}, {0.6, false}, {-0.01, false}}) {
    lo.control.heading_slow_deadband_rad = d;
    LocalPlanner lp;
    EXPECT_EQ(lp.init(lo).ok(), ok) << d;
  }
}

// A start 1.2 rad off a straight band: turns in place, then (rolling off) drives off on the
// turn's last part. Returns the largest distance from the band's line and the time to 0.3 m
// along it.
std::pair<double, double> start_drive(double roll_off_rad) {
  BandControllerOptions o;
  o.rotate_in_place_above_rad = 0.6;
  o.roll_off_heading_rad = roll_off_rad;
  o.roll_off_clearance_m = 0.15;
  BandController ctl(o);
  VelocityCommand cur;
  Pose2D p{0.0, 0.0, 1.2};
  double max_y = 0.0;
  for (int i = 0; i < 1000; ++i) {
    const auto band = straight_band(std::max(0.0, p.x_m), 3.0, 0.0, 0.16);
    cur = ctl.compute(p, band, true, false, std::nullopt, cur, 0.0, 0.01).cmd;
    p.yaw_rad += cur.angular_radps * 0.01;
    p.x_m += cur.linear_mps * std::cos(p.yaw_rad) * 0.01;
    p.y_m += cur.linear_mps * std::sin(p.yaw_rad) * 0.01;
    max_y = std::max(max_y, std::fabs(p.y_m));
    if (p.x_m >= 0.3) return {max_y, 0.01 * (i + 1)};
  }
  return {max_y, 1e9};
}

TEST(LocalPlannerTurns, RollingOffStaysInsideTheStartBubbleAndIsSooner) {
  const auto [y_turn, t_turn] = start_drive(0.15);  // off: turns in place to 0.15 rad
  const auto [y_roll, t_roll] = start_drive(0.5);
  EXPECT_LT(y_roll, 0.05);  // well inside the 0.16 m own bubble
  EXPECT_LT(t_roll, t_turn - 0.1);
  EXPECT_LE(y_turn, y_roll);
}

TEST(LocalPlannerTurns, GoalHeadingToleranceOnBothSides) {
  // Both sides of 0.18 in the controller.
  BandControllerOptions o;
  o.yaw_goal_tolerance_rad = 0.18;
  const auto band = straight_band(0.0, 2.0, 0.0);
  BandController a(o);
  EXPECT_EQ(a.compute({1.95, 0.0, pi / 2 - 0.17}, band, true, true, pi / 2, {}, 0.0, 0.01).state,
            ControlState::kGoalReached);
  BandController b(o);
  EXPECT_EQ(b.compute({1.95, 0.0, pi / 2 - 0.19}, band, true, true, pi / 2, {}, 0.0, 0.01).state,
            ControlState::kTurningAtGoal);
}

// Drives a straight band to a goal with a base that lags the command by `lag_cycles` cycles;
// returns the overshoot past the goal (m, negative: short of it).
double goal_overshoot(const BandControllerOptions& o, int lag_cycles) {
  BandController ctl(o);
  std::vector<VelocityCommand> pipe(static_cast<std::size_t>(lag_cycles) + 1);
  VelocityCommand cmd;
  Pose2D p{0.0, 0.0, 0.0};
  for (int i = 0; i < 2000; ++i) {
    const auto band = straight_band(p.x_m, 3.0, 0.0);
    cmd = ctl.compute(p, band, true, true, std::nullopt, cmd, 0.0, 0.01).cmd;
    pipe.insert(pipe.begin(), cmd);
    pipe.pop_back();
    p.x_m += pipe.back().linear_mps * 0.01;
    if (ctl.state() == ControlState::kGoalReached && pipe.back().linear_mps == 0.0 &&
        cmd.linear_mps == 0.0) {
      break;
    }
  }
  return p.x_m - 3.0;
}

TEST(LocalPlannerTurns, TheGoalApproachAimsShortOfTheGoalForTheBasesLag) {
  BandControllerOptions o;
  o.xy_goal_tolerance_m = 0.09;
  // A base 10 cycles (0.1 s) behind: aimed at the goal itself it ends well past it ...
  o.goal_stop_short_m = 0.0;
  const double plain = goal_overshoot(o, 10);
  EXPECT_GT(plain, 0.07);
  // ... aimed 0.045 m short, within the tolerance either way.
  o.goal_stop_short_m = 0.045;
  const double aimed = goal_overshoot(o, 10);
  EXPECT_LT(aimed, plain - 0.03);
  EXPECT_LT(std::fabs(aimed), 0.09);
  // With no lag it still reaches the goal region (it does not stall short of it).
  const double no_lag = goal_overshoot(o, 0);
  EXPECT_LT(std::fabs(no_lag), 0.09);
  // A temporary band end (not the goal) is approached to its end as before.
  BandController ctl(o);
  const auto band = straight_band(2.9, 3.0, 0.0);
  const auto at_goal =
      ctl.compute({2.9, 0.0, 0.0}, band, true, true, std::nullopt, {0.5, 0.0}, 0.0, 0.01);
  BandController ctl2(o);
  const auto temporary =
      ctl2.compute({2.9, 0.0, 0.0}, band, true, false, std::nullopt, {0.5, 0.0}, 0.0, 0.01);
  EXPECT_NEAR(temporary.speed_limit_mps, std::sqrt(2.0 * 1.0 * 0.1), 1e-9);
  EXPECT_NEAR(at_goal.speed_limit_mps, std::sqrt(2.0 * 1.0 * (0.1 - 0.045)), 1e-9);
}

// The final stretch: the carrot is the goal point, 0.4 m ahead; the robot heads along x, `y_m`
// to the side of the band, so driving straight on passes the goal at |y_m|.
ControlOutput final_stretch_step(const BandControllerOptions& o, double y_m,
                                 std::optional<double> goal_yaw, double band_end_x = 3.0) {
  BandController ctl(o);
  const auto band = straight_band(2.6, band_end_x, 0.0);
  return ctl.compute({2.6, y_m, 0.0}, band, true, true, goal_yaw, {0.5, 0.0}, 0.0, 0.01);
}

TEST(LocalPlannerGoalApproach, NoTurnAwayFromTheGoalHeadingOnBothSidesOfTheMiss) {
  BandControllerOptions o;
  o.xy_goal_tolerance_m = 0.09;  // the miss bound: 0.5 × 0.09 = 0.045 m
  // Left of the band, the carrot turns right (w < 0); the goal heading is left (+π/2).
  const auto within = final_stretch_step(o, 0.044, pi / 2);
  EXPECT_EQ(within.state, ControlState::kFollowing);
  EXPECT_EQ(within.cmd.angular_radps, 0.0);
  EXPECT_GT(within.cmd.linear_mps, 0.0);
  const auto beyond = final_stretch_step(o, 0.046, pi / 2);
  EXPECT_LT(beyond.cmd.angular_radps, 0.0);  // it would miss by more: steered as before
  // The goal heading to the right: the carrot's turn is towards it, kept.
  EXPECT_LT(final_stretch_step(o, 0.044, -pi / 2).cmd.angular_radps, 0.0);
  // No goal heading, or the rule off: steered as before.
  EXPECT_LT(final_stretch_step(o, 0.044, std::nullopt).cmd.angular_radps, 0.0);
  BandControllerOptions off = o;
  off.goal_approach_miss_fraction = 0.0;
  EXPECT_LT(final_stretch_step(off, 0.044, pi / 2).cmd.angular_radps, 0.0);
  // Not yet the final stretch (the band runs on past the lookahead): steered as before.
  EXPECT_LT(final_stretch_step(o, 0.044, pi / 2, 3.5).cmd.angular_radps, 0.0);
}

// Drives the final stretch from (2.6, y0) heading along x, at 0.5 m/s, to the goal (3, 0)
// with heading +π/2; returns the time to kGoalReached (s), the distance to the goal then, and
// the most negative yaw rate commanded (the turn away from the goal heading).
struct Arrival {
  double t_s = 0.0;
  double miss_m = 0.0;
  double min_w_radps = 0.0;
};
Arrival arrive(const BandControllerOptions& o, double y0) {
  BandController ctl(o);
  Pose2D p{2.6, y0, 0.0};
  VelocityCommand cmd{0.5, 0.0};
  Arrival a;
  for (int i = 0; i < 1000 && ctl.state() != ControlState::kGoalReached; ++i) {
    const auto band = straight_band(p.x_m, 3.0, 0.0);
    cmd = ctl.compute(p, band, true, true, pi / 2, cmd, 0.0, 0.01).cmd;
    a.min_w_radps = std::min(a.min_w_radps, cmd.angular_radps);
    p.yaw_rad += cmd.angular_radps * 0.01;
    p.x_m += cmd.linear_mps * std::cos(p.yaw_rad) * 0.01;
    p.y_m += cmd.linear_mps * std::sin(p.yaw_rad) * 0.01;
    a.t_s += 0.01;
  }
  a.miss_m = std::hypot(p.x_m - 3.0, p.y_m);
  return a;
}

// The controller's goal tolerances as controller_options() derives them from the navigator's
// defaults: xy 0.09 m, yaw 0.18 rad, the approach aimed half the xy tolerance short.
BandControllerOptions derived_goal_tolerances() {
  BandControllerOptions o;
  o.xy_goal_tolerance_m = 0.09;
  o.yaw_goal_tolerance_rad = 0.18;
  o.goal_stop_short_m = 0.045;
  return o;
}

TEST(LocalPlannerGoalApproach, ArrivesWithoutTurningAwayAndTurnsSooner) {
  const BandControllerOptions o = derived_goal_tolerances();
  BandControllerOptions off = o;
  off.goal_approach_miss_fraction = 0.0;
  const Arrival chased = arrive(off, 0.03);
  const Arrival straight = arrive(o, 0.03);
  EXPECT_LT(chased.min_w_radps, -0.02);  // before: turned away from the goal heading
  EXPECT_EQ(straight.min_w_radps, 0.0);  // now: never
  EXPECT_LT(straight.t_s, chased.t_s);   // and the goal turn is shorter
  EXPECT_LE(straight.miss_m, o.xy_goal_tolerance_m);
  EXPECT_LE(chased.miss_m, o.xy_goal_tolerance_m);
}

TEST(LocalPlannerGoalApproach, TheGoalTurnStartsRollingOnBothSidesOfTheStopPoint) {
  // At 0.5 m/s a stop rolls 0.5² / 2 = 0.125 m, or 0.175 m with the base 0.1 s behind, and
  // bends 1.5 × 0.5⁴ / 24 = 0.0039 m: both end within 0.09 m of the goal (3, 0) for x in
  // [3 − 0.125 − 0.0861, 3 − 0.175 + 0.0861] = [2.7889, 2.9111] (from 2.91 on it is in the
  // goal region anyway).
  BandControllerOptions o;
  o.xy_goal_tolerance_m = 0.09;
  auto at = [&](const BandControllerOptions& opt, double x, std::optional<double> yaw) {
    BandController ctl(opt);
    const auto band = straight_band(x, 3.0, 0.0);
    ctl.compute({x, 0.0, 0.0}, band, true, true, yaw, {0.5, 0.0}, 0.0, 0.01);  // -> following
    return ctl.compute({x, 0.0, 0.0}, band, true, true, yaw, {0.5, 0.0}, 0.0, 0.01);
  };
  const auto early = at(o, 2.795, pi / 2);
  EXPECT_EQ(early.state, ControlState::kTurningAtGoal);
  EXPECT_GT(early.cmd.angular_radps, 0.0);
  EXPECT_NEAR(early.cmd.linear_mps, 0.5 - 1.0 * 0.01, 1e-9);  // braking at max_decel_mps2
  EXPECT_EQ(at(o, 2.782, pi / 2).state, ControlState::kFollowing);
  EXPECT_EQ(at(o, 2.905, pi / 2).state, ControlState::kTurningAtGoal);
  // At 0.9 m/s it rolls 0.405 or 0.495 m and bends 0.041 m: both stops are within 0.09 m for
  // x in [2.5461, 2.5539] only — where a robot braking for the goal 0.045 m short is.
  auto fast = [&](double x) {
    BandController ctl(o);
    const auto band = straight_band(x, 3.0, 0.0);
    ctl.compute({x, 0.0, 0.0}, band, true, true, pi / 2, {0.9, 0.0}, 0.0, 0.01);
    return ctl.compute({x, 0.0, 0.0}, band, true, true, pi / 2, {0.9, 0.0}, 0.0, 0.01).state;
  };
  EXPECT_EQ(fast(2.545), ControlState::kFollowing);  // with the lag: past the goal region
  EXPECT_EQ(fast(2.550), ControlState::kTurningAtGoal);
  EXPECT_EQ(fast(2.555), ControlState::kFollowing);  // without it: short of it
  // Off, or no turn to make (the heading within its tolerance, or none given): following.
  BandControllerOptions off = o;
  off.early_goal_turn_lag_s = -1.0;
  EXPECT_EQ(at(off, 2.795, pi / 2).state, ControlState::kFollowing);
  EXPECT_EQ(at(o, 2.795, 0.05).state, ControlState::kFollowing);
  EXPECT_EQ(at(o, 2.795, std::nullopt).state, ControlState::kFollowing);
  // Turned early and within the yaw tolerance while still rolling outside the xy tolerance:
  // not reached yet (the navigator would find it outside its tolerance); stopped, it is.
  BandController ctl(o);
  const auto band = straight_band(2.795, 3.0, 0.0);
  ctl.compute({2.795, 0.0, 0.0}, band, true, true, pi / 2, {0.5, 0.0}, 0.0, 0.01);
  ctl.compute({2.795, 0.0, 0.0}, band, true, true, pi / 2, {0.5, 0.0}, 0.0, 0.01);
  ASSERT_EQ(ctl.state(), ControlState::kTurningAtGoal);
  EXPECT_EQ(ctl.compute({2.85, 0.0, pi / 2 - 0.05}, band, true, true, pi / 2, {0.3, 0.0}, 0.0, 0.01)
                .state,
            ControlState::kTurningAtGoal);
  EXPECT_EQ(ctl.compute({2.92, 0.0, pi / 2 - 0.05}, band, true, true, pi / 2, {0.2, 0.0}, 0.0, 0.01)
                .state,
            ControlState::kGoalReached);
  BandController stopped(o);
  stopped.compute({2.795, 0.0, 0.0}, band, true, true, pi / 2, {0.5, 0.0}, 0.0, 0.01);
  stopped.compute({2.795, 0.0, 0.0}, band, true, true, pi / 2, {0.5, 0.0}, 0.0, 0.01);
  EXPECT_EQ(
      stopped.compute({2.85, 0.0, pi / 2 - 0.05}, band, true, true, pi / 2, {}, 0.0, 0.01).state,
      ControlState::kGoalReached);
}

// From rest at the origin along x to the goal (3, 0) with heading +π/2, on a base that lags
// the command by 10 cycles (0.1 s); returns the time to kGoalReached and where it stopped.
std::pair<double, double> lagged_arrival(const BandControllerOptions& o) {
  BandController ctl(o);
  std::vector<VelocityCommand> pipe(11);
  VelocityCommand cmd;
  Pose2D p{0.0, 0.0, 0.0};
  double t = 0.0;
  for (int i = 0; i < 3000; ++i) {
    const auto band = straight_band(p.x_m, 3.0, 0.0);
    cmd = ctl.compute(p, band, true, true, pi / 2, cmd, 0.0, 0.01).cmd;
    pipe.insert(pipe.begin(), cmd);
    pipe.pop_back();
    const VelocityCommand& b = pipe.back();
    p.yaw_rad += b.angular_radps * 0.01;
    p.x_m += b.linear_mps * std::cos(p.yaw_rad) * 0.01;
    p.y_m += b.linear_mps * std::sin(p.yaw_rad) * 0.01;
    if (ctl.state() == ControlState::kGoalReached) break;
    t += 0.01;
  }
  while (pipe.back().linear_mps != 0.0 || pipe.back().angular_radps != 0.0) {
    pipe.insert(pipe.begin(), VelocityCommand{});
    pipe.pop_back();
    const VelocityCommand& b = pipe.back();
    p.yaw_rad += b.angular_radps * 0.01;
    p.x_m += b.linear_mps * std::cos(p.yaw_rad) * 0.01;
    p.y_m += b.linear_mps * std::sin(p.yaw_rad) * 0.01;
  }
  return {t, std::hypot(p.x_m - 3.0, p.y_m)};
}

TEST(LocalPlannerGoalApproach, TheEarlyGoalTurnIsSoonerAndStopsWithinTheTolerance) {
  const BandControllerOptions o = derived_goal_tolerances();
  BandControllerOptions off = o;
  off.early_goal_turn_lag_s = -1.0;
  const auto [t_early, miss_early] = lagged_arrival(o);
  const auto [t_late, miss_late] = lagged_arrival(off);
  EXPECT_LT(t_early, t_late - 0.3);
  EXPECT_LE(miss_early, o.xy_goal_tolerance_m);
  EXPECT_LE(miss_late, o.xy_goal_tolerance_m);
}

// ---------------------------------------------------------------------------------------------
// Rotation recovery

TEST(LocalPlannerRecovery, TurnsOneFullTurnAndReportsExhaustion) {
  RotationRecovery rec;
  rec.start(0.3);
  double yaw = 0.3;
  VelocityCommand cur;
  RecoveryOutput out;
  int steps = 0;
  for (; steps < 10000; ++steps) {
    out = rec.step(yaw, false, cur, 0.01);
    cur = out.cmd;
    ASSERT_LE(std::fabs(cur.angular_radps), 0.5 + 1e-9);
    ASSERT_EQ(cur.linear_mps, 0.0);
    yaw = normalize_angle(yaw + cur.angular_radps * 0.01);
    if (out.status != RecoveryStatus::kRotating) break;
  }
  EXPECT_EQ(out.status, RecoveryStatus::kExhausted);
  EXPECT_NEAR(out.rotated_rad, 2 * pi, 0.02);
  EXPECT_LT(out.elapsed_s, 15.0);  // 2π at 0.5 rad/s ≈ 12.6 s plus the ramps
  for (int i = 0; i < 100; ++i) cur = rec.step(yaw, false, cur, 0.01).cmd;
  EXPECT_EQ(cur.angular_radps, 0.0);
}

TEST(LocalPlannerRecovery, EndsEarlyWhenLocalizedAndTimesOutWhenTheBaseDoesNotTurn) {
  RotationRecoveryOptions o;
  o.localized_updates_needed = 3;
  RotationRecovery rec(o);
  rec.start(0.0, true);
  double yaw = 0.0;
  VelocityCommand cur;
  RecoveryOutput out;
  for (int i = 0; i < 300; ++i) {
    out = rec.step(yaw, i >= 200, cur, 0.01);
    cur = out.cmd;
    yaw += cur.angular_radps * 0.01;
    if (out.status != RecoveryStatus::kRotating) break;
  }
  EXPECT_EQ(out.status, RecoveryStatus::kSucceeded);
  EXPECT_LT(yaw, 0.0);                      // clockwise
  EXPECT_NEAR(out.elapsed_s, 2.03, 0.011);  // the third localized report
  o.timeout_s = 2.0;
  RotationRecovery stuck(o);
  stuck.start(1.0);
  for (int i = 0; i < 250; ++i) out = stuck.step(1.0, false, {}, 0.01);  // yaw never changes
  EXPECT_EQ(out.status, RecoveryStatus::kTimedOut);
  EXPECT_NEAR(out.rotated_rad, 0.0, 1e-12);
}

// ---------------------------------------------------------------------------------------------
// Closed loop: a unicycle base driven by the LocalPlanner.

struct DriveResult {
  LocalPlannerStatus final = LocalPlannerStatus::kIdle;
  Pose2D pose;
  double min_clearance_m = 1e9;
  double max_speed_mps = 0.0;
  double time_s = 0.0;
  bool replan_requested = false;
  bool turned_in_place_first = false;
};

DriveResult drive(LocalPlanner& lp, const World& w, Pose2D p, double max_time_s,
                  const std::function<void(double, LocalPlanner&)>& event = {},
                  double pitch_rad = 0.0) {
  const DistanceFieldClearance c(w.field);
  DriveResult r;
  VelocityCommand cur;
  const double dt = 0.01;
  bool started = false;
  for (int k = 0; k * dt < max_time_s; ++k) {
    const double t = k * dt;
    if (event) event(t, lp);
    const auto out = lp.step(p, cur, c, pitch_rad, dt);
    if (!started) {
      r.turned_in_place_first = out.status == LocalPlannerStatus::kTurningInPlace;
      started = true;
    }
    cur = out.cmd;
    r.replan_requested = r.replan_requested || out.replan_requested;
    p.x_m += cur.linear_mps * dt * std::cos(p.yaw_rad);
    p.y_m += cur.linear_mps * dt * std::sin(p.yaw_rad);
    p.yaw_rad = normalize_angle(p.yaw_rad + cur.angular_radps * dt);
    r.min_clearance_m = std::min(r.min_clearance_m, c.clearance_m(p.x_m, p.y_m));
    r.max_speed_mps = std::max(r.max_speed_mps, cur.linear_mps);
    r.final = out.status;
    r.time_s = t;
    if (out.status == LocalPlannerStatus::kGoalReached && cur == VelocityCommand{}) break;
  }
  r.pose = p;
  return r;
}

// The robot up a 1.2 m ramp at 4.76° (the café's) to its top: the speed it holds on the centre
// line with the free-way rule and without it, and that it still stops short of a wall across
// the ramp.
DriveResult drive_up_ramp(double lag_s, bool wall) {
  auto w = ramp_corridor();
  if (wall) w.box(6.0, 2.4, 6.2, 3.6);
  w.update();
  const DistanceFieldClearance c(w.field);
  LocalPlannerOptions lo;
  lo.control.slope_edge_clearance_m = 0.1;
  lo.control.slope_free_way_lag_s = lag_s;
  LocalPlanner lp;
  EXPECT_TRUE(lp.init(lo).ok());
  const Pose2D start{1.0, 3.0, 0.0};
  EXPECT_EQ(lp.set_plan(line({1.0, 3.0}, {9.0, 3.0}), std::nullopt, start, c), BandStatus::kOk);
  const double pitch = -4.76 * pi / 180.0;  // climbing (REP-103: nose up is negative)
  return drive(lp, w, start, 20.0, {}, pitch);
}

TEST(LocalPlannerClosedLoop, UpANarrowRampTheFreeWayLetsItDriveAtTheSlopesLimit) {
  const double slope_cap = 1.0 - 0.5 * 4.76 / 10.0;  // 0.762 m/s
  const auto off = drive_up_ramp(-1.0, false);
  const auto on = drive_up_ramp(0.1, false);
  // Off: the free-radius rule (0.28 m + the 0.1 m credit) holds it well below the slope's cap.
  EXPECT_LT(off.max_speed_mps, 0.7);
  // On: the slope's own limit, and the footprint as far from the edges as before.
  EXPECT_GT(on.max_speed_mps, slope_cap - 0.01);
  EXPECT_LE(on.max_speed_mps, slope_cap + 1e-9);
  EXPECT_GT(on.min_clearance_m, 0.32 + 0.2);
  EXPECT_GT(on.pose.x_m, 8.5);
  EXPECT_FALSE(on.replan_requested);
  // A wall across the ramp: it stops short of it, the footprint clear of it.
  const auto walled = drive_up_ramp(0.1, true);
  EXPECT_TRUE(walled.replan_requested);
  EXPECT_LT(walled.pose.x_m, 6.0 - 0.32);
  EXPECT_GT(walled.min_clearance_m, 0.32);
}

TEST(LocalPlannerClosedLoop, DrivesAnLShapedCorridorToTheGoal) {
  // Corridors: along x at y 2..4 for x < 6, then up along y at x 4..6.
  World w(10.0, 10.0);
  w.box(0.0, 0.0, 10.0, 1.95);
  w.box(0.0, 4.05, 3.95, 10.0);
  w.box(6.05, 1.95, 10.0, 10.0);
  w.update();
  LocalPlanner lp;
  ASSERT_TRUE(lp.init({}).ok());
  const DistanceFieldClearance c(w.field);
  std::vector<Point2D> path = line({1.0, 3.0}, {5.0, 3.0});
  const auto up = line({5.0, 3.0}, {5.0, 8.5});
  path.insert(path.end(), up.begin() + 1, up.end());
  const Pose2D start{1.0, 3.0, pi};  // facing away from the path
  ASSERT_EQ(lp.set_plan(path, pi / 2, start, c), BandStatus::kOk);
  const auto r = drive(lp, w, start, 60.0);
  EXPECT_EQ(r.final, LocalPlannerStatus::kGoalReached);
  EXPECT_TRUE(r.turned_in_place_first);
  EXPECT_LT(std::hypot(r.pose.x_m - 5.0, r.pose.y_m - 8.5), 0.1);
  EXPECT_LT(std::fabs(angle_diff(r.pose.yaw_rad, pi / 2)), 0.1);
  EXPECT_GT(r.min_clearance_m, 0.32);  // the footprint never touched a wall
  EXPECT_LT(r.time_s, 20.0);
  EXPECT_FALSE(r.replan_requested);
}

TEST(LocalPlannerClosedLoop, AWallAcrossThePathStopsTheRobotAndAsksForANewPath) {
  auto w = corridor();
  LocalPlanner lp;
  ASSERT_TRUE(lp.init({}).ok());
  const DistanceFieldClearance c(w.field);
  const Pose2D start{1.0, 3.0, 0.0};
  ASSERT_EQ(lp.set_plan(line({1.0, 3.0}, {9.0, 3.0}), std::nullopt, start, c), BandStatus::kOk);
  bool placed = false;
  World* wp = &w;
  const auto r = drive(lp, w, start, 15.0, [&](double t, LocalPlanner&) {
    if (!placed && t > 1.0) {  // a door closes 4 m ahead
      wp->box(5.5, 2.0, 5.7, 4.0);
      wp->update();
      placed = true;
    }
  });
  EXPECT_TRUE(r.replan_requested);
  EXPECT_NE(r.final, LocalPlannerStatus::kGoalReached);
  EXPECT_LT(r.pose.x_m, 5.5 - 0.32);  // stopped before the door
  EXPECT_GT(r.min_clearance_m, 0.32);
  EXPECT_GT(r.pose.x_m, 3.0);  // but drove on while the band was good
}

TEST(LocalPlannerClosedLoop, GoesAroundABoxOnThePath) {
  auto w = corridor();
  w.box(4.0, 1.95, 4.4, 2.6);  // leaves 1.45 m free above it
  w.update();
  LocalPlanner lp;
  ASSERT_TRUE(lp.init({}).ok());
  const DistanceFieldClearance c(w.field);
  // The global path hugs the box closely (as a coarse plan might): within the footprint.
  const Pose2D start{1.0, 3.0, 0.0};
  ASSERT_EQ(lp.set_plan(line({1.0, 2.9}, {8.0, 2.9}), std::nullopt, start, c), BandStatus::kOk);
  const auto r = drive(lp, w, start, 30.0);
  EXPECT_EQ(r.final, LocalPlannerStatus::kGoalReached);
  EXPECT_GT(r.min_clearance_m, 0.32);
}

TEST(LocalPlannerClosedLoop, AnObstacleAtTheRobotStopsItAtTheEmergencyDeceleration) {
  auto w = corridor();
  LocalPlanner lp;
  ASSERT_TRUE(lp.init({}).ok());
  const DistanceFieldClearance c(w.field);
  const Pose2D p{2.0, 3.0, 0.0};
  ASSERT_EQ(lp.set_plan(line({1.0, 3.0}, {9.0, 3.0}), std::nullopt, p, c), BandStatus::kOk);
  w.box(2.2, 2.9, 2.3, 3.1);  // someone steps right in front of the robot
  w.update();
  const auto out = lp.step(p, {0.8, 0.0}, c, 0.0, 0.01);
  EXPECT_EQ(out.status, LocalPlannerStatus::kBandBroken);
  EXPECT_EQ(out.band, BandStatus::kStartInCollision);
  EXPECT_TRUE(out.replan_requested);
  EXPECT_NEAR(out.cmd.linear_mps, 0.8 - 2.0 * 0.01, 1e-9);
}

TEST(LocalPlannerClosedLoop, NoPlanMeansStop) {
  const auto w = corridor();
  LocalPlanner lp;
  ASSERT_TRUE(lp.init({}).ok());
  const DistanceFieldClearance c(w.field);
  auto out = lp.step({1.0, 3.0, 0.0}, {0.5, 0.0}, c, 0.0, 0.01);
  EXPECT_EQ(out.status, LocalPlannerStatus::kIdle);
  EXPECT_LT(out.cmd.linear_mps, 0.5);
  EXPECT_EQ(lp.set_plan({}, std::nullopt, {1.0, 3.0, 0.0}, c), BandStatus::kNoPath);
  out = lp.step({1.0, 3.0, 0.0}, {}, c, 0.0, 0.01);
  EXPECT_EQ(out.status, LocalPlannerStatus::kInvalidPlan);
  EXPECT_EQ(out.cmd, VelocityCommand{});
}

// ---- The movers' way swept into the band's clearance ---------------------------------------

// Everywhere `d` metres free, known everywhere.
class OpenClearance final : public ClearanceMap {
 public:
  explicit OpenClearance(double d) : d_(d) {}
  [[nodiscard]] double clearance_m(double, double) const noexcept override { return d_; }
  [[nodiscard]] bool covers(double x, double) const noexcept override { return x < 100.0; }

 private:
  double d_;
};

TrackedObstacle walker(Point2D at, Point2D velocity, double radius_m = 0.25) {
  TrackedObstacle m;
  m.position = at;
  m.velocity = velocity;
  m.radius_m = radius_m;
  m.moving = true;
  return m;
}

TEST(SweptMoverClearance, TheDiscSweptAlongTheVelocityForTheHorizonOnly) {
  const OpenClearance open(10.0);
  const std::array<TrackedObstacle, 1> m{walker({0.0, 0.0}, {0.8, 0.0})};
  const SweptMoverClearance one(open, m, 1.0);  // the way from (0, 0) to (0.8, 0)
  // Beside the way: 0.5 m from the segment, less the radius.
  EXPECT_NEAR(one.clearance_m(0.4, 0.5), 0.25, 1e-12);
  // Behind the walker the disc alone, ahead of the way's end the end's disc.
  EXPECT_NEAR(one.clearance_m(-0.4, 0.3), 0.25, 1e-12);
  EXPECT_NEAR(one.clearance_m(1.3, 0.0), 0.25, 1e-12);
  // The horizon's end on both sides: 0.3 m beside (0.7, 0) is inside the way at 1 s and
  // outside at 0.5 s (the way then ends at 0.4).
  EXPECT_NEAR(one.clearance_m(0.7, 0.3), 0.05, 1e-12);
  const SweptMoverClearance half(open, m, 0.5);
  EXPECT_NEAR(half.clearance_m(0.7, 0.3), std::hypot(0.3, 0.3) - 0.25, 1e-12);
  EXPECT_NEAR(half.clearance_m(0.4, 0.3), 0.05, 1e-12);
  // Inside the way: 0, never negative.
  EXPECT_EQ(one.clearance_m(0.5, 0.1), 0.0);
  // A horizon of 0 (or below) and a mover standing still: the disc where it is.
  for (const double h : {0.0, -1.0}) {
    const SweptMoverClearance none(open, m, h);
    EXPECT_NEAR(none.clearance_m(0.7, 0.3), std::hypot(0.7, 0.3) - 0.25, 1e-12) << h;
  }
  const std::array<TrackedObstacle, 1> still{walker({0.0, 0.0}, {0.0, 0.0})};
  EXPECT_NEAR(SweptMoverClearance(open, still, 1.0).clearance_m(0.0, 1.0), 0.75, 1e-12);
}

TEST(SweptMoverClearance, TheNearerOfTheMapAndEachMoverAndTheMapsCover) {
  const OpenClearance tight(0.1);
  const std::array<TrackedObstacle, 2> m{walker({0.0, 0.0}, {0.8, 0.0}),
                                         walker({5.0, 0.0}, {0.0, -1.0})};
  const SweptMoverClearance c(tight, m, 1.0);
  EXPECT_NEAR(c.clearance_m(0.4, 2.0), 0.1, 1e-12);    // the map is nearer
  EXPECT_NEAR(c.clearance_m(0.4, 0.3), 0.05, 1e-12);   // the first mover is
  EXPECT_NEAR(c.clearance_m(5.3, -0.6), 0.05, 1e-12);  // the second mover's way
  EXPECT_NEAR(SweptMoverClearance(tight, {}, 1.0).clearance_m(0.4, 0.3), 0.1, 1e-12);
  EXPECT_TRUE(c.covers(99.0, 0.0));
  EXPECT_FALSE(c.covers(101.0, 0.0));
}

// A person beside the band's path, walking towards it: sized on where the person is, the band
// bends away from them, in front of them, into where they walk in the next second; sized on
// their way it keeps out of that way (here it goes round the way's far end).
TEST(SweptMoverClearance, TheBandKeepsOutOfACrossingPersonsNextSecond) {
  const OpenClearance open(10.0);
  const std::array<TrackedObstacle, 1> m{walker({3.0, -0.75}, {0.0, 0.8})};
  const SweptMoverClearance now(open, m, 0.0);
  const SweptMoverClearance way(open, m, 1.0);
  const auto path = line({0.0, 0.0}, {7.0, 0.0});
  // How deep the band's footprint reaches into the person's way in the next second.
  const auto into_way = [&](const ElasticBand& b) {
    double worst = 10.0;
    for (const Bubble& x : b.bubbles()) {
      worst = std::min(
          worst, way.clearance_m(x.center.x_m, x.center.y_m) - ElasticBandOptions{}.robot_radius_m);
    }
    return worst;
  };
  auto plain = make_band();
  ASSERT_EQ(plain.set_path(path, {0.0, 0.0, 0.0}, now), BandStatus::kOk);
  for (int i = 0; i < 20; ++i) ASSERT_EQ(plain.update({0.0, 0.0, 0.0}, now), BandStatus::kOk);
  double highest = -1.0;
  for (const Bubble& x : plain.bubbles()) highest = std::max(highest, x.center.y_m);
  EXPECT_GT(highest, 0.05);  // pushed away from the person: towards +y, their way
  EXPECT_LT(into_way(plain), 0.0);
  auto swept = make_band();
  BandStatus st = swept.set_path(path, {0.0, 0.0, 0.0}, way);
  for (int i = 0; i < 20 && st == BandStatus::kOk; ++i) st = swept.update({0.0, 0.0, 0.0}, way);
  ASSERT_EQ(st, BandStatus::kOk);
  EXPECT_GE(into_way(swept), 0.0);
}

// With the robot's arrival, a point sees the way only from where the walker is margin_s before
// the robot could first be there: near the robot the whole way, farther off its later part, and
// nothing once that is past the horizon (the band may cross behind the walker there).
TEST(SweptMoverClearance, WithTheArrivalEachPointSeesTheWayFromTheRobotsArrivalOn) {
  const OpenClearance open(10.0);
  const std::array<TrackedObstacle, 1> m{walker({0.0, 0.0}, {1.0, 0.0})};  // (0,0) → (1,0)
  // The robot 1 m behind the walker's start, standing; 1 m/s top, 0.5 m/s², 0.2 s margin.
  const RobotArrival a{{-1.0, 0.0}, 0.0, 1.0, 0.5, 0.2};
  const SweptMoverClearance c(open, m, 1.0, &a);
  // (−0.8, 0.5): 0.54 m from the robot, reached at 1.47 s: past the horizon plus the margin.
  EXPECT_NEAR(c.clearance_m(-0.8, 0.5), 10.0, 1e-12);
  // (−1.0, 0.3): 0.3 m away, reached at 1.10 s: the way from 0.90 s on, (0.90, 0) to (1, 0).
  const double from = earliest_arrival_s(0.3, 0.0, 1.0, 0.5) - 0.2;
  ASSERT_GT(from, 0.0);
  ASSERT_LT(from, 1.0);
  EXPECT_NEAR(c.clearance_m(-1.0, 0.3), std::hypot(-1.0 - from, 0.3) - 0.25, 1e-12);
  // Both sides of the horizon: the point whose arrival less the margin is just within 1 s
  // still sees the way's end; just beyond it, nothing.
  const auto at = [](double t) {  // the distance reached from rest in t seconds (t < 2 s)
    return 0.25 * t * t;
  };
  EXPECT_LT(c.clearance_m(-1.0, at(1.2 - 1e-6)), 10.0);
  EXPECT_NEAR(c.clearance_m(-1.0, at(1.2 + 1e-6)), 10.0, 1e-12);
  // At the robot (arrival 0) the whole way, as without the arrival.
  const SweptMoverClearance whole(open, m, 1.0);
  EXPECT_NEAR(c.clearance_m(-1.0, 0.0), whole.clearance_m(-1.0, 0.0), 1e-12);
  // A rolling robot arrives sooner: (−1.0, 0.3) then sees more of the way.
  const RobotArrival rolling{{-1.0, 0.0}, 0.8, 1.0, 0.5, 0.2};
  EXPECT_LT(SweptMoverClearance(open, m, 1.0, &rolling).clearance_m(-0.8, 0.5),
            c.clearance_m(-0.8, 0.5));
}

// ---- Goal turn on a tight goal --------------------------------------------------------------
// The goal lies next to a wall (the wall at y = 0, the goal's bubble a few centimetres): the
// localization's jitter takes the robot's own bubble below min_bubble_radius_m while it turns
// in place there. A circular footprint turning in place sweeps only its own disc: the band
// must not break for that, but must still break when an obstacle is inside the footprint.

// Clearance to a wall along y = 0 and to a disc (a person) that the test moves.
class WallAndPerson final : public ClearanceMap {
 public:
  Point2D person{50.0, 50.0};  // far away unless moved
  double person_radius_m = 0.25;
  [[nodiscard]] double clearance_m(double x, double y) const noexcept override {
    const double to_person = std::hypot(x - person.x_m, y - person.y_m) - person_radius_m;
    return std::max(0.0, std::min(y, to_person));
  }
  [[nodiscard]] bool covers(double, double) const noexcept override { return true; }
};

constexpr double kRobotRadius = 0.32;                // the options' default footprint
const Point2D kTightGoal{5.0, kRobotRadius + 0.03};  // goal bubble 0.03 m

std::vector<Point2D> path_to_tight_goal() {
  return line({2.0, 0.8}, kTightGoal);
}

TEST(LocalPlannerGoalTurn, HoldJudgesOnlyTheFootprintOnBothSidesOfItsThreshold) {
  const WallAndPerson c;
  auto band = make_band();
  ASSERT_EQ(band.set_path(path_to_tight_goal(), {2.0, 0.8, 0.0}, c), BandStatus::kOk);
  // Own bubble 0.01 m (below min_bubble_radius_m, above 0): turning in place is fine ...
  const Pose2D tight{4.96, kRobotRadius + 0.01, 1.0};
  EXPECT_EQ(band.hold(tight, c, 0.0), BandStatus::kOk);
  EXPECT_EQ(band.size(), 2);
  EXPECT_NEAR(band.bubbles()[0].radius_m, 0.01, 1e-12);
  EXPECT_TRUE(band.reaches_path_end());
  EXPECT_FALSE(band.path_blocked());
  EXPECT_NEAR(band.length_m(), std::hypot(0.04, 0.02), 1e-12);
  // ... driving on from there is not: the normal update keeps its margin.
  EXPECT_EQ(band.update(tight, c), BandStatus::kStartInCollision);
  // The footprint overlapping the wall by 0.01 m breaks the held band too.
  EXPECT_EQ(band.hold({4.96, kRobotRadius - 0.01, 1.0}, c, 0.0), BandStatus::kStartInCollision);
  // Exactly at the goal: a band of zero length that is the path's end.
  EXPECT_EQ(band.hold({kTightGoal.x_m, kTightGoal.y_m, 0.0}, c, 0.0), BandStatus::kOk);
  EXPECT_EQ(band.size(), 2);
  EXPECT_EQ(band.length_m(), 0.0);
  EXPECT_TRUE(band.reaches_path_end());
  // update() takes over from the held band again once there is room.
  EXPECT_EQ(band.update({4.8, 0.6, 0.0}, c), BandStatus::kOk);
  EXPECT_TRUE(connected(band));
  EXPECT_TRUE(band.reaches_path_end());
  // A threshold above 0: both sides of it.
  ElasticBandOptions o;
  o.min_turn_in_place_radius_m = 0.015;
  auto strict = make_band(o);
  ASSERT_EQ(strict.set_path(path_to_tight_goal(), {2.0, 0.8, 0.0}, c), BandStatus::kOk);
  EXPECT_EQ(strict.hold({4.96, kRobotRadius + 0.016, 0.0}, c, 0.0), BandStatus::kOk);
  EXPECT_EQ(strict.hold({4.96, kRobotRadius + 0.014, 0.0}, c, 0.0), BandStatus::kStartInCollision);
  // Still rolling: the distance the robot rolls on comes on top, on both sides.
  EXPECT_EQ(strict.hold({4.96, kRobotRadius + 0.02, 0.0}, c, 0.004), BandStatus::kOk);
  EXPECT_EQ(strict.hold({4.96, kRobotRadius + 0.02, 0.0}, c, 0.006), BandStatus::kStartInCollision);
}

TEST(LocalPlannerGoalTurn, HoldRejectsBadInputAndBadOptions) {
  const WallAndPerson c;
  auto band = make_band();
  EXPECT_EQ(band.hold({5.0, 1.0, 0.0}, c, 0.0), BandStatus::kNoPath);
  ASSERT_EQ(band.set_path(path_to_tight_goal(), {2.0, 0.8, 0.0}, c), BandStatus::kOk);
  EXPECT_EQ(band.hold({std::nan(""), 1.0, 0.0}, c, 0.0), BandStatus::kInvalidInput);
  EXPECT_EQ(band.hold({5.0, 1.0, 0.0}, c, std::nan("")), BandStatus::kInvalidInput);
  ElasticBandOptions o;
  o.min_turn_in_place_radius_m = -0.001;  // an overlapping footprint is never fine
  ElasticBand e;
  EXPECT_FALSE(e.init(o).ok());
  o.min_turn_in_place_radius_m = o.min_bubble_radius_m + 0.001;  // stricter than driving on
  EXPECT_FALSE(e.init(o).ok());
  o.min_turn_in_place_radius_m = o.min_bubble_radius_m;
  EXPECT_TRUE(e.init(o).ok());
}

TEST(LocalPlannerGoalTurn, TightOwnBubbleAtTheGoalOnBothSidesOfTheGoalRegion) {
  const WallAndPerson c;
  // A new path while the robot stands at the goal (as after a replan there), own bubble
  // 0.01 m: the band cannot be laid, but the robot only has to turn: it does.
  LocalPlanner lp;
  ASSERT_TRUE(lp.init({}).ok());
  const double tol = lp.options().control.xy_goal_tolerance_m;
  const Pose2D inside{kTightGoal.x_m - (tol - 0.01), kRobotRadius + 0.01, 0.0};
  EXPECT_EQ(lp.set_plan(path_to_tight_goal(), pi / 2, inside, c), BandStatus::kStartInCollision);
  auto out = lp.step(inside, {}, c, 0.0, 0.01);
  EXPECT_EQ(out.band, BandStatus::kOk);
  EXPECT_EQ(out.status, LocalPlannerStatus::kTurningAtGoal);
  EXPECT_FALSE(out.replan_requested);
  EXPECT_EQ(out.cmd.linear_mps, 0.0);
  EXPECT_GT(out.cmd.angular_radps, 0.0);
  // Just outside the goal tolerance the robot would have to drive: the band breaks.
  LocalPlanner far;
  ASSERT_TRUE(far.init({}).ok());
  const Pose2D outside{kTightGoal.x_m - (tol + 0.01), kRobotRadius + 0.01, 0.0};
  (void)far.set_plan(path_to_tight_goal(), pi / 2, outside, c);
  out = far.step(outside, {}, c, 0.0, 0.01);
  EXPECT_EQ(out.status, LocalPlannerStatus::kBandBroken);
  EXPECT_EQ(out.band, BandStatus::kStartInCollision);
  EXPECT_TRUE(out.replan_requested);
  // Inside the tolerance, still rolling: the own bubble must hold the distance the robot
  // rolls on braking (v² / 2 max_decel_mps2), on both sides; rolling farther than the driving
  // margin (min_bubble_radius_m) the band is updated with that margin.
  const double decel = LocalPlannerOptions{}.control.max_decel_mps2;
  const double v_ok = std::sqrt(2.0 * decel * 0.009);     // rolls 9 mm on: 0.01 m suffices
  const double v_far = std::sqrt(2.0 * decel * 0.011);    // 11 mm: it does not
  const double v_drive = std::sqrt(2.0 * decel * 0.021);  // beyond the 2 cm driving margin
  for (const auto& [v, want] : {std::pair{v_ok, LocalPlannerStatus::kTurningAtGoal},
                                std::pair{v_far, LocalPlannerStatus::kBandBroken},
                                std::pair{v_drive, LocalPlannerStatus::kBandBroken}}) {
    LocalPlanner rolling;
    ASSERT_TRUE(rolling.init({}).ok());
    (void)rolling.set_plan(path_to_tight_goal(), pi / 2, inside, c);
    out = rolling.step(inside, {v, 0.0}, c, 0.0, 0.01);
    EXPECT_EQ(out.status, want) << "at " << v << " m/s";
    EXPECT_EQ(out.band, want == LocalPlannerStatus::kBandBroken ? BandStatus::kStartInCollision
                                                                : BandStatus::kOk);
  }
}

// Turns a unicycle base, given a path to the tight goal while it stands 5 cm short of it
// (inside the goal tolerance), to the heading pi/2 (a turn of nearly pi); the planner sees the pose
// with a deterministic jitter in y of up to jitter_m (as AMCL's); `event` sees the last output and
// may move the person. Stops at the first replan request or at the goal.
struct GoalTurnRun {
  LocalPlannerOutput last;
  Pose2D pose;
  bool replan_requested = false;
  bool turned_at_goal = false;
  double min_own_bubble_m = 1e9;      ///< as seen by the planner while turning at the goal
  double prev_turn_rate_radps = 0.0;  ///< the command before the last
};

GoalTurnRun goal_turn_run(
    WallAndPerson& c, double jitter_m,
    const std::function<void(const LocalPlannerOutput&, WallAndPerson&)>& event = {}) {
  LocalPlanner lp;
  EXPECT_TRUE(lp.init({}).ok());
  Pose2D p{kTightGoal.x_m - 0.05, kTightGoal.y_m, -pi / 2 + 0.2};
  EXPECT_EQ(lp.set_plan(path_to_tight_goal(), pi / 2, p, c), BandStatus::kOk);
  std::uint32_t lcg = 12345;  // deterministic jitter
  auto jitter = [&] {
    lcg = lcg * 1664525u + 1013904223u;
    return jitter_m * (2.0 * static_cast<double>(lcg >> 8) / static_cast<double>(1u << 24) - 1.0);
  };
  GoalTurnRun r;
  const double dt = 0.01;
  for (int k = 0; k * dt < 40.0; ++k) {
    if (event) event(r.last, c);
    const Pose2D seen{p.x_m, p.y_m + jitter(), p.yaw_rad};
    r.prev_turn_rate_radps = r.last.cmd.angular_radps;
    r.last = lp.step(seen, r.last.cmd, c, 0.0, dt);
    if (r.last.status == LocalPlannerStatus::kTurningAtGoal) {
      r.turned_at_goal = true;
      r.min_own_bubble_m = std::min(r.min_own_bubble_m, r.last.clearance_m);
    }
    if (r.last.replan_requested) {
      r.replan_requested = true;
      break;
    }
    const VelocityCommand& v = r.last.cmd;
    p.x_m += v.linear_mps * dt * std::cos(p.yaw_rad);
    p.y_m += v.linear_mps * dt * std::sin(p.yaw_rad);
    p.yaw_rad = normalize_angle(p.yaw_rad + v.angular_radps * dt);
    if (r.last.status == LocalPlannerStatus::kGoalReached && v == VelocityCommand{}) break;
  }
  r.pose = p;
  return r;
}

TEST(LocalPlannerGoalTurn, JitterDuringTheFinalTurnDoesNotBreakTheBand) {
  WallAndPerson c;
  // 2.5 cm of jitter on a goal bubble of 3 cm: the own bubble seen dips below
  // min_bubble_radius_m (0.02) during the half turn, never below 0.
  const auto r = goal_turn_run(c, 0.025);
  EXPECT_TRUE(r.turned_at_goal);
  EXPECT_LT(r.min_own_bubble_m, 0.02);
  EXPECT_GE(r.min_own_bubble_m, 0.0);
  EXPECT_FALSE(r.replan_requested);
  EXPECT_EQ(r.last.status, LocalPlannerStatus::kGoalReached);
  EXPECT_LT(std::fabs(angle_diff(r.pose.yaw_rad, pi / 2)), 0.1);
  EXPECT_LT(std::hypot(r.pose.x_m - kTightGoal.x_m, r.pose.y_m - kTightGoal.y_m), 0.1);
}

TEST(LocalPlannerGoalTurn, APersonWalkingIntoTheTurningRobotStillBreaksTheBand) {
  WallAndPerson c;
  // Once the robot turns at the goal, a person walks down onto it at 0.3 m/s from 0.5 m.
  bool walking = false;
  const auto r = goal_turn_run(c, 0.0, [&](const LocalPlannerOutput& last, WallAndPerson& m) {
    if (!walking && last.status == LocalPlannerStatus::kTurningAtGoal) {
      walking = true;
      m.person = {kTightGoal.x_m, kTightGoal.y_m + kRobotRadius + m.person_radius_m + 0.5};
    }
    if (walking) m.person.y_m -= 0.003;
  });
  ASSERT_TRUE(walking);
  // The gap fell through (0, min_bubble_radius_m) with the turn going on ...
  EXPECT_LT(r.min_own_bubble_m, 0.02);
  EXPECT_GE(r.min_own_bubble_m, 0.0);
  // ... and the band broke once the person was inside the footprint: stop at the emergency
  // deceleration and ask for a new path.
  EXPECT_TRUE(r.replan_requested);
  EXPECT_EQ(r.last.status, LocalPlannerStatus::kBandBroken);
  EXPECT_EQ(r.last.band, BandStatus::kStartInCollision);
  EXPECT_LT(r.last.clearance_m, 0.0);
  EXPECT_GT(r.prev_turn_rate_radps, 0.1);  // turning the short way, positive
  EXPECT_NEAR(r.last.cmd.angular_radps, r.prev_turn_rate_radps - 2.0 * 0.01, 1e-9);
}

// ---- KeepClear: moving obstacles ----------------------------------------------------------

// A disc obstacle (a person) that the test moves; clearance is to its edge.
class DiscClearance final : public ClearanceMap {
 public:
  Point2D centre{5.0, 0.0};
  double radius_m = 0.25;
  [[nodiscard]] double clearance_m(double x, double y) const noexcept override {
    return std::max(0.0, std::hypot(x - centre.x_m, y - centre.y_m) - radius_m);
  }
  [[nodiscard]] bool covers(double, double) const noexcept override { return true; }
};

struct KeepClearRun {
  KeepClear kc;
  DiscClearance map;
  Pose2D robot{0.0, 0.0, 0.0};
  VelocityCommand cur;
  double t_s = 0.0;
  static constexpr double kDt = 0.01;
  explicit KeepClearRun(const KeepClearOptions& o = {}) { EXPECT_TRUE(kc.init(o).ok()); }
  /// One cycle: the obstacle moves by `obstacle_v` (m/s along x), the robot follows the
  /// filtered command exactly.
  KeepClearOutput step(const VelocityCommand& want, double obstacle_v) {
    t_s += kDt;
    map.centre.x_m += obstacle_v * kDt;
    const KeepClearOutput out = kc.step(t_s, robot, want, cur, map, kDt);
    cur = out.cmd;
    robot.x_m += cur.linear_mps * std::cos(robot.yaw_rad) * kDt;
    robot.y_m += cur.linear_mps * std::sin(robot.yaw_rad) * kDt;
    robot.yaw_rad = normalize_angle(robot.yaw_rad + cur.angular_radps * kDt);
    return out;
  }
};

TEST(KeepClear, StaticObstacleTheRobotDrivesTowardsIsNotAnApproach) {
  // The gap falls at the robot's own speed only: the command passes unchanged (the band's
  // job is to slow down for it).
  KeepClearRun r;
  r.map.centre = {2.0, 0.0};
  r.cur = {0.6, 0.0};
  for (int i = 0; i < 150; ++i) {
    const auto o = r.step({0.6, 0.0}, 0.0);
    EXPECT_EQ(o.state, KeepClearState::kClear) << i;
    EXPECT_NEAR(o.closing_speed_mps, 0.0, 1e-6);
    EXPECT_EQ(o.cmd, (VelocityCommand{0.6, 0.0}));
  }
}

TEST(KeepClear, ApproachSpeedThresholdOnBothSides) {
  KeepClearOptions o;
  o.approach_speed_mps = 0.3;
  for (double v : {0.25, 0.35}) {
    KeepClearRun r(o);
    r.map.centre = {1.3, 0.0};  // gap 0.73: inside watch_gap_m
    bool reacted = false;
    for (int i = 0; i < 40; ++i) {
      reacted |= r.step({}, -v).state != KeepClearState::kClear;
    }
    EXPECT_EQ(reacted, v > o.approach_speed_mps) << v;
  }
}

TEST(KeepClear, FarObstacleIsIgnored) {
  KeepClearOptions o;
  o.watch_gap_m = 0.8;
  KeepClearRun r(o);
  r.map.centre = {2.0, 0.0};  // gap 1.43, closing at 0.8 m/s for 0.5 s: still beyond 0.8
  for (int i = 0; i < 50; ++i) EXPECT_EQ(r.step({}, -0.8).state, KeepClearState::kClear) << i;
}

TEST(KeepClear, PersonWalkingIntoAStoppedRobotMakesItBackAwayAndNeverTouch) {
  // The robot stands still facing +x; a person walks at it at 0.5 m/s and stops 0.55 m from
  // the robot's start (a "stopped robot is hit" situation without the filter: gap < 0).
  for (double yaw : {0.0, std::numbers::pi}) {
    KeepClearRun r;
    r.robot.yaw_rad = yaw;
    r.map.centre = {2.0, 0.0};
    double min_gap = 1e9;
    bool backed = false;
    for (int i = 0; i < 300; ++i) {
      const double v = r.map.centre.x_m > 0.55 ? -0.5 : 0.0;
      const auto o = r.step({}, v);
      min_gap = std::min(min_gap, o.gap_m);
      if (o.state == KeepClearState::kBackingOff) {
        backed = true;
        // Away from the person: reverse when facing it, forwards when it comes from behind.
        EXPECT_LE(o.cmd.linear_mps * std::cos(yaw), 0.0);
      }
    }
    EXPECT_TRUE(backed) << yaw;
    EXPECT_GT(min_gap, 0.0) << yaw;
    EXPECT_LT(r.robot.x_m, 0.0) << yaw;  // moved away (−x)
  }
}

TEST(KeepClear, WithoutTheFilterTheSameWalkHitsTheRobot) {
  // The reference for the test above: a disabled filter passes the stop and the gap closes.
  KeepClearOptions o;
  o.enabled = false;
  KeepClearRun r(o);
  r.map.centre = {2.0, 0.0};
  double min_gap = 1e9;
  for (int i = 0; i < 300; ++i) {
    const double v = r.map.centre.x_m > 0.55 ? -0.5 : 0.0;
    r.step({}, v);
    min_gap = std::min(min_gap, r.map.clearance_m(r.robot.x_m, r.robot.y_m) - 0.32);
  }
  EXPECT_LT(min_gap, 0.0);
}

TEST(KeepClear, YieldStopsDrivingTowardsAnApproachingObstacle) {
  // Driving at it at 0.5 m/s while it comes at 0.8 m/s: the time to contact falls below
  // yield_time_s and the forward command is dropped at the deceleration limit.
  KeepClearOptions o;
  o.decel_mps2 = 2.0;
  KeepClearRun r(o);
  r.map.centre = {2.2, 0.0};
  r.cur = {0.5, 0.0};
  bool yielded = false;
  double min_v = 1.0;
  double min_gap = 1e9;
  for (int i = 0; i < 200; ++i) {
    const VelocityCommand before = r.cur;
    const auto out = r.step({0.5, 0.0}, r.map.centre.x_m > r.robot.x_m + 1.0 ? -0.8 : 0.0);
    min_gap = std::min(min_gap, out.gap_m);
    if (out.state != KeepClearState::kClear) {
      yielded = true;
      min_v = std::min(min_v, out.cmd.linear_mps);
      EXPECT_LE(out.cmd.linear_mps, 0.5);
      EXPECT_GE(out.cmd.linear_mps, before.linear_mps - o.decel_mps2 * KeepClearRun::kDt - 1e-9);
    }
  }
  EXPECT_TRUE(yielded);
  EXPECT_LE(min_v, 0.0);  // it stopped driving at the person while it came closer
  EXPECT_GT(min_gap, 0.0);
}

TEST(KeepClear, SideApproachDoesNotBackOffAlongAUselessHeading) {
  // The person comes from +y; the robot faces +x (alignment 0 < min_alignment): backing off
  // along the heading would not open the gap, so it only yields.
  KeepClearRun r;
  r.map.centre = {0.0, 1.5};
  for (int i = 0; i < 150; ++i) {
    r.t_s += KeepClearRun::kDt;
    r.map.centre.y_m = std::max(0.7, r.map.centre.y_m - 0.8 * KeepClearRun::kDt);
    const auto o = r.kc.step(r.t_s, r.robot, {}, r.cur, r.map, KeepClearRun::kDt);
    EXPECT_NE(o.state, KeepClearState::kBackingOff) << i;
    EXPECT_EQ(o.cmd, VelocityCommand{}) << i;
  }
}

TEST(KeepClear, YieldEndsHoldTimeAfterTheLastApproach) {
  KeepClearOptions o;
  o.hold_s = 0.6;
  KeepClearRun r(o);
  r.map.centre = {1.6, 0.0};
  for (int i = 0; i < 30; ++i) r.step({}, -0.8);  // approaching; stops 1.36 m away (gap 0.79)
  ASSERT_NE(r.step({}, 0.0).state, KeepClearState::kClear);
  // The closing estimate falls below the threshold within the window; the hold runs on.
  int clear_at = -1;
  for (int i = 0; i < 150 && clear_at < 0; ++i) {
    if (r.step({0.3, 0.0}, 0.0).state == KeepClearState::kClear) clear_at = i;
  }
  ASSERT_GE(clear_at, 0);
  const double after_s = (clear_at + 2) * KeepClearRun::kDt;
  EXPECT_GT(after_s, o.hold_s);
  EXPECT_LT(after_s, o.hold_s + o.rate_window_s + 0.05);
}

TEST(KeepClear, HeldOnAnObstacleCreepsOutOnlyWhenHeldAndInside) {
  KeepClearOptions o;
  o.escape_gap_m = 0.03;
  o.escape_speed_mps = 0.1;
  // The obstacle overlaps the footprint in front (gap −0.02): held, the robot reverses out.
  {
    KeepClearRun r(o);
    r.map.centre = {0.55, 0.0};
    auto out = r.step({}, 0.0);
    EXPECT_EQ(out.state, KeepClearState::kEscaping);
    for (int i = 0; i < 100; ++i) out = r.step({}, 0.0);
    EXPECT_NEAR(r.cur.linear_mps, 0.0, 0.1);
    EXPECT_GE(out.gap_m, o.escape_gap_m - 0.002);  // stopped escaping once out
    EXPECT_LT(r.robot.x_m, 0.0);
  }
  // Just outside the escape gap: nothing.
  {
    KeepClearRun r(o);
    r.map.centre = {0.61, 0.0};  // gap 0.04
    EXPECT_EQ(r.step({}, 0.0).state, KeepClearState::kClear);
  }
  // Not held (the band is turning the robot): the command passes.
  {
    KeepClearRun r(o);
    r.map.centre = {0.55, 0.0};
    const auto out = r.step({0.0, 0.5}, 0.0);
    EXPECT_EQ(out.state, KeepClearState::kClear);
    EXPECT_EQ(out.cmd, (VelocityCommand{0.0, 0.5}));
  }
}

TEST(KeepClear, HeldOnAnObstacleAcrossTheWayOutTurnsFirst) {
  // The obstacle is at the robot's side (+y, overlapping): moving along the heading would not
  // get out, so it turns in place until the heading (or its reverse) points away, then creeps.
  KeepClearOptions o;
  o.min_alignment = 0.3;
  KeepClearRun r(o);
  r.map.centre = {0.0, 0.55};  // gap −0.02
  auto out = r.step({}, 0.0);
  EXPECT_EQ(out.state, KeepClearState::kEscaping);
  EXPECT_EQ(out.cmd.linear_mps, 0.0);
  EXPECT_NE(out.cmd.angular_radps, 0.0);
  bool crept = false;
  for (int i = 0; i < 800 && out.gap_m < o.escape_gap_m; ++i) {
    out = r.step({}, 0.0);
    crept |= out.cmd.linear_mps != 0.0;
  }
  EXPECT_TRUE(crept);
  EXPECT_GE(out.gap_m, o.escape_gap_m);
  EXPECT_LT(r.robot.y_m, 0.0);  // moved away from the obstacle
}

TEST(KeepClear, BackingOffRespectsTheAccelerationLimit) {
  KeepClearOptions o;
  o.accel_mps2 = 0.5;
  KeepClearRun r(o);
  r.map.centre = {0.9, 0.0};  // gap 0.33
  VelocityCommand prev;
  bool backed = false;
  for (int i = 0; i < 100; ++i) {
    const auto out = r.step({}, r.map.centre.x_m > 0.7 ? -0.8 : 0.0);
    if (out.state != KeepClearState::kClear) {
      // Speeding up within accel_mps2, braking within decel_mps2.
      const bool faster = std::fabs(out.cmd.linear_mps) > std::fabs(prev.linear_mps);
      EXPECT_LE(std::fabs(out.cmd.linear_mps - prev.linear_mps),
                (faster ? o.accel_mps2 : o.decel_mps2) * KeepClearRun::kDt + 1e-9);
      EXPECT_GE(out.cmd.linear_mps, -o.back_off_speed_mps - 1e-9);
      backed |= out.state == KeepClearState::kBackingOff;
    }
    prev = out.cmd;
  }
  EXPECT_TRUE(backed);
}

TEST(KeepClear, EmergencyBrakeOnBothSidesOfTheStoppingDistance) {
  // v·reaction + v²/(2·brake_decel) + margin at 0.6 m/s: 0.09 + 0.18 + 0.1 = 0.37 m.
  KeepClearOptions o;
  o.reaction_s = 0.15;
  o.brake_decel_mps2 = 1.0;
  o.emergency_margin_m = 0.1;
  KeepClear kc;
  ASSERT_TRUE(kc.init(o).ok());
  const VelocityCommand cur{0.6, 0.0};
  EXPECT_TRUE(kc.emergency_brake(0.36, cur, {0.5, 0.0}));
  EXPECT_FALSE(kc.emergency_brake(0.38, cur, {0.5, 0.0}));
  EXPECT_FALSE(kc.emergency_brake(0.1, cur, {0.6, 0.0}));  // not braking
  EXPECT_FALSE(kc.emergency_brake(0.1, cur, {0.7, 0.0}));
  EXPECT_TRUE(kc.emergency_brake(0.36, {-0.6, 0.0}, {-0.5, 0.0}));  // braking in reverse
  EXPECT_FALSE(kc.emergency_brake(0.1, cur, {-0.1, 0.0}));          // reversing is not braking
}

TEST(KeepClear, AStopInsideTheStoppingDistanceIsFlaggedAsAnEmergency) {
  // Driving at 0.6 m/s at a static obstacle and asked to stop (the band broke): flagged when
  // the gap is inside the normal stopping distance (0.37 m), not when it is outside.
  for (double gap : {0.30, 0.45}) {
    KeepClearRun r;
    r.map.centre = {0.32 + 0.25 + gap, 0.0};
    r.cur = {0.6, 0.0};
    const auto out = r.kc.step(0.01, r.robot, {}, r.cur, r.map, KeepClearRun::kDt);
    EXPECT_EQ(out.emergency_brake, gap < 0.37) << gap;
    EXPECT_EQ(out.cmd.linear_mps, 0.0) << gap;
  }
}

TEST(KeepClear, ADrivenYieldHoldInsideTheStoppingDistanceStopsAtOnce) {
  // Driving at 0.6 m/s at a person walking at the robot at 0.8 m/s. Seen far off, the yield's
  // hold ramps down at decel_mps2 and is never an emergency; seen inside the normal stopping
  // distance (0.37 m), the forward command drops to zero at once.
  for (double start_gap : {1.0, 0.55}) {
    KeepClearRun r;
    r.map.centre = {0.32 + 0.25 + start_gap, 0.0};
    r.cur = {0.6, 0.0};
    bool ramped = false;
    bool dropped = false;
    for (int i = 0; i < 100 && !dropped; ++i) {
      const VelocityCommand before = r.cur;
      const auto out = r.step({0.6, 0.0}, -0.8);
      if (before.linear_mps <= 0.0 || out.cmd.linear_mps >= before.linear_mps) continue;
      if (out.emergency_brake) {
        EXPECT_EQ(out.cmd.linear_mps, 0.0);
        dropped = true;
      } else {
        EXPECT_NEAR(out.cmd.linear_mps, before.linear_mps - 2.0 * KeepClearRun::kDt, 1e-9);
        ramped = true;
      }
    }
    EXPECT_EQ(dropped, start_gap < 1.0) << start_gap;
    EXPECT_EQ(ramped, start_gap == 1.0) << start_gap;
  }
}

// Two discs: a walker and something else (another person, a table leg).
class TwoDiscClearance final : public ClearanceMap {
 public:
  Point2D a{5.0, 0.0};
  Point2D b{50.0, 0.0};
  double radius_m = 0.25;
  [[nodiscard]] double clearance_m(double x, double y) const noexcept override {
    return std::max(
        0.0,
        std::min(std::hypot(x - a.x_m, y - a.y_m), std::hypot(x - b.x_m, y - b.y_m)) - radius_m);
  }
  [[nodiscard]] bool covers(double, double) const noexcept override { return true; }
};

// A runner catches up from behind at 1.4 m/s; the robot drives away at 0.6 m/s and the band,
// seeing the clearance shrink, asks for 0.3 below a 0.4 m gap. Whether the filter ever keeps
// 0.6 over the band's 0.3: with a table `table_ahead_m` ahead at the start (< 0: none) and
// the band ahead `band_m` long (< 0: not given). A held cycle is a back-off.
bool runner_speed_held(double table_ahead_m, double band_m) {
  KeepClear kc;
  EXPECT_TRUE(kc.init({}).ok());
  TwoDiscClearance map;
  map.a = {-(0.32 + 0.25 + 0.7), 0.0};
  if (table_ahead_m >= 0.0) map.b = {0.32 + 0.25 + table_ahead_m, 0.0};
  Pose2D robot{0.0, 0.0, 0.0};
  VelocityCommand cur{0.6, 0.0};
  bool held = false;
  for (int i = 1; i <= 60; ++i) {
    map.a.x_m += 1.4 * KeepClearRun::kDt;
    const double gap_behind = std::hypot(robot.x_m - map.a.x_m, robot.y_m - map.a.y_m) - 0.57;
    const VelocityCommand band{gap_behind < 0.4 ? 0.3 : 0.6, 0.0};
    const std::array<Bubble, 2> ahead{Bubble{{robot.x_m, 0.0}, 1.0},
                                      Bubble{{robot.x_m + band_m, 0.0}, 1.0}};
    const auto out =
        kc.step(i * KeepClearRun::kDt, robot, band, cur, map, KeepClearRun::kDt,
                band_m >= 0.0 ? std::span<const Bubble>(ahead) : std::span<const Bubble>{});
    if (band.linear_mps < 0.6 && out.cmd.linear_mps >= 0.6 - 1e-9) {
      held = true;
      EXPECT_EQ(out.state, KeepClearState::kBackingOff) << i;
    }
    cur = out.cmd;
    robot.x_m += cur.linear_mps * KeepClearRun::kDt;
  }
  return held;
}

TEST(KeepClear, DrivingAwayFromAWalkerKeepsTheSpeedWhileTheWayAheadIsFree) {
  // The filter keeps 0.6 while a stop from it straight ahead (0.27 m) stays in free space;
  // with a table 0.45 m ahead at the start (0.6 m/s closes it below that within 0.3 s) it
  // lets the band slow.
  EXPECT_TRUE(runner_speed_held(-1.0, -1.0));
  EXPECT_FALSE(runner_speed_held(0.45, -1.0));
}

TEST(KeepClear, DrivingAwayKeepsTheSpeedOnlyWhileItsStopFitsInTheBandAhead) {
  // In free space, with the band ahead of the robot given: its end is the goal (or where the
  // plan stops), and a band braking for it must not be held on. A stop from 0.6 m/s needs
  // 0.6 * 0.15 + 0.6^2 / 2 = 0.27 m: a 0.35 m band keeps the speed, a 0.2 m band lets the
  // band slow.
  EXPECT_TRUE(runner_speed_held(-1.0, 0.35));
  EXPECT_FALSE(runner_speed_held(-1.0, 0.2));
}

TEST(KeepClear, BackOffStartsOnTheTimeToContactOnBothSides) {
  // A stopped robot facing +x, a person walking at it from behind: at 0.8 m/s the time to
  // contact falls below back_off_time_s (0.8 s) while the gap is still 0.4-0.55 m (> the
  // 0.2 m gap rule); at 0.4 m/s it does not, so it only yields there.
  for (double v : {0.8, 0.4}) {
    KeepClearRun r;
    r.map.centre = {-(0.32 + 0.25 + 0.75), 0.0};
    bool backed_early = false;
    for (int i = 0; i < 300; ++i) {
      const auto out = r.step({}, v);
      if (out.gap_m > 0.4 && out.gap_m < 0.55 && out.state == KeepClearState::kBackingOff) {
        backed_early = true;
        EXPECT_GT(out.cmd.linear_mps, 0.0);  // forwards, away from it
      }
    }
    EXPECT_EQ(backed_early, v > 0.6) << v;
  }
}

TEST(KeepClear, BadOptionsAreRejected) {
  KeepClear kc;
  EXPECT_TRUE(kc.init({}).ok());
  KeepClearOptions o;
  o.back_off_gap_m = o.watch_gap_m;
  EXPECT_FALSE(kc.init(o).ok());
  o = {};
  o.approach_speed_mps = 0.0;
  EXPECT_FALSE(kc.init(o).ok());
  o = {};
  o.escape_gap_m = o.back_off_gap_m;
  EXPECT_FALSE(kc.init(o).ok());
  o = {};
  o.min_alignment = 1.5;
  EXPECT_FALSE(kc.init(o).ok());
}

TEST(KeepClear, LocalPlannerTakesTheFootprintAndLimitsFromItsOwnOptions) {
  LocalPlannerOptions o;
  o.band.robot_radius_m = 0.4;
  o.control.emergency_decel_mps2 = 3.0;
  LocalPlanner lp;
  ASSERT_TRUE(lp.init(o).ok());
  EXPECT_DOUBLE_EQ(lp.options().keep_clear.robot_radius_m, 0.4);
  EXPECT_DOUBLE_EQ(lp.options().keep_clear.decel_mps2, 3.0);
  EXPECT_GE(lp.options().keep_clear.escape_gap_m, o.band.min_bubble_radius_m);
}

// ---- KeepClear: the path ahead ------------------------------------------------------------

// The robot drives along +x from the origin; a person (disc of 0.25 m) walks along −y across
// x = cross_x from y = start_y at `speed`. The robot follows the filtered command exactly.
struct CrossingRun {
  KeepClear kc;
  DiscClearance map;
  Pose2D robot{0.0, 0.0, 0.0};
  VelocityCommand cur;
  double t_s = 0.0;
  double min_gap = 1e9;
  KeepClearOutput last;
  CrossingRun(const KeepClearOptions& o, double cross_x, double start_y) {
    EXPECT_TRUE(kc.init(o).ok());
    map.centre = {cross_x, start_y};
  }
  void step(double want_v, double person_vx, double person_vy) {
    constexpr double kDt = 0.01;
    t_s += kDt;
    map.centre.x_m += person_vx * kDt;
    map.centre.y_m += person_vy * kDt;
    last = kc.step(t_s, robot, {want_v, 0.0}, cur, map, kDt);
    // The base brakes at 1 m/s² at most (the safety supervisor's limit).
    cur.linear_mps = std::max(last.cmd.linear_mps, cur.linear_mps - 1.0 * kDt);
    robot.x_m += cur.linear_mps * kDt;
    min_gap = std::min(min_gap, map.clearance_m(robot.x_m, robot.y_m) - 0.32);
  }
};

TEST(KeepClearPath, StopsShortOfAPersonWalkingIntoThePathAhead) {
  // Without the path watch the robot at 0.6 m/s reaches the person's line at x = 2 as the
  // person does, and the nearest-gap rule stops it within centimetres of the person; with it,
  // it stops well short, the person passes in front, and it drives on.
  for (bool watch : {false, true}) {
    KeepClearOptions o;
    o.watch_path = watch;
    CrossingRun r(o, 2.0, 3.0);
    r.cur = {0.6, 0.0};
    bool capped = false;
    double x_at_crossing = 0.0;  // where the robot is when the person crosses its line
    for (int i = 0; i < 800; ++i) {
      r.step(0.6, 0.0, -0.8);
      if (r.map.centre.y_m > 0.0) x_at_crossing = r.robot.x_m;
      capped |= r.last.path_speed_cap_mps < 0.6;
    }
    EXPECT_EQ(capped, watch);
    if (watch) {
      EXPECT_GT(r.min_gap, 0.4);
      EXPECT_LT(x_at_crossing, 2.0 - 0.57 - 0.4);  // stopped short of the person's line ...
      EXPECT_GT(x_at_crossing, 0.5);               // ... not at once
      EXPECT_GT(r.robot.x_m, 3.0);                 // and drove on once it had passed
    } else {
      EXPECT_LT(r.min_gap, 0.05);
    }
  }
}

TEST(KeepClearPath, ApproachSpeedThresholdOnBothSides) {
  // The same walk at 0.25 m/s (below approach_speed_mps = 0.3) is not watched; at 0.35 it is.
  for (double v : {0.25, 0.35}) {
    KeepClearOptions o;
    o.approach_speed_mps = 0.3;
    CrossingRun r(o, 2.0, 1.4);
    r.cur = {0.3, 0.0};
    bool capped = false;
    for (int i = 0; i < 150; ++i) {
      r.step(0.3, 0.0, -v);
      capped |= r.last.path_speed_cap_mps < 1e9;
    }
    EXPECT_EQ(capped, v > o.approach_speed_mps) << v;
  }
}

TEST(KeepClearPath, ConflictGapThresholdOnBothSides) {
  // The robot requested forward but not yet moving (its spot fixed); the person walks at
  // 0.8 m/s towards the point 1 m ahead. There the predicted gap after the horizon (2 s: the
  // passing time at 0.35 m/s is longer) is (y − 0.25) − 0.32 − 1.6: below conflict_gap_m
  // = 0.15 for y < 2.32.
  for (double y_end : {2.27, 2.37}) {
    KeepClearOptions o;
    CrossingRun r(o, 1.0, y_end + 0.8 * 0.4);
    for (int i = 0; i < 40; ++i) r.step(0.0, 0.0, -0.8);  // history, nothing requested
    r.kc.step(r.t_s + 0.01, r.robot, {0.5, 0.0}, r.cur, r.map, 0.01);
    r.t_s += 0.01;
    r.map.centre.y_m -= 0.008;
    const auto out = r.kc.step(r.t_s + 0.01, r.robot, {0.5, 0.0}, r.cur, r.map, 0.01);
    const bool conflict = out.conflict_distance_m < 1e9;
    EXPECT_EQ(conflict, y_end < 2.32) << y_end;
    if (conflict) {
      EXPECT_NEAR(out.conflict_distance_m, 1.0, 0.25) << y_end;
    }
  }
}

TEST(KeepClearPath, StoppingSpeedStopsWithinTheDistanceAndNoFaster) {
  KeepClearOptions o;
  o.stop_decel_mps2 = 0.7;
  o.reaction_s = 0.15;
  KeepClear kc;
  ASSERT_TRUE(kc.init(o).ok());
  auto stop_distance = [&](double v) { return v * o.reaction_s + v * v / (2.0 * 0.7); };
  for (double d : {0.1, 0.5, 1.0, 2.0}) {
    const double v = kc.stopping_speed(d);
    EXPECT_NEAR(stop_distance(v), d, 1e-9) << d;
    EXPECT_GT(stop_distance(1.05 * v), d) << d;  // a little faster overshoots
  }
  EXPECT_EQ(kc.stopping_speed(-0.2), 0.0);
}

TEST(KeepClearPath, AConflictSeenTooLateIsCrossedUnlessHeadOn) {
  // The person appears (as at the local costmap's edge) 0.9 m to the side of the point 0.5 m
  // ahead, walking at 0.8 m/s towards the path: at 0.8 m/s the robot cannot stop 0.5 m short
  // of it any more, so it drives on (no motion slowed by the filter). The same appearance
  // coming head-on along the path is not crossed: the robot brakes.
  for (bool head_on : {false, true}) {
    KeepClearOptions o;
    CrossingRun r(o, head_on ? 2.3 : 0.9, head_on ? 0.0 : 1.15);
    r.cur = {0.8, 0.0};
    DiscClearance far;  // before it appears: nothing near
    far.centre = {50.0, 50.0};
    for (int i = 0; i < 40; ++i) {
      r.t_s += 0.01;
      (void)r.kc.step(r.t_s, r.robot, {0.8, 0.0}, r.cur, far, 0.01);
    }
    bool crossing = false;
    bool slowed = false;
    for (int i = 0; i < 40; ++i) {
      r.step(0.8, head_on ? -0.8 : 0.0, head_on ? 0.0 : -0.8);
      crossing |= r.last.state == KeepClearState::kCrossing;
      slowed |= r.last.cmd.linear_mps < 0.8 - 1e-9;
    }
    EXPECT_EQ(crossing, !head_on) << head_on;
    EXPECT_EQ(slowed, head_on) << head_on;
  }
}

// ---- KeepClear: a mover's path (the line it walks) -----------------------------------------

namespace mover_path {

// A walker along y = 0 (east, 0.8 m/s), the robot near its line; nothing else in the world
// unless `wall` is set (a disc the way out must avoid).
struct Walk {
  KeepClear kc;
  DiscClearance map;
  KeepClearOptions o;
  Pose2D robot{0.0, 0.0, std::numbers::pi / 2};  // facing north, across the line
  VelocityCommand cur;
  Point2D walker{-3.0, 0.0};
  Point2D walker_v{0.8, 0.0};
  bool walker_moving = true;   // the tracker's verdict
  bool walker_seen = true;     // in the tracker's output at all
  bool walker_in_map = false;  // on the clearance map too (the costmap's marks of it)
  /// The base follows the output within these (the safety supervisor's ramps; 0: exactly).
  double base_accel_mps2 = 0.0;
  double base_decel_mps2 = 0.0;
  double t_s = 10.0;
  static constexpr double kDt = 0.01;
  explicit Walk(const KeepClearOptions& opt = {}) : o(opt) {
    map.centre = {50.0, 50.0};  // free space (the walker is in the movers only)
    EXPECT_TRUE(kc.init(o).ok());
  }
  [[nodiscard]] double half() const { return o.robot_radius_m + 0.25 + o.mover_path_margin_m; }
  /// One cycle; the robot follows the output exactly (the walker keeps walking).
  KeepClearOutput step(const VelocityCommand& want, bool move_robot = true,
                       std::span<const Bubble> ahead = {}) {
    t_s += kDt;
    walker.x_m += walker_v.x_m * kDt;
    walker.y_m += walker_v.y_m * kDt;
    if (walker_in_map) {
      map.centre = walker;
      map.radius_m = 0.25;
    }
    TrackedObstacle m;
    m.id = 7;
    m.position = walker;
    m.velocity = walker_moving ? walker_v : Point2D{};
    m.radius_m = 0.25;
    m.first_seen_s = 0.0;
    m.last_seen_s = t_s;
    m.moving = walker_moving;
    const std::span<const TrackedObstacle> tracks =
        walker_seen ? std::span<const TrackedObstacle>(&m, 1) : std::span<const TrackedObstacle>{};
    const std::span<const TrackedObstacle> movers =
        walker_seen && walker_moving ? tracks : std::span<const TrackedObstacle>{};
    const KeepClearOutput out = kc.step(t_s, robot, want, cur, map, kDt, ahead, movers, tracks);
    if (move_robot) {
      const VelocityCommand was = cur;
      cur = out.cmd;
      if (base_decel_mps2 > 0.0) {
        const bool braking = std::fabs(cur.linear_mps) < std::fabs(was.linear_mps) ||
                             cur.linear_mps * was.linear_mps < 0.0;
        const double dv = (braking ? base_decel_mps2 : base_accel_mps2) * kDt;
        cur.linear_mps = std::clamp(cur.linear_mps, was.linear_mps - dv, was.linear_mps + dv);
      }
      robot.x_m += cur.linear_mps * std::cos(robot.yaw_rad) * kDt;
      robot.y_m += cur.linear_mps * std::sin(robot.yaw_rad) * kDt;
      robot.yaw_rad = normalize_angle(robot.yaw_rad + cur.angular_radps * kDt);
    }
    return out;
  }
  [[nodiscard]] double gap() const {
    return std::hypot(robot.x_m - walker.x_m, robot.y_m - walker.y_m) - o.robot_radius_m - 0.25;
  }
};

}  // namespace mover_path

TEST(KeepClearMoverPath, AHeldRobotInAWalkersPathLeavesItSidewaysAndIsNeverTouched) {
  // Standing on the line, the walker 3 m away: out of the strip (forwards or in reverse)
  // within the base's limits, well before the walker passes; never turning in place.
  mover_path::Walk w;
  bool left = false;
  double min_gap = 1e9;
  for (int i = 0; i < 600; ++i) {
    const KeepClearOutput out = w.step({});
    if (i == 0) {
      EXPECT_EQ(out.state, KeepClearState::kLeavingPath);
      EXPECT_EQ(out.path_mover_id, 7u);
    }
    EXPECT_LE(std::fabs(out.cmd.linear_mps), 0.6 + 1e-9);
    min_gap = std::min(min_gap, w.gap());
    if (!left && std::fabs(w.robot.y_m) >= w.half()) {
      left = true;
      EXPECT_LT(w.walker.x_m, -w.half()) << "out of the strip before the walker gets there";
    }
  }
  EXPECT_TRUE(left);
  EXPECT_GT(min_gap, 0.1);
}

// Free space as the rolling costmap sees it: known only within its window around the robot
// (the café's 3 m x 4 m), clearance 0 beyond.
class WindowClearance final : public ClearanceMap {
 public:
  Point2D centre;
  double half_x_m = 1.5;
  double half_y_m = 2.0;
  [[nodiscard]] double clearance_m(double x, double y) const noexcept override {
    return covers(x, y) ? 10.0 : 0.0;
  }
  [[nodiscard]] bool covers(double x, double y) const noexcept override {
    return std::fabs(x - centre.x_m) <= half_x_m && std::fabs(y - centre.y_m) <= half_y_m;
  }
};

TEST(KeepClearMoverPath, AWayOutReachingPastTheCostmapsWindowIsNotAWall) {
  // Facing the walker along its line (a person coming down a ramp), 3 m away: the way out
  // runs along the line farther than the window reaches. Beyond the window nothing is known,
  // nothing is in the way: the robot leaves, by the same rule as with the whole world known.
  for (const bool windowed : {false, true}) {
    KeepClearOptions o;
    KeepClear kc;
    ASSERT_TRUE(kc.init(o).ok());
    WindowClearance window;
    DiscClearance open;
    open.centre = {50.0, 50.0};
    const ClearanceMap& map = windowed ? static_cast<const ClearanceMap&>(window) : open;
    const Pose2D robot{0.0, 0.0, std::numbers::pi};
    window.centre = {robot.x_m, robot.y_m};
    TrackedObstacle m;
    m.id = 7;
    m.position = {-3.0, 0.0};
    m.velocity = {0.8, 0.0};
    m.radius_m = 0.25;
    m.first_seen_s = 9.0;
    m.last_seen_s = 10.0;
    m.moving = true;
    const std::span<const TrackedObstacle> movers(&m, 1);
    const KeepClearOutput out = kc.step(10.0, robot, {}, {}, map, 0.01, {}, movers, movers);
    EXPECT_EQ(out.state, KeepClearState::kLeavingPath) << windowed;
    EXPECT_EQ(out.path_mover_id, 7u) << windowed;
  }
}

TEST(KeepClearMoverPath, TheStripsHalfWidthOnBothSides) {
  for (const double y : {-0.02, 0.02}) {
    mover_path::Walk w;
    w.robot.y_m = w.half() + y;
    const KeepClearOutput out = w.step({}, false);
    EXPECT_EQ(out.state == KeepClearState::kLeavingPath, y < 0.0) << y;
  }
}

TEST(KeepClearMoverPath, TheHorizonOnBothSides) {
  // The walker reaches the robot's disc (the strip's half-width short of its centre) in
  // mover_path_horizon_s minus or plus 0.1 s.
  for (const double dt : {-0.1, 0.1}) {
    mover_path::Walk w;
    const double arrive = w.o.mover_path_horizon_s + dt;
    w.walker.x_m = -(w.half() + 0.8 * arrive) + 0.8 * mover_path::Walk::kDt;
    const KeepClearOutput out = w.step({}, false);
    EXPECT_EQ(out.state == KeepClearState::kLeavingPath, dt < 0.0) << dt;
  }
}

TEST(KeepClearMoverPath, BehindAWalkerWalkingAwayIsNoConflict) {
  mover_path::Walk w;
  w.walker.x_m = -w.half() - 0.3;  // the robot is behind it
  w.walker_v = {-0.8, 0.0};
  const KeepClearOutput out = w.step({}, false);
  EXPECT_NE(out.state, KeepClearState::kLeavingPath);
  EXPECT_EQ(out.cmd.linear_mps, 0.0);
}

TEST(KeepClearMoverPath, DrivingOutInTimePassesTheBandsCommandOnBothSidesOfTheMargin) {
  // Starting from a stop on the line's centre north at 0.6 m/s (0.5 m/s²): with the walker
  // 2.3 m away its footprint stays the strip's half-width clear of the walker and of where
  // the walker is mover_time_margin_s later, all the way out; 2.1 m away it does not (it
  // would without the margin: 1.7 m is the limit then).
  for (const double x : {-2.1, -2.3}) {
    mover_path::Walk w;
    w.walker.x_m = x - 0.8 * mover_path::Walk::kDt;
    const KeepClearOutput out = w.step({0.6, 0.0}, false);
    if (x < -2.2) {
      EXPECT_NE(out.state, KeepClearState::kLeavingPath) << x;
      EXPECT_DOUBLE_EQ(out.cmd.linear_mps, 0.6) << x;
    } else {
      EXPECT_EQ(out.state, KeepClearState::kLeavingPath) << x;
    }
  }
  // Under way already (0.6 m/s), the same walker 2.1 m away lets it drive on: only the
  // clearance counts then (a crossing decided on is not broken off).
  mover_path::Walk w;
  w.cur = {0.6, 0.0};
  w.walker.x_m = -2.1 - 0.8 * mover_path::Walk::kDt;
  EXPECT_NE(w.step({0.6, 0.0}, false).state, KeepClearState::kLeavingPath);
}

TEST(KeepClearMoverPath, DrivingOutUnderWayKeepsItsSpeedWhileItsStopIsFree) {
  // On the line at 0.9 m/s northwards, the walker 2 m away: out in time. The band slows to
  // 0.5 (the clearance the walker leaves); the filter keeps 0.9, slower is longer in the
  // walker's way — while a stop from 0.9 (0.9 * 0.15 + 0.9^2 / 2 = 0.54 m) straight on stays
  // in free space and within the band ahead.
  auto command = [](double disc_gap_m, double band_m) {
    mover_path::Walk w;
    w.cur = {0.9, 0.0};
    w.walker.x_m = -2.0 - 0.8 * mover_path::Walk::kDt;
    if (disc_gap_m >= 0.0) {  // a table leg ahead, this far from the footprint
      w.map.radius_m = 0.1;
      w.map.centre = {0.0, w.o.robot_radius_m + disc_gap_m + 0.1};
    }
    const std::array<Bubble, 2> ahead{Bubble{{0.0, 0.0}, 1.0}, Bubble{{0.0, band_m}, 1.0}};
    const KeepClearOutput out =
        w.step({0.5, 0.0}, false,
               band_m >= 0.0 ? std::span<const Bubble>(ahead) : std::span<const Bubble>{});
    EXPECT_NE(out.state, KeepClearState::kLeavingPath) << disc_gap_m << " " << band_m;
    return out.cmd.linear_mps;
  };
  EXPECT_DOUBLE_EQ(command(-1.0, -1.0), 0.9);
  EXPECT_DOUBLE_EQ(command(0.62, -1.0), 0.9);  // the stop ends 0.06 m short of the leg
  EXPECT_DOUBLE_EQ(command(0.5, -1.0), 0.5);   // it would end on it
  EXPECT_DOUBLE_EQ(command(-1.0, 0.6), 0.9);
  EXPECT_DOUBLE_EQ(command(-1.0, 0.5), 0.5);  // the band (the goal) ends inside the stop
}

TEST(KeepClearMoverPath, LeavingForwardsUnderWayIsNotSlowerThanNow) {
  // 0.1 m north of the line at 0.9 m/s, the walker 0.1 s from the strip's half-width: even at 0.9
  // the band's way out is not in time, so the filter leaves — forwards, at the 0.9 it has
  // rather than braking to leave_speed_mps (0.6), while a stop from 0.9 beyond the strip's
  // edge (0.62 + 0.54 m) stays free; with a table leg 0.98 m ahead it only is from 0.6
  // (0.62 + 0.27 m), and the filter brakes towards that.
  for (const bool leg : {false, true}) {
    mover_path::Walk w;
    w.robot.y_m = 0.1;
    w.cur = {0.9, 0.0};
    w.walker.x_m = -(w.half() + 0.8 * 0.1) - 0.8 * mover_path::Walk::kDt;
    if (leg) {
      w.map.radius_m = 0.1;
      w.map.centre = {0.0, 0.1 + 0.98 + w.o.robot_radius_m + w.o.stop_path_gap_m + 0.1};
    }
    const KeepClearOutput out = w.step({0.9, 0.0}, false);
    ASSERT_EQ(out.state, KeepClearState::kLeavingPath) << leg;
    if (leg) {
      EXPECT_LT(out.cmd.linear_mps, 0.9) << leg;
      EXPECT_GT(out.cmd.linear_mps, 0.6) << "braking at the base's limit, not a jump";
    } else {
      EXPECT_DOUBLE_EQ(out.cmd.linear_mps, 0.9) << leg;
    }
  }
}

TEST(KeepClearMoverPath, OutsideItDoesNotDriveIntoTheStripUnlessItCrossesInTime) {
  // South of the line driving north at 0.6 m/s: the walker near (crossing not in time) stops
  // the robot outside the strip; far (beyond the horizon) lets it cross.
  for (const double start_x : {-2.0, -8.0}) {
    mover_path::Walk w;
    w.robot.y_m = -2.0;
    w.walker.x_m = start_x;
    double deepest = -10.0;  // the robot's centre, northmost while the walker is near
    double min_gap = 1e9;
    for (int i = 0; i < 1200; ++i) {
      const KeepClearOutput out = w.step({0.6, 0.0});
      EXPECT_NE(out.state, KeepClearState::kLeavingPath) << start_x;
      if (w.walker.x_m < w.half()) deepest = std::max(deepest, w.robot.y_m);
      min_gap = std::min(min_gap, w.gap());
    }
    if (start_x > -3.0) {
      EXPECT_LE(deepest, -w.half()) << "stopped outside";
      EXPECT_GT(w.robot.y_m, w.half()) << "crossed behind it once it passed";
    } else {
      EXPECT_GT(w.robot.y_m, w.half()) << "crossed ahead of it";
    }
    EXPECT_GT(min_gap, 0.3) << start_x;
  }
}

TEST(KeepClearMoverPath, TheWayOutIsTheFreeOne) {
  // North of the centre the shorter way out is forwards; an obstacle ahead makes it reverse.
  for (const bool blocked : {false, true}) {
    mover_path::Walk w;
    w.robot.y_m = 0.2;
    if (blocked) {
      w.map.centre = {0.0, 1.0};
      w.map.radius_m = 0.2;
    }
    const KeepClearOutput out = w.step({}, false);
    ASSERT_EQ(out.state, KeepClearState::kLeavingPath) << blocked;
    EXPECT_EQ(out.cmd.linear_mps > 0.0, !blocked) << blocked;
    EXPECT_LT(out.cmd.linear_mps, 0.0 + (blocked ? 0.0 : 1.0)) << blocked;
  }
}

TEST(KeepClearMoverPath, HeadingAlongTheLineItTurnsOutOnTheWay) {
  // Facing the walker along its line (head-on): it drives away from it (reverse) turning
  // towards the nearer edge, and is out before the walker arrives.
  mover_path::Walk w;
  w.robot.yaw_rad = std::numbers::pi;  // facing west, the walker coming east 3 m away
  w.robot.y_m = 0.1;
  const KeepClearOutput first = w.step({});
  ASSERT_EQ(first.state, KeepClearState::kLeavingPath);
  EXPECT_NE(first.cmd.angular_radps, 0.0);
  double min_gap = 1e9;
  for (int i = 0; i < 600; ++i) {
    w.step({});
    min_gap = std::min(min_gap, w.gap());
  }
  EXPECT_GT(min_gap, 0.0);
}

TEST(KeepClearMoverPath, ALostWalkerIsWatchedForTheMemoryOnBothSides) {
  // Tracked for a second, then lost (behind legs): still left for mover_memory_s, moved on.
  for (const double memory : {0.0, 2.0}) {
    KeepClearOptions o;
    o.mover_memory_s = memory;
    mover_path::Walk w(o);
    w.walker.x_m = -5.5;
    w.step({}, false);
    w.walker_seen = false;
    const KeepClearOutput out = w.step({}, false);
    EXPECT_EQ(out.state == KeepClearState::kLeavingPath, memory > 0.0) << memory;
    for (int i = 0; i < 210; ++i) w.step({}, false);
    EXPECT_NE(w.step({}, false).state, KeepClearState::kLeavingPath) << "forgotten";
  }
}

TEST(KeepClearMoverPath, AWalkerThatStopsOnItsLineIsWatchedBothWays) {
  // The robot stands on the line behind the walker: no conflict while it walks away; when it
  // stops (turning round at the end of its walk: its track lives, not moving) it may come
  // back, and the robot leaves.
  for (const bool stops : {false, true}) {
    mover_path::Walk w;
    w.walker = {-1.5, 0.0};
    w.walker_v = {-0.8, 0.0};
    w.step({}, false);
    w.walker_moving = !stops;
    if (stops) w.walker_v = {};
    const KeepClearOutput out = w.step({}, false);
    EXPECT_EQ(out.state == KeepClearState::kLeavingPath, stops) << stops;
  }
}

TEST(KeepClearMoverPath, BadOptionsAreRejected) {
  KeepClear kc;
  KeepClearOptions o;
  o.mover_path_horizon_s = 0.0;
  EXPECT_FALSE(kc.init(o).ok());
  o = {};
  o.leave_speed_mps = 0.0;
  EXPECT_FALSE(kc.init(o).ok());
  o = {};
  o.mover_memory_s = -1.0;
  EXPECT_FALSE(kc.init(o).ok());
  o = {};
  o.mover_path_margin_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(kc.init(o).ok());
  o = {};
  o.leave_mover_paths = false;
  o.leave_speed_mps = 0.0;  // not checked when off
  EXPECT_TRUE(kc.init(o).ok());
}

namespace mover_path {

/// A walker seen 0.8 m/s east along y = 0, `walker_x_m` west of a robot `robot_y_m` south of
/// its line driving north at 0.95 m/s; the base ramps at the safety supervisor's limits and the
/// walker is on the clearance map too. Runs 5 s asking for `request_mps`.
struct Crossing {
  double min_gap_m = 1e9;        // footprint to walker, edge to edge
  double min_inside_mps = 1e9;   // slowest speed while in the strip
  double max_y_m = -1e9;         // northmost while the walker is west of the robot
  bool out_north_first = false;  // north of the strip before the walker reaches x = 0
};
Crossing cross(double walker_x_m, double robot_y_m, double request_mps) {
  Walk w;
  w.walker_in_map = true;
  w.base_accel_mps2 = 0.5;
  w.base_decel_mps2 = 1.0;
  w.robot.y_m = robot_y_m;
  w.cur = {0.95, 0.0};
  w.walker.x_m = walker_x_m;
  Crossing c;
  for (int i = 0; i < 500; ++i) {
    w.step({request_mps, 0.0});
    c.min_gap_m = std::min(c.min_gap_m, w.gap());
    if (std::fabs(w.robot.y_m) < w.half()) {
      c.min_inside_mps = std::min(c.min_inside_mps, w.cur.linear_mps);
    }
    if (w.walker.x_m < 0.0) {
      c.max_y_m = std::max(c.max_y_m, w.robot.y_m);
      c.out_north_first |= w.robot.y_m > w.half();
    }
  }
  return c;
}

}  // namespace mover_path

TEST(KeepClearMoverPath, TooLateToStopShortItCrossesOnlyWhereThatIsPredictedContactFree) {
  // 0.18 m short of the strip at 0.95 m/s a stop ends 0.4 m inside it. The walker 1.7 m
  // away: driving on is predicted to pass it without contact, 0.15 m from the margin, and
  // keeps clearer than stopping there and backing out (which leaves 0.1 m); 1.5 m away,
  // driving on would touch it: the robot stops and backs out.
  const mover_path::Crossing far = mover_path::cross(-1.7, -0.9, 0.95);
  EXPECT_TRUE(far.out_north_first);
  EXPECT_GE(far.min_inside_mps, 0.95 - 1e-9) << "no braking in the walker's way";
  EXPECT_GT(far.min_gap_m, 0.12);
  const mover_path::Crossing near = mover_path::cross(-1.5, -0.9, 0.95);
  EXPECT_FALSE(near.out_north_first);
  EXPECT_LT(near.min_inside_mps, 0.0) << "backed out";
  EXPECT_GT(near.min_gap_m, 0.0);
}

TEST(KeepClearMoverPath, AStopAskedForUnderWayEndsOutsideAWalkersWay) {
  // The navigator stops the robot to replan (the band broke on the walker). 0.18 m short of
  // the strip the stop would end inside it: the robot drives on across it ahead of the walker
  // 2 m away (the way free); 0.88 m short, the stop ends outside it and is kept.
  const mover_path::Crossing late = mover_path::cross(-2.0, -0.9, 0.0);
  EXPECT_TRUE(late.out_north_first);
  EXPECT_GE(late.min_inside_mps, 0.95 - 1e-9);
  EXPECT_GT(late.min_gap_m, 0.3);
  const mover_path::Crossing early = mover_path::cross(-2.0, -1.6, 0.0);
  EXPECT_LT(early.max_y_m, -0.72) << "stopped short of the strip";
  EXPECT_GT(early.min_gap_m, 0.3);
  // The walker 4 m away: the stop ends in the strip, but the robot can leave it long before
  // the walker comes; stopping is no worse than driving on, so the stop is kept.
  const mover_path::Crossing far = mover_path::cross(-4.0, -0.9, 0.0);
  EXPECT_LT(far.min_inside_mps, 0.1) << "braked as asked";
  EXPECT_GT(far.min_gap_m, 0.15) << "out of the strip (its margin kept) before the walker came";
}

}  // namespace
}  // namespace incline::core
