// Unit tests of maps/slam2d on synthetic worlds (tests/maps/slam2d_test_world.h): scan points,
// the correlation grid, the scan matcher, the pose graph and SPA, and the Slam2D loop.

#include "maps/slam2d/slam2d.h"

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "maps/slam2d/correlation_grid.h"
#include "maps/slam2d/grid_builder.h"
#include "maps/slam2d/pose_graph.h"
#include "maps/slam2d/scan_matcher.h"
#include "maps/slam2d/scan_points.h"

#include "tests/maps/slam2d_test_world.h"

namespace incline::maps::slam2d {
namespace {

using core::Pose2D;
using testing::LaserModel;
using testing::TestWorld;

constexpr double kDeg = std::numbers::pi / 180.0;

double trans_err(const Pose2D& a, const Pose2D& b) {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}
double rot_err(const Pose2D& a, const Pose2D& b) {
  return std::abs(core::angle_diff(a.yaw_rad, b.yaw_rad));
}

ScanPoints points_of(const core::LaserScan& s, const ScanPointsOptions& o = {}) {
  ScanPoints p;
  EXPECT_EQ(extract_scan_points(s, o, p), ScanPointsStatus::kOk);
  return p;
}

// A local map made of scans of `world` taken at `poses`.
CorrelationGrid map_of(const TestWorld& world, const std::vector<Pose2D>& poses, int levels,
                       const CorrelationGridOptions& go = {}, const LaserModel& lm = {}) {
  std::vector<MapPoint> pts;
  unsigned seed = 100;
  for (const auto& p : poses) append_map_points(p, points_of(world.scan(p, lm, seed++)), pts);
  CorrelationGrid g(go);
  g.build(pts, levels);
  return g;
}

// ---------------------------------------------------------------- scan points

TEST(ScanPoints, WallNormalFacesSensor) {
  core::LaserScan s;
  s.angle_min_rad = -0.5f;
  s.angle_increment_rad = 0.01f;
  s.count = 101;
  for (int i = 0; i < s.count; ++i) {
    s.ranges_m[static_cast<std::size_t>(i)] =
        static_cast<float>(2.0 / std::cos(static_cast<double>(s.angle(i))));
  }
  const ScanPoints p = points_of(s);
  ASSERT_EQ(p.size(), 101);
  for (int i = 0; i < p.size(); ++i) {
    ASSERT_TRUE(p.has_normal[static_cast<std::size_t>(i)]);
    EXPECT_NEAR(p.normals[static_cast<std::size_t>(i)].x(), -1.0, 1e-6);
    EXPECT_NEAR(p.points[static_cast<std::size_t>(i)].x(), 2.0, 1e-5);
  }
}

// One beam at `angle_rad` with range `range_m`.
core::LaserScan one_beam(double angle_rad, double range_m) {
  core::LaserScan s;
  s.angle_min_rad = static_cast<float>(angle_rad);
  s.angle_increment_rad = 0.01f;
  s.count = 1;
  s.ranges_m[0] = static_cast<float>(range_m);
  return s;
}

// The laser pitched nose up by 4.76° (a 1:12 ramp), 0.30 m above the floor.
LaserTilt ramp_tilt(double height_m) {
  LaserTilt t;
  t.level_R_laser = Eigen::AngleAxisd(-4.76 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix();
  t.origin_height_m = height_m;
  return t;
}

TEST(ScanPoints, LevellingProjectsAPitchedBeamOntoTheFloorPlane) {
  ScanPoints p;
  // Forward beam 5 m: it spans 5·cos(4.76°) horizontally, not 5 m.
  ASSERT_EQ(extract_scan_points(one_beam(0.0, 5.0), {}, p, ramp_tilt(0.0)), ScanPointsStatus::kOk);
  ASSERT_EQ(p.size(), 1);
  EXPECT_NEAR(p.points[0].x(), 5.0 * std::cos(4.76 * kDeg), 1e-6);
  EXPECT_NEAR(p.points[0].y(), 0.0, 1e-9);
  // A level scan (the default tilt) is unchanged.
  ASSERT_EQ(extract_scan_points(one_beam(0.0, 5.0), {}, p), ScanPointsStatus::kOk);
  EXPECT_NEAR(p.points[0].x(), 5.0, 1e-6);
  // Height unknown (0): levelled, nothing dropped, even a beam that droops far.
  ASSERT_EQ(extract_scan_points(one_beam(std::numbers::pi, 20.0), {}, p, ramp_tilt(0.0)),
            ScanPointsStatus::kOk);
  EXPECT_EQ(p.size(), 1);
  EXPECT_EQ(p.floor_hits, 0);
}

TEST(ScanPoints, DroopingBeamIsAFloorHitBothSidesOfTheMinimumHeight) {
  // Backward beam of a nose-up laser 0.30 m high: its return is 0.10 m above the floor at
  // r = 0.20 / sin(4.76°) ≈ 2.41 m; lower (longer) returns are the floor, not a wall.
  const double threshold_m = (0.30 - 0.10) / std::sin(4.76 * kDeg);
  ScanPointsOptions o;
  o.min_hit_height_m = 0.10;
  for (const double r : {threshold_m - 0.05, threshold_m + 0.05}) {
    ScanPoints p;
    ASSERT_EQ(extract_scan_points(one_beam(std::numbers::pi, r), o, p, ramp_tilt(0.30)),
              ScanPointsStatus::kOk);
    const bool floor = r > threshold_m;
    EXPECT_EQ(p.size(), floor ? 0 : 1) << r;
    EXPECT_EQ(p.floor_hits, floor ? 1 : 0) << r;
  }
  // Forward beams of the same laser rise: never floor hits, however far.
  ScanPoints p;
  ASSERT_EQ(extract_scan_points(one_beam(0.0, 25.0), o, p, ramp_tilt(0.30)), ScanPointsStatus::kOk);
  EXPECT_EQ(p.size(), 1);
}

TEST(ScanPoints, LevelScanShortensPitchedReturnsAndInvalidatesFloorHits) {
  const double threshold_m = (0.30 - 0.10) / std::sin(4.76 * kDeg);
  core::LaserScan s;
  s.angle_min_rad = 0.0f;
  s.angle_increment_rad = static_cast<float>(std::numbers::pi);  // forward, backward
  s.count = 2;
  for (const double back_m : {threshold_m - 0.05, threshold_m + 0.05}) {
    s.ranges_m[0] = 5.0f;
    s.ranges_m[1] = static_cast<float>(back_m);
    const int floor = level_scan(s, {}, ramp_tilt(0.30));
    const bool is_floor = back_m > threshold_m;
    EXPECT_EQ(floor, is_floor ? 1 : 0) << back_m;
    EXPECT_NEAR(s.ranges_m[0], 5.0 * std::cos(4.76 * kDeg), 1e-5);
    EXPECT_EQ(std::isnan(s.ranges_m[1]), is_floor) << back_m;
  }
  // Level and height unknown: ranges unchanged.
  s.ranges_m[0] = 5.0f;
  s.ranges_m[1] = 20.0f;
  EXPECT_EQ(level_scan(s, {}, LaserTilt{}), 0);
  EXPECT_FLOAT_EQ(s.ranges_m[0], 5.0f);
  EXPECT_FLOAT_EQ(s.ranges_m[1], 20.0f);
}

TEST(ScanPoints, DropsInvalidAndOutOfRangeReadings) {
  core::LaserScan s;
  s.angle_min_rad = 0.0f;
  s.angle_increment_rad = 0.01f;
  s.range_min_m = 0.1f;
  s.range_max_m = 10.0f;
  s.count = 6;
  s.ranges_m[0] = 1.0f;
  s.ranges_m[1] = core::LaserScan::kInvalid;
  s.ranges_m[2] = 0.05f;  // below the sensor minimum
  s.ranges_m[3] = 12.0f;  // beyond the sensor maximum
  s.ranges_m[4] = 8.0f;   // beyond the options' maximum below
  s.ranges_m[5] = 2.0f;
  ScanPointsOptions o;
  o.max_range_m = 7.5;
  const ScanPoints p = points_of(s, o);
  ASSERT_EQ(p.size(), 2);
  EXPECT_NEAR(p.points[0].norm(), 1.0, 1e-6);
  EXPECT_NEAR(p.points[1].norm(), 2.0, 1e-6);
  EXPECT_NEAR(p.max_point_range_m, 2.0, 1e-6);
}

TEST(ScanPoints, RejectsBadGeometry) {
  core::LaserScan s;
  ScanPoints p;
  s.count = core::LaserScan::kMaxBeams + 1;
  EXPECT_EQ(extract_scan_points(s, {}, p), ScanPointsStatus::kTooManyBeams);
  s.count = 3;
  s.angle_increment_rad = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(extract_scan_points(s, {}, p), ScanPointsStatus::kBadGeometry);
}

TEST(ScanPoints, DenseScansAreThinnedSparseOnesAreNot) {
  // A wall 2 m ahead seen by 1081 beams over 90°: ~2.6 mm between neighbours at the centre.
  TestWorld w;
  w.add_segment(2.0, -5.0, 2.0, 5.0);
  LaserModel lm;
  lm.beams = 1081;
  lm.fov_rad = std::numbers::pi / 2;
  const core::LaserScan dense = w.scan({0, 0, 0}, lm);
  ScanPointsOptions o;
  o.min_point_spacing_m = 0.05;
  o.thin_above_points = 500;
  const ScanPoints p = points_of(dense, o);
  ASSERT_GT(p.size(), 50);
  ASSERT_LT(p.size(), 100);  // the wall is 4 m long: about 80 points at 5 cm
  for (int i = 1; i < p.size(); ++i) {
    EXPECT_GE(
        (p.points[static_cast<std::size_t>(i)] - p.points[static_cast<std::size_t>(i - 1)]).norm(),
        0.05 - 1e-9);
    EXPECT_TRUE(p.has_normal[static_cast<std::size_t>(i)]);  // fitted before thinning
  }
  // Below the point count the scan is kept whole.
  o.thin_above_points = 2000;
  EXPECT_EQ(points_of(dense, o).size(), 1081);
}

TEST(ScanPoints, CornerPointHasNoNormalLineOneDoes) {
  // Two walls meeting at a right angle at (2, 2), seen from the origin.
  TestWorld w;
  w.add_segment(2.0, -3.0, 2.0, 2.0);
  w.add_segment(2.0, 2.0, -3.0, 2.0);
  LaserModel lm;
  lm.beams = 91;
  lm.fov_rad = std::numbers::pi / 2;
  const ScanPoints p = points_of(w.scan({0, 0, std::numbers::pi / 4}, lm));
  // The beam at 45° hits the corner; the one at 0° the middle of a wall.
  const auto mid = static_cast<std::size_t>(p.size() / 2);
  EXPECT_FALSE(p.has_normal[mid]);
  EXPECT_TRUE(p.has_normal[0]);
  EXPECT_TRUE(p.has_normal[static_cast<std::size_t>(p.size() - 1)]);
}

// ---------------------------------------------------------------- correlation grid

TEST(CorrelationGrid, KernelIsGaussianOfExactDistance) {
  CorrelationGridOptions o;
  o.resolution_m = 0.05;
  o.kernel_sigma_m = 0.05;
  o.kernel_radius_m = 0.15;
  CorrelationGrid g(o);
  std::vector<MapPoint> pts(1);
  pts[0].point = {1.013, 2.004};
  g.build(pts, 1);
  for (int dx = -4; dx <= 4; ++dx) {
    const int cx = g.cell_x(1.013) + dx;
    const int cy = g.cell_y(2.004);
    const double wx = g.origin().x() + (cx + 0.5) * 0.05;
    const double wy = g.origin().y() + (cy + 0.5) * 0.05;
    const double d = std::hypot(wx - 1.013, wy - 2.004);
    const double expect = d <= 0.15 ? 255.0 * std::exp(-d * d / (2 * 0.05 * 0.05)) : 0.0;
    EXPECT_NEAR(g.value(0, cx, cy), expect, 2.0) << "dx " << dx;
    EXPECT_EQ(g.nearest_point(cx, cy), d <= 0.15 ? 0 : -1);
  }
  EXPECT_EQ(g.value(0, -1, 0), 0);  // outside reads 0
  EXPECT_EQ(g.nearest_point(g.width(), 0), -1);
}

TEST(CorrelationGrid, LevelsAreExactMaxPoolsAndNearestIsNearest) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 3.0);
  std::vector<MapPoint> pts(60);
  for (auto& p : pts) p.point = {u(rng), u(rng)};
  CorrelationGrid g;
  g.build(pts, 5);
  ASSERT_EQ(g.levels(), 5);
  for (int h = 1; h < 5; ++h) {
    // Also from outside the grid: windows that start off it and reach into it.
    for (int y = -20; y < g.height(); y += 3) {
      for (int x = -20; x < g.width(); x += 3) {
        int best = 0;
        for (int dy = 0; dy < (1 << h); ++dy) {
          for (int dx = 0; dx < (1 << h); ++dx)
            best = std::max<int>(best, g.value(0, x + dx, y + dy));
        }
        ASSERT_EQ(g.value(h, x, y), best) << "level " << h << " at " << x << "," << y;
      }
    }
  }
  // Nearest map point of a cell, among those within the kernel radius.
  for (int y = 0; y < g.height(); y += 5) {
    for (int x = 0; x < g.width(); x += 5) {
      const Eigen::Vector2d c = g.origin() + 0.05 * Eigen::Vector2d(x + 0.5, y + 0.5);
      int want = -1;
      double bd = 0.15 * 0.15;
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const double d2 = (pts[i].point - c).squaredNorm();
        if (d2 <= bd) {
          bd = d2;
          want = static_cast<int>(i);
        }
      }
      ASSERT_EQ(g.nearest_point(x, y), want);
    }
  }
}

