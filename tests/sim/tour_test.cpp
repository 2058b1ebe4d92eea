// The real Segway, Hokuyo and depth-camera code on a lockstep café tour: zero protocol errors
// over 60 s, and byte-identical runs for a seed. Longer than the unit tests: label "slow".
#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "drivers/hokuyo/hokuyo_driver.h"
#include "drivers/segway/segway_driver.h"
#include "drivers/sim/loopback.h"
#include "drivers/sim/teleop.h"

namespace incline::drivers::sim {
namespace {

const std::string kCafe = std::string(INCLINE_SOURCE_DIR) + "/config/worlds/cafe.yaml";
constexpr std::int64_t kMs = 1'000'000;

const std::vector<core::Point2D> kTour{{1, 1},   {7, 1},     {10.6, 3.0}, {10.6, 4.2}, {7, 5},
                                       {3, 9.2}, {8.5, 9.2}, {11.5, 8},   {11.5, 6.6}};

struct Hash {
  std::uint64_t h = 1469598103934665603ULL;
  // FNV-1a over 8-byte words (the tail bytewise): fast enough for depth frames.
  void add(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    std::size_t i = 0;
    for (; i + 8 <= n; i += 8) {
      std::uint64_t w = 0;
      std::memcpy(&w, b + i, 8);
      h = (h ^ w) * 1099511628211ULL;
    }
    for (; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
  }
  template <class T>
  void add(const T& v) {
    add(&v, sizeof(T));
  }
};

struct TourResult {
  std::uint64_t hash = 0;
  int scans = 0;
  int frames = 0;
  segway::SegwayCounters base;
  segway::SegwayFault fault = segway::SegwayFault::kNoStatusYet;
  hokuyo::HokuyoCounters laser;
  hokuyo::HokuyoState laser_state = hokuyo::HokuyoState::kStarting;
  DeviceStats devices;
  SafetyTally safety;
  core::Pose2D odom;
  Pose3D truth;
  double distance_m = 0.0;
};

TourResult tour(double seconds, std::uint64_t seed, bool with_actors, bool hash) {
  auto world = load_world(kCafe);
  EXPECT_TRUE(world) << world.error();
  LoopbackOptions o;
  o.seed = seed;
  if (!with_actors) o.actors = std::vector<std::string>{};
  auto sim = LoopbackSim::create(*world, o);
  EXPECT_TRUE(sim) << sim.error();
  auto& s = **sim;
  segway::SegwayDriver base(s.robot().can(), segway::SegwayOptions{});
  hokuyo::HokuyoDriver laser(*s.robot().laser_stream(), hokuyo::HokuyoOptions{});
  rgbd::DepthFrame frame;
  frame.allocate(s.robot().depth().info());
  TeleopRouteFollower teleop(kTour, TeleopOptions{});
  core::LaserScan scan;
  TourResult r;
  Hash h;
  for (std::int64_t t = 0; t <= static_cast<std::int64_t>(seconds * 1e9); t += 10 * kMs) {
    EXPECT_EQ(s.step_to(t), StepStatus::kOk);
    base.poll(t);
    laser.poll(t);
    if (laser.take_scan(scan)) {
      ++r.scans;
      if (hash) {
        h.add(scan.stamp_ns);
        h.add(scan.ranges_m.data(), sizeof(float) * static_cast<std::size_t>(scan.count));
      }
    }
    if (s.robot().depth().grab(frame, t) == rgbd::DepthStatus::kOk) {
      ++r.frames;
      if (hash) {
        h.add(frame.stamp_ns);
        h.add(frame.depth_mm.data(), frame.depth_mm.size() * sizeof(std::uint16_t));
      }
    }
    const auto cmd = teleop.update(s.evaluation().true_pose().planar(), 0.01);
    base.send_command(t, cmd.v_mps, cmd.w_radps);
    if (hash) {
      h.add(base.state().odom);
      h.add(s.evaluation().true_pose());
    }
  }
  r.hash = h.h;
  r.base = base.counters();
  r.fault = base.state().fault;
  r.laser = laser.counters();
  r.laser_state = laser.state();
  r.devices = s.evaluation().devices();
  r.safety = s.evaluation().safety();
  r.odom = base.state().odom;
  r.truth = s.evaluation().true_pose();
  r.distance_m = s.evaluation().distance_m();
  return r;
}

TEST(CafeTour, RealDriversRunASixtySecondCafeTourWithZeroProtocolErrors) {
  const TourResult r = tour(60.0, 1, false, false);
  // The Segway driver and the simulated base.
  EXPECT_EQ(r.base.decode_errors, 0u);
  EXPECT_EQ(r.base.foreign_frames, 0u);
  EXPECT_EQ(r.base.commands_failed, 0u);
  EXPECT_EQ(r.base.odometry_discontinuities, 0u);
  EXPECT_EQ(r.fault, segway::SegwayFault::kNone);
  EXPECT_GT(r.base.status_frames, 59u * 100u * 9u);
  EXPECT_EQ(r.devices.rmp.protocol_errors, 0u);
  EXPECT_EQ(r.devices.rmp.tx_failures, 0u);
  EXPECT_GT(r.devices.rmp.commands, 5900u);
  // The Hokuyo driver and the simulated UTM-30LX.
  EXPECT_EQ(r.laser.bad_checksums, 0u);
  EXPECT_EQ(r.laser.garbage_lines, 0u);
  EXPECT_EQ(r.laser.lines_too_long, 0u);
  EXPECT_EQ(r.laser.bad_data, 0u);
  EXPECT_EQ(r.laser.bad_status, 0u);
  EXPECT_EQ(r.laser.sensor_errors, 0u);
  EXPECT_EQ(r.laser.stale_events, 0u);
  EXPECT_EQ(r.laser.disconnects, 0u);
  EXPECT_EQ(r.laser_state, hokuyo::HokuyoState::kStreaming);
  EXPECT_EQ(r.devices.utm.rejected_commands, 0u);
  EXPECT_EQ(r.devices.utm.replies_dropped, 0u);
  EXPECT_GE(r.scans, 60 * 40 - 5);
  // The depth camera.
  EXPECT_GE(r.frames, 60 * 30 - 2);
  // The tour itself: it drove, without touching anything, and the driver's odometry is close
  // to the truth but not equal (uncalibrated wheels).
  EXPECT_GT(r.distance_m, 15.0);
  EXPECT_EQ(r.safety.collisions, 0);
  EXPECT_EQ(r.safety.stair_entries, 0);
  const double err = std::hypot(r.odom.x_m - r.truth.x_m, r.odom.y_m - r.truth.y_m);
  EXPECT_LT(err, 1.5);
  EXPECT_GT(err, 0.01);
}

TEST(CafeTour, TwoLockstepRunsWithTheSameSeedAreByteIdentical) {
  // 15 s, with the person (who appears at 6 s) walking.
  const TourResult a = tour(15.0, 7, true, true);
  const TourResult b = tour(15.0, 7, true, true);
  const TourResult c = tour(5.0, 8, true, true);
  const TourResult a5 = tour(5.0, 7, true, true);
  EXPECT_NE(a5.hash, c.hash);
  EXPECT_EQ(a.hash, b.hash);
  EXPECT_EQ(a.scans, b.scans);
}

}  // namespace
}  // namespace incline::drivers::sim
