// Unit tests of core/localization: each model against analytic cases, both sides of every
// threshold, and the filter on synthetic rooms (tracking, gating, KLD adaptation, global
// localization, kidnap recovery).

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "core/localization/amcl.h"
#include "core/localization/kld_sampling.h"
#include "core/localization/likelihood_field.h"
#include "core/localization/low_variance_resampler.h"
#include "core/localization/motion_model.h"
#include "core/localization/rng.h"

#include "tests/core/localization_test_util.h"

namespace incline::core {
namespace {

using std::numbers::pi;
using testing::make_room;
using testing::simulate_scan;

// ---------------------------------------------------------------------------------------------
// Rng

TEST(LocalizationRng, SameSeedSameSequenceOtherSeedOther) {
  Rng a(7);
  Rng b(7);
  Rng c(8);
  int same_c = 0;
  for (int i = 0; i < 100; ++i) {
    const auto va = a.next();
    EXPECT_EQ(va, b.next());
    same_c += va == c.next() ? 1 : 0;
  }
  EXPECT_EQ(same_c, 0);
}

TEST(LocalizationRng, GaussianHasRequestedMoments) {
  Rng r(3);
  const int n = 200000;
  double s = 0.0;
  double s2 = 0.0;
  for (int i = 0; i < n; ++i) {
    const double g = r.gaussian(2.0);
    s += g;
    s2 += g * g;
  }
  EXPECT_NEAR(s / n, 0.0, 0.02);
  EXPECT_NEAR(std::sqrt(s2 / n), 2.0, 0.02);
}

TEST(LocalizationRng, UniformAndBelowStayInRange) {
  Rng r(5);
  for (int i = 0; i < 10000; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    ASSERT_LT(r.below(7), 7u);
  }
}

// ---------------------------------------------------------------------------------------------
// Motion model

TEST(LocalizationMotion, DecomposeThenApplyIsExact) {
  const Pose2D from{1.0, 2.0, 0.3};
  for (const Pose2D to : {Pose2D{2.0, 2.5, 0.9}, Pose2D{0.2, 1.7, 0.3} /* backwards */,
                          Pose2D{1.0, 2.0, -2.0} /* turn on the spot */,
                          Pose2D{1.004, 2.003, 0.35} /* a tiny step */}) {
    const auto step = DiffDriveMotionModel::decompose(from, to);
    Pose2D p = from;
    DiffDriveMotionModel::apply(step, p);
    EXPECT_NEAR(p.x_m, to.x_m, 1e-12);
    EXPECT_NEAR(p.y_m, to.y_m, 1e-12);
    EXPECT_NEAR(angle_diff(p.yaw_rad, to.yaw_rad), 0.0, 1e-12);
  }
}

TEST(LocalizationMotion, ZeroAlphasSampleExactly) {
  DiffDriveMotionModel m(MotionModelOptions{0.0, 0.0, 0.0, 0.0});
  Rng rng(1);
  const Pose2D from{0.0, 0.0, 0.0};
  const Pose2D to{1.0, 0.5, 0.7};
  const auto step = DiffDriveMotionModel::decompose(from, to);
  Pose2D p{5.0, 5.0, pi / 2};  // a particle elsewhere moves by the same relative motion
  m.sample(step, p, rng);
  const Pose2D expect = compose(Pose2D{5.0, 5.0, pi / 2}, between(from, to));
  EXPECT_NEAR(p.x_m, expect.x_m, 1e-12);
  EXPECT_NEAR(p.y_m, expect.y_m, 1e-12);
  EXPECT_NEAR(angle_diff(p.yaw_rad, expect.yaw_rad), 0.0, 1e-12);
}

// Sample statistics of many draws of one step from the origin.
struct Spread {
  double mean_x = 0, sd_x = 0, sd_y = 0, sd_yaw = 0, mean_yaw = 0;
};
Spread spread(const MotionModelOptions& o, const Pose2D& to, int n = 40000) {
  DiffDriveMotionModel m(o);
  Rng rng(11);
  const auto step = DiffDriveMotionModel::decompose({}, to);
  std::vector<Pose2D> ps(static_cast<std::size_t>(n));
  Spread s;
  for (auto& p : ps) {
    p = {};
    m.sample(step, p, rng);
    s.mean_x += p.x_m / n;
    s.mean_yaw += angle_diff(p.yaw_rad, to.yaw_rad) / n;
  }
  for (const auto& p : ps) {
    s.sd_x += (p.x_m - s.mean_x) * (p.x_m - s.mean_x) / n;
    s.sd_y += (p.y_m - to.y_m) * (p.y_m - to.y_m) / n;
    const double dy = angle_diff(p.yaw_rad, to.yaw_rad);
    s.sd_yaw += dy * dy / n;
  }
  s.sd_x = std::sqrt(s.sd_x);
  s.sd_y = std::sqrt(s.sd_y);
  s.sd_yaw = std::sqrt(s.sd_yaw);
  return s;
}

TEST(LocalizationMotion, TranslationNoiseFollowsAlpha3) {
  // 2 m straight ahead, only α3: sd(trans) = sqrt(α3)·d along x, nothing else.
  const auto s = spread({0.0, 0.0, 0.01, 0.0}, {2.0, 0.0, 0.0});
  EXPECT_NEAR(s.mean_x, 2.0, 0.005);
  EXPECT_NEAR(s.sd_x, 0.1 * 2.0, 0.004);
  EXPECT_NEAR(s.sd_y, 0.0, 1e-9);
  EXPECT_NEAR(s.sd_yaw, 0.0, 1e-9);
}

TEST(LocalizationMotion, RotationNoiseFollowsAlpha1AndAlpha4) {
  // Turning 1 rad on the spot: rot2 carries the turn, sd(yaw) = sqrt(α1)·1 rad; α4 moves the
  // robot: sd(trans) = sqrt(α4)·|rot2|.
  const auto s = spread({0.04, 0.0, 0.0, 0.0}, {0.0, 0.0, 1.0});
  EXPECT_NEAR(s.sd_yaw, 0.2, 0.004);
  EXPECT_NEAR(s.sd_x, 0.0, 1e-9);
  const auto t = spread({0.0, 0.0, 0.0, 0.01}, {0.0, 0.0, 1.0});
  EXPECT_NEAR(t.sd_yaw, 0.0, 1e-9);
  EXPECT_GT(t.sd_x + t.sd_y, 0.05);
}

TEST(LocalizationMotion, RotationNoiseFromTranslationFollowsAlpha2) {
  // 1 m ahead, only α2: rot1 and rot2 each get sd sqrt(α2)·1; yaw = rot1 + rot2.
  const auto s = spread({0.0, 0.01, 0.0, 0.0}, {1.0, 0.0, 0.0});
  EXPECT_NEAR(s.sd_yaw, std::sqrt(2.0) * 0.1, 0.004);
}

TEST(LocalizationMotion, ReversingIsNotAHalfTurnOfNoise) {
  const MotionModelOptions o{0.2, 0.0, 0.0, 0.0};  // rotation noise from rotation only
  const auto fwd = spread(o, {1.0, 0.0, 0.0});
  const auto back = spread(o, {-1.0, 0.0, 0.0});
  EXPECT_NEAR(fwd.sd_yaw, 0.0, 1e-9);
  EXPECT_NEAR(back.sd_yaw, 0.0, 1e-6);  // rot1 = π folds to 0
}

// ---------------------------------------------------------------------------------------------
// Likelihood field

maps::OccupancyGrid wall_map() {
  // 4 m × 2 m at 0.1 m: one wall column at x-cell 10 (x = 1.0..1.1 m), the right part unknown.
  maps::OccupancyGrid g(maps::GridGeometry{40, 20, 0.1, {}}, maps::cell::kFree);
  for (int y = 0; y < 20; ++y) g.set(10, y, maps::cell::kOccupied);
  for (int y = 0; y < 20; ++y) {
    for (int x = 30; x < 40; ++x) g.set(x, y, maps::cell::kUnknown);
  }
  return g;
}

TEST(LocalizationLikelihood, BeamLikelihoodIsGaussianOfDistanceClippedAtMax) {
  for (const auto table : {LikelihoodTable::kLinear, LikelihoodTable::kLog}) {
    LikelihoodField f;
    LikelihoodFieldOptions o;
    o.z_hit = 0.9;
    o.z_rand = 0.1;
    o.range_max_m = 10.0;
    o.sigma_hit_m = 0.2;
    o.max_occ_dist_m = 0.5;
    o.table = table;
    ASSERT_TRUE(f.build(wall_map(), o).ok());
    auto expect = [&](double d) { return 0.9 * std::exp(-d * d / (2 * 0.04)) + 0.1 / 10.0; };
    EXPECT_NEAR(f.beam_likelihood(1.05, 1.0), expect(0.0), 1e-6);
    EXPECT_NEAR(f.beam_likelihood(1.35, 1.0), expect(0.3), 1e-6);  // 3 cells away
    EXPECT_NEAR(f.beam_likelihood(0.65, 1.0), expect(0.4), 1e-6);  // 4 cells away
    EXPECT_NEAR(f.beam_likelihood(1.55, 1.0), expect(0.5), 1e-6);  // exactly at the clip
    EXPECT_NEAR(f.beam_likelihood(1.75, 1.0), expect(0.5), 1e-6);  // beyond: clipped
    EXPECT_NEAR(f.beam_likelihood(-1.0, 1.0), expect(0.5), 1e-6);  // off the map
    const double v = static_cast<double>(f.value_at_world(1.35, 1.0));
    EXPECT_NEAR(v, table == LikelihoodTable::kLog ? std::log(expect(0.3)) : expect(0.3), 1e-5);
  }
}

TEST(LocalizationLikelihood, UnknownIsNotAnObstacleNorFreeSpace) {
  LikelihoodField f;
  ASSERT_TRUE(f.build(wall_map(), {}).ok());
  // 40×20 cells: 20 wall, 200 unknown, the rest free.
  EXPECT_EQ(f.free_cell_count(), 40u * 20u - 20u - 200u);
  EXPECT_LT(f.beam_likelihood(3.55, 1.0), f.beam_likelihood(1.05, 1.0));
  Rng rng(2);
  for (int i = 0; i < 2000; ++i) {
    const auto p = f.random_free_pose(rng);
    const auto c = f.geometry().world_to_cell(p.x_m, p.y_m);
    const auto v = wall_map().get(c);
    ASSERT_EQ(v, maps::cell::kFree) << p.x_m << " " << p.y_m;
  }
}

TEST(LocalizationLikelihood, RejectsBadOptionsAndUnusableMaps) {
  LikelihoodField f;
  LikelihoodFieldOptions o;
  o.sigma_hit_m = 0.0;
  EXPECT_FALSE(f.build(wall_map(), o).ok());
  o = {};
  o.z_hit = 1.5;
  EXPECT_FALSE(f.build(wall_map(), o).ok());
  o = {};
  o.range_max_m = 0.0;
  EXPECT_FALSE(f.build(wall_map(), o).ok());
  o = {};
  o.z_rand = 0.0;
  o.sigma_hit_m = 0.001;
  o.table = LikelihoodTable::kLog;  // p(z) underflows to 0 far from the wall: ln 0
  EXPECT_FALSE(f.build(wall_map(), o).ok());
  o.table = LikelihoodTable::kLinear;
  EXPECT_TRUE(f.build(wall_map(), o).ok());
  const maps::OccupancyGrid all_wall(maps::GridGeometry{5, 5, 0.1, {}}, maps::cell::kOccupied);
  const auto r = f.build(all_wall, {});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("no free cell"), std::string::npos);
  EXPECT_FALSE(f.build(maps::OccupancyGrid{}, {}).ok());
}

// ---------------------------------------------------------------------------------------------
// KLD-sampling

TEST(LocalizationKld, QuantileMatchesTables) {
  EXPECT_NEAR(standard_normal_quantile(0.99), 2.326348, 1e-5);
  EXPECT_NEAR(standard_normal_quantile(0.975), 1.959964, 1e-5);
  EXPECT_NEAR(standard_normal_quantile(0.5), 0.0, 1e-9);
  EXPECT_TRUE(std::isnan(standard_normal_quantile(1.0)));
}

TEST(LocalizationKld, BoundApproximatesChiSquareQuantile) {
  // n = χ²_{k−1, 1−δ} / (2ε); Wilson-Hilferty is within 1 % for k − 1 ≥ 10.
  const double z = standard_normal_quantile(0.99);
  const double eps = 0.01;
  EXPECT_NEAR(kld_sample_bound(11, eps, z), 23.209 / (2 * eps), 0.01 * 23.209 / (2 * eps));
  EXPECT_NEAR(kld_sample_bound(51, eps, z), 76.154 / (2 * eps), 0.01 * 76.154 / (2 * eps));
  EXPECT_NEAR(kld_sample_bound(101, eps, z), 135.807 / (2 * eps), 0.01 * 135.807 / (2 * eps));
  EXPECT_EQ(kld_sample_bound(1, eps, z), 1);
  EXPECT_EQ(kld_sample_bound(0, eps, z), 1);
  EXPECT_LT(kld_sample_bound(20, eps, z), kld_sample_bound(21, eps, z));  // monotone in k
  EXPECT_GT(kld_sample_bound(20, eps / 2, z), kld_sample_bound(20, eps, z));
}

TEST(LocalizationKld, BinsSplitAtTheirEdgesAndWrapInYaw) {
  PoseBinning b;
  b.bin_xy_m = 0.5;
  b.bin_yaw_rad = pi / 2;
  EXPECT_EQ(b.yaw_bins(), 4);
  EXPECT_EQ(b.key({0.49, 0.0, 0.0}), b.key({0.01, 0.2, 0.1}));
  EXPECT_NE(b.key({0.49, 0.0, 0.0}), b.key({0.51, 0.0, 0.0}));
  EXPECT_NE(b.key({-0.01, 0.0, 0.0}), b.key({0.01, 0.0, 0.0}));
  int ix = 0;
  int iy = 0;
  int it = 0;
  b.indices({0.0, 0.0, pi - 0.01}, ix, iy, it);
  EXPECT_EQ(it, 3);
  EXPECT_EQ(b.key(ix, iy, it + 1), b.key(ix, iy, 0));  // wraps
}

TEST(LocalizationKld, BinSetInsertsFindsClearsAndFills) {
  BinSet s;
  s.reserve(3);
  EXPECT_EQ(s.insert(10), 0);
  EXPECT_EQ(s.insert(20), 1);
  EXPECT_EQ(s.insert(10), 0);
  EXPECT_EQ(s.find(20), 1);
  EXPECT_EQ(s.find(30), -1);
  EXPECT_EQ(s.insert(30), 2);
  EXPECT_EQ(s.insert(40), -1);  // full
  EXPECT_EQ(s.size(), 3);
  s.clear();
  EXPECT_EQ(s.size(), 0);
  EXPECT_EQ(s.find(10), -1);
  EXPECT_EQ(s.insert(40), 0);
}

// ---------------------------------------------------------------------------------------------
// Low-variance resampler

TEST(LocalizationResampler, CopiesAreFloorOrCeilOfExpectation) {
  Rng rng(4);
  for (int trial = 0; trial < 50; ++trial) {
    const int m = 1 + static_cast<int>(rng.below(300));
    const int n = 1 + static_cast<int>(rng.below(2000));
    std::vector<double> w(static_cast<std::size_t>(m));
    double sum = 0.0;
    for (auto& x : w) {
      x = rng.uniform() < 0.3 ? 0.0 : rng.uniform();
      sum += x;
    }
    if (sum == 0.0) w[0] = sum = 1.0;
    for (auto& x : w) x /= sum;
    std::vector<int> counts(static_cast<std::size_t>(m));
    systematic_counts(w.data(), m, n, rng.uniform(), counts.data());
    int total = 0;
    for (int i = 0; i < m; ++i) {
      const double e = n * w[static_cast<std::size_t>(i)];
      const int c = counts[static_cast<std::size_t>(i)];
      total += c;
      ASSERT_GE(c, static_cast<int>(std::floor(e - 1e-9))) << i;
      ASSERT_LE(c, static_cast<int>(std::ceil(e + 1e-9))) << i;
      if (w[static_cast<std::size_t>(i)] == 0.0) {
        ASSERT_EQ(c, 0);
      }
    }
    ASSERT_EQ(total, n);
  }
}

// ---------------------------------------------------------------------------------------------
// The filter on the synthetic room

AmclOptions room_options() {
  AmclOptions o;
  o.min_particles = 300;
  o.max_particles = 2000;
  o.seed = 42;
  o.motion = {0.05, 0.05, 0.05, 0.05};
  o.update_min_d_m = 0.1;
  o.update_min_a_rad = 0.2;
  return o;
}

// A loop through the room (poses of the base; the laser sits on the base).
std::vector<Pose2D> room_route() {
  std::vector<Pose2D> route;
  const Pose2D corners[] = {{1.5, 1.0, 0.0},    {5.5, 1.0, pi / 2}, {5.5, 4.5, pi},
                            {1.5, 6.5, pi / 2}, {8.5, 7.0, 0.0},    {5.0, 7.3, -pi / 2}};
  for (int c = 0; c + 1 < 6; ++c) {
    const auto& a = corners[c];
    const auto& b = corners[c + 1];
    const double len = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
    const double heading = std::atan2(b.y_m - a.y_m, b.x_m - a.x_m);
    const int steps = static_cast<int>(len / 0.15);
    for (int i = 0; i < steps; ++i) {
      const double t = static_cast<double>(i) / steps;
      route.push_back({a.x_m + t * (b.x_m - a.x_m), a.y_m + t * (b.y_m - a.y_m), heading});
    }
  }
  return route;
}

// Odometry that drifts: each true step is perturbed by the motion model with `alphas`.
std::vector<Pose2D> noisy_odometry(const std::vector<Pose2D>& truth, MotionModelOptions alphas,
                                   std::uint64_t seed) {
  DiffDriveMotionModel m(alphas);
  Rng rng(seed);
  std::vector<Pose2D> odom{Pose2D{0.0, 0.0, 0.0}};
  for (std::size_t i = 1; i < truth.size(); ++i) {
    Pose2D p = odom.back();
    m.sample(DiffDriveMotionModel::decompose(truth[i - 1], truth[i]), p, rng);
    odom.push_back(p);
  }
  return odom;
}

double position_error(const Pose2D& a, const Pose2D& b) {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

struct RunStats {
  double rms_m = 0.0;
  double max_m = 0.0;
  double rms_yaw_rad = 0.0;
  int updates = 0;
};

RunStats track(Amcl& amcl, const maps::OccupancyGrid& map, const std::vector<Pose2D>& truth,
               const std::vector<Pose2D>& odom, std::uint64_t scan_seed, std::size_t skip = 0) {
  Rng rng(scan_seed);
  LaserScan scan;
  RunStats s;
  double se = 0.0;
  double sy = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    simulate_scan(map, truth[i], scan, rng);
    const auto r = amcl.update(odom[i], scan);
    if (r.status == AmclUpdateStatus::kUpdated) ++s.updates;
    if (i < skip) continue;
    const Pose2D est = amcl.pose_at(odom[i]);
    const double e = position_error(est, truth[i]);
    se += e * e;
    sy += angle_diff(est.yaw_rad, truth[i].yaw_rad) * angle_diff(est.yaw_rad, truth[i].yaw_rad);
    s.max_m = std::max(s.max_m, e);
    ++n;
  }
  s.rms_m = std::sqrt(se / n);
  s.rms_yaw_rad = std::sqrt(sy / n);
  return s;
}

TEST(LocalizationAmcl, TracksADriftingOdometryInTheRoom) {
  const auto map = make_room();
  const auto truth = room_route();
  const auto odom = noisy_odometry(truth, {0.02, 0.02, 0.02, 0.02}, 9);
  for (auto comb : {BeamCombination::kSumOfCubes, BeamCombination::kProduct}) {
    Amcl amcl;
    auto o = room_options();
    o.combination = comb;
    ASSERT_TRUE(amcl.init(map, o).ok());
    amcl.set_pose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.005).asDiagonal());
    const auto s = track(amcl, map, truth, odom, 1);
    // ROS's sum of cubes weighs near-misses almost like hits: it tracks, but loosely.
    const double tol = comb == BeamCombination::kProduct ? 1.0 : 3.0;
    EXPECT_LT(s.rms_m, 0.05 * tol) << static_cast<int>(comb);
    EXPECT_LT(s.max_m, 0.15 * tol) << static_cast<int>(comb);
    EXPECT_LT(s.rms_yaw_rad, 0.03 * tol) << static_cast<int>(comb);
    EXPECT_EQ(amcl.estimate().health, LocalizationHealth::kLocalized);
    // Odometry alone drifts well beyond that.
    const Pose2D dead_reckoned = compose(truth[0], between(odom[0], odom.back()));
    EXPECT_GT(position_error(dead_reckoned, truth.back()), 0.3);
  }
}