TEST(CorrelationGrid, RegionLimitsTheGrid) {
  std::vector<MapPoint> pts(2);
  pts[0].point = {0.0, 0.0};
  pts[1].point = {20.0, 20.0};
  CorrelationGrid g;
  g.build(pts, {-1.0, -1.0}, {1.0, 1.0}, 1);
  EXPECT_LE(g.width(), 41);
  EXPECT_LE(g.height(), 41);
  const int cx = g.cell_x(0.0);
  const int cy = g.cell_y(0.0);
  EXPECT_EQ(g.nearest_point(cx, cy), 0);
  EXPECT_GT(g.value(0, cx, cy), 150);  // the cell centre is within 3.6 cm of the point
  EXPECT_EQ(g.nearest_point(g.cell_x(2.0), g.cell_y(2.0)), -1);  // outside the region
}

// ---------------------------------------------------------------- scan matcher

class MatcherTest : public ::testing::Test {
 protected:
  TestWorld world_ = testing::room_world();
  Pose2D map_pose_{6.0, 4.0, 0.3};
};

TEST_F(MatcherTest, RecoversKnownOffsetPrecisely) {
  ScanMatcherOptions o;
  o.linear_window_m = 0.5;
  o.angular_window_rad = 0.3;
  ScanMatcher m(o);
  const CorrelationGrid g = map_of(world_, {map_pose_}, m.levels_needed(0.05));
  const Pose2D truth{6.4, 4.3, 0.45};
  LaserModel lm;
  lm.range_noise_m = 0.01;
  const ScanPoints scan = points_of(world_.scan(truth, lm, 3));
  const Pose2D prior = core::compose(truth, {0.25, -0.2, 10 * kDeg});
  const MatchResult r = m.match(scan, prior, g);
  ASSERT_EQ(r.status, MatchStatus::kOk) << to_string(r.status);
  EXPECT_LT(trans_err(r.pose, truth), 0.01);
  EXPECT_LT(rot_err(r.pose, truth), 0.2 * kDeg);
  EXPECT_TRUE(r.refined);
  EXPECT_GT(r.score, 0.7);
  EXPECT_GT(r.inlier_fraction, 0.8);
  // A well-structured room: the covariance is small and positive definite.
  EXPECT_GT(r.covariance.determinant(), 0.0);
  EXPECT_LT(std::sqrt(r.covariance(0, 0)), 0.03);
  EXPECT_LT(std::sqrt(r.covariance(2, 2)), 1.0 * kDeg);
}

