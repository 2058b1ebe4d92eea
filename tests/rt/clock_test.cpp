#include "rt/clock.h"

#include <atomic>
#include <chrono>
#include <thread>

#include <gtest/gtest.h>
#include <pthread.h>
#include <signal.h>

namespace incline::rt {
namespace {

constexpr std::int64_t kMs = 1'000'000;

TEST(MonotonicClock, NeverGoesBackwards) {
  MonotonicClock clock;
  std::int64_t prev = clock.now_ns();
  for (int i = 0; i < 10'000; ++i) {
    const auto t = clock.now_ns();
    ASSERT_GE(t, prev);
    prev = t;
  }
  EXPECT_TRUE(clock.is_system_monotonic());
  const auto via_chrono = std::chrono::duration_cast<std::chrono::nanoseconds>(
                              std::chrono::steady_clock::now().time_since_epoch())
                              .count();
  EXPECT_NEAR(static_cast<double>(MonotonicClock::read()), static_cast<double>(via_chrono),
              1e9);  // same clock as steady_clock (CLOCK_MONOTONIC) on Linux
}

TEST(MonotonicClock, SleepUntilWakesAtOrAfterTheAbsoluteDeadline) {
  MonotonicClock clock;
  for (int i = 0; i < 5; ++i) {
    const auto deadline = clock.now_ns() + 2 * kMs;
    const auto woke = clock.sleep_until_ns(deadline);
    EXPECT_GE(woke, deadline);
    EXPECT_GE(clock.now_ns(), deadline);
  }
}

TEST(MonotonicClock, DeadlineInThePastReturnsAtOnce) {
  MonotonicClock clock;
  const auto now = clock.now_ns();
  const auto woke = clock.sleep_until_ns(now - 1000 * kMs);
  EXPECT_GE(woke, now);
}

std::atomic<int> g_signals{0};
void on_signal(int /*sig*/) {
  g_signals.fetch_add(1);
}

// Signals interrupt clock_nanosleep with EINTR; the sleep must resume to the same deadline.
TEST(MonotonicClock, SignalsDoNotShortenTheSleep) {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: the sleep really is interrupted
  ASSERT_EQ(sigaction(SIGUSR1, &sa, nullptr), 0);
  MonotonicClock clock;
  const pthread_t sleeper = pthread_self();
  std::atomic<bool> stop{false};
  std::thread pester([&] {
    while (!stop.load()) {
      pthread_kill(sleeper, SIGUSR1);
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  });
  const auto deadline = clock.now_ns() + 40 * kMs;
  const auto woke = clock.sleep_until_ns(deadline);
  stop.store(true);
  pester.join();
  signal(SIGUSR1, SIG_DFL);
  EXPECT_GE(woke, deadline);
  EXPECT_GT(g_signals.load(), 0);
}

TEST(SimulatedClock, MovesOnlyWhenMovedAndNeverBackwards) {
  SimulatedClock clock({.start_ns = 1000});
  EXPECT_EQ(clock.now_ns(), 1000);
  EXPECT_EQ(clock.now_ns(), 1000);
  EXPECT_EQ(clock.set_ns(5000), 5000);
  EXPECT_EQ(clock.set_ns(4000), 5000);  // the past is ignored
  EXPECT_EQ(clock.now_ns(), 5000);
  EXPECT_EQ(clock.advance_ns(250), 5250);
  EXPECT_EQ(clock.advance_ns(-100), 5250);
  EXPECT_EQ(clock.advance_ns(0), 5250);
  EXPECT_FALSE(clock.is_system_monotonic());
}

TEST(SimulatedClock, SleepJumpsToTheDeadlinePlusWakeLatency) {
  SimulatedClock exact;
  EXPECT_EQ(exact.sleep_until_ns(10 * kMs), 10 * kMs);
  EXPECT_EQ(exact.now_ns(), 10 * kMs);
  EXPECT_EQ(exact.sleep_until_ns(5 * kMs), 10 * kMs);  // past deadline: at once, no change

  SimulatedClock late({.start_ns = 0, .wake_latency_ns = 30'000});
  EXPECT_EQ(late.sleep_until_ns(kMs), kMs + 30'000);
  EXPECT_EQ(late.sleep_until_ns(2 * kMs), 2 * kMs + 30'000);
}

TEST(SimulatedClock, ConcurrentAdvancesAllCount) {
  SimulatedClock clock;
  const int n = 10'000;
  std::thread a([&] {
    for (int i = 0; i < n; ++i) clock.advance_ns(1);
  });
  for (int i = 0; i < n; ++i) clock.advance_ns(1);
  a.join();
  EXPECT_EQ(clock.now_ns(), 2 * n);
}

}  // namespace
}  // namespace incline::rt