TEST(LocalizationAmcl, SameSeedSameParticlesOtherSeedOthers) {
  const auto map = make_room();
  const auto truth = room_route();
  const auto odom = noisy_odometry(truth, {0.02, 0.02, 0.02, 0.02}, 9);
  auto run = [&](std::uint64_t seed) {
    Amcl amcl;
    auto o = room_options();
    o.seed = seed;
    EXPECT_TRUE(amcl.init(map, o).ok());
    amcl.set_pose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.005).asDiagonal());
    std::vector<Pose2D> poses;
    const std::vector<Pose2D> t(truth.begin(), truth.begin() + 20);
    track(amcl, map, t, odom, 1);
    return std::vector<Pose2D>(amcl.particles(), amcl.particles() + amcl.particle_count());
  };
  EXPECT_EQ(run(5), run(5));
  EXPECT_NE(run(5), run(6));
}

// The initial cloud is the seed's draws in one fixed order, in every build: yaw, then y, then
// x for each particle. (Drawn inside one argument list, gcc and clang builds disagreed, and a
// seeded run of the sanitizer builds was not the run of the release build.)
TEST(LocalizationAmcl, InitialCloudDrawsInOneOrderInEveryBuild) {
  const auto map = make_room();
  Amcl amcl;
  auto o = room_options();
  o.seed = 11;
  ASSERT_TRUE(amcl.init(map, o).ok());
  const Pose2D at{2.0, 1.5, 0.25};
  const double sx = 0.3;
  const double sy = 0.02;
  const double syaw = 0.004;
  amcl.set_pose(at, Eigen::Vector3d(sx * sx, sy * sy, syaw * syaw).asDiagonal());
  Rng r(11);
  ASSERT_EQ(amcl.particle_count(), o.max_particles);
  for (int i = 0; i < 50; ++i) {
    const double g_yaw = r.gaussian(1.0);
    const double g_y = r.gaussian(1.0);
    const double g_x = r.gaussian(1.0);
    const Pose2D& p = amcl.particles()[i];
    ASSERT_NEAR(p.x_m, at.x_m + sx * g_x, 1e-12) << "particle " << i;
    ASSERT_NEAR(p.y_m, at.y_m + sy * g_y, 1e-12) << "particle " << i;
    ASSERT_NEAR(p.yaw_rad, at.yaw_rad + syaw * g_yaw, 1e-12) << "particle " << i;
  }
}