TEST_F(MatcherTest, BranchAndBoundFindsTheExhaustiveOptimum) {
  ScanMatcherOptions fast;
  fast.linear_window_m = 0.4;
  fast.angular_window_rad = 0.2;
  fast.refine = false;
  fast.min_score = 0.0;
  ScanMatcherOptions slow = fast;
  slow.exhaustive_search = true;
  ScanMatcher mf(fast);
  ScanMatcher ms(slow);
  const CorrelationGrid g = map_of(world_, {map_pose_}, mf.levels_needed(0.05));
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 8; ++trial) {
    const Pose2D truth{6.0 + u(rng), 4.0 + u(rng), 0.3 + 0.3 * u(rng)};
    const ScanPoints scan = points_of(world_.scan(truth, {}, 20u + static_cast<unsigned>(trial)));
    const Pose2D prior = core::compose(truth, {0.3 * u(rng), 0.3 * u(rng), 0.15 * u(rng)});
    const MatchResult a = mf.match(scan, prior, g);
    const MatchResult b = ms.match(scan, prior, g);
    EXPECT_FLOAT_EQ(static_cast<float>(a.lattice_score), static_cast<float>(b.lattice_score));
    EXPECT_NEAR(a.pose.x_m, b.pose.x_m, 1e-9);
    EXPECT_NEAR(a.pose.y_m, b.pose.y_m, 1e-9);
    EXPECT_NEAR(a.pose.yaw_rad, b.pose.yaw_rad, 1e-9);
    EXPECT_LT(a.lattice_evaluations * 5, b.lattice_evaluations);  // and it is much cheaper
  }
}

TEST_F(MatcherTest, OffsetInsideTheWindowIsFoundOutsideItIsNot) {
  ScanMatcherOptions o;
  o.linear_window_m = 0.4;
  o.angular_window_rad = 0.1;
  o.prior_linear_weight_per_m2 = 0.0;
  o.prior_angular_weight_per_rad2 = 0.0;
  ScanMatcher m(o);
  const CorrelationGrid g = map_of(world_, {map_pose_}, m.levels_needed(0.05));
  const Pose2D truth{6.2, 4.1, 0.3};
  const ScanPoints scan = points_of(world_.scan(truth, {}, 5));
  // 0.35 m off along x: inside the ±0.4 m window.
  const MatchResult in = m.match(scan, core::compose(truth, {0.35, 0.0, 0.0}), g);
  EXPECT_EQ(in.status, MatchStatus::kOk);
  EXPECT_LT(trans_err(in.pose, truth), 0.01);
  // 0.6 m off: the true pose is not in the window, the result cannot be it.
  const MatchResult out = m.match(scan, core::compose(truth, {0.6, 0.0, 0.0}), g);
  EXPECT_GT(trans_err(out.pose, truth), 0.1);
  // Same for the angle: 0.08 rad inside ±0.1, 0.2 rad outside.
  const MatchResult ain = m.match(scan, core::compose(truth, {0.0, 0.0, 0.08}), g);
  EXPECT_LT(rot_err(ain.pose, truth), 0.2 * kDeg);
  const MatchResult aout = m.match(scan, core::compose(truth, {0.0, 0.0, 0.2}), g);
  EXPECT_GT(rot_err(aout.pose, truth), 2.0 * kDeg);
}

TEST_F(MatcherTest, MinScoreGateBothSides) {
  ScanMatcherOptions o;
  ScanMatcher probe(o);
  const CorrelationGrid g = map_of(world_, {map_pose_}, probe.levels_needed(0.05));
  // A scan from a place the map saw only partly: a middling score.
  const Pose2D truth{9.0, 5.0, 2.0};
  const ScanPoints scan = points_of(world_.scan(truth, {}, 9));
  const double s = probe.match(scan, truth, g).score;
  ASSERT_GT(s, 0.2);
  o.min_score = s - 0.02;
  EXPECT_EQ(ScanMatcher(o).match(scan, truth, g).status, MatchStatus::kOk);
  o.min_score = s + 0.02;
  EXPECT_EQ(ScanMatcher(o).match(scan, truth, g).status, MatchStatus::kBelowMinScore);
}

TEST_F(MatcherTest, TooFewPointsAndEmptyMap) {
  ScanMatcher m;
  ScanPoints few;
  few.points.assign(5, Eigen::Vector2d(1.0, 0.0));
  few.normals.assign(5, Eigen::Vector2d::Zero());
  few.has_normal.assign(5, 0);
  const CorrelationGrid g = map_of(world_, {map_pose_}, 4);
  EXPECT_EQ(m.match(few, map_pose_, g).status, MatchStatus::kTooFewPoints);
  const CorrelationGrid empty;
  const ScanPoints scan = points_of(world_.scan(map_pose_));
  EXPECT_EQ(m.match(scan, map_pose_, empty).status, MatchStatus::kEmptyMap);
}

