#include "rt/executive.h"

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

namespace incline::rt {
namespace {

constexpr std::int64_t kUs = 1000;
constexpr std::int64_t kMs = 1'000'000;

ExecutiveOptions options_ms(std::int64_t period_ms) {
  ExecutiveOptions o;
  o.period_us = period_ms * 1000;
  return o;
}

TEST(Executive, RejectsBadPeriodAndDeadline) {
  SimulatedClock clock;
  EXPECT_THROW(Executive({.period_us = 0}, clock), std::invalid_argument);
  EXPECT_THROW(Executive({.period_us = -5}, clock), std::invalid_argument);
  EXPECT_NO_THROW(Executive({.period_us = 1}, clock));
  EXPECT_THROW(Executive({.period_us = 1000, .deadline_us = 1001}, clock), std::invalid_argument);
  EXPECT_THROW(Executive({.period_us = 1000, .deadline_us = -1}, clock), std::invalid_argument);
  EXPECT_NO_THROW(Executive({.period_us = 1000, .deadline_us = 1000}, clock));
}

TEST(Executive, AddStageValidatesEveryField) {
  SimulatedClock clock;
  Executive exec(options_ms(10), clock);
  const auto noop = [](const CycleInfo&) {};
  EXPECT_EQ(exec.add_stage({.name = ""}, noop), AddStageStatus::kEmptyName);
  EXPECT_EQ(exec.add_stage({.name = "a", .every_n_cycles = 0}, noop), AddStageStatus::kBadRate);
  EXPECT_EQ(exec.add_stage({.name = "a", .every_n_cycles = 3, .phase = 3}, noop),
            AddStageStatus::kBadRate);
  EXPECT_EQ(exec.add_stage({.name = "a", .every_n_cycles = 3, .phase = 2}, noop),
            AddStageStatus::kOk);
  EXPECT_EQ(exec.add_stage({.name = "a"}, noop), AddStageStatus::kDuplicateName);
  EXPECT_EQ(exec.add_stage({.name = "b", .budget_us = -1}, noop), AddStageStatus::kBadBudget);
  EXPECT_EQ(exec.add_stage({.name = "b", .budget_us = 0}, noop), AddStageStatus::kOk);
  EXPECT_EQ(exec.add_stage({.name = "c"}, StageFn{}), AddStageStatus::kNoFunction);
  for (std::size_t i = exec.stage_count(); i < kMaxStages; ++i) {
    ASSERT_EQ(exec.add_stage({.name = "s" + std::to_string(i)}, noop), AddStageStatus::kOk);
  }
  EXPECT_EQ(exec.add_stage({.name = "one_too_many"}, noop), AddStageStatus::kFull);
  EXPECT_EQ(exec.stage_count(), kMaxStages);
  EXPECT_FALSE(to_string(AddStageStatus::kFull).empty());
}

TEST(Executive, NoStagesAfterTheLoopStarted) {
  SimulatedClock clock;
  Executive exec(options_ms(10), clock);
  exec.run_cycle();
  EXPECT_EQ(exec.add_stage({.name = "late"}, [](const CycleInfo&) {}), AddStageStatus::kRunning);
}

TEST(Executive, RunsStagesInOrderOnTheFixedGrid) {
  SimulatedClock clock({.start_ns = 5 * kMs});
  Executive exec(options_ms(10), clock);
  std::vector<std::string> trace;
  std::vector<std::int64_t> releases;
  ASSERT_EQ(exec.add_stage({.name = "first"},
                           [&](const CycleInfo& c) {
                             trace.push_back("first");
                             releases.push_back(c.release_ns);
                           }),
            AddStageStatus::kOk);
  ASSERT_EQ(
      exec.add_stage({.name = "second"}, [&](const CycleInfo&) { trace.push_back("second"); }),
      AddStageStatus::kOk);
  exec.run(5);
  ASSERT_EQ(trace.size(), 10u);
  for (std::size_t i = 0; i < trace.size(); i += 2) {
    EXPECT_EQ(trace[i], "first");
    EXPECT_EQ(trace[i + 1], "second");
  }
  // run() starts one period after it was called and never drifts.
  ASSERT_EQ(releases.size(), 5u);
  for (std::size_t i = 0; i < releases.size(); ++i) {
    EXPECT_EQ(releases[i], 5 * kMs + static_cast<std::int64_t>(i + 1) * 10 * kMs);
  }
  EXPECT_EQ(exec.cycles(), 5u);
  EXPECT_EQ(clock.now_ns(), 55 * kMs);
  EXPECT_EQ(exec.deadline_misses(), 0u);
  EXPECT_EQ(exec.skipped_periods(), 0u);
  EXPECT_EQ(exec.wake_latency().count(), 5u);
  EXPECT_EQ(exec.wake_latency().max(), 0);
  EXPECT_EQ(exec.stage(0).runs, 5u);
  EXPECT_EQ(exec.stage(0).duration.count(), 5u);
}

TEST(Executive, EveryKthCycleWithPhase) {
  SimulatedClock clock;
  Executive exec(options_ms(10), clock);
  std::vector<std::uint64_t> ran;
  ASSERT_EQ(exec.add_stage({.name = "slow", .every_n_cycles = 3, .phase = 1},
                           [&](const CycleInfo& c) { ran.push_back(c.cycle); }),
            AddStageStatus::kOk);
  exec.run(10);
  EXPECT_EQ(ran, (std::vector<std::uint64_t>{1, 4, 7}));
  EXPECT_EQ(exec.stage(0).runs, 3u);
}

TEST(Executive, MeasuresWakeUpLatencyAgainstTheRelease) {
  SimulatedClock clock({.start_ns = 0, .wake_latency_ns = 37 * kUs});
  Executive exec(options_ms(1), clock);
  ASSERT_EQ(
      exec.add_stage({.name = "x"},
                     [](const CycleInfo& c) { EXPECT_EQ(c.wake_ns - c.release_ns, 37 * kUs); }),
      AddStageStatus::kOk);
  exec.run(100);
  const auto s = exec.wake_latency().summary();
  EXPECT_EQ(s.count, 100u);
  EXPECT_EQ(s.p50_ns, 37 * kUs);  // clamped to the exact min = max
  EXPECT_EQ(s.max_ns, 37 * kUs);
  EXPECT_EQ(exec.late_wakeups(), 0u);
  EXPECT_EQ(exec.deadline_misses(), 0u);
}

TEST(Executive, WakingAfterTheDeadlineIsALateWakeupNotAStageMiss) {
  // 1 ms period, 0.5 ms deadline; the thread wakes 0.6 ms late every time.
  SimulatedClock clock({.start_ns = 0, .wake_latency_ns = 600 * kUs});
  Executive exec({.period_us = 1000, .deadline_us = 500}, clock);
  ASSERT_EQ(exec.add_stage({.name = "x"}, [](const CycleInfo&) {}), AddStageStatus::kOk);
  exec.run(4);
  EXPECT_EQ(exec.late_wakeups(), 4u);
  EXPECT_EQ(exec.deadline_misses(), 4u);
  EXPECT_EQ(exec.stage(0).deadline_misses, 0u);
  EXPECT_EQ(exec.skipped_periods(), 0u);  // still inside the period: nothing skipped
}

// The overrun test the issue asks for: deadline misses counted per stage on the simulated
// clock, and the loop skips to the next period instead of bursting.
TEST(Executive, OverrunIsChargedToTheStageAndSkipsWithoutBursting) {
  SimulatedClock clock;
  Executive exec(options_ms(10), clock);
  std::vector<std::int64_t> releases;
  ASSERT_EQ(exec.add_stage({.name = "a"},
                           [&](const CycleInfo& c) {
                             releases.push_back(c.release_ns);
                             clock.advance_ns(1 * kMs);
                           }),
            AddStageStatus::kOk);
  ASSERT_EQ(exec.add_stage(
                {.name = "b"},
                [&](const CycleInfo& c) { clock.advance_ns(c.cycle == 3 ? 25 * kMs : 2 * kMs); }),
            AddStageStatus::kOk);
  ASSERT_EQ(exec.add_stage({.name = "c"}, [&](const CycleInfo&) { clock.advance_ns(1 * kMs); }),
            AddStageStatus::kOk);
  exec.run(8);
  EXPECT_EQ(exec.deadline_misses(), 1u);
  EXPECT_EQ(exec.stage(0).deadline_misses, 0u);
  EXPECT_EQ(exec.stage(1).deadline_misses, 1u);  // the deadline passed during b
  EXPECT_EQ(exec.stage(2).deadline_misses, 0u);  // c ran after it: not charged again
  EXPECT_EQ(exec.late_wakeups(), 0u);
  // Cycle 3 was released at 40 ms and ended at 40 + 1 + 25 + 1 = 67 ms: the releases at 50 and
  // 60 ms are skipped and the next cycle starts at 70 ms, on the grid.
  EXPECT_EQ(exec.skipped_periods(), 2u);
  const std::vector<std::int64_t> expected = {10 * kMs, 20 * kMs, 30 * kMs, 40 * kMs,
                                              70 * kMs, 80 * kMs, 90 * kMs, 100 * kMs};
  EXPECT_EQ(releases, expected);
  EXPECT_EQ(exec.cycles(), 8u);
  // No burst: no two cycles closer than a period.
  for (std::size_t i = 1; i < releases.size(); ++i) {
    EXPECT_GE(releases[i] - releases[i - 1], 10 * kMs);
  }
}

TEST(Executive, EndingExactlyAtTheDeadlineIsNotAMiss) {
  for (const std::int64_t extra : {std::int64_t{0}, std::int64_t{1}}) {
    SimulatedClock clock;
    Executive exec(options_ms(10), clock);
    ASSERT_EQ(exec.add_stage({.name = "work"},
                             [&](const CycleInfo&) { clock.advance_ns(10 * kMs + extra); }),
              AddStageStatus::kOk);
    exec.run(3);
    if (extra == 0) {
      EXPECT_EQ(exec.deadline_misses(), 0u);
      EXPECT_EQ(exec.skipped_periods(), 0u);
    } else {
      EXPECT_EQ(exec.deadline_misses(), 3u);
      EXPECT_EQ(exec.stage(0).deadline_misses, 3u);
      EXPECT_EQ(exec.skipped_periods(), 3u);
    }
  }
}

TEST(Executive, ShorterDeadlineMissesWithoutSkipping) {
  SimulatedClock clock;
  Executive exec({.period_us = 10'000, .deadline_us = 5'000}, clock);
  int n = 0;
  ASSERT_EQ(
      exec.add_stage({.name = "work"},
                     [&](const CycleInfo&) { clock.advance_ns(n++ % 2 ? 6 * kMs : 4 * kMs); }),
      AddStageStatus::kOk);
  exec.run(6);
  EXPECT_EQ(exec.deadline_misses(), 3u);  // the 6 ms runs
  EXPECT_EQ(exec.stage(0).deadline_misses, 3u);
  EXPECT_EQ(exec.skipped_periods(), 0u);
}

TEST(Executive, BudgetOverrunsUseRealTime) {
  SimulatedClock clock;
  Executive exec(options_ms(10), clock);
  const auto spin = [](std::chrono::microseconds d) {
    const auto end = std::chrono::steady_clock::now() + d;
    while (std::chrono::steady_clock::now() < end) {
    }
  };
  ASSERT_EQ(exec.add_stage({.name = "over", .budget_us = 200},
                           [&](const CycleInfo&) { spin(std::chrono::microseconds(1000)); }),
            AddStageStatus::kOk);
  ASSERT_EQ(exec.add_stage({.name = "within", .budget_us = 2'000'000}, [](const CycleInfo&) {}),
            AddStageStatus::kOk);
  exec.run(3);
  EXPECT_EQ(exec.stage(0).overruns, 3u);
  EXPECT_GE(exec.stage(0).duration.min(), 1000 * kUs);  // real CPU time, not simulated
  EXPECT_EQ(exec.stage(1).overruns, 0u);
  EXPECT_EQ(clock.now_ns(), 30 * kMs);  // simulated time did not move with the work
  EXPECT_EQ(exec.deadline_misses(), 0u);
}

TEST(Executive, LockstepDrivingBySimulator) {
  SimulatedClock clock({.start_ns = 1 * kMs});
  Executive exec(options_ms(10), clock);
  std::vector<std::int64_t> wakes;
  ASSERT_EQ(
      exec.add_stage({.name = "ctl"}, [&](const CycleInfo& c) { wakes.push_back(c.wake_ns); }),
      AddStageStatus::kOk);
  EXPECT_FALSE(exec.armed());
  exec.run_cycle();  // first cycle: released now
  for (int i = 0; i < 4; ++i) {
    clock.set_ns(exec.next_release_ns());  // the simulator advances time between cycles
    exec.run_cycle();
  }
  EXPECT_EQ(wakes, (std::vector<std::int64_t>{1 * kMs, 11 * kMs, 21 * kMs, 31 * kMs, 41 * kMs}));
  EXPECT_EQ(exec.wake_latency().max(), 0);
  EXPECT_EQ(exec.next_release_ns(), 51 * kMs);
  EXPECT_EQ(exec.heartbeat().last_ns(), 41 * kMs);
  EXPECT_EQ(exec.heartbeat().beats(), 5u);
}

TEST(Executive, ArmSetsTheFirstRelease) {
  SimulatedClock clock;
  Executive exec(options_ms(10), clock);
  std::int64_t first = -1;
  ASSERT_EQ(exec.add_stage({.name = "x"},
                           [&](const CycleInfo& c) {
                             if (first < 0) first = c.release_ns;
                           }),
            AddStageStatus::kOk);
  exec.arm(123 * kMs);
  exec.run(1);
  EXPECT_EQ(first, 123 * kMs);
}

TEST(Executive, StopRequestedBeforeRunIsNotLost) {
  SimulatedClock clock;
  Executive exec(options_ms(10), clock);
  ASSERT_EQ(exec.add_stage({.name = "x"}, [](const CycleInfo&) {}), AddStageStatus::kOk);
  exec.request_stop();
  exec.run();
  EXPECT_EQ(exec.cycles(), 0u);
  exec.clear_stop();
  exec.run(2);
  EXPECT_EQ(exec.cycles(), 2u);
}

TEST(Executive, StopFromAnotherThreadOnTheRealClock) {
  MonotonicClock clock;
  Executive exec({.period_us = 1000}, clock);
  std::atomic<std::uint64_t> seen{0};
  ASSERT_EQ(exec.add_stage({.name = "x"}, [&](const CycleInfo&) { seen.fetch_add(1); }),
            AddStageStatus::kOk);
  std::thread loop([&] { exec.run(); });
  while (exec.cycles() < 20) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  exec.request_stop();
  loop.join();
  EXPECT_GE(exec.cycles(), 20u);
  EXPECT_EQ(seen.load(), exec.cycles());
  EXPECT_EQ(exec.wake_latency().count(), exec.cycles());
  EXPECT_GE(exec.wake_latency().min(), 0);
  EXPECT_EQ(exec.stage(0).runs, exec.cycles());
}

TEST(Executive, PublishesSummariesForOtherThreads) {
  SimulatedClock clock;
  Executive exec({.period_us = 10'000, .summary_every_cycles = 5}, clock);
  ASSERT_EQ(exec.add_stage({.name = "x"}, [&](const CycleInfo&) { clock.advance_ns(kMs); }),
            AddStageStatus::kOk);
  ExecutiveSummary s;
  EXPECT_FALSE(exec.fetch_summary(s));
  exec.run(4);
  EXPECT_FALSE(exec.fetch_summary(s));  // not yet
  exec.run(8);
  ASSERT_TRUE(exec.fetch_summary(s));
  EXPECT_EQ(s.cycles, 10u);  // the newest of the two published (cycles 5 and 10)
  EXPECT_EQ(s.stage_count, 1u);
  EXPECT_EQ(s.stages[0].runs, 10u);
  EXPECT_EQ(s.wake_latency.count, 10u);
  EXPECT_FALSE(exec.fetch_summary(s));
}

TEST(Executive, ResetStatisticsKeepsTheSchedule) {
  SimulatedClock clock;
  Executive exec(options_ms(10), clock);
  ASSERT_EQ(exec.add_stage({.name = "x"},
                           [&](const CycleInfo& c) {
                             if (c.cycle == 0) clock.advance_ns(15 * kMs);
                           }),
            AddStageStatus::kOk);
  exec.run(2);
  EXPECT_EQ(exec.deadline_misses(), 1u);
  const auto next = exec.next_release_ns();
  exec.reset_statistics();
  EXPECT_EQ(exec.deadline_misses(), 0u);
  EXPECT_EQ(exec.skipped_periods(), 0u);
  EXPECT_EQ(exec.stage(0).runs, 0u);
  EXPECT_EQ(exec.wake_latency().count(), 0u);
  EXPECT_EQ(exec.next_release_ns(), next);
}

}  // namespace
}  // namespace incline::rt