TEST(LocalizationAmcl, GatesUpdatesOnBothSidesOfTheMotionThresholds) {
  const auto map = make_room();
  Amcl amcl;
  auto o = room_options();
  o.update_min_d_m = 0.2;
  o.update_min_a_rad = 0.3;
  ASSERT_TRUE(amcl.init(map, o).ok());
  const Pose2D start{3.0, 4.0, 0.0};
  amcl.set_pose(start, Eigen::Vector3d(0.01, 0.01, 0.005).asDiagonal());
  Rng rng(1);
  LaserScan scan;
  simulate_scan(map, start, scan, rng);
  EXPECT_EQ(amcl.update({0, 0, 0}, scan).status, AmclUpdateStatus::kUpdated);  // first: forced
  EXPECT_EQ(amcl.update({0.19, 0, 0}, scan).status, AmclUpdateStatus::kSkippedSmallMotion);
  EXPECT_EQ(amcl.update({0.0, 0.19, 0.29}, scan).status, AmclUpdateStatus::kSkippedSmallMotion);
  EXPECT_EQ(amcl.update({0.0, 0.0, 0.31}, scan).status, AmclUpdateStatus::kUpdated);
  EXPECT_EQ(amcl.update({0.21, 0.0, 0.31}, scan).status, AmclUpdateStatus::kUpdated);
  EXPECT_EQ(amcl.update({0.22, 0.0, 0.31}, scan).status, AmclUpdateStatus::kSkippedSmallMotion);
  EXPECT_EQ(amcl.update({0.22, 0.0, 0.31}, scan, true).status, AmclUpdateStatus::kUpdated);
  EXPECT_EQ(amcl.updates(), 4);
}