TEST(ScanMatcher, CorridorIsUncertainAlongItsAxisAndStaysAtThePrior) {
  const TestWorld w = testing::corridor_world();
  ScanMatcherOptions o;
  o.linear_window_m = 0.5;
  ScanMatcher m(o);
  LaserModel lm;
  lm.max_range_m = 8.0;  // the ends of the corridor are out of reach
  const CorrelationGrid g = map_of(w, {{0.0, 0.0, 0.0}}, m.levels_needed(0.05), {}, lm);
  const Pose2D truth{0.3, 0.2, 0.05};
  const ScanPoints scan = points_of(w.scan(truth, lm, 4));
  const Pose2D prior{0.1, 0.1, 0.0};
  const MatchResult r = m.match(scan, prior, g);
  ASSERT_EQ(r.status, MatchStatus::kOk);
  EXPECT_NEAR(r.pose.y_m, truth.y_m, 0.01);           // across: observed
  EXPECT_NEAR(r.pose.yaw_rad, truth.yaw_rad, 0.005);  // heading: observed
  EXPECT_NEAR(r.pose.x_m, prior.x_m, 0.05);           // along: the prior's
  EXPECT_GT(r.covariance(0, 0), 100.0 * r.covariance(1, 1));
}

TEST(ScanMatcher, RepeatedStructureIsAmbiguousUniqueIsNot) {
  const TestWorld w = testing::periodic_world();
  ScanMatcherOptions o;
  o.linear_window_m = 1.3;  // more than one period of the alcoves
  o.angular_window_rad = 0.05;
  o.prior_linear_weight_per_m2 = 0.0;
  o.prior_angular_weight_per_rad2 = 0.0;
  o.ambiguity_ratio = 0.9;
  LaserModel lm;
  lm.max_range_m = 4.0;
  ScanMatcher m(o);
  // The map covers more than the scan does, so a scan shifted by one period still lies on it.
  const CorrelationGrid g = map_of(w, {{-4.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {4.0, 0.0, 0.0}},
                                   m.levels_needed(0.05), {}, lm);
  const Pose2D truth{0.2, 0.0, 0.0};
  const ScanPoints scan = points_of(w.scan(truth, lm, 2));
  const MatchResult r = m.match(scan, truth, g);
  EXPECT_EQ(r.status, MatchStatus::kAmbiguous);
  EXPECT_GT(r.runner_up_score, 0.9 * r.lattice_score);
  // In the room the best pose is unique.
  const TestWorld room = testing::room_world();
  const CorrelationGrid rg = map_of(room, {{6.0, 4.0, 0.0}}, m.levels_needed(0.05));
  const Pose2D rt{6.3, 4.2, 0.0};
  const MatchResult u = m.match(points_of(room.scan(rt)), rt, rg);
  EXPECT_EQ(u.status, MatchStatus::kOk);
  EXPECT_EQ(u.runner_up_score, 0.0);
}

// ---------------------------------------------------------------- pose graph and SPA

Eigen::Matrix3d info_of(double lin_std, double ang_std) {
  Eigen::Matrix3d i = Eigen::Matrix3d::Zero();
  i(0, 0) = i(1, 1) = 1.0 / (lin_std * lin_std);
  i(2, 2) = 1.0 / (ang_std * ang_std);
  return i;
}

TEST(PoseGraph, JacobiansMatchNumericalDerivatives) {
  PoseGraph g;
  g.add_node({0.3, -0.2, 0.4});
  g.add_node({1.5, 0.7, -1.1});
  PoseGraphEdge e;
  e.from = 0;
  e.to = 1;
  e.measurement = {1.0, 0.4, -1.3};
  g.add_edge(e);
  Eigen::Vector3d err;
  Eigen::Matrix3d a;
  Eigen::Matrix3d b;
  g.jacobians(g.edge(0), err, a, b);
  const double h = 1e-6;
  for (int node = 0; node < 2; ++node) {
    for (int k = 0; k < 3; ++k) {
      PoseGraph p = g;
      Pose2D x = p.pose(node);
      double* v[3] = {&x.x_m, &x.y_m, &x.yaw_rad};
      *v[k] += h;
      p.set_pose(node, x);
      const Eigen::Vector3d num = (p.edge_error(0) - err) / h;
      const Eigen::Vector3d ana = node == 0 ? a.col(k) : b.col(k);
      EXPECT_LT((num - ana).norm(), 1e-5) << "node " << node << " var " << k;
    }
  }
}

// A square loop of 4 m sides, 8 nodes per side, with biased odometry and one loop closure.
struct SquareLoop {
  PoseGraph graph;
  std::vector<Pose2D> truth;
};

SquareLoop square_loop(bool close) {
  SquareLoop s;
  Pose2D p;
  for (int side = 0; side < 4; ++side) {
    for (int k = 0; k < 8; ++k) {
      s.truth.push_back(p);
      p = core::compose(p, k == 7 ? Pose2D{0.5, 0.0, std::numbers::pi / 2} : Pose2D{0.5, 0.0, 0.0});
    }
  }
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 1.0);
  Pose2D est = s.truth[0];
  s.graph.add_node(est);
  for (std::size_t i = 1; i < s.truth.size(); ++i) {
    Pose2D z = core::between(s.truth[i - 1], s.truth[i]);
    z.x_m += 0.02 + 0.01 * n(rng);  // odometry over-reads and drifts
    z.yaw_rad += 0.02 + 0.01 * n(rng);
    est = core::compose(est, z);
    s.graph.add_node(est);
    PoseGraphEdge e;
    e.from = static_cast<int>(i) - 1;
    e.to = static_cast<int>(i);
    e.measurement = z;
    e.information = info_of(0.03, 0.03);
    s.graph.add_edge(e);
  }
  if (close) {
    PoseGraphEdge lc;
    lc.from = 0;
    lc.to = static_cast<int>(s.truth.size()) - 1;
    lc.measurement = core::between(s.truth.front(), s.truth.back());
    lc.information = info_of(0.01, 0.005);
    lc.kind = EdgeKind::kLoopClosure;
    s.graph.add_edge(lc);
  }
  return s;
}

double max_error(const PoseGraph& g, const std::vector<Pose2D>& truth) {
  double m = 0.0;
  for (int i = 0; i < g.node_count(); ++i)
    m = std::max(m, trans_err(g.pose(i), truth[static_cast<std::size_t>(i)]));
  return m;
}

