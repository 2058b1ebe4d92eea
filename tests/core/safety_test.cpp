#include <cmath>
#include <limits>
#include <memory>
#include <ostream>
#include <random>

#include <gtest/gtest.h>

#include "core/safety/safety_supervisor.h"
#include "rt/alloc_guard.h"

namespace incline::core::safety {

void PrintTo(SafetyState s, std::ostream* os) {
  *os << to_string(s);
}
void PrintTo(StopCause c, std::ostream* os) {
  *os << to_string(c);
}

namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kCycle = 10 * kMs;

class SafetyTest : public ::testing::Test {
 protected:
  void SetUp() override { make(); }
  void make() { sup = std::make_unique<SafetySupervisor>(opt); }

  /// One cycle `dt` after the last; the data stamps follow `now` while `fresh` says so.
  SafetyOutput step(std::int64_t dt = kCycle) {
    now += dt;
    in.now_ns = now;
    if (fresh_odom) in.odometry_stamp_ns = now;
    if (fresh_laser) in.laser_stamp_ns = now;
    if (fresh_loc) in.localization_stamp_ns = now;
    return sup->step(in);
  }
  /// Runs until the start-up hold-off has passed and commands go through.
  void arm() {
    for (int i = 0; i < 1000 && sup->state() != SafetyState::kRunning; ++i) step();
    ASSERT_EQ(sup->state(), SafetyState::kRunning);
  }
  /// From the cycle that entered the hold-off: still held 1 ns before it ends, running at
  /// its end.
  void expect_hold_off_then_running() {
    EXPECT_EQ(step(opt.recovery_holdoff_us * 1000 - 1).state, SafetyState::kHoldOff);
    EXPECT_EQ(step(1).state, SafetyState::kRunning);
  }
  /// Drives with `cmd` until the output settles there (under the acceleration limits).
  void settle(VelocityCommand cmd) {
    in.requested = cmd;
    for (int i = 0; i < 1000; ++i) step();
    in.requested = cmd;
  }