TEST(LocalizationAmcl, ResamplesEveryIntervalUpdates) {
  const auto map = make_room();
  Amcl amcl;
  auto o = room_options();
  o.resample_interval = 3;
  ASSERT_TRUE(amcl.init(map, o).ok());
  const Pose2D start{3.0, 4.0, 0.0};
  amcl.set_pose(start, Eigen::Vector3d(0.01, 0.01, 0.005).asDiagonal());
  Rng rng(1);
  LaserScan scan;
  simulate_scan(map, start, scan, rng);
  // A cloud of 1 mm: the scan cannot tell its particles apart, no tempering; the schedule
  // alone decides. Then a wide cloud: the scan is sharp against it, tempered, resampled now.
  amcl.set_pose(start, Eigen::Vector3d(1e-6, 1e-6, 1e-7).asDiagonal());
  std::vector<bool> resampled;
  for (int i = 0; i < 7; ++i) {
    const auto r = amcl.update({}, scan, true);
    ASSERT_EQ(r.temper, 1.0) << i;
    resampled.push_back(r.resampled);
  }
  EXPECT_EQ(resampled, (std::vector<bool>{false, false, true, false, false, true, false}));
  amcl.set_pose(start, Eigen::Vector3d(0.25, 0.25, 0.1).asDiagonal());
  const auto r = amcl.update({}, scan, true);
  EXPECT_LT(r.temper, 1.0);
  EXPECT_TRUE(r.resampled);
}