TEST(Spa, LoopClosureCorrectsDriftAndKeepsTheFirstNodeFixed) {
  SquareLoop s = square_loop(true);
  const double before = max_error(s.graph, s.truth);
  const Pose2D first = s.graph.pose(0);
  const SpaResult r = s.graph.optimize();
  EXPECT_EQ(r.status, SpaStatus::kConverged) << to_string(r.status);
  EXPECT_LT(r.final_cost, 0.01 * r.initial_cost);
  EXPECT_EQ(s.graph.pose(0), first);
  const double after = max_error(s.graph, s.truth);
  EXPECT_GT(before, 0.5);
  EXPECT_LT(after, 0.25 * before);
  EXPECT_LT(s.graph.edge_chi2(s.graph.edge_count() - 1), 1.0);
}

TEST(Spa, HuberKernelLimitsAWrongClosure) {
  auto run = [&](double huber) {
    SquareLoop s = square_loop(true);
    PoseGraphEdge bad;
    bad.from = 4;
    bad.to = 20;  // across the square: truly ~4 m apart, claimed to coincide
    bad.measurement = {0.0, 0.0, 0.0};
    bad.information = info_of(0.01, 0.005);
    bad.kind = EdgeKind::kLoopClosure;
    s.graph.add_edge(bad);
    SpaOptions o;
    o.loop_huber_sigma = huber;
    o.max_iterations = 100;
    s.graph.optimize(o);
    return max_error(s.graph, s.truth);
  };
  const double plain = run(0.0);
  const double robust = run(3.0);
  EXPECT_GT(plain, 1.0);           // least squares folds the square
  EXPECT_LT(robust, 0.5 * plain);  // the kernel bounds the wrong edge's pull
}

TEST(Spa, DisconnectedGraphFailsCleanly) {
  PoseGraph g;
  g.add_node({});
  g.add_node({1, 0, 0});
  g.add_node({2, 0, 0});
  PoseGraphEdge e;
  e.from = 0;
  e.to = 1;
  e.measurement = {1, 0, 0};
  g.add_edge(e);  // node 2 has no edge
  const Pose2D before = g.pose(2);
  const SpaResult r = g.optimize();
  EXPECT_EQ(r.status, SpaStatus::kDisconnected);
  EXPECT_EQ(g.pose(2), before);
  EXPECT_FALSE(g.connected());
  PoseGraphMarginals m;
  EXPECT_FALSE(m.compute(g));
  EXPECT_THROW(g.add_edge({0, 7, {}, Eigen::Matrix3d::Identity(), EdgeKind::kOdometry, true}),
               std::out_of_range);
}

TEST(Marginals, ChainUncertaintyGrowsAndGatesCandidates) {
  // A straight chain of 10 edges along x with σ = 0.1 m: the last node's x variance is 10σ².
  PoseGraph g;
  g.add_node({});
  for (int i = 1; i <= 10; ++i) {
    g.add_node({static_cast<double>(i), 0.0, 0.0});
    PoseGraphEdge e;
    e.from = i - 1;
    e.to = i;
    e.measurement = {1.0, 0.0, 0.0};
    e.information = info_of(0.1, 0.01);
    g.add_edge(e);
  }
  PoseGraphMarginals m;
  ASSERT_TRUE(m.compute(g));
  PoseGraphEdge probe;
  probe.from = 0;
  probe.to = 10;
  probe.measurement = {10.0, 0.0, 0.0};
  const Eigen::Matrix3d s = m.edge_covariance(probe);
  EXPECT_NEAR(s(0, 0), 10 * 0.01, 1e-6);
  // Candidate closures with a tight covariance: 0.3 m off is ~1σ of the chain, 2 m is ~6σ.
  PoseGraphEdge near = probe;
  near.measurement = {10.3, 0.0, 0.0};
  near.information = info_of(0.01, 0.001);
  PoseGraphEdge far = probe;
  far.measurement = {12.0, 0.0, 0.0};
  far.information = near.information;
  const double chi_near = m.innovation_chi2(near);
  const double chi_far = m.innovation_chi2(far);
  EXPECT_NEAR(chi_near, 0.09 / (0.1 + 1e-4), 1e-3);
  EXPECT_GT(chi_far, 30.0);
}

// ---------------------------------------------------------------- Slam2D

Slam2DOptions quiet_options() {
  Slam2DOptions o;
  o.points.max_range_m = 20.0;
  return o;
}

TEST(Slam2D, NodeCreationDistanceThresholdBothSides) {
  const TestWorld w = testing::room_world();
  for (const double step : {0.19, 0.21}) {
    Slam2D slam(quiet_options());
    const Pose2D start{4.0, 4.0, 0.1};
    slam.add_scan(w.scan(start), start);
    const Pose2D next = core::compose(start, {step, 0.0, 0.0});
    const ScanUpdate up = slam.add_scan(w.scan(next, {}, 2), next);
    EXPECT_EQ(up.status, step < 0.2 ? ScanStatus::kTracked : ScanStatus::kNodeAdded)
        << "step " << step;
    EXPECT_EQ(slam.node_count(), step < 0.2 ? 1 : 2);
    EXPECT_LT(trans_err(up.pose, next), 0.01);
  }
}

TEST(Slam2D, NodeCreationRotationThresholdBothSides) {
  const TestWorld w = testing::room_world();
  for (const double deg : {9.0, 11.0}) {
    Slam2D slam(quiet_options());
    const Pose2D start{4.0, 4.0, 0.1};
    slam.add_scan(w.scan(start), start);
    const Pose2D next = core::compose(start, {0.0, 0.0, deg * kDeg});
    const ScanUpdate up = slam.add_scan(w.scan(next, {}, 2), next);
    EXPECT_EQ(up.node >= 0, deg > 10.0) << deg << " deg";
    EXPECT_LT(rot_err(up.pose, next), 0.2 * kDeg);
  }
}

TEST(Slam2D, NonFiniteTiltIsBadOdometry) {
  const TestWorld w = testing::room_world();
  Slam2D slam(quiet_options());
  const Pose2D start{4.0, 4.0, 0.1};
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(slam.add_scan(w.scan(start), start, {nan, 0.0}).status, ScanStatus::kBadOdometry);
  EXPECT_EQ(slam.add_scan(w.scan(start), start, {0.0, nan}).status, ScanStatus::kBadOdometry);
  EXPECT_EQ(slam.scan_count(), 0);
  EXPECT_EQ(slam.add_scan(w.scan(start), start, {0.0, 0.0}).status, ScanStatus::kNodeAdded);
}

TEST(Slam2D, TiltDropsTheBeamsThatDroopWithTheLaserMountedEitherWay) {
  // A scan of long forward beams (±0.5 rad) with the base pitched nose up (climbing): they
  // rise when the laser looks forward and droop to the floor when it is mounted backwards.
  core::LaserScan s;
  s.angle_min_rad = -0.5f;
  s.angle_increment_rad = 0.01f;
  s.count = 101;
  for (int i = 0; i < s.count; ++i) s.ranges_m[static_cast<std::size_t>(i)] = 8.0f;
  const BaseTilt climbing{0.0, -4.76 * kDeg};
  for (const double mount_yaw : {0.0, std::numbers::pi}) {
    Slam2DOptions o = quiet_options();
    o.laser_in_base = {0.15, 0.0, mount_yaw};
    o.laser_height_m = 0.30;
    Slam2D slam(o);
    (void)slam.add_scan(s, {}, climbing);
    EXPECT_EQ(slam.statistics().floor_hits, mount_yaw == 0.0 ? 0 : 101) << mount_yaw;
    // Level: nothing is dropped either way.
    Slam2D level(o);
    (void)level.add_scan(s, {}, BaseTilt{});
    EXPECT_EQ(level.statistics().floor_hits, 0);
  }
}

