// The real Segway, Hokuyo and depth-camera code against the loopback simulator.
#include "drivers/sim/loopback.h"

#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "drivers/hokuyo/hokuyo_driver.h"
#include "drivers/hokuyo/scip_codec.h"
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
  // A coarser depth image (80x60 rays, delivered as rendered): the faults are what is tested,
  // and this keeps 17 s of simulation affordable in unoptimised sanitizer builds.
  o.depth.decimation = 8;
  o.camera.full_resolution = false;
  Harness h(o);
  bool laser_stale = false, laser_garbage = false, bus_off = false, silent = false;
  int frames_in_dropout = 0, frames_before_dropout = 0, frames_after_dropout = 0;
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
    if (s > 11.05 && s < 11.95 && got) ++frames_before_dropout;
    if (s > 12.05 && s < 12.95 && got) ++frames_in_dropout;
    if (s > 13.05 && s < 13.95 && got) ++frames_after_dropout;
  }
  EXPECT_TRUE(laser_stale);
  EXPECT_TRUE(laser_garbage);
  EXPECT_TRUE(recovered_laser);
  EXPECT_TRUE(bus_off);
  EXPECT_TRUE(recovered_base);
  EXPECT_TRUE(silent);
  EXPECT_GE(frames_before_dropout, 25);  // 30 Hz on both sides of the dropout, none inside
  EXPECT_EQ(frames_in_dropout, 0);
  EXPECT_GE(frames_after_dropout, 25);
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
  // A coarse depth image (40x30 rays, delivered as rendered) so that the simulator keeps up
  // with the wall clock even in an unoptimised sanitizer build on a loaded host: what is tested
  // here is the thread and the clock, not the rendering speed (that is a benchmark).
  o.depth.decimation = 16;
  o.camera.full_resolution = false;
  Harness h(o);
  ASSERT_TRUE(h.sim->start_realtime());
  EXPECT_TRUE(h.sim->realtime_running());
  EXPECT_EQ(h.sim->step_to(0), StepStatus::kRealtimeRunning);
  rt::MonotonicClock clock;
  const std::int64_t t0 = clock.now_ns();
  std::int64_t wake = t0;
  // At least 1.5 s, then until the robot side has seen enough (a starved sanitizer build on a
  // loaded host needs longer; 30 s is the give-up point, far beyond that).
  auto enough = [&] {
    return h.scans >= 30 && h.frames >= 20 && h.base->can_drive() &&
           h.sim->evaluation().true_pose().x_m > 1.05;
  };
  while (clock.now_ns() - t0 < 1500 * kMs || (!enough() && clock.now_ns() - t0 < 30'000 * kMs)) {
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
  const std::int64_t stopped = clock.now_ns();
  EXPECT_FALSE(h.sim->realtime_running());
  // The simulated clock is the monotonic clock: never ahead of it, and it kept up.
  EXPECT_LE(h.sim->now_ns(), stopped);
  EXPECT_GT(h.sim->now_ns(), t0 + 1000 * kMs);
  // 1.5 s of real time: ~60 scans and ~45 frames minus start-up.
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

// The simulated UTM-30LX alone on a socketpair, parsed by the real SCIP codec: every command it
// answers, and the ones it refuses.
TEST(SimUtm, AnswersEveryScipCommandAndRefusesBadOnes) {
  auto pair = hokuyo::make_stream_pair();
  ASSERT_TRUE(pair) << pair.error();
  // Named references, not a structured binding: lambdas below capture them (clang < 16).
  hokuyo::FdStream& host = *pair.value().first;
  hokuyo::FdStream& device = *pair.value().second;
  SimUtm30lx sensor(device, SimUtmOptions{}, 1);
  hokuyo::ScipParser parser;
  std::int64_t t = 0;
  // Sends one command line and returns the replies that came back.
  auto ask = [&](std::string_view line) {
    std::size_t n = 0;
    EXPECT_EQ(host.write_some(line, n), hokuyo::IoResult::kOk);
    EXPECT_EQ(n, line.size());
    t += 10 * kMs;
    sensor.service(t);
    std::vector<hokuyo::ScipReply> replies;
    char buf[8192];
    while (host.read_some(buf, n) == hokuyo::IoResult::kOk && n > 0) {
      std::size_t off = 0;
      while (off < n) {
        std::size_t used = 0;
        const auto e = parser.feed({buf + off, n - off}, used);
        off += used;
        EXPECT_NE(e, hokuyo::ParseEvent::kBadChecksum);
        if (e == hokuyo::ParseEvent::kReply) replies.push_back(parser.reply());
        if (e == hokuyo::ParseEvent::kNeedMore) break;
      }
    }
    return replies;
  };
  auto status = [](const hokuyo::ScipReply& r) { return std::string(r.status.data(), 2); };

  auto vv = ask("VV\n");
  ASSERT_EQ(vv.size(), 1u);
  EXPECT_EQ(status(vv[0]), "00");
  EXPECT_NE(vv[0].field("PROD").find("UTM-30LX"), std::string_view::npos);
  EXPECT_EQ(vv[0].field("SERI"), "SIM00001");
  auto pp = ask("PP\n");
  ASSERT_EQ(pp.size(), 1u);
  EXPECT_EQ(pp[0].field("DMIN"), "23");
  EXPECT_EQ(pp[0].field("DMAX"), "60000");
  EXPECT_EQ(pp[0].field("AMAX"), "1080");
  EXPECT_EQ(pp[0].field("AFRT"), "540");
  EXPECT_EQ(pp[0].field("SCAN"), "2400");
  auto ii = ask("II\n");
  ASSERT_EQ(ii.size(), 1u);
  EXPECT_EQ(ii[0].field("LASR"), "OFF");

  // GD with the laser off is refused; BM turns it on (twice: "02" already on).
  auto gd_off = ask("GD0000108001\n");
  ASSERT_EQ(gd_off.size(), 1u);
  EXPECT_EQ(status(gd_off[0]), "10");
  auto bm = ask("BM\n");
  ASSERT_EQ(bm.size(), 1u);
  EXPECT_EQ(status(bm[0]), "00");
  EXPECT_EQ(status(ask("BM\n").at(0)), "02");
  EXPECT_TRUE(sensor.laser_on());

  // GD: one scan at the next scan time, nothing before it.
  EXPECT_TRUE(ask("GD0000108001\n").empty());
  EXPECT_TRUE(sensor.wants_scan());
  core::LaserScan scan;
  scan.count = 1081;
  for (int i = 0; i < scan.count; ++i) scan.ranges_m[static_cast<std::size_t>(i)] = 2.0f;
  scan.ranges_m[540] = std::numeric_limits<float>::quiet_NaN();  // no return
  sensor.scan_complete(scan, t);
  auto gd = ask("");
  ASSERT_EQ(gd.size(), 1u);
  EXPECT_EQ(status(gd[0]), "00");
  ASSERT_EQ(gd[0].count, 1081);
  EXPECT_EQ(gd[0].ranges_mm[0], 2000u);
  EXPECT_EQ(gd[0].ranges_mm[1080], 2000u);
  EXPECT_LT(gd[0].ranges_mm[540], 23u);  // an error code below DMIN
  EXPECT_FALSE(sensor.wants_scan());

  // Refused: an unknown command, a malformed scan command, a step beyond AMAX. The host's
  // parser drops replies to commands it would never send (their echo is not a command), so
  // these are checked byte for byte: echo, error status with its checksum, empty line.
  auto ask_raw = [&](std::string_view line) {
    std::size_t n = 0;
    EXPECT_EQ(host.write_some(line, n), hokuyo::IoResult::kOk);
    t += 10 * kMs;
    sensor.service(t);
    std::string got;
    char buf[512];
    while (host.read_some(buf, n) == hokuyo::IoResult::kOk && n > 0) got.append(buf, n);
    return got;
  };
  const std::uint64_t rejected = sensor.counters().rejected_commands;
  EXPECT_EQ(ask_raw("XX\n"), "XX\n0Ee\n\n");                            // unknown command
  EXPECT_EQ(ask_raw("MD000010800\n"), "MD000010800\n0Ee\n\n");          // wrong length
  EXPECT_EQ(ask_raw("MD0000108101000\n"), "MD0000108101000\n04T\n\n");  // end step > AMAX
  EXPECT_EQ(sensor.counters().rejected_commands, rejected + 3);
  EXPECT_FALSE(sensor.wants_scan());  // none of them started a scan

  // QT: laser off, no scans.
  EXPECT_EQ(status(ask("QT\n").at(0)), "00");
  EXPECT_FALSE(sensor.laser_on());
  EXPECT_EQ(ask("II\n").at(0).field("LASR"), "OFF");
}

}  // namespace
}  // namespace incline::drivers::sim