TEST(LocalizationAmcl, KldShrinksTheSetWhenConvergedAndKeepsItWhenSpread) {
  const auto map = make_room();
  Amcl amcl;
  auto o = room_options();
  o.resample_interval = 1;
  ASSERT_TRUE(amcl.init(map, o).ok());
  const Pose2D start{3.0, 4.0, 0.3};
  Rng rng(1);
  LaserScan scan;
  simulate_scan(map, start, scan, rng);
  // Spread over the room, most particles still scattered after one update: stays at max.
  amcl.global_localization();
  EXPECT_EQ(amcl.particle_count(), o.max_particles);
  const auto r = amcl.update({}, scan, true);
  EXPECT_EQ(r.particles, o.max_particles);
  // A tight cloud in the middle of one bin: k = 1, the count drops to min_particles.
  const Pose2D centre{3.25, 4.25, -std::numbers::pi + 18.5 * o.kld_bins.bin_yaw_rad};
  simulate_scan(map, centre, scan, rng);
  amcl.set_pose(centre, Eigen::Vector3d(0.0004, 0.0004, 0.0001).asDiagonal());
  EXPECT_EQ(amcl.update({}, scan, true).particles, o.min_particles);
  // The same cloud on a bin corner occupies 4 bins: n(4) = χ²(3, 0.99)/(2ε) ≈ 567.
  simulate_scan(map, {3.0, 4.0, centre.yaw_rad}, scan, rng);
  amcl.set_pose({3.0, 4.0, centre.yaw_rad}, Eigen::Vector3d(0.0004, 0.0004, 0.0001).asDiagonal());
  EXPECT_NEAR(amcl.update({}, scan, true).particles, 567, 6);
  // A wider cloud spans more bins: more particles, still below max.
  amcl.set_pose(start, Eigen::Vector3d(0.36, 0.36, 0.1).asDiagonal());
  amcl.update({}, scan, true);  // weighting, resampling keeps a wider set
  EXPECT_GT(amcl.particle_count(), o.min_particles);
}

TEST(LocalizationAmcl, EstimateCarriesTheCovarianceOfTheCloud) {
  const auto map = make_room();
  Amcl amcl;
  auto o = room_options();
  o.max_particles = o.min_particles = 4000;
  o.kld_bins.bin_xy_m = 2.0;  // one cluster for the whole cloud
  o.kld_bins.bin_yaw_rad = 1.0;
  ASSERT_TRUE(amcl.init(map, o).ok());
  Eigen::Matrix3d cov;
  cov << 0.04, 0.01, 0.0, 0.01, 0.09, 0.0, 0.0, 0.0, 0.01;
  amcl.set_pose({5.0, 4.0, 1.0}, cov);
  LaserScan empty;  // every beam invalid: a motion-only update with uniform weights
  empty.count = 10;
  for (int i = 0; i < 10; ++i) empty.ranges_m[static_cast<std::size_t>(i)] = LaserScan::kInvalid;
  EXPECT_EQ(amcl.update({}, empty).status, AmclUpdateStatus::kNoUsableBeams);
  const auto& e = amcl.estimate();
  EXPECT_NEAR(e.pose.x_m, 5.0, 0.02);
  EXPECT_NEAR(e.pose.y_m, 4.0, 0.02);
  EXPECT_NEAR(e.pose.yaw_rad, 1.0, 0.01);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(e.covariance(r, c), cov(r, c), 0.006) << r << c;
  }
  EXPECT_EQ(e.clusters, 1);
}

TEST(LocalizationAmcl, ClustersPickTheHeavierOfTwoHypotheses) {
  const auto map = make_room();
  Amcl amcl;
  auto o = room_options();
  o.min_particles = o.max_particles = 1000;
  ASSERT_TRUE(amcl.init(map, o).ok());
  const Pose2D truth{3.0, 4.0, 0.3};
  Rng rng(3);
  LaserScan scan;
  simulate_scan(map, truth, scan, rng);
  // Half the particles at the truth, half 3 m away: after weighting the right one wins, and
  // the estimate is its mean (not the mean of both).
  amcl.set_pose(truth, Eigen::Vector3d(0.001, 0.001, 0.0005).asDiagonal());
  auto* ps = const_cast<Pose2D*>(amcl.particles());
  for (int i = 0; i < 500; ++i) ps[i].x_m += 3.0;
  amcl.update({}, scan, true);
  EXPECT_GE(amcl.estimate().clusters, 2);
  EXPECT_LT(position_error(amcl.estimate().pose, truth), 0.05);
  EXPECT_GT(amcl.estimate().cluster_weight, 0.9);
}

// The continuity gate on a synthetic two-hypothesis room: the robot at `truth`, a second
// cloud at `far` (3.9 m away, the heading turned by 2 rad), and scans in which a "person"
// hides part of the view: every beam i with i % 5 < far_share5 is the one the robot would see
// from `far`, the others are the true ones. With 3 in 5 the far pose explains more beams, yet
// the true pose still matches over a third of them: what a person beside the robot did to
// the scan in the mapped café (issue 9).
struct TwoHypotheses {
  maps::OccupancyGrid map = make_room();
  Pose2D truth{3.0, 4.0, 0.3};
  Pose2D far{6.0, 6.5, -1.7};
  Rng rng{3};

  AmclOptions options() const {
    auto o = room_options();
    o.min_particles = o.max_particles = 1000;
    return o;
  }
  // Converged on the truth (kLocalized, so the gate is armed), then split(): every other
  // particle moved to the far pose.
  void start(Amcl& amcl) {
    amcl.set_pose(truth, Eigen::Vector3d(0.001, 0.001, 0.0005).asDiagonal());
    LaserScan scan;
    for (int i = 0; i < 3; ++i) {
      simulate_scan(map, truth, scan, rng);
      amcl.update({}, scan, true);
    }
    ASSERT_EQ(amcl.estimate().health, LocalizationHealth::kLocalized);
    split(amcl);
  }
  void split(Amcl& amcl) const {
    auto* ps = const_cast<Pose2D*>(amcl.particles());
    for (int i = 0; i < amcl.particle_count(); i += 2) {
      const Pose2D d = between(truth, ps[i]);
      ps[i] = compose(far, d);
    }
  }
  // 63 of every 64 particles moved to the far pose: the far cluster is the heaviest.
  void move_most_far(Amcl& amcl) const {
    auto* ps = const_cast<Pose2D*>(amcl.particles());
    for (int i = 0; i < amcl.particle_count(); ++i) {
      if (i % 64 != 0) ps[i] = compose(far, between(truth, ps[i]));
    }
  }
  void scan(LaserScan& out, int far_share5) {
    LaserScan a;
    LaserScan b;
    simulate_scan(map, truth, a, rng);
    simulate_scan(map, far, b, rng);
    out = a;
    for (int i = 0; i < a.count; ++i) {
      if (i % 5 < far_share5) {
        const auto ui = static_cast<std::size_t>(i);
        out.ranges_m[ui] = b.ranges_m[ui];
      }
    }
  }
};