TEST(Slam2D, ThresholdsAreOptions) {
  const TestWorld w = testing::room_world();
  Slam2DOptions o = quiet_options();
  o.node_min_travel_m = 0.5;
  Slam2D slam(o);
  const Pose2D start{4.0, 4.0, 0.1};
  slam.add_scan(w.scan(start), start);
  const Pose2D next = core::compose(start, {0.3, 0.0, 0.0});
  EXPECT_EQ(slam.add_scan(w.scan(next), next).status, ScanStatus::kTracked);
}

// Drives the ring corridor once and a bit more, with odometry that over-reads distance and
// drifts in heading; returns the SLAM and the true laser pose of every scan.
struct RingRun {
  std::vector<Pose2D> truth;
  std::vector<ScanUpdate> updates;
};

RingRun drive_ring(Slam2D& slam, unsigned seed) {
  const TestWorld w = testing::ring_world();
  RingRun run;
  // Waypoints along the corridor centre line (1 m from the outer wall), counter-clockwise,
  // past the start again to close the loop.
  const std::vector<Eigen::Vector2d> wp = {{3, 1},  {17, 1}, {19, 2}, {19, 12}, {17, 13},
                                           {3, 13}, {1, 12}, {1, 2},  {3, 1},   {8, 1}};
  std::vector<Pose2D> path;
  for (std::size_t k = 0; k + 1 < wp.size(); ++k) {
    const Eigen::Vector2d d = wp[k + 1] - wp[k];
    const double yaw = std::atan2(d.y(), d.x());
    const int steps = static_cast<int>(std::ceil(d.norm() / 0.3));
    for (int i = 0; i < steps; ++i) {
      const Eigen::Vector2d p = wp[k] + d * (static_cast<double>(i) / steps);
      path.push_back({p.x(), p.y(), yaw});
    }
  }
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  Pose2D odom = path[0];
  LaserModel lm;
  lm.range_noise_m = 0.01;
  for (std::size_t i = 0; i < path.size(); ++i) {
    if (i > 0) {
      Pose2D d = core::between(path[i - 1], path[i]);
      d.x_m *= 1.03;  // wheel radius error
      d.yaw_rad += 0.004 + 0.003 * n(rng);
      d.y_m += 0.005 * n(rng);
      odom = core::compose(odom, d);
    }
    run.truth.push_back(path[i]);
    run.updates.push_back(slam.add_scan(
        w.scan(path[i], lm, seed * 1000u + static_cast<unsigned>(i), static_cast<std::int64_t>(i)),
        odom));
  }
  return run;
}

// Largest error of any scan's pose relative to the first (the map frame starts at scan 0).
double worst_error(const Slam2D& slam, const RingRun& run, int& at) {
  double worst = 0.0;
  for (int i = 0; i < slam.scan_count(); ++i) {
    const Pose2D rel_est = core::between(slam.scan_pose(0), slam.scan_pose(i));
    const Pose2D rel_true = core::between(run.truth[0], run.truth[static_cast<std::size_t>(i)]);
    const double e = trans_err(rel_est, rel_true);
    if (e > worst) {
      worst = e;
      at = i;
    }
  }
  return worst;
}

TEST(Slam2D, ClosesTheRingAndCorrectsTheDrift) {
  // The corridors are long and nearly featureless: along them the odometry (3 % over-read)
  // decides, so the map drifts by decimetres until the loop closes.
  Slam2DOptions no_loops = quiet_options();
  no_loops.loop_closure = false;
  Slam2D open_loop(no_loops);
  const RingRun run_open = drive_ring(open_loop, 5);
  Slam2D slam(quiet_options());
  const RingRun run = drive_ring(slam, 5);
  ASSERT_EQ(slam.scan_count(), static_cast<int>(run.truth.size()));
  EXPECT_GT(slam.statistics().loops_accepted, 0);
  EXPECT_GT(slam.graph_version(), 0u);
  int at_open = 0;
  int at = 0;
  const double open_worst = worst_error(open_loop, run_open, at_open);
  const double closed_worst = worst_error(slam, run, at);
  EXPECT_GT(open_worst, 0.3);
  EXPECT_LT(closed_worst, 0.5 * open_worst) << "worst at scan " << at;
  // Where the loop closed (the end of the run), the error is gone.
  const int last = slam.scan_count() - 1;
  const Pose2D end_est = core::between(slam.scan_pose(0), slam.scan_pose(last));
  const Pose2D end_true = core::between(run.truth[0], run.truth.back());
  EXPECT_LT(trans_err(end_est, end_true), 0.05);
  const Pose2D open_end = core::between(open_loop.scan_pose(0), open_loop.scan_pose(last));
  EXPECT_GT(trans_err(open_end, end_true), 0.3);
}

TEST(Slam2D, DeliberatelyWrongClosureDoesNotWreckTheMap) {
  Slam2D slam(quiet_options());
  drive_ring(slam, 6);
  const int n = slam.node_count();
  ASSERT_GT(n, 60);
  std::vector<Pose2D> before;
  for (int i = 0; i < n; ++i) before.push_back(slam.node(i).pose);
  const std::uint64_t version = slam.graph_version();
  // Claim that a node on the far side of the ring is 0.5 m from node 5, with high confidence.
  const int far = n / 2;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov(0, 0) = cov(1, 1) = 0.01 * 0.01;
  cov(2, 2) = 0.005 * 0.005;
  EXPECT_EQ(slam.add_loop_closure(5, far, {0.5, 0.0, 0.0}, cov),
            LoopDecision::kRejectedInconsistent);
  for (int i = 0; i < n; ++i) EXPECT_EQ(slam.node(i).pose, before[static_cast<std::size_t>(i)]);
  EXPECT_EQ(slam.graph_version(), version);

  // With the innovation gate off, the residual check catches it and restores the graph.
  Slam2DOptions o = quiet_options();
  o.loop_max_innovation_chi2 = 0.0;
  Slam2D open_gate(o);
  drive_ring(open_gate, 6);
  std::vector<Pose2D> kept;
  for (int i = 0; i < open_gate.node_count(); ++i) kept.push_back(open_gate.node(i).pose);
  EXPECT_EQ(open_gate.add_loop_closure(5, far, {0.5, 0.0, 0.0}, cov),
            LoopDecision::kRejectedResidual);
  double moved = 0.0;
  for (int i = 0; i < open_gate.node_count(); ++i) {
    moved = std::max(moved, trans_err(open_gate.node(i).pose, kept[static_cast<std::size_t>(i)]));
  }
  EXPECT_LT(moved, 0.01);

  // A correct closure through the same call is accepted.
  const Pose2D rel = core::between(slam.node(5).pose, slam.node(6).pose);
  EXPECT_EQ(slam.add_loop_closure(5, 6, rel, cov), LoopDecision::kAccepted);
  EXPECT_EQ(slam.add_loop_closure(5, 5, rel, cov), LoopDecision::kInvalid);
  EXPECT_EQ(slam.add_loop_closure(5, 6, rel, -cov), LoopDecision::kInvalid);
}

