// AMCL in the loopback café (drivers/sim): the real Segway and Hokuyo drivers against the
// simulated RMP100 and UTM-30LX, the robot driven around the café's mapping tour — up the
// ramp onto the platform — by the teleop stand-in. The map AMCL uses is built first from a
// separate run's scans placed at the true poses (what `incline map --true-poses` does); the
// localization run has other noise (another seed), biased wheel odometry from the driver, and
// the tilted laser seeing the ramp. The error is measured against the simulator's true pose.

#include <cmath>
#include <functional>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/localization/amcl.h"
#include "drivers/hokuyo/hokuyo_driver.h"
#include "drivers/segway/segway_driver.h"
#include "drivers/sim/loopback.h"
#include "drivers/sim/teleop.h"

#include "tests/core/localization_test_util.h"

namespace incline::core {
namespace {

namespace sim = drivers::sim;
constexpr std::int64_t kMs = 1'000'000;
const std::string kCafe = std::string(INCLINE_SOURCE_DIR) + "/config/worlds/cafe.yaml";
const std::vector<Point2D> kTour{{1, 1},   {7, 1},     {10.6, 3.0}, {10.6, 4.2}, {7, 5},
                                 {3, 9.2}, {8.5, 9.2}, {11.5, 8},   {11.5, 6.6}};
const Pose2D kMount{0.15, 0.0, 0.0};  // the simulated laser's planar mount

// What a drive hands to its observer at every laser scan.
struct Sample {
  const LaserScan* scan;
  Pose2D odom;       // the Segway driver's odometry (base_link in odom)
  double pitch_rad;  // ... and the base's pitch and roll as it reports them (0x401)
  double roll_rad;
  sim::Pose3D truth;  // the simulator's true base pose
  double t_s;
};

// Drives the tour with the real drivers in lockstep; calls `observe` for each scan.
void drive_tour(std::uint64_t seed, double max_s, const std::function<void(const Sample&)>& observe,
                std::vector<sim::FaultSpec> faults = {}) {
  auto world = sim::load_world(kCafe);
  ASSERT_TRUE(world) << world.error();
  sim::LoopbackOptions o;
  o.seed = seed;
  o.actors = std::vector<std::string>{};
  o.depth_enabled = false;
  o.start = Pose2D{1.0, 1.0, 0.0};
  o.faults = std::move(faults);
  auto created = sim::LoopbackSim::create(*world, o);
  ASSERT_TRUE(created) << created.error();
  auto& s = **created;
  drivers::segway::SegwayDriver base(s.robot().can(), drivers::segway::SegwayOptions{});
  drivers::hokuyo::HokuyoDriver laser(*s.robot().laser_stream(), drivers::hokuyo::HokuyoOptions{});
  sim::TeleopRouteFollower teleop(kTour, sim::TeleopOptions{});
  auto scan = std::make_unique<LaserScan>();
  for (std::int64_t t = 0; t <= static_cast<std::int64_t>(max_s * 1e9); t += 10 * kMs) {
    s.step_to(t);
    base.poll(t);
    laser.poll(t);
    if (laser.take_scan(*scan) && base.state().odom_valid) {
      observe({scan.get(), base.state().odom, base.state().pitch_rad, base.state().roll_rad,
               s.evaluation().true_pose(), static_cast<double>(t) * 1e-9});
    }
    const auto cmd = teleop.update(s.evaluation().true_pose().planar(), 0.01);
    base.send_command(t, cmd.v_mps, cmd.w_radps);
    if (cmd.done) break;
  }
}

// The map: scans of a mapping run placed at the true 3D poses, each beam levelled and beams
// that end on the ground (below 5 cm over the robot's ground plane) dropped, ray-cast into a
// 5 cm grid over the café.
const maps::OccupancyGrid& cafe_map() {
  static const auto map = [] {
    maps::GridGeometry geo{260, 200, 0.05, {}};
    testing::OccupancyBuilder b(geo);
    int k = 0;
    drive_tour(101, 200.0, [&](const Sample& s) {
      if (k++ % 4 != 0) return;
      const Eigen::Isometry3d body = s.truth.isometry();
      const Eigen::Vector3d origin = body * Eigen::Vector3d(kMount.x_m, kMount.y_m, 0.30);
      for (int i = 0; i < s.scan->count; ++i) {
        const double r = s.scan->ranges_m[static_cast<std::size_t>(i)];
        if (!std::isfinite(r) || r > 12.0) continue;
        const double a = static_cast<double>(s.scan->angle(i));
        const Eigen::Vector3d local(kMount.x_m + r * std::cos(a), kMount.y_m + r * std::sin(a),
                                    0.30);
        const Eigen::Vector3d end = body * local;
        // Height over the robot's own ground plane, levelled (as AMCL's tilted update does).
        const Eigen::Vector3d rel = body.linear() * local;
        if (rel.z() < 0.05) continue;
        b.add_ray(origin.x(), origin.y(), end.x(), end.y());
      }
    });
    return b.finish();
  }();
  return map;
}

struct Errors {
  double rms_xy_m = 0.0;
  double max_xy_m = 0.0;
  double rms_yaw_rad = 0.0;
  double rms_xy_ramp_m = 0.0;  // where the robot is tilted (on the ramp and its ends)
  double rms_yaw_ramp_rad = 0.0;
  int samples = 0;
  int ramp_samples = 0;
  int lost = 0;
  double odom_final_m = 0.0;
};

Errors localize_tour(std::uint64_t seed, const AmclOptions& o, bool global, double skip_s,
                     bool tilt_aware = true) {
  const auto& map = cafe_map();
  auto amcl = std::make_unique<Amcl>();
  EXPECT_TRUE(amcl->init(map, o).ok());
  bool started = false;
  Errors e;
  double se = 0.0;
  double sy = 0.0;
  double ser = 0.0;
  double syr = 0.0;
  Pose2D odom0;
  Pose2D last_odom;
  sim::Pose3D last_truth;
  drive_tour(seed, 200.0, [&](const Sample& s) {
    if (!started) {
      if (global) {
        amcl->global_localization();
      } else {
        // The task's initial guess: the true start, 0.2 m / 0.1 rad off.
        const Pose2D guess = compose(s.truth.planar(), {0.2, -0.15, 0.1});
        amcl->set_pose(guess, Eigen::Vector3d(0.04, 0.04, 0.01).asDiagonal());
      }
      odom0 = s.odom;
      started = true;
    }
    if (tilt_aware) {
      amcl->update(s.odom, *s.scan, s.pitch_rad, s.roll_rad);
    } else {
      amcl->update(s.odom, *s.scan);
    }
    if (amcl->estimate().health == LocalizationHealth::kLost) ++e.lost;
    last_odom = s.odom;
    last_truth = s.truth;
    if (s.t_s < skip_s) return;
    const Pose2D est = amcl->pose_at(s.odom);
    const double ex = std::hypot(est.x_m - s.truth.x_m, est.y_m - s.truth.y_m);
    const double ey = angle_diff(est.yaw_rad, s.truth.yaw_rad);
    se += ex * ex;
    sy += ey * ey;
    e.max_xy_m = std::max(e.max_xy_m, ex);
    ++e.samples;
    if (std::fabs(s.truth.pitch_rad) > 0.02) {
      ser += ex * ex;
      syr += ey * ey;
      ++e.ramp_samples;
    }
  });
  e.rms_xy_m = std::sqrt(se / std::max(1, e.samples));
  e.rms_yaw_rad = std::sqrt(sy / std::max(1, e.samples));
  e.rms_xy_ramp_m = std::sqrt(ser / std::max(1, e.ramp_samples));
  e.rms_yaw_ramp_rad = std::sqrt(syr / std::max(1, e.ramp_samples));
  const Pose2D dr = compose(Pose2D{1.0, 1.0, 0.0}, between(odom0, last_odom));
  e.odom_final_m = std::hypot(dr.x_m - last_truth.x_m, dr.y_m - last_truth.y_m);
  return e;
}

AmclOptions cafe_options() {
  AmclOptions o;
  o.laser_in_base = kMount;
  o.motion = {0.02, 0.02, 0.02, 0.02};
  o.laser.range_max_m = 30.0;
  return o;
}

TEST(LocalizationCafe, TracksTheTourUpTheRampWithinThreeCentimetres) {
  const auto e = localize_tour(7, cafe_options(), false, 5.0);
  std::printf(
      "cafe tour: %d samples, RMS %.4f m %.3f deg, max %.3f m; ramp (%d): RMS %.4f m "
      "%.3f deg; lost %d; odometry alone ends %.2f m off\n",
      e.samples, e.rms_xy_m, e.rms_yaw_rad * 180 / std::numbers::pi, e.max_xy_m, e.ramp_samples,
      e.rms_xy_ramp_m, e.rms_yaw_ramp_rad * 180 / std::numbers::pi, e.lost, e.odom_final_m);
  EXPECT_GT(e.samples, 2000);
  EXPECT_GT(e.ramp_samples, 100);
  EXPECT_LT(e.rms_xy_m, 0.03);
  EXPECT_LT(e.rms_yaw_rad, 1.0 * std::numbers::pi / 180);
  EXPECT_LT(e.rms_xy_ramp_m, 0.03);
  EXPECT_LT(e.rms_yaw_ramp_rad, 1.0 * std::numbers::pi / 180);
  EXPECT_EQ(e.lost, 0);
}

TEST(LocalizationCafe, LevellingTheBeamsOnTheRampMatters) {
  // The same run with the attitude ignored: the beams hitting the ramp and the floor from
  // the slope mislead the filter (reported for comparison; the tilt-aware run must be better
  // on the ramp).
  const auto flat = localize_tour(7, cafe_options(), false, 5.0, false);
  const auto tilt = localize_tour(7, cafe_options(), false, 5.0, true);
  std::printf("cafe ramp: attitude ignored RMS %.4f m %.3f deg; levelled RMS %.4f m %.3f deg\n",
              flat.rms_xy_ramp_m, flat.rms_yaw_ramp_rad * 180 / std::numbers::pi,
              tilt.rms_xy_ramp_m, tilt.rms_yaw_ramp_rad * 180 / std::numbers::pi);
  EXPECT_LE(tilt.rms_xy_ramp_m, flat.rms_xy_ramp_m + 0.002);
}

TEST(LocalizationCafe, GlobalLocalizationConverges) {
  auto o = cafe_options();
  o.max_particles = 10000;
  const auto e = localize_tour(8, o, true, 20.0);
  std::printf("cafe global: after 20 s RMS %.4f m %.3f deg, max %.3f m\n", e.rms_xy_m,
              e.rms_yaw_rad * 180 / std::numbers::pi, e.max_xy_m);
  EXPECT_LT(e.rms_xy_m, 0.05);
  EXPECT_LT(e.max_xy_m, 0.3);
}

TEST(LocalizationCafe, DetectsAKidnapAndRecovers) {
  // 25 s into the tour the robot is carried 3.5 m away and turned (the simulator's kidnap
  // fault); odometry does not see it. The filter must say it is lost within a few updates and
  // find itself again with its own random particles, the tour going on meanwhile.
  sim::FaultSpec kidnap;
  kidnap.kind = sim::FaultKind::kKidnap;
  kidnap.at_s = 25.0;
  kidnap.kidnap_to = Pose2D{7.0, 4.9, -0.5};
  const auto& map = cafe_map();
  auto amcl = std::make_unique<Amcl>();
  ASSERT_TRUE(amcl->init(map, cafe_options()).ok());
  bool started = false;
  double lost_at = -1.0;
  double recovered_at = -1.0;
  double worst_after = 0.0;
  drive_tour(
      9, 200.0,
      [&](const Sample& s) {
        if (!started) {
          amcl->set_pose(s.truth.planar(), Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal());
          started = true;
        }
        amcl->update(s.odom, *s.scan, s.pitch_rad, s.roll_rad);
        const auto h = amcl->estimate().health;
        const Pose2D est = amcl->pose_at(s.odom);
        const double err = std::hypot(est.x_m - s.truth.x_m, est.y_m - s.truth.y_m);
        if (s.t_s < 25.0) {
          EXPECT_NE(h, LocalizationHealth::kLost) << s.t_s;
          return;
        }
        if (lost_at < 0 && h == LocalizationHealth::kLost) lost_at = s.t_s - 25.0;
        if (lost_at >= 0 && recovered_at < 0 && err < 0.1 && h == LocalizationHealth::kLocalized) {
          recovered_at = s.t_s - 25.0;
        }
        if (recovered_at >= 0 && s.t_s - 25.0 > recovered_at + 2.0) {
          worst_after = std::max(worst_after, err);
        }
      },
      {kidnap});
  std::printf(
      "cafe kidnap: lost after %.2f s, recovered after %.2f s, worst error 2 s after "
      "recovery %.3f m\n",
      lost_at, recovered_at, worst_after);
  ASSERT_GE(lost_at, 0.0) << "kidnap not detected";
  EXPECT_LT(lost_at, 3.0);
  ASSERT_GE(recovered_at, 0.0) << "not recovered";
  EXPECT_LT(recovered_at, 30.0);
  EXPECT_LT(worst_after, 0.1);
}

}  // namespace
}  // namespace incline::core