TEST(LocalizationAmcl, ContinuityGateHoldsTheTrackedPoseUntilAFarClusterHoldsForConfirmUpdates) {
  TwoHypotheses room;
  LaserScan scan;
  // Without the gate (the behaviour before it), the first disputed scan moves the estimate to
  // the far cloud: the jump the gate exists for.
  {
    Amcl amcl;
    auto o = room.options();
    o.jump_gate_xy_m = 0.0;
    ASSERT_TRUE(amcl.init(room.map, o).ok());
    room.start(amcl);
    room.scan(scan, 3);
    const auto r = amcl.update({}, scan, true);
    EXPECT_FALSE(r.jump_rejected);
    EXPECT_LT(position_error(amcl.estimate().pose, room.far), 0.1);
  }
  Amcl amcl;
  auto o = room.options();
  ASSERT_EQ(o.jump_confirm_updates, 3);
  ASSERT_TRUE(amcl.init(room.map, o).ok());
  room.start(amcl);
  // Updates 1 and 2 of the dispute (below jump_confirm_updates): the far cluster is the
  // heaviest, the estimate stays at the truth, flagged uncertain; the tracked cluster keeps
  // jump_keep_fraction of the particles.
  for (int k = 1; k <= 2; ++k) {
    room.scan(scan, 3);
    const auto r = amcl.update({}, scan, true);
    EXPECT_TRUE(r.jump_rejected) << k;
    EXPECT_FALSE(r.relocalized) << k;
    EXPECT_EQ(r.random_fraction, 0.0);
    EXPECT_LT(position_error(amcl.estimate().pose, room.truth), 0.1) << k;
    EXPECT_EQ(amcl.estimate().health, LocalizationHealth::kUncertain) << k;
    int near_truth = 0;
    for (int i = 0; i < amcl.particle_count(); ++i) {
      near_truth += position_error(amcl.particles()[i], room.truth) < 0.3 ? 1 : 0;
    }
    EXPECT_GE(near_truth, amcl.particle_count() / 2) << k;
    EXPECT_EQ(amcl.jumps_rejected(), k);
  }
  // The third consecutive update (at jump_confirm_updates): followed, and said so.
  room.scan(scan, 3);
  const auto r = amcl.update({}, scan, true);
  EXPECT_FALSE(r.jump_rejected);
  EXPECT_TRUE(r.relocalized);
  EXPECT_LT(position_error(amcl.estimate().pose, room.far), 0.1);
  EXPECT_EQ(amcl.relocalizations(), 1);
}

// The gate's second rule: a far cluster counts towards a jump only while its pose matches the
// scan better than the tracked one (by jump_min_match_gain, 0.1 of the beams). Here it is the
// heaviest in every update (it holds 63 of every 64 particles, re-split before each scan), past
// jump_confirm_updates: with the scan explaining 2 beams in 5 from the far pose (the tracked
// pose matches better) it is never followed; with 3 in 5 (the far pose matches better, by about
// 0.2 of the beams) it is, at the third update.
TEST(LocalizationAmcl, ContinuityGateNeverFollowsAHeavierClusterThatMatchesWorse) {
  for (const int share : {2, 3}) {
    SCOPED_TRACE(share);
    TwoHypotheses room;
    Amcl amcl;
    ASSERT_TRUE(amcl.init(room.map, room.options()).ok());
    room.start(amcl);
    LaserScan scan;
    for (int k = 1; k <= 5; ++k) {
      room.move_most_far(amcl);
      room.scan(scan, share);
      const auto r = amcl.update({}, scan, true);
      if (share == 2) {
        EXPECT_TRUE(r.jump_rejected) << k;  // the far cluster is the heaviest, held off
        EXPECT_FALSE(r.relocalized) << k;
        EXPECT_LT(position_error(amcl.estimate().pose, room.truth), 0.1) << k;
      } else if (k < 3) {
        EXPECT_TRUE(r.jump_rejected) << k;
      } else {
        EXPECT_TRUE(r.relocalized) << k;
        EXPECT_LT(position_error(amcl.estimate().pose, room.far), 0.1) << k;
        break;
      }
    }
    EXPECT_EQ(amcl.relocalizations(), share == 2 ? 0 : 1);
  }
}

// jump_min_match_gain: a far pose that matches the scan better, but by less than the gain, is
// never followed; the rule itself on both sides of the gain.
TEST(LocalizationAmcl, ContinuityGateFollowsOnlyAFarPoseThatMatchesBetterByTheGain) {
  EXPECT_TRUE(far_match_wins(0.70, 0.60, 0.1 - 1e-9));
  EXPECT_FALSE(far_match_wins(0.70, 0.60, 0.1 + 1e-9));
  EXPECT_TRUE(far_match_wins(0.60, 0.60, 0.0));  // 0: a tie counts, as before the option
  EXPECT_FALSE(far_match_wins(0.60 - 1e-9, 0.60, 0.0));
  // With 3 beams in 5 from the far pose it matches about 0.2 of the beams more than the
  // tracked one (the previous test): followed at the third update with the default gain,
  // never over 6 updates with a gain of 0.5.
  for (const double gain : {0.1, 0.5}) {
    SCOPED_TRACE(gain);
    TwoHypotheses room;
    Amcl amcl;
    auto o = room.options();
    ASSERT_DOUBLE_EQ(AmclOptions{}.jump_min_match_gain, 0.1);
    o.jump_min_match_gain = gain;
    ASSERT_TRUE(amcl.init(room.map, o).ok());
    room.start(amcl);
    LaserScan scan;
    for (int k = 1; k <= 6; ++k) {
      room.move_most_far(amcl);
      room.scan(scan, 3);
      const auto r = amcl.update({}, scan, true);
      if (gain > 0.2 || k < 3) {
        EXPECT_TRUE(r.jump_rejected) << k;
        EXPECT_LT(position_error(amcl.estimate().pose, room.truth), 0.1) << k;
      } else {
        EXPECT_TRUE(r.relocalized) << k;
        EXPECT_LT(position_error(amcl.estimate().pose, room.far), 0.1) << k;
        break;
      }
    }
    EXPECT_EQ(amcl.relocalizations(), gain > 0.2 ? 0 : 1);
  }
}

TEST(LocalizationAmcl, ContinuityGateForgetsADisputeTheTrackedPoseWins) {
  TwoHypotheses room;
  Amcl amcl;
  ASSERT_TRUE(amcl.init(room.map, room.options()).ok());
  room.start(amcl);
  LaserScan scan;
  // Two disputed updates, two clear ones (the person has passed; the far cloud fades and is
  // resampled away), a new far cloud and two disputed updates again: the streak restarted,
  // so none of them is followed.
  int k = 0;
  for (const int share : {3, 3, 0, 0, 3, 3}) {
    if (k++ == 4) room.split(amcl);
    room.scan(scan, share);
    const auto r = amcl.update({}, scan, true);
    EXPECT_FALSE(r.relocalized) << k;
    EXPECT_EQ(r.jump_rejected, share == 3) << k;
    EXPECT_LT(position_error(amcl.estimate().pose, room.truth), 0.1) << k;
  }
  EXPECT_EQ(amcl.jumps_rejected(), 4);
  EXPECT_EQ(amcl.relocalizations(), 0);
  room.scan(scan, 0);
  amcl.update({}, scan, true);
  EXPECT_EQ(amcl.estimate().health, LocalizationHealth::kLocalized);
}