// A graph that drifted and is too sure of itself refuses each correct closure alone; a group
// of closures that agree with each other gets in together, and one that does not, does not.
struct GroupCase {
  std::unique_ptr<Slam2D> slam;
  RingRun run;
  std::vector<int> scan_of_node;
};

GroupCase drifted_ring(const Slam2DOptions& base) {
  Slam2DOptions o = base;
  o.loop_closure = false;  // the closures come from the test
  // Too confident a graph: the innovation gate alone refuses the true closures below.
  o.loop_max_innovation_chi2 = 1.0;
  GroupCase c;
  c.slam = std::make_unique<Slam2D>(o);
  c.run = drive_ring(*c.slam, 5);
  for (int i = 0; i < c.slam->node_count(); ++i)
    c.scan_of_node.push_back(c.slam->node(i).scan_index);
  return c;
}

// The true pose of node `to` in the frame of node `from`, shifted sideways by `offset_m`.
Pose2D true_relation(const GroupCase& c, int from, int to, double offset_m) {
  Pose2D r = core::between(
      c.run.truth[static_cast<std::size_t>(c.scan_of_node[static_cast<std::size_t>(from)])],
      c.run.truth[static_cast<std::size_t>(c.scan_of_node[static_cast<std::size_t>(to)])]);
  r.y_m += offset_m;
  return r;
}

Eigen::Matrix3d closure_cov() {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov(0, 0) = cov(1, 1) = 0.02 * 0.02;
  cov(2, 2) = 0.01 * 0.01;
  return cov;
}

// The node of the run's second half whose true position is nearest node `from`'s: the end of
// the run passes the start again.
int nearest_late_node(const GroupCase& c, int from) {
  const int n = c.slam->node_count();
  int best = n / 2;
  double best_d = 1e9;
  for (int j = n / 2; j < n; ++j) {
    const Pose2D r = true_relation(c, from, j, 0.0);
    if (std::hypot(r.x_m, r.y_m) < best_d) {
      best_d = std::hypot(r.x_m, r.y_m);
      best = j;
    }
  }
  return best;
}

// Three closures from nodes 2, 3, 4 to their true places at the end of the run; the last one
// moved `last_shift_m` further from what the drifted graph believes (so it stays refused alone).
std::vector<LoopDecision> add_three_closures(GroupCase& c, double last_shift_m) {
  std::vector<LoopDecision> d;
  for (int from = 2; from <= 4; ++from) {
    const int to = nearest_late_node(c, from);
    Pose2D rel = true_relation(c, from, to, 0.0);
    if (from == 4) {
      const Pose2D graph = core::between(c.slam->node(from).pose, c.slam->node(to).pose);
      const Eigen::Vector2d away(rel.x_m - graph.x_m, rel.y_m - graph.y_m);
      rel.x_m += last_shift_m * away.normalized().x();
      rel.y_m += last_shift_m * away.normalized().y();
    }
    d.push_back(c.slam->add_loop_closure(from, to, rel, closure_cov()));
  }
  return d;
}

TEST(Slam2D, ConsistentClosuresRefusedAloneAreAcceptedTogether) {
  for (const int min_size : {0, 3}) {
    Slam2DOptions o = quiet_options();
    o.loop_group_min_size = min_size;
    GroupCase c = drifted_ring(o);
    ASSERT_GT(c.slam->node_count(), 60);
    int at = 0;
    const double drift = worst_error(*c.slam, c.run, at);
    const std::vector<LoopDecision> d = add_three_closures(c, 0.0);
    EXPECT_EQ(d[0], LoopDecision::kRejectedInconsistent) << min_size;
    EXPECT_EQ(d[1], LoopDecision::kRejectedInconsistent) << min_size;
    EXPECT_EQ(d[2], min_size == 3 ? LoopDecision::kAccepted : LoopDecision::kRejectedInconsistent)
        << min_size;
    const auto& st = c.slam->statistics();
    EXPECT_EQ(st.loops_accepted_in_groups, min_size == 3 ? 3 : 0);
    EXPECT_EQ(st.loops_accepted, min_size == 3 ? 3 : 0);
    EXPECT_EQ(st.loops_rejected_inconsistent, min_size == 3 ? 0 : 3);
    const double after = worst_error(*c.slam, c.run, at);
    // Times between scans follow the optimised poses too (the octree's keyframes need them).
    const int last = c.slam->scan_count() - 1;
    ASSERT_TRUE(c.slam->laser_pose_at(c.slam->scan_stamp_ns(last)));
    EXPECT_EQ(*c.slam->laser_pose_at(c.slam->scan_stamp_ns(last)), c.slam->scan_pose(last));
    if (min_size == 3) {
      EXPECT_LT(after, 0.5 * drift) << "drift " << drift;
    } else {
      EXPECT_DOUBLE_EQ(after, drift);
    }
  }
}

TEST(Slam2D, ClosureGroupToleranceBothSides) {
  // The third closure is 8 cm or 12 cm off the other two (the cycle through the graph closes
  // within about a centimetre for true closures), against a tolerance of 10 cm.
  for (const double shift : {0.08, 0.12}) {
    GroupCase c = drifted_ring(quiet_options());
    ASSERT_DOUBLE_EQ(c.slam->options().loop_group_max_linear_m, 0.10);
    const std::vector<LoopDecision> d = add_three_closures(c, shift);
    EXPECT_EQ(d[2], shift < 0.1 ? LoopDecision::kAccepted : LoopDecision::kRejectedInconsistent)
        << shift;
    EXPECT_EQ(c.slam->statistics().loops_accepted_in_groups, shift < 0.1 ? 3 : 0) << shift;
  }
}

TEST(Slam2D, TrackedScansRideOnTheirNode) {
  const TestWorld w = testing::room_world();
  Slam2D slam(quiet_options());
  const Pose2D a{4.0, 4.0, 0.0};
  slam.add_scan(w.scan(a), a);
  const Pose2D b = core::compose(a, {0.1, 0.0, 0.0});
  const ScanUpdate up = slam.add_scan(w.scan(b, {}, 2, 5), b);
  ASSERT_EQ(up.status, ScanStatus::kTracked);
  EXPECT_EQ(slam.scan_stamp_ns(1), 5);
  const Pose2D rel = core::between(slam.scan_pose(0), slam.scan_pose(1));
  EXPECT_NEAR(rel.x_m, 0.1, 0.01);
  // The node list is what the 3D mapping pipeline reads.
  const auto nodes = slam.nodes();
  ASSERT_EQ(nodes.size(), 1u);
  EXPECT_EQ(nodes[0].scan_index, 0);
  EXPECT_EQ(nodes[0].pose, slam.scan_pose(0));
}

