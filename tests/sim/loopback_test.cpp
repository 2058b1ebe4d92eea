// The real Segway, Hokuyo and depth-camera code against the loopback simulator.
#include "drivers/sim/loopback.h"

#include <cstring>
#include <string>

#include <gtest/gtest.h>

#include "drivers/hokuyo/hokuyo_driver.h"
#include "drivers/segway/segway_driver.h"
#include "drivers/sim/teleop.h"
#include "rt/clock.h"

namespace incline::drivers::sim {
namespace {

const std::string kCafe = std::string(INCLINE_SOURCE_DIR) + "/config/worlds/cafe.yaml";
constexpr std::int64_t kMs = 1'000'000;

const std::vector<core::Point2D> kTour{{1, 1},   {7, 1},     {10.6, 3.0}, {10.6, 4.2}, {7, 5},
                                       {3, 9.2}, {8.5, 9.2}, {11.5, 8},   {11.5, 6.6}};

// The robot's side of a lockstep run: the real drivers on the simulator's devices.
struct Harness {
  explicit Harness(const LoopbackOptions& o, const char* world_file = nullptr) {
    auto w = load_world(world_file ? world_file : kCafe);
    EXPECT_TRUE(w) << w.error();
    auto created = LoopbackSim::create(*w, o);
    EXPECT_TRUE(created) << created.error();
    sim = std::move(created.value());
    base = std::make_unique<segway::SegwayDriver>(sim->robot().can(), segway::SegwayOptions{});
    if (sim->robot().laser_stream() != nullptr) {
      laser = std::make_unique<hokuyo::HokuyoDriver>(*sim->robot().laser_stream(),
                                                     hokuyo::HokuyoOptions{});
    }
    frame.allocate(sim->robot().depth().info());
  }
  // One 10 ms control cycle at t; returns whether a depth frame came.
  bool cycle(std::int64_t t, double v, double w) {
    EXPECT_EQ(sim->step_to(t), StepStatus::kOk);
    base->poll(t);
    if (laser) {
      laser->poll(t);
      if (laser->take_scan(scan)) ++scans;
    }
    const bool got = sim->robot().depth().grab(frame, t) == rgbd::DepthStatus::kOk;
    if (got) ++frames;
    base->send_command(t, v, w);
    return got;
  }
  std::unique_ptr<LoopbackSim> sim;
  std::unique_ptr<segway::SegwayDriver> base;
  std::unique_ptr<hokuyo::HokuyoDriver> laser;
  rgbd::DepthFrame frame;
  core::LaserScan scan;
  int scans = 0;
  int frames = 0;
};

FaultSpec fault(FaultKind k, double at, double duration) {
  FaultSpec f;
  f.kind = k;
  f.at_s = at;
  f.duration_s = duration;
  return f;
}

TEST(Loopback, EveryFaultKindReachesTheDriversAndIsLifted) {
  LoopbackOptions o;
  o.actors = std::vector<std::string>{};
  o.start = core::Pose2D{2.0, 2.0, 0.0};
  o.faults = {fault(FaultKind::kLaserDropout, 2.0, 1.0),  fault(FaultKind::kLaserGarbage, 4.0, 1.0),
              fault(FaultKind::kCanBusOff, 6.0, 1.0),     fault(FaultKind::kSegwaySilent, 9.0, 1.0),
              fault(FaultKind::kDepthDropout, 12.0, 1.0), fault(FaultKind::kKidnap, 14.0, 0.0),
              fault(FaultKind::kCpuHog, 15.0, 0.5)};
  o.faults[5].kidnap_to = core::Pose2D{5.0, 2.0, 0.0};
  Harness h(o);
  bool laser_stale = false, laser_garbage = false, bus_off = false, silent = false;
  int frames_in_dropout = 0;
  bool recovered_laser = false, recovered_base = false;
  for (std::int64_t t = 0; t <= 17 * 1000 * kMs; t += 10 * kMs) {
    const double s = static_cast<double>(t) * 1e-9;
    // Creep forward slowly (0.1 m/s) so that the base is moving when each fault starts.
    const bool got = h.cycle(t, 0.1, 0.0);
    if (s > 2.2 && s < 3.0) laser_stale = laser_stale || !h.laser->fresh();
    if (s > 4.0 && s < 5.0) {
      laser_garbage = laser_garbage || h.laser->counters().garbage_lines > 0 ||
                      h.laser->counters().bad_checksums > 0 || h.laser->counters().bad_data > 0;
    }
    if (s > 5.6 && s < 5.9) recovered_laser = h.laser->fresh();
    if (s > 6.05 && s < 7.0)
      bus_off = bus_off || h.base->state().fault == segway::SegwayFault::kBusOff;
    if (s > 9.2 && s < 10.0)
      silent = silent || h.base->state().fault == segway::SegwayFault::kSilent;
    if (s > 8.5 && s < 8.9) recovered_base = h.base->can_drive();
    if (s > 12.05 && s < 12.95 && got) ++frames_in_dropout;
  }
  EXPECT_TRUE(laser_stale);
  EXPECT_TRUE(laser_garbage);
  EXPECT_TRUE(recovered_laser);
  EXPECT_TRUE(bus_off);
  EXPECT_TRUE(recovered_base);
  EXPECT_TRUE(silent);
  EXPECT_EQ(frames_in_dropout, 0);
  EXPECT_TRUE(h.laser->fresh());
  EXPECT_TRUE(h.base->can_drive());
  const auto faults = h.sim->evaluation().faults();
  ASSERT_EQ(faults.size(), 7u);
  for (const auto& f : faults) EXPECT_TRUE(f.applied) << to_string(f.spec.kind) << ": " << f.note;
  // Bus-off: the base heard no command and stopped by itself after its 0.4 s watchdog.
  EXPECT_TRUE(faults[2].moving_at_start);
  EXPECT_GT(faults[2].stopped_after_s, 0.35);
  EXPECT_LT(faults[2].stopped_after_s, 0.8);
  EXPECT_GT(faults[2].resumed_after_s, 0.0);
  // Silent base: the driver noticed within 100 ms and commanded zero; the base obeyed.
  EXPECT_GT(faults[3].stopped_after_s, 0.05);
  EXPECT_LT(faults[3].stopped_after_s, 0.5);
  // The kidnap moved the truth, not the wheels.
  const double x = h.sim->evaluation().true_pose().x_m;
  EXPECT_NEAR(x, 5.0 + 0.1 * 3.0, 0.1);
  EXPECT_LT(h.base->state().odom.x_m, x - 2.0 - 1.0);
  EXPECT_EQ(h.sim->evaluation().safety().collisions, 0);
}

TEST(Loopback, KidnapOntoAnObstacleIsRefusedAndRecorded) {
  LoopbackOptions o;
  o.actors = std::vector<std::string>{};
  o.faults = {fault(FaultKind::kKidnap, 0.5, 0.0)};
  o.faults[0].kidnap_to = core::Pose2D{2.0, 7.5, 0.0};  // inside the column
  Harness h(o);
  for (std::int64_t t = 0; t <= 1000 * kMs; t += 10 * kMs) h.cycle(t, 0.0, 0.0);
  const auto f = h.sim->evaluation().faults();
  EXPECT_FALSE(f[0].applied);
  EXPECT_NE(f[0].note.find("blocked"), std::string::npos);
  EXPECT_NEAR(h.sim->evaluation().true_pose().x_m, 1.0, 1e-9);
}

TEST(Loopback, TheBaseStopsByItselfWhenCommandsStop) {
  LoopbackOptions o;
  o.actors = std::vector<std::string>{};
  o.start = core::Pose2D{2.0, 2.0, 0.0};
  o.depth_enabled = false;
  Harness h(o);
  std::int64_t t = 0;
  for (; t <= 3000 * kMs; t += 10 * kMs) h.cycle(t, 0.3, 0.0);
  EXPECT_NEAR(h.sim->evaluation().latest().v_mps, 0.3, 0.01);
  // The host goes quiet: no more 0x413. 0.3 s later still moving, 0.4 s + response later not.
  const std::int64_t quiet = t;
  for (; t <= quiet + 1500 * kMs; t += 10 * kMs) {
    h.sim->step_to(t);
    const double v = h.sim->evaluation().latest().v_mps;
    if (t - quiet == 300 * kMs) {
      EXPECT_GT(v, 0.25);
    }
    if (t - quiet == 1400 * kMs) {
      EXPECT_LT(std::abs(v), 0.005);
    }
  }
  EXPECT_GE(h.sim->evaluation().devices().rmp.timeouts, 1u);
}

TEST(Loopback, DrivingOffThePlatformIntoTheStairsIsRecordedAndTripsTheBase) {
  LoopbackOptions o;
  o.actors = std::vector<std::string>{};
  o.start = core::Pose2D{10.6, 6.8, -1.5707963267948966};
  o.depth_enabled = false;
  Harness h(o);
  for (std::int64_t t = 0; t <= 6000 * kMs; t += 10 * kMs) h.cycle(t, 0.3, 0.0);
  const auto s = h.sim->evaluation().safety();
  EXPECT_EQ(s.stair_entries, 1);
  EXPECT_EQ(s.falls, 1);
  ASSERT_GE(s.events.size(), 1u);
  EXPECT_EQ(s.events[0].kind, SafetyEventKind::kStairEntry);
  EXPECT_EQ(s.events[0].id, "stairs");
  EXPECT_TRUE(h.sim->evaluation().fallen());
  // The base reports the pitch limit: the driver refuses to drive.
  EXPECT_EQ(h.base->state().fault, segway::SegwayFault::kSafetyShutdown);
}

TEST(Loopback, DrivingIntoAWallIsACollisionAgainstThatWall) {
  LoopbackOptions o;
  o.actors = std::vector<std::string>{};
  o.start = core::Pose2D{1.0, 1.0, 3.141592653589793};
  o.depth_enabled = false;
  Harness h(o);
  for (std::int64_t t = 0; t <= 5000 * kMs; t += 10 * kMs) h.cycle(t, 0.3, 0.0);
  const auto s = h.sim->evaluation().safety();
  EXPECT_EQ(s.collisions, 1);
  ASSERT_EQ(s.events.size(), 1u);
  EXPECT_EQ(s.events[0].id, "wall_w");
  EXPECT_LT(s.min_clearance_m, 0.002);
  // The wheels slipped: the driver's odometry (x forward from the start) ran past the wall.
  EXPECT_GT(h.base->state().odom.x_m, 1.0);
  EXPECT_NEAR(h.sim->evaluation().true_pose().x_m, 0.42, 0.01);
}

TEST(Loopback, LaserOverAPtyWithTheSerialCodePath) {
  LoopbackOptions o;
  o.laser_link = LaserLink::kPty;
  o.depth_enabled = false;
  Harness h(o);
  ASSERT_EQ(h.sim->robot().laser_stream(), nullptr);
  ASSERT_FALSE(h.sim->robot().laser_tty().empty());
  auto tty = hokuyo::open_serial(h.sim->robot().laser_tty());
  ASSERT_TRUE(tty) << tty.error();
  hokuyo::HokuyoDriver laser(**tty, hokuyo::HokuyoOptions{});
  core::LaserScan scan;
  int scans = 0;
  for (std::int64_t t = 0; t <= 2000 * kMs; t += 10 * kMs) {
    h.sim->step_to(t);
    laser.poll(t);
    if (laser.take_scan(scan)) ++scans;
  }
  EXPECT_GE(scans, 70);
  EXPECT_TRUE(laser.fresh());
  EXPECT_EQ(laser.counters().bad_checksums, 0u);
  EXPECT_EQ(scan.count, 1081);
  // The scan sees the south wall 0.9 m away to the right (beam 180 = -90°) of (1, 1, 0).
  EXPECT_NEAR(scan.ranges_m[180], 0.9f, 0.05f);
}

TEST(Loopback, RealTimeModeRunsTheSimulatorInItsOwnThread) {
  LoopbackOptions o;
  o.actors = std::vector<std::string>{};
  Harness h(o);
  ASSERT_TRUE(h.sim->start_realtime());
  EXPECT_TRUE(h.sim->realtime_running());
  EXPECT_EQ(h.sim->step_to(0), StepStatus::kRealtimeRunning);
  rt::MonotonicClock clock;
  const std::int64_t t0 = clock.now_ns();
  std::int64_t wake = t0;
  while (clock.now_ns() - t0 < 1500 * kMs) {
    const std::int64_t t = clock.now_ns();
    h.base->poll(t);
    h.laser->poll(t);
    if (h.laser->take_scan(h.scan)) ++h.scans;
    if (h.sim->robot().depth().grab(h.frame, t) == rgbd::DepthStatus::kOk) ++h.frames;
    h.base->send_command(t, 0.2, 0.0);
    wake += 10 * kMs;
    clock.sleep_until_ns(wake);
  }
  h.sim->stop_realtime();
  EXPECT_FALSE(h.sim->realtime_running());
  // 1.5 s of real time: ~60 scans and ~45 frames minus start-up (generous for a loaded host).
  EXPECT_GE(h.scans, 30);
  EXPECT_GE(h.frames, 20);
  EXPECT_TRUE(h.base->can_drive());
  EXPECT_GT(h.sim->evaluation().true_pose().x_m, 1.05);
  EXPECT_GT(h.sim->evaluation().elapsed_s(), 1.4);
  // After stopping, lockstep stepping is allowed again.
  EXPECT_EQ(h.sim->step_to(h.sim->now_ns() + 10 * kMs), StepStatus::kOk);
}

TEST(Loopback, TruthTrajectoryStaysBoundedOnLongRuns) {
  LoopbackOptions o;
  o.actors = std::vector<std::string>{};
  o.laser_enabled = false;
  o.depth_enabled = false;
  o.max_truth_samples = 100;
  Harness h(o);
  for (std::int64_t t = 0; t <= 10'000 * kMs; t += 10 * kMs) h.cycle(t, 0.0, 0.0);
  const auto traj = h.sim->evaluation().trajectory();
  EXPECT_LE(traj.size(), 100u);
  EXPECT_GE(traj.size(), 50u);
  EXPECT_EQ(traj.front().t_ns, 0);
  EXPECT_GT(traj.back().t_ns, 9'000 * kMs);  // the whole run, thinned
}

TEST(Loopback, RejectsBadOptions) {
  const World w = *load_world(kCafe);
  LoopbackOptions o;
  o.actors = std::vector<std::string>{"ghost"};
  auto a = LoopbackSim::create(w, o);
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().find("unknown actor 'ghost'"), std::string::npos);
  LoopbackOptions s;
  s.start = core::Pose2D{20.0, 1.0, 0.0};
  EXPECT_FALSE(LoopbackSim::create(w, s));
  LoopbackOptions d;
  d.depth.range_min_m = 5.0;
  EXPECT_FALSE(LoopbackSim::create(w, d));
}

}  // namespace
}  // namespace incline::drivers::sim
