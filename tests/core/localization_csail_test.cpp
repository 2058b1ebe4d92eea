// AMCL on real data: the MIT CSAIL log (../shared/data/carmen/csail-corrected.log) against a
// map built from the log's own corrected poses. `incline slam --known-poses` builds that map
// in the finished project; until it is on main the map comes from the small ray-casting
// builder in localization_test_util.h. The log has one scan per ~1 m / 0.4 rad of travel.

#include <cstdlib>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "core/localization/log_localizer.h"
#include "maps/carmen/carmen_log.h"

#include "tests/core/localization_test_util.h"

namespace incline::core {
namespace {

std::string shared_dir() {
  const char* env = std::getenv("INCLINE_SHARED_DIR");
  return env != nullptr ? env : INCLINE_SHARED_DIR;
}

class LocalizationCsail : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto log = maps::read_carmen_log(shared_dir() + "/data/carmen/csail-corrected.log");
    if (!log) return;
    log_ = std::make_unique<maps::CarmenLog>(std::move(*log));
    map_ = std::make_unique<maps::OccupancyGrid>(testing::map_from_log_poses(*log_, 0.05));
  }
  static void TearDownTestSuite() {
    log_.reset();
    map_.reset();
  }
  void SetUp() override {
    if (!log_) GTEST_SKIP() << "no CSAIL log under " << shared_dir() << "/data/carmen";
  }
  static std::unique_ptr<maps::CarmenLog> log_;
  static std::unique_ptr<maps::OccupancyGrid> map_;
};
std::unique_ptr<maps::CarmenLog> LocalizationCsail::log_;
std::unique_ptr<maps::OccupancyGrid> LocalizationCsail::map_;

LogLocalizationOptions tracking_options(double noise) {
  LogLocalizationOptions o;
  if (noise > 0.0) o.odom_noise = MotionModelOptions{noise, noise, noise, noise};
  const double a = std::max(noise, 0.01);
  o.amcl.motion = {a, a, a, a};
  return o;
}

TEST_F(LocalizationCsail, TracksWithTheLoggedOdometry) {
  const auto r = localize_log(*log_, *map_, tracking_options(0.0));
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->converged_index, 0);
  EXPECT_LT(r->rms_error_m, 0.06);
  EXPECT_LT(r->rms_error_yaw_rad, 0.03);
  EXPECT_EQ(r->lost_scans, 0);
}

TEST_F(LocalizationCsail, CorrectsOdometryWithRealisticNoise) {
  // α = 0.01 gives ~7° and ~10 cm of error per step, what CSAIL's raw odometry shows against
  // the corrected poses; dead reckoning ends tens of metres off.
  for (const std::uint64_t seed : {1u, 2u}) {
    auto o = tracking_options(0.01);
    o.noise_seed = seed;
    o.amcl.seed = seed;
    const auto r = localize_log(*log_, *map_, o);
    ASSERT_TRUE(r.ok()) << r.error();
    EXPECT_GT(r->odometry_rms_error_m, 5.0) << seed;
    EXPECT_LT(r->rms_error_m, 0.25) << seed;
    EXPECT_LT(r->max_error_m, 1.2) << seed;
    EXPECT_LT(r->lost_scans, 20) << seed;
  }
}

TEST_F(LocalizationCsail, GlobalLocalizationConverges) {
  // The first 120 scans, starting with 20,000 particles over the whole building.
  maps::CarmenLog part;
  part.scans.assign(log_->scans.begin(), log_->scans.begin() + 120);
  auto o = tracking_options(0.01);
  o.global = true;
  o.amcl.max_particles = 20000;
  const auto r = localize_log(part, *map_, o);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_GE(r->first_localized_index, 0);
  EXPECT_LT(r->first_localized_index, 30);
  EXPECT_LT(r->rms_error_after_convergence_m, 0.3);
}

TEST_F(LocalizationCsail, DetectsAKidnapAndRelocalizes) {
  // Scans 0..99, then the robot is carried to where scan 250 was taken; the odometry goes on
  // from scan 99 with the relative motion of scans 250, 251, ...
  maps::CarmenLog k;
  k.scans.assign(log_->scans.begin(), log_->scans.begin() + 100);
  for (std::size_t i = 250; i < 370; ++i) {
    auto s = log_->scans[i];
    s.odom = compose(k.scans.back().odom, between(log_->scans[i - 1].odom, log_->scans[i].odom));
    k.scans.push_back(std::move(s));
  }
  auto o = tracking_options(0.01);
  o.amcl.max_particles = 20000;
  o.global_on_lost = true;
  const auto r = localize_log(k, *map_, o);
  ASSERT_TRUE(r.ok()) << r.error();
  ASSERT_GE(r->first_lost_index, 100) << "lost before the kidnap";
  EXPECT_LE(r->first_lost_index, 100 + 2 + o.amcl.lost_after_updates);
  EXPECT_GE(r->global_restarts, 1);
  ASSERT_GE(r->converged_index, 0);
  EXPECT_LT(r->converged_index, 100 + 60);
  EXPECT_LT(r->rms_error_after_convergence_m, 0.3);
}

}  // namespace
}  // namespace incline::core