TEST(LocalizationAmcl, ContinuityGateFollowsAtOnceWhenTheTrackedPoseStopsMatching) {
  // A kidnap: every beam is the far pose's, the true pose matches almost none (below
  // lost_match_fraction): the far cluster is taken on the first update.
  TwoHypotheses room;
  Amcl amcl;
  ASSERT_TRUE(amcl.init(room.map, room.options()).ok());
  room.start(amcl);
  LaserScan scan;
  room.scan(scan, 5);
  const auto r = amcl.update({}, scan, true);
  EXPECT_TRUE(r.relocalized);
  EXPECT_FALSE(r.jump_rejected);
  EXPECT_LT(position_error(amcl.estimate().pose, room.far), 0.1);
}

TEST(LocalizationAmcl, ContinuityGateLetsACorrectionInsideTheGatePass) {
  // Both sides of jump_gate_xy_m: the second cloud 0.35 m from the truth (inside the 0.5 m
  // gate) is followed on the first update; the same cloud with a 0.2 m gate is held.
  for (const double gate_m : {0.5, 0.2}) {
    TwoHypotheses room;
    room.far = {room.truth.x_m + 0.35, room.truth.y_m, room.truth.yaw_rad};
    Amcl amcl;
    auto o = room.options();
    o.jump_gate_xy_m = gate_m;
    // The two clouds share a connected cluster here (0.5 m bins): the tracked pose is what
    // lies within the gate of the prediction, not a whole cluster.
    o.lost_match_fraction = 0.05;  // not the kidnap rule: the distance gate alone
    ASSERT_TRUE(amcl.init(room.map, o).ok());
    room.start(amcl);
    LaserScan scan;
    room.scan(scan, 5);
    const auto r = amcl.update({}, scan, true);
    if (gate_m > 0.35) {
      EXPECT_FALSE(r.jump_rejected);
      EXPECT_FALSE(r.relocalized);
      EXPECT_LT(position_error(amcl.estimate().pose, room.far), 0.05);
    } else {
      EXPECT_TRUE(r.jump_rejected);
      EXPECT_LT(position_error(amcl.estimate().pose, room.truth), 0.1);
    }
  }
}

TEST(LocalizationAmcl, GlobalLocalizationConvergesInTheRoom) {
  const auto map = make_room();
  const auto truth = room_route();
  const auto odom = noisy_odometry(truth, {0.02, 0.02, 0.02, 0.02}, 9);
  Amcl amcl;
  auto o = room_options();
  o.max_particles = 5000;
  ASSERT_TRUE(amcl.init(map, o).ok());
  amcl.global_localization();
  EXPECT_EQ(amcl.estimate().health, LocalizationHealth::kUncertain);
  Rng rng(2);
  LaserScan scan;
  int converged_at = -1;
  double se = 0.0;
  double worst = 0.0;
  int after = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    simulate_scan(map, truth[i], scan, rng);
    amcl.update(odom[i], scan);
    const double e = position_error(amcl.pose_at(odom[i]), truth[i]);
    if (converged_at < 0 && e < 0.1 && amcl.estimate().health == LocalizationHealth::kLocalized) {
      converged_at = static_cast<int>(i);
    }
    if (converged_at >= 0) {
      se += e * e;
      worst = std::max(worst, e);
      ++after;
    }
  }
  ASSERT_GE(converged_at, 0);
  EXPECT_LT(converged_at, 40);
  // Once found, it stays: the 90° turns at the corners are the worst moments.
  EXPECT_LT(std::sqrt(se / after), 0.06);
  EXPECT_LT(worst, 0.3);
  EXPECT_LT(amcl.particle_count(), 1500);  // KLD shrank the set after convergence
}

TEST(LocalizationAmcl, DetectsAKidnapAndRecoversWithRandomParticles) {
  const auto map = make_room();
  const auto truth = room_route();
  const auto odom = noisy_odometry(truth, {0.01, 0.01, 0.01, 0.01}, 9);
  const std::size_t kidnap = 30;
  // The robot is carried from truth[kidnap] to a far part of the route: odometry does not see
  // it, so from then on the true poses are truth[kidnap + jump + i] while odometry continues.
  const std::size_t jump = 40;
  std::vector<Pose2D> seen_truth(truth.begin(), truth.begin() + kidnap);
  seen_truth.insert(seen_truth.end(), truth.begin() + kidnap + jump, truth.end());
  std::vector<Pose2D> seen_odom(odom.begin(), odom.begin() + kidnap);
  for (std::size_t i = kidnap + jump; i < truth.size(); ++i) {
    seen_odom.push_back(compose(seen_odom.back(), between(odom[i - 1], odom[i])));
  }
  // 0: the lost test's random particles only (the default); 1: augmented MCL too; 2: none;
  // 3: augmented MCL alone (alpha_slow/alpha_fast, no lost-state injection).
  for (const int mode : {0, 1, 2, 3}) {
    const bool recovery = mode != 2;
    Amcl amcl;
    auto o = room_options();
    o.max_particles = 5000;
    if (mode == 1 || mode == 3) {
      o.recovery_alpha_slow = 0.001;
      o.recovery_alpha_fast = 0.1;
    }
    if (mode == 2 || mode == 3) o.lost_random_fraction = 0.0;
    ASSERT_TRUE(amcl.init(map, o).ok());
    amcl.set_pose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.005).asDiagonal());
    Rng rng(2);
    LaserScan scan;
    int lost_at = -1;
    int recovered_at = -1;
    double max_random = 0.0;
    for (std::size_t i = 0; i < seen_truth.size(); ++i) {
      simulate_scan(map, seen_truth[i], scan, rng);
      const auto r = amcl.update(seen_odom[i], scan);
      max_random = std::max(max_random, r.random_fraction);
      const bool lost = amcl.estimate().health == LocalizationHealth::kLost;
      if (i < kidnap) {
        ASSERT_FALSE(lost) << i;
        continue;
      }
      if (lost && lost_at < 0) lost_at = static_cast<int>(i - kidnap);
      const bool good = position_error(amcl.pose_at(seen_odom[i]), seen_truth[i]) < 0.1 &&
                        amcl.estimate().health == LocalizationHealth::kLocalized;
      if (good && recovered_at < 0 && lost_at >= 0) recovered_at = static_cast<int>(i - kidnap);
    }
    ASSERT_GE(lost_at, 0) << "the kidnap was not detected, mode " << mode;
    EXPECT_LE(lost_at, o.lost_after_updates + 2);
    if (recovery) {
      EXPECT_GT(max_random, 0.0);
      ASSERT_GE(recovered_at, 0) << "not recovered, mode " << mode;
      EXPECT_LT(recovered_at, 70) << mode;
      std::printf("mode %d: lost after %d updates, recovered after %d\n", mode, lost_at,
                  recovered_at);
    } else {
      EXPECT_EQ(max_random, 0.0);
      EXPECT_LT(recovered_at, 0);
    }
  }
}