TEST(Slam2D, LaserOffsetOnTheBase) {
  // The laser sits 0.3 m ahead of the base; odometry is of the base.
  const TestWorld w = testing::room_world();
  Slam2DOptions o = quiet_options();
  o.laser_in_base = {0.3, 0.0, 0.0};
  Slam2D slam(o);
  const Pose2D base0{4.0, 4.0, 0.0};
  const Pose2D base1 = core::compose(base0, {0.0, 0.0, 30 * kDeg});  // turn on the spot
  slam.add_scan(w.scan(core::compose(base0, o.laser_in_base)), base0);
  const ScanUpdate up = slam.add_scan(w.scan(core::compose(base1, o.laser_in_base), {}, 2), base1);
  ASSERT_EQ(up.status, ScanStatus::kNodeAdded);
  EXPECT_LT(trans_err(up.pose, core::compose(base1, o.laser_in_base)), 0.01);
}

TEST(Slam2D, PoseAtTimeInterpolatesBetweenScansAndStopsAtTheEnds) {
  const TestWorld w = testing::room_world();
  Slam2DOptions o = quiet_options();
  o.laser_in_base = {0.3, 0.0, 0.0};
  Slam2D slam(o);
  EXPECT_FALSE(slam.laser_pose_at(0));
  const Pose2D base0{4.0, 4.0, 3.0};
  // 0.4 m ahead and a turn through ±π (3.0 → 3.2 rad): the heading must go the short way.
  const Pose2D base1 = core::compose(base0, {0.4, 0.0, 0.2});
  slam.add_scan(w.scan(core::compose(base0, o.laser_in_base), {}, 1, 1000), base0);
  slam.add_scan(w.scan(core::compose(base1, o.laser_in_base), {}, 2, 3000), base1);
  ASSERT_EQ(slam.scan_count(), 2);
  EXPECT_FALSE(slam.laser_pose_at(999));
  EXPECT_FALSE(slam.laser_pose_at(3001));
  ASSERT_TRUE(slam.laser_pose_at(1000));
  EXPECT_EQ(*slam.laser_pose_at(1000), slam.scan_pose(0));
  EXPECT_EQ(*slam.laser_pose_at(3000), slam.scan_pose(1));
  const auto mid = slam.base_pose_at(2000);
  ASSERT_TRUE(mid);
  const Pose2D expect =
      core::compose(base0, {0.2, 0.0, 0.1});  // constant-curvature halfway, near enough
  EXPECT_LT(trans_err(*mid, expect), 0.02);
  EXPECT_NEAR(core::angle_diff(mid->yaw_rad, expect.yaw_rad), 0.0, 0.01);
}

TEST(Slam2D, BadInputIsRejectedAndNotRecorded) {
  const TestWorld w = testing::room_world();
  Slam2D slam(quiet_options());
  const Pose2D a{4.0, 4.0, 0.0};
  EXPECT_EQ(slam.add_scan(w.scan(a), {std::nan(""), 0.0, 0.0}).status, ScanStatus::kBadOdometry);
  core::LaserScan bad = w.scan(a);
  bad.count = -1;
  EXPECT_EQ(slam.add_scan(bad, a).status, ScanStatus::kBadScan);
  EXPECT_EQ(slam.scan_count(), 0);
  EXPECT_EQ(slam.add_scan(w.scan(a), a).status, ScanStatus::kNodeAdded);
  // An empty scan after the first: nothing to match, the odometry carries the pose.
  core::LaserScan empty = w.scan(a);
  empty.count = 0;
  const ScanUpdate up = slam.add_scan(empty, core::compose(a, {0.5, 0.0, 0.0}));
  EXPECT_EQ(up.status, ScanStatus::kOdometryOnly);
  EXPECT_EQ(up.match_status, MatchStatus::kTooFewPoints);
  EXPECT_NEAR(up.pose.x_m, 4.5, 1e-9);
}

TEST(Slam2D, PayloadsAttachToNodes) {
  const TestWorld w = testing::room_world();
  Slam2D slam(quiet_options());
  const Pose2D a{4.0, 4.0, 0.0};
  slam.add_scan(w.scan(a), a);
  auto p = std::make_shared<KeyframePayload>();
  p->id = 42;
  p->cloud_m = {{1.0f, 0.0f, 0.5f}};
  EXPECT_TRUE(slam.attach_payload(0, p));
  EXPECT_FALSE(slam.attach_payload(1, p));
  ASSERT_NE(slam.node(0).payload, nullptr);
  EXPECT_EQ(slam.node(0).payload->id, 42u);
  EXPECT_THROW((void)slam.node(3), std::out_of_range);
}

TEST(VoxelDownsample, KeepsOnePointPerVoxel) {
  std::vector<Eigen::Vector3f> cloud;
  for (int i = 0; i < 100; ++i) cloud.emplace_back(0.001f * static_cast<float>(i), 0.0f, 0.0f);
  cloud.emplace_back(1.0f, 1.0f, 1.0f);
  cloud.emplace_back(std::nanf(""), 0.0f, 0.0f);
  const auto out = voxel_downsample(cloud, 0.05);
  EXPECT_EQ(out.size(), 3u);  // [0, 0.05), [0.05, 0.1) and the far point; NaN dropped
  EXPECT_EQ(voxel_downsample(cloud, 0.0).size(), cloud.size());
}

// ---------------------------------------------------------------- grid builder

TEST(GridBuilder, WallIsOccupiedFreeSpaceBeforeItUnknownBehind) {
  TestWorld w;
  w.add_segment(3.025, -5.0, 3.025, 5.0);  // mid-cell: the grid origin is 1 m left of the sensor
  LaserModel lm;
  lm.beams = 61;
  lm.fov_rad = 1.0;
  const std::vector<Pose2D> poses = {{0.0, 0.0, 0.0}};
  const std::vector<core::LaserScan> scans = {w.scan(poses[0], lm)};
  GridBuilderOptions o;
  o.margin_m = 1.0;
  auto g = build_occupancy_grid(poses, scans, o);
  ASSERT_TRUE(g) << g.error();
  EXPECT_TRUE(g->is_occupied(g->geometry().world_to_cell(3.025, 0.0)));
  EXPECT_TRUE(g->is_free(g->geometry().world_to_cell(1.5, 0.0)));
  EXPECT_TRUE(g->is_unknown(g->geometry().world_to_cell(3.6, 0.0)));
  EXPECT_FALSE(build_occupancy_grid(poses, {}, o));
  o.max_cells = 10;
  EXPECT_FALSE(build_occupancy_grid(poses, scans, o));
}

}  // namespace
}  // namespace incline::maps::slam2d