  SafetyOptions opt;
  std::unique_ptr<SafetySupervisor> sup;
  SafetyInput in;
  std::int64_t now = 5000 * kMs;
  bool fresh_odom = true;
  bool fresh_laser = true;
  bool fresh_loc = true;
};

TEST_F(SafetyTest, StartsStoppedAndReleasesAfterTheHoldOff) {
  // The default (startup_holdoff): the start waits the hold-off, as a recovery.
  in.requested = {0.5, 0.0};
  auto o = step();
  EXPECT_EQ(o.state, SafetyState::kHoldOff);  // fresh data from the first cycle
  EXPECT_EQ(o.command, VelocityCommand{});
  const std::int64_t t0 = now;
  while (now + kCycle < t0 + opt.recovery_holdoff_us * 1000) {
    o = step();
    ASSERT_EQ(o.command, VelocityCommand{});
  }
  EXPECT_EQ(sup->state(), SafetyState::kHoldOff);
  o = step();
  EXPECT_EQ(o.state, SafetyState::kRunning);
  EXPECT_NEAR(o.command.v_mps, opt.max_accel_mps2 * 0.01, 1e-12);  // ramps up from zero
  EXPECT_EQ(sup->stats().stops, 0u);                               // start-up is not a stop
  EXPECT_EQ(sup->event_count(), 0u);
}

// The start without the hold-off (startup_holdoff = false): inputs still arriving are no fault.
class SafetyStartTest : public SafetyTest {
 protected:
  void SetUp() override {
    opt.startup_holdoff = false;
    make();
  }
};

TEST_F(SafetyStartTest, StartsStoppedAndRunsOnceEveryInputIsFresh) {
  // Before the first cycle it is stopped; fresh data and no fault from the first cycle on: an
  // input arriving is no fault recovered from, so no hold-off.
  EXPECT_EQ(sup->state(), SafetyState::kStopped);
  in.requested = {0.5, 0.0};
  const auto o = step();
  EXPECT_EQ(o.state, SafetyState::kRunning);
  EXPECT_NEAR(o.command.v_mps, opt.max_accel_mps2 * 0.01, 1e-12);  // ramps up from zero
  EXPECT_EQ(sup->stats().stops, 0u);                               // start-up is not a stop
  EXPECT_EQ(sup->event_count(), 0u);
}

TEST_F(SafetyStartTest, InputsArrivingAtStartUpReleaseInTheCycleTheLastArrives) {
  in.requested = {0.5, 0.0};
  fresh_loc = false;  // localization converges after odometry and laser
  for (int i = 0; i < 20; ++i) {
    const auto o = step();
    ASSERT_EQ(o.state, SafetyState::kStopped);
    ASSERT_EQ(o.causes, bit(StopCause::kStaleLocalization));
  }
  // The first estimate is already older than the maximum age (a slow first update): it is
  // not fresh yet, and not a fault either.
  in.localization_stamp_ns = now + kCycle - opt.localization_max_age_us * 1000 - 1;
  EXPECT_EQ(step().state, SafetyState::kStopped);
  fresh_loc = true;
  const auto o = step();
  EXPECT_EQ(o.state, SafetyState::kRunning);
  EXPECT_GT(o.command.v_mps, 0.0);
  EXPECT_EQ(sup->stats().stops, 0u);
  EXPECT_EQ(sup->event_count(), 0u);
}

TEST_F(SafetyTest, WithTheStartUpHoldOffInputsArrivingLateStillWaitIt) {
  in.requested = {0.5, 0.0};
  fresh_loc = false;
  for (int i = 0; i < 20; ++i) ASSERT_EQ(step().state, SafetyState::kStopped);
  fresh_loc = true;
  auto o = step();
  EXPECT_EQ(o.state, SafetyState::kHoldOff);
  expect_hold_off_then_running();
}

TEST_F(SafetyStartTest, InputFreshOnceThenStaleAtStartUpNeedsTheHoldOff) {
  // Odometry arrives, then stops before the laser's first scan: the odometry recovering is a
  // recovery from a fault, not an arrival, although motion was never allowed yet.
  in.requested = {0.5, 0.0};
  fresh_laser = false;
  step();
  fresh_odom = false;
  step(opt.odometry_max_age_us * 1000 + 1);
  EXPECT_EQ(sup->active_causes(), bit(StopCause::kStaleOdometry) | bit(StopCause::kStaleLaser));
  fresh_odom = true;
  fresh_laser = true;
  auto o = step();
  const std::int64_t cleared = now;
  EXPECT_EQ(o.state, SafetyState::kHoldOff);
  o = step(opt.recovery_holdoff_us * 1000 - 1);
  EXPECT_EQ(o.state, SafetyState::kHoldOff);
  EXPECT_EQ(o.command, VelocityCommand{});
  o = step(1);
  EXPECT_EQ(now - cleared, opt.recovery_holdoff_us * 1000);
  EXPECT_EQ(o.state, SafetyState::kRunning);
  EXPECT_EQ(sup->event_count(), 0u);  // before the first release: start-up, not logged
}

TEST_F(SafetyStartTest, FaultAtStartUpNeedsTheHoldOff) {
  // A driver fault while the inputs are still arriving: the hold-off runs once it clears.
  in.requested = {0.5, 0.0};
  fresh_laser = false;
  in.driver_fault_flags = 1;
  step();
  step();
  in.driver_fault_flags = 0;
  fresh_laser = true;
  auto o = step();
  EXPECT_EQ(o.state, SafetyState::kHoldOff);
  expect_hold_off_then_running();
}

TEST_F(SafetyStartTest, DriversComingUpAtStartUpNeedNoHoldOff) {
  // The base's start-up (no status yet, the driver's hold on its first status): stopped while
  // it lasts, running in the cycle it ends, when the caller says the drivers are starting ...
  in.requested = {0.5, 0.0};
  in.driver_fault_flags = 1;
  in.drivers_starting = true;
  for (int i = 0; i < 20; ++i) ASSERT_EQ(step().state, SafetyState::kStopped);
  in.driver_fault_flags = 0;
  in.drivers_starting = false;
  auto o = step();
  EXPECT_EQ(o.state, SafetyState::kRunning);
  EXPECT_GT(o.command.v_mps, 0.0);
  EXPECT_EQ(sup->event_count(), 0u);
  // ... and with the hold-off when another cause came with it (an operator stop).
  make();
  in.driver_fault_flags = 1;
  in.drivers_starting = true;
  in.operator_stop = true;
  step();
  in.operator_stop = false;
  step();
  in.driver_fault_flags = 0;
  in.drivers_starting = false;
  o = step();
  EXPECT_EQ(o.state, SafetyState::kHoldOff);
  expect_hold_off_then_running();
}

TEST_F(SafetyStartTest, LocalizationRequiredLaterIsAwaitedWithoutTheHoldOff) {
  // A mapping tour ends and navigation starts: localization becomes required before its first
  // estimate. The robot stops (a logged event: it had been running) and runs again when the
  // estimate arrives, without the hold-off; a second loss of it is a fault.
  in.localization_required = false;
  fresh_loc = false;
  in.localization_stamp_ns = 0;
  arm();
  in.localization_required = true;
  auto o = step();
  EXPECT_EQ(o.state, SafetyState::kStopped);
  ASSERT_EQ(sup->event_count(), 1u);
  EXPECT_EQ(sup->event(0).cause, StopCause::kStaleLocalization);
  fresh_loc = true;
  o = step();
  EXPECT_EQ(o.state, SafetyState::kRunning);
  EXPECT_EQ(sup->event(0).released_ns, now);
  fresh_loc = false;
  step(opt.localization_max_age_us * 1000 + 1);
  EXPECT_EQ(sup->state(), SafetyState::kStopped);
  fresh_loc = true;
  EXPECT_EQ(step().state, SafetyState::kHoldOff);
}

TEST_F(SafetyStartTest, StaleInputAfterRunningNeedsTheHoldOff) {
  arm();
  fresh_laser = false;
  step(opt.laser_max_age_us * 1000 + 1);
  EXPECT_EQ(sup->state(), SafetyState::kStopped);
  fresh_laser = true;
  auto o = step();
  EXPECT_EQ(o.state, SafetyState::kHoldOff);
  expect_hold_off_then_running();
  EXPECT_EQ(sup->event(0).released_ns, now);
}

TEST_F(SafetyTest, MissingDataAtStartUpKeepsItStopped) {
  fresh_laser = false;  // never a scan
  for (int i = 0; i < 200; ++i) {
    const auto o = step();
    ASSERT_EQ(o.state, SafetyState::kStopped);
    ASSERT_TRUE(has(o.causes, StopCause::kStaleLaser));
  }
  EXPECT_EQ(sup->event_count(), 0u);
}

TEST_F(SafetyTest, SpeedLimitsOnBothSides) {
  arm();
  settle({1.0, 0.0});
  auto o = step();
  EXPECT_DOUBLE_EQ(o.command.v_mps, 1.0);
  EXPECT_FALSE(o.speed_limited);
  settle({1.2, 0.6});
  o = step();
  EXPECT_TRUE(o.speed_limited);
  EXPECT_FALSE(o.accel_limited);
  EXPECT_NEAR(o.command.v_mps, 1.0, 1e-9);  // curvature kept: w scaled by the same factor
  EXPECT_NEAR(o.command.w_radps, 0.5, 1e-9);

  settle({0.0, 1.0});
  o = step();
  EXPECT_DOUBLE_EQ(o.command.w_radps, 1.0);
  EXPECT_FALSE(o.speed_limited);
  in.requested = {0.0, 1.01};
  o = step();
  EXPECT_TRUE(o.speed_limited);
  EXPECT_NEAR(o.command.w_radps, 1.0, 1e-12);

  settle({-0.3, 0.0});
  o = step();
  EXPECT_DOUBLE_EQ(o.command.v_mps, -0.3);
  EXPECT_FALSE(o.speed_limited);
  in.requested = {-0.4, 0.0};
  o = step();
  EXPECT_TRUE(o.speed_limited);
  EXPECT_NEAR(o.command.v_mps, -0.3, 1e-12);
}

TEST_F(SafetyTest, PerAxisClampWithoutCurvaturePreservation) {
  opt.preserve_curvature = false;
  make();
  arm();
  settle({1.5, 0.5});
  const auto o = step();
  EXPECT_NEAR(o.command.v_mps, 1.0, 1e-12);
  EXPECT_NEAR(o.command.w_radps, 0.5, 1e-12);
}

TEST_F(SafetyTest, AccelerationLimitsOnBothSides) {
  arm();
  settle({0.0, 0.0});
  in.requested = {0.005, 0.0};  // exactly max_accel * period
  auto o = step();
  EXPECT_FALSE(o.accel_limited);
  EXPECT_DOUBLE_EQ(o.command.v_mps, 0.005);
  in.requested = {0.0101, 0.0};
  o = step();
  EXPECT_TRUE(o.accel_limited);
  EXPECT_NEAR(o.command.v_mps, 0.010, 1e-12);

  settle({1.0, 0.0});
  in.requested = {0.0, 0.0};  // braking: max_decel * period = 0.01
  o = step();
  EXPECT_TRUE(o.accel_limited);
  EXPECT_NEAR(o.command.v_mps, 0.99, 1e-12);

  settle({0.0, 0.0});
  in.requested = {0.0, 0.015};  // max_yaw_accel * period
  o = step();
  EXPECT_FALSE(o.accel_limited);
  in.requested = {0.0, 0.0301};
  o = step();
  EXPECT_TRUE(o.accel_limited);
  EXPECT_NEAR(o.command.w_radps, 0.030, 1e-12);
}

TEST_F(SafetyTest, EmergencyBrakeDropsTheSpeedAtOnceOnlyWhenFlagged) {
  arm();
  settle({0.8, 0.2});
  // Not flagged: braking ramps at max_decel (0.01 per cycle), the arc kept.
  in.requested = {0.0, 0.0};
  in.emergency_brake = false;
  auto o = step();
  EXPECT_TRUE(o.accel_limited);
  EXPECT_FALSE(o.emergency_braked);
  EXPECT_NEAR(o.command.v_mps, 0.79, 1e-12);
  // Flagged: the command falls at once (the base brakes at its own limit), the turn too.
  in.emergency_brake = true;
  o = step();
  EXPECT_TRUE(o.emergency_braked);
  EXPECT_EQ(o.command, (VelocityCommand{0.0, 0.0}));
  EXPECT_EQ(sup->stats().emergency_brake_cycles, 1u);
}

TEST_F(SafetyTest, EmergencyBrakeNeverSpeedsUpOrTurnsHarderUnlimited) {
  arm();
  settle({0.5, 0.0});
  in.emergency_brake = true;
  // Speeding up: still max_accel * period.
  in.requested = {0.9, 0.0};
  auto o = step();
  EXPECT_FALSE(o.emergency_braked);
  EXPECT_NEAR(o.command.v_mps, 0.505, 1e-12);
  // Braking while turning harder: the speed falls at once, the turn stays rate-limited.
  in.requested = {0.1, 0.5};
  o = step();
  EXPECT_TRUE(o.emergency_braked);
  EXPECT_DOUBLE_EQ(o.command.v_mps, 0.1);
  EXPECT_NEAR(o.command.w_radps, 0.015, 1e-12);
  // A brake within the normal limit is not an emergency brake.
  in.requested = {0.095, 0.015};
  o = step();
  EXPECT_FALSE(o.emergency_braked);
  EXPECT_DOUBLE_EQ(o.command.v_mps, 0.095);
  // Reversing brakes to zero first: flagged, at once (never on into reverse unramped).
  in.requested = {-0.3, 0.015};
  o = step();
  EXPECT_TRUE(o.emergency_braked);
  EXPECT_DOUBLE_EQ(o.command.v_mps, 0.0);
  // From zero the other way: max_accel * period, flagged or not.
  o = step();
  EXPECT_FALSE(o.emergency_braked);
  EXPECT_NEAR(o.command.v_mps, -0.005, 1e-12);
}

TEST_F(SafetyTest, ReversingBrakesAtTheBrakingLimitThenSpeedsUpAtTheAccelerationLimit) {
  // Backing away from a person while driving towards them brakes as fast as a stop does
  // (max_decel * period = 0.01 per cycle), not at the acceleration limit (0.005).
  for (const double v0 : {0.3, -0.25}) {
    arm();
    settle({v0, 0.0});
    const double sg = v0 > 0.0 ? 1.0 : -1.0;
    in.requested = {-sg * 0.25, 0.0};
    auto o = step();
    EXPECT_TRUE(o.accel_limited) << v0;
    EXPECT_NEAR(o.command.v_mps, v0 - sg * 0.01, 1e-12) << v0;
    // Down to zero at 0.01 per cycle: a stop request brakes the same.
    int cycles = 1;
    while (o.command.v_mps * sg > 1e-9 && cycles < 1000) {
      o = step();
      ++cycles;
    }
    EXPECT_EQ(cycles, static_cast<int>(std::round(std::fabs(v0) / 0.01))) << v0;
    EXPECT_NEAR(o.command.v_mps, 0.0, 1e-9) << v0;
    // Then the other way at 0.005 per cycle.
    const double at_zero = o.command.v_mps;
    o = step();
    EXPECT_NEAR(o.command.v_mps, at_zero - sg * 0.005, 1e-9) << v0;
  }
}

TEST_F(SafetyTest, AccelerationLimitKeepsTheArc) {
  arm();
  settle({0.0, 0.0});
  in.requested = {0.8, 0.4};
  const auto o = step();
  ASSERT_GT(o.command.w_radps, 0.0);
  EXPECT_NEAR(o.command.v_mps / o.command.w_radps, 2.0, 1e-9);
}

TEST_F(SafetyTest, BrakingIsNotSlowedByTheTurnRatesRamp) {
  // Braking out of a turn (slowing to 0.55 with the turn ending, as the keep-clear filter's
  // leave does): the yaw rate falls at max_yaw_accel * period = 0.015 per cycle and |v| at
  // max_decel * period = 0.01. Scaled with the turn rate's ramp (0.015 of the 0.3 asked) |v|
  // would fall 0.0025 in the cycle instead: the robot ends farther on, towards what it brakes for.
  arm();
  settle({0.6, -0.3});
  in.requested = {0.55, 0.0};
  auto o = step();
  EXPECT_TRUE(o.accel_limited);
  EXPECT_NEAR(o.command.v_mps, 0.59, 1e-12);
  EXPECT_NEAR(o.command.w_radps, -0.285, 1e-12);
  // A brake within the braking limit goes through as asked, the turn rate ramping on.
  in.requested = {0.585, 0.0};
  o = step();
  EXPECT_NEAR(o.command.v_mps, 0.585, 1e-12);
  EXPECT_NEAR(o.command.w_radps, -0.27, 1e-12);
  // Speeding up into a turn still keeps the arc (the other side of the rule): both scaled by
  // the tighter of 0.005 / 0.2 and 0.015 / 0.3.
  settle({0.2, 0.0});
  in.requested = {0.4, 0.3};
  o = step();
  EXPECT_TRUE(o.accel_limited);
  EXPECT_NEAR(o.command.v_mps, 0.205, 1e-12);
  EXPECT_NEAR(o.command.w_radps, 0.0075, 1e-12);
}

TEST_F(SafetyTest, StaleOdometryOnBothSidesOfTheAge) {
  arm();
  settle({0.5, 0.0});
  fresh_odom = false;
  const std::int64_t stamp = in.odometry_stamp_ns;
  // Age exactly 50 ms: still fresh.
  auto o = step(50 * kMs);
  EXPECT_EQ(o.state, SafetyState::kRunning);
  EXPECT_GT(o.command.v_mps, 0.0);
  o = step(1);  // 1 ns past
  EXPECT_EQ(o.state, SafetyState::kStopped);
  EXPECT_TRUE(has(o.causes, StopCause::kStaleOdometry));
  EXPECT_EQ(o.command, VelocityCommand{});
  ASSERT_EQ(sup->event_count(), 1u);
  const StopEvent& e = sup->event(0);
  EXPECT_EQ(e.cause, StopCause::kStaleOdometry);
  EXPECT_EQ(e.cause_ns, stamp + 50 * kMs);
  EXPECT_EQ(e.zero_commanded_ns, now);
  EXPECT_EQ(e.latency_ns(), 1);
  EXPECT_EQ(sup->stats().stops, 1u);
}

TEST_F(SafetyTest, StaleLaserAndLocalization) {
  arm();
  fresh_laser = false;
  auto o = step(100 * kMs);
  EXPECT_EQ(o.state, SafetyState::kRunning);
  o = step(1);
  EXPECT_TRUE(has(o.causes, StopCause::kStaleLaser));

  make();
  fresh_laser = true;
  arm();
  fresh_loc = false;
  o = step(250 * kMs);
  EXPECT_EQ(o.state, SafetyState::kRunning);
  o = step(1);
  EXPECT_TRUE(has(o.causes, StopCause::kStaleLocalization));

  // A mapping tour runs without localization: its age does not matter.
  make();
  in.localization_required = false;
  in.localization_stamp_ns = 0;
  arm();
  o = step(1000 * kMs);
  EXPECT_EQ(o.state, SafetyState::kRunning);
}

TEST_F(SafetyTest, ZeroMaxAgeDisablesTheCheck) {
  opt.laser_max_age_us = 0;
  make();
  fresh_laser = false;
  in.laser_stamp_ns = 0;
  arm();
  EXPECT_EQ(step(10'000 * kMs).state, SafetyState::kRunning);
}

TEST_F(SafetyTest, FutureStampIsAClockFault) {
  arm();
  fresh_odom = false;
  in.odometry_stamp_ns = now + kCycle + kCycle;  // one period ahead of the next cycle
  auto o = step();
  EXPECT_EQ(o.state, SafetyState::kRunning);
  in.odometry_stamp_ns = now + kCycle + kCycle + 1;
  o = step();
  EXPECT_TRUE(has(o.causes, StopCause::kStaleOdometry));
}

TEST_F(SafetyTest, LaserStopsWithinTwoCyclesInA100HzLoop) {
  // Scans every 25 ms (40 Hz), odometry every cycle; the laser dies at some odd time.
  arm();
  settle({0.8, 0.0});
  fresh_laser = false;
  std::int64_t last_scan = now;
  const std::int64_t dies_at = now + 1234 * kMs + 567;
  int stopped_cycle = -1;
  for (int i = 0; i < 200 && stopped_cycle < 0; ++i) {
    if (now + kCycle < dies_at && now + kCycle - last_scan >= 25 * kMs) {
      last_scan = now + kCycle;
      in.laser_stamp_ns = last_scan;
    }
    if (step().state == SafetyState::kStopped) stopped_cycle = i;
  }
  ASSERT_GE(stopped_cycle, 0);
  ASSERT_EQ(sup->event_count(), 1u);
  const StopEvent& e = sup->event(0);
  EXPECT_EQ(e.cause_ns, last_scan + 100 * kMs);
  EXPECT_GT(e.latency_ns(), 0);
  EXPECT_LE(e.latency_ns(), 2 * kCycle);
  EXPECT_EQ(sup->stats().over_budget, 0u);
  EXPECT_EQ(sup->stats().max_latency_ns, e.latency_ns());
}

TEST_F(SafetyTest, DeadlineMissStreakOnBothSides) {
  arm();
  in.deadline_missed = true;
  step();
  EXPECT_EQ(step().state, SafetyState::kRunning);  // 2 in a row
  in.deadline_missed = false;
  step();  // the streak breaks
  in.deadline_missed = true;
  step();
  step();
  EXPECT_EQ(sup->state(), SafetyState::kRunning);
  const auto o = step();  // 3 in a row
  EXPECT_EQ(o.state, SafetyState::kStopped);
  EXPECT_TRUE(has(o.causes, StopCause::kDeadlineMisses));
  EXPECT_EQ(sup->event(0).latency_ns(), 0);
  in.deadline_missed = false;
  EXPECT_EQ(step().state, SafetyState::kHoldOff);
}

TEST_F(SafetyTest, DriverFaultLatencyFromTheDriversStamp) {
  arm();
  in.driver_fault_flags = 0x1;
  in.driver_fault_since_ns = now + kCycle - 20 * kMs;  // raised 20 ms before this cycle
  auto o = step();
  EXPECT_TRUE(has(o.causes, StopCause::kDriverFault));
  EXPECT_EQ(sup->event(0).latency_ns(), 20 * kMs);
  EXPECT_EQ(sup->stats().over_budget, 0u);  // exactly 2 cycles: within the budget
  in.driver_fault_flags = 0x4;
  step();
  EXPECT_EQ(sup->event(0).driver_fault_flags, 0x5u);  // every flag seen during the fault
  EXPECT_EQ(sup->event_count(), 1u);                  // still the same cause

  in.driver_fault_flags = 0;
  make();
  arm();
  in.driver_fault_flags = 0x2;
  in.driver_fault_since_ns = now + kCycle - 20 * kMs - 1;
  step();
  EXPECT_EQ(sup->stats().over_budget, 1u);

  in.driver_fault_flags = 0;
  make();
  arm();
  in.driver_fault_flags = 0x2;
  in.driver_fault_since_ns = now + 10 * kCycle;  // in the future: taken as now
  step();
  EXPECT_EQ(sup->event(0).latency_ns(), 0);
}

TEST_F(SafetyTest, OperatorStopAndInvalidCommand) {
  arm();
  in.operator_stop = true;
  auto o = step();
  EXPECT_TRUE(has(o.causes, StopCause::kOperatorStop));
  EXPECT_EQ(o.command, VelocityCommand{});
  in.operator_stop = false;

  make();
  arm();
  in.requested = {std::numeric_limits<double>::quiet_NaN(), 0.0};
  o = step();
  EXPECT_TRUE(has(o.causes, StopCause::kInvalidCommand));
  EXPECT_EQ(o.command, VelocityCommand{});
  in.requested = {0.0, std::numeric_limits<double>::infinity()};
  EXPECT_EQ(step().state, SafetyState::kStopped);
  in.requested = {0.1, 0.0};
  EXPECT_EQ(step().state, SafetyState::kHoldOff);
}

TEST_F(SafetyTest, HoldOffOnBothSidesAndReleaseRamps) {
  arm();
  settle({0.5, 0.0});
  in.operator_stop = true;
  step();
  in.operator_stop = false;
  auto o = step();
  const std::int64_t cleared = now;
  EXPECT_EQ(o.state, SafetyState::kHoldOff);
  EXPECT_EQ(sup->event(0).cleared_ns, cleared);
  o = step(opt.recovery_holdoff_us * 1000 - 1);
  EXPECT_EQ(o.state, SafetyState::kHoldOff);
  EXPECT_EQ(o.command, VelocityCommand{});
  EXPECT_EQ(sup->event(0).released_ns, 0);
  o = step(1);
  EXPECT_EQ(o.state, SafetyState::kRunning);
  EXPECT_NEAR(o.command.v_mps, 0.005, 1e-12);  // from zero, under the acceleration limit
  EXPECT_EQ(sup->event(0).released_ns, now);
}

TEST_F(SafetyTest, CauseDuringHoldOffRestartsItInTheSameEpisode) {
  arm();
  in.operator_stop = true;
  step();
  in.operator_stop = false;
  step();
  step(200 * kMs);
  in.deadline_missed = true;
  step();
  step();
  step();  // a streak of 3 during the hold-off
  EXPECT_EQ(sup->state(), SafetyState::kStopped);
  in.deadline_missed = false;
  step();
  const std::int64_t cleared = now;
  while (now + kCycle < cleared + opt.recovery_holdoff_us * 1000) step();
  EXPECT_EQ(sup->state(), SafetyState::kHoldOff);
  step();
  EXPECT_EQ(sup->state(), SafetyState::kRunning);
  EXPECT_EQ(sup->stats().stops, 1u);
  EXPECT_EQ(sup->stats().events, 2u);
  EXPECT_EQ(sup->event(0).released_ns, now);
  EXPECT_EQ(sup->event(1).released_ns, now);
}

TEST_F(SafetyTest, ReleaseWaitsForEveryCause) {
  arm();
  in.operator_stop = true;
  in.driver_fault_flags = 1;
  auto o = step();
  ASSERT_EQ(sup->event_count(), 2u);
  EXPECT_EQ(sup->event(0).cause, StopCause::kDriverFault);  // logged in cause-bit order
  EXPECT_EQ(sup->event(1).cause, StopCause::kOperatorStop);
  in.operator_stop = false;
  o = step();
  EXPECT_EQ(o.state, SafetyState::kStopped);
  EXPECT_EQ(sup->event(0).cleared_ns, 0);
  EXPECT_EQ(sup->event(1).cleared_ns, now);
  in.driver_fault_flags = 0;
  EXPECT_EQ(step().state, SafetyState::kHoldOff);
}

TEST_F(SafetyTest, EventLogOverwritesTheOldest) {
  opt.event_log_capacity = 2;
  opt.recovery_holdoff_us = 0;
  make();
  arm();
  for (int i = 0; i < 3; ++i) {
    in.operator_stop = true;
    step();
    in.operator_stop = false;
    step();
  }
  EXPECT_EQ(sup->event_count(), 2u);
  EXPECT_EQ(sup->stats().events, 3u);
  EXPECT_EQ(sup->stats().events_overwritten, 1u);
  EXPECT_EQ(sup->stats().stops, 3u);
  EXPECT_EQ(sup->event(0).seq, 1u);
  EXPECT_EQ(sup->event(1).seq, 2u);
  EXPECT_NE(sup->event(1).released_ns, 0);
}

TEST(SafetyOptionsCheck, RejectsBadOptions) {
  EXPECT_EQ(check_options(SafetyOptions{}), nullptr);
  SafetyOptions o;
  o.period_us = 0;
  EXPECT_NE(check_options(o), nullptr);
  o = {};
  o.max_accel_mps2 = 0.0;
  EXPECT_NE(check_options(o), nullptr);
  o = {};
  o.deadline_miss_streak = 0;
  EXPECT_NE(check_options(o), nullptr);
  o = {};
  o.event_log_capacity = 0;
  EXPECT_NE(check_options(o), nullptr);
  o = {};
  o.laser_max_age_us = -1;
  EXPECT_NE(check_options(o), nullptr);
}

TEST(SafetyNames, EveryCauseHasAName) {
  for (int i = 0; i < kCauseCount; ++i) {
    EXPECT_STRNE(to_string(static_cast<StopCause>(1u << i)), "unknown");
  }
  EXPECT_STREQ(to_string(SafetyState::kHoldOff), "hold_off");
}

TEST(SafetyAlloc, StepNeverAllocates) {
  ASSERT_TRUE(rt::AllocCounter::hook_installed());
  SafetyOptions opt;
  opt.event_log_capacity = 8;  // small, so the log wraps during the run
  opt.recovery_holdoff_us = 0;
  SafetySupervisor sup(opt);
  SafetyInput in;
  std::int64_t now = 1'000'000'000;
  rt::AllocCounter allocs;
  allocs.attach_current_thread();
  for (int i = 0; i < 5000; ++i) {
    now += kCycle;
    in.now_ns = now;
    in.odometry_stamp_ns = now;
    in.laser_stamp_ns = i % 50 < 40 ? now : in.laser_stamp_ns;
    in.localization_stamp_ns = now;
    in.operator_stop = i % 300 == 0;
    in.requested = {0.8, 0.2};
    (void)sup.step(in);
  }
  rt::AllocCounter::detach_current_thread();
  EXPECT_EQ(allocs.allocations(), 0u);
  EXPECT_GT(sup.stats().events_overwritten, 0u);
}

// Whatever comes in, what goes out is finite, inside the limits, changes no faster than the
// limits allow (a stop excepted), and is zero whenever the supervisor is not running.
TEST(SafetyRandom, OutputAlwaysWithinLimits) {
  SafetyOptions opt;
  opt.recovery_holdoff_us = 50000;
  SafetySupervisor sup(opt);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SafetyInput in;
  std::int64_t now = 1'000'000'000;
  VelocityCommand last;
  const double dt = 0.01;
  for (int i = 0; i < 300000; ++i) {
    now += kCycle;
    in.now_ns = now;
    if (u(rng) < 0.98) in.odometry_stamp_ns = now;
    if (u(rng) < 0.5) in.laser_stamp_ns = now;
    if (u(rng) < 0.5) in.localization_stamp_ns = now;
    in.deadline_missed = u(rng) < 0.05;
    in.driver_fault_flags = u(rng) < 0.001 ? 1u : 0u;
    in.operator_stop = u(rng) < 0.0005;
    const double r = u(rng);
    in.requested = {r < 0.001 ? std::numeric_limits<double>::quiet_NaN() : (u(rng) - 0.4) * 3.0,
                    (u(rng) - 0.5) * 4.0};
    const SafetyOutput o = sup.step(in);
    ASSERT_TRUE(std::isfinite(o.command.v_mps) && std::isfinite(o.command.w_radps));
    if (o.state != SafetyState::kRunning) {
      ASSERT_EQ(o.command, VelocityCommand{});
    } else {
      ASSERT_LE(o.command.v_mps, opt.max_speed_mps + 1e-12);
      ASSERT_GE(o.command.v_mps, -opt.max_reverse_speed_mps - 1e-12);
      ASSERT_LE(std::abs(o.command.w_radps), opt.max_yaw_rate_radps + 1e-12);
      ASSERT_LE(std::abs(o.command.v_mps - last.v_mps), opt.max_decel_mps2 * dt + 1e-12);
      ASSERT_LE(std::abs(o.command.w_radps - last.w_radps), opt.max_yaw_accel_radps2 * dt + 1e-12);
    }
    last = o.command;
  }
  EXPECT_GT(sup.stats().stops, 10u);
  EXPECT_EQ(sup.stats().over_budget, 0u);
}

}  // namespace
}  // namespace incline::core::safety