TEST(LocalizationAmcl, RejectsBadInputWithDistinctStatuses) {
  const auto map = make_room();
  Amcl amcl;
  ASSERT_TRUE(amcl.init(map, room_options()).ok());
  LaserScan scan;
  Rng rng(1);
  simulate_scan(map, {3.0, 4.0, 0.0}, scan, rng);
  EXPECT_EQ(amcl.update({}, scan).status, AmclUpdateStatus::kNotInitialized);
  amcl.set_pose({3.0, 4.0, 0.0}, Eigen::Matrix3d::Identity() * 0.01);
  EXPECT_EQ(amcl.update({std::nan(""), 0.0, 0.0}, scan).status, AmclUpdateStatus::kInvalidOdometry);
  LaserScan bad = scan;
  bad.count = 0;
  EXPECT_EQ(amcl.update({}, bad).status, AmclUpdateStatus::kInvalidScan);
  bad.count = LaserScan::kMaxBeams + 1;
  EXPECT_EQ(amcl.update({}, bad).status, AmclUpdateStatus::kInvalidScan);
  bad = scan;
  bad.angle_increment_rad = std::numeric_limits<float>::infinity();
  EXPECT_EQ(amcl.update({}, bad).status, AmclUpdateStatus::kInvalidScan);
  EXPECT_EQ(amcl.update({}, scan).status, AmclUpdateStatus::kUpdated);
}

TEST(LocalizationAmcl, RejectsBadOptionsNamingTheField) {
  const auto map = make_room();
  Amcl amcl;
  auto o = room_options();
  o.min_particles = 10;
  o.max_particles = 5;
  auto r = amcl.init(map, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("max_particles"), std::string::npos);
  o = room_options();
  o.max_beams = 0;
  r = amcl.init(map, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("max_beams"), std::string::npos);
  o = room_options();
  o.recovery_alpha_slow = 0.01;
  o.recovery_alpha_fast = 0.005;  // fast must be faster than slow
  EXPECT_FALSE(amcl.init(map, o).ok());
  o.recovery_alpha_fast = 0.02;
  EXPECT_TRUE(amcl.init(map, o).ok());
  o = room_options();
  o.lost_random_fraction = 1.5;
  EXPECT_FALSE(amcl.init(map, o).ok());
  o = room_options();
  o.motion.alpha3 = -1.0;
  EXPECT_FALSE(amcl.init(map, o).ok());
  o = room_options();
  o.laser.sigma_hit_m = -1.0;
  r = amcl.init(map, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("sigma_hit_m"), std::string::npos);
  o = room_options();
  o.jump_gate_xy_m = -0.1;
  r = amcl.init(map, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("jump_gate_xy_m"), std::string::npos);
  o.jump_gate_xy_m = 0.0;  // off
  EXPECT_TRUE(amcl.init(map, o).ok());
  o = room_options();
  o.jump_gate_yaw_rad = 0.0;
  EXPECT_FALSE(amcl.init(map, o).ok());
  o = room_options();
  o.jump_confirm_updates = 0;
  r = amcl.init(map, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("jump_confirm_updates"), std::string::npos);
  o = room_options();
  o.jump_keep_fraction = 1.01;
  r = amcl.init(map, o);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("jump_keep_fraction"), std::string::npos);
  for (const double gain : {-0.01, 1.01}) {
    o = room_options();
    o.jump_min_match_gain = gain;
    r = amcl.init(map, o);
    ASSERT_FALSE(r.ok()) << gain;
    EXPECT_NE(r.error().find("jump_min_match_gain"), std::string::npos);
  }
  for (const double gain : {0.0, 1.0}) {
    o = room_options();
    o.jump_min_match_gain = gain;
    EXPECT_TRUE(amcl.init(map, o).ok()) << gain;
  }
}

TEST(LocalizationAmcl, PoseBetweenUpdatesFollowsOdometry) {
  const auto map = make_room();
  Amcl amcl;
  ASSERT_TRUE(amcl.init(map, room_options()).ok());
  amcl.set_pose({3.0, 4.0, 0.5}, Eigen::Matrix3d::Identity() * 1e-4);
  LaserScan scan;
  Rng rng(1);
  simulate_scan(map, {3.0, 4.0, 0.5}, scan, rng);
  const Pose2D odom0{10.0, -2.0, 1.0};
  amcl.update(odom0, scan);
  const Pose2D odom1 = compose(odom0, {0.05, 0.0, 0.02});  // below the gates
  const Pose2D p = amcl.pose_at(odom1);
  const Pose2D expect = compose(amcl.estimate().pose, {0.05, 0.0, 0.02});
  EXPECT_NEAR(p.x_m, expect.x_m, 1e-9);
  EXPECT_NEAR(p.y_m, expect.y_m, 1e-9);
  const Pose2D q = compose(amcl.map_to_odom(), odom1);
  EXPECT_NEAR(q.x_m, p.x_m, 1e-9);
  EXPECT_NEAR(q.y_m, p.y_m, 1e-9);
  EXPECT_NEAR(angle_diff(q.yaw_rad, p.yaw_rad), 0.0, 1e-9);
}

TEST(LocalizationAmcl, LaserOffsetIsHonoured) {
  // The laser 0.15 m ahead of and 0.05 m left of the base, turned 0.1 rad; scans simulated
  // from there while the base drives: the base is tracked. A filter told the laser sits on
  // the base axle tracks the laser instead, ~0.16 m off.
  const auto map = make_room();
  const Pose2D mount{0.15, 0.05, 0.1};
  std::vector<Pose2D> truth;
  truth.reserve(40);
  for (int i = 0; i < 40; ++i) truth.push_back({2.0 + 0.1 * i, 3.5, 0.0});
  const auto odom = noisy_odometry(truth, {0.0, 0.0, 0.0, 0.0}, 1);
  for (const bool told : {true, false}) {
    Amcl amcl;
    auto o = room_options();
    o.laser_in_base = told ? mount : Pose2D{};
    ASSERT_TRUE(amcl.init(map, o).ok());
    amcl.set_pose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal());
    Rng rng(1);
    LaserScan scan;
    double err = 0.0;
    for (std::size_t i = 0; i < truth.size(); ++i) {
      simulate_scan(map, compose(truth[i], mount), scan, rng);
      amcl.update(odom[i], scan);
      if (i >= 20) err = std::max(err, position_error(amcl.pose_at(odom[i]), truth[i]));
    }
    if (told) {
      EXPECT_LT(err, 0.06);
    } else {
      EXPECT_GT(err, 0.1);
    }
  }
}

}  // namespace
}  // namespace incline::core
