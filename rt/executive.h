#pragma once
// The executive: the fixed-rate loop of the control thread.
//
// Each cycle has a release time on a fixed grid (t0, t0 + period, t0 + 2 period, ...). The
// executive sleeps until the release, then runs the registered stages in registration order
// (a stage may run only every k-th cycle), and measures:
//  - wake-up latency: actual wake time - release time (on the executive's clock);
//  - each stage's duration (real CPU time, CLOCK_MONOTONIC, also on a simulated clock);
//  - deadline misses: a cycle misses when its last stage ends after release + deadline
//    (deadline = period unless set shorter). The miss is charged to the stage during which
//    the deadline passed, or to the wake-up when the thread woke after the deadline, so the
//    per-stage misses plus late_wakeups add up to deadline_misses.
// After an overrun the next release is the first grid point after the end of the cycle: the
// periods that passed are skipped (counted), never run back to back to catch up.
//
// Clocks: on MonotonicClock the loop runs in real time. On SimulatedClock, run() advances the
// clock itself (deterministic, as fast as the CPU allows), or a simulator drives it lockstep:
//
//   rt::SimulatedClock clock;
//   rt::Executive exec({.period_us = 10'000}, clock);
//   exec.add_stage({.name = "drivers"}, [&](const rt::CycleInfo& c) { drivers.poll(c); });
//   exec.add_stage({.name = "amcl", .every_n_cycles = 2}, [&](const rt::CycleInfo&) {...});
//   for (;;) {                                // lockstep: the simulator owns the loop
//     clock.set_ns(exec.next_release_ns());   // advance simulated time to the next release
//     world.step_to(clock.now_ns());          // the simulated devices produce their data
//     exec.run_cycle();                       // one control cycle
//   }
//
// Real time, on a thread the controller owns (see rt/thread.h for the SCHED_FIFO set-up):
//
//   rt::MonotonicClock clock;
//   rt::Executive exec(options, clock);
//   ... add_stage() for drivers poll, AMCL, costmap, band, safety, CAN out ...
//   rt::RtThread control({.name = "incline-ctl", .fifo_priority = 80, .cpu = 1},
//                        [&] { exec.run(); });
//   ... exec.request_stop(); control.join();
//   exec.stage(i).duration.summary(), exec.wake_latency(), exec.deadline_misses() ...
//
// Threads: add_stage() before the loop starts; run()/run_cycle() on one thread at a time;
// request_stop(), heartbeat(), cycles() and fetch_summary() (one reader) from any thread
// while it runs; the histograms and per-stage statistics once run() has returned (or between
// run_cycle() calls on the driving thread).

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "rt/alloc_guard.h"
#include "rt/clock.h"
#include "rt/heartbeat.h"
#include "rt/histogram.h"
#include "rt/mailbox.h"

namespace incline::rt {

inline constexpr std::size_t kMaxStages = 16;

struct ExecutiveOptions {
  std::int64_t period_us = 10'000;  // 100 Hz
  /// Relative deadline of a cycle; 0 means the period. At most the period.
  std::int64_t deadline_us = 0;
  /// Allocations on the loop thread while stages run are counted from this cycle on (the
  /// first cycles may fill caches and lazily sized buffers). Needs incline_rt_alloc_hook.
  std::uint64_t warmup_cycles = 10;
  bool count_allocations = true;
  /// Every this many cycles a summary is published for other threads (fetch_summary());
  /// 0 = never. Costs a few microseconds once per summary, after the stages.
  std::uint64_t summary_every_cycles = 100;
};

struct StageOptions {
  std::string name;
  /// The stage runs in cycles whose index c satisfies c % every_n_cycles == phase (index of
  /// executed cycles, so a stage runs once every k executed cycles even after skips).
  std::uint32_t every_n_cycles = 1;
  std::uint32_t phase = 0;
  /// When > 0, a run longer than this is counted as an overrun of the stage.
  std::int64_t budget_us = 0;
};

/// What a stage learns about the cycle it runs in.
struct CycleInfo {
  std::uint64_t cycle = 0;       // executed cycles before this one
  std::int64_t release_ns = 0;   // scheduled start (executive clock)
  std::int64_t wake_ns = 0;      // actual start (executive clock)
  std::int64_t deadline_ns = 0;  // release + deadline
  std::int64_t period_ns = 0;
};

/// A stage is any callable; it must not throw, allocate, lock or block (it runs on the
/// control thread). The std::function is built at registration, calling it never allocates.
using StageFn = std::function<void(const CycleInfo&)>;

enum class AddStageStatus {
  kOk,
  kFull,     // kMaxStages stages registered already
  kRunning,  // the loop has started; stages are fixed from then on
  kEmptyName,
  kDuplicateName,
  kBadRate,    // every_n_cycles == 0 or phase >= every_n_cycles
  kBadBudget,  // budget_us < 0
  kNoFunction,
};
[[nodiscard]] std::string_view to_string(AddStageStatus s) noexcept;

struct StageStats {
  std::string name;
  std::uint32_t every_n_cycles = 1;
  std::uint32_t phase = 0;
  std::int64_t budget_ns = 0;
  std::uint64_t runs = 0;
  std::uint64_t deadline_misses = 0;  // cycles whose deadline passed while this stage ran
  std::uint64_t overruns = 0;         // runs longer than budget_us
  LatencyHistogram duration;          // ns of real time per run
};

/// A fixed-size snapshot for other threads (status line, watchdog STATUS=).
struct ExecutiveSummary {
  struct Stage {
    std::uint64_t runs = 0;
    std::uint64_t deadline_misses = 0;
    std::uint64_t overruns = 0;
    LatencySummary duration;
  };
  std::uint64_t cycles = 0;
  std::uint64_t deadline_misses = 0;
  std::uint64_t late_wakeups = 0;
  std::uint64_t skipped_periods = 0;
  std::uint64_t heap_allocs_after_init = 0;
  std::int64_t next_release_ns = 0;
  LatencySummary wake_latency;
  LatencySummary cycle_time;
  std::size_t stage_count = 0;
  std::array<Stage, kMaxStages> stages{};  // same order as Executive::stage(i)
};

class Executive {
 public:
  /// The clock must outlive the executive. Not real-time safe.
  Executive(const ExecutiveOptions& options, Clock& clock);
  Executive(const Executive&) = delete;
  Executive& operator=(const Executive&) = delete;

  /// Registers a stage, run after the ones registered before it. Not real-time safe.
  AddStageStatus add_stage(StageOptions options, StageFn fn);

  /// Sets the first release time (otherwise: run() starts one period after it is called,
  /// run_cycle() at the clock's current time). Call before the first cycle. Real-time safe.
  void arm(std::int64_t first_release_ns) noexcept;

  /// Runs cycles at the fixed rate, sleeping on the clock between them, until request_stop()
  /// or until max_cycles more cycles ran (0: no limit). Blocks the calling thread.
  /// Real-time safe (after the stages are registered: no allocation, no lock).
  void run(std::uint64_t max_cycles = 0) noexcept;
  /// Makes run() return after the cycle in progress. Any thread, real-time safe. The request
  /// stays until clear_stop(), so a stop sent before run() starts is not lost.
  void request_stop() noexcept { stop_.store(true, std::memory_order_release); }
  void clear_stop() noexcept { stop_.store(false, std::memory_order_release); }
  [[nodiscard]] bool stop_requested() const noexcept {
    return stop_.load(std::memory_order_acquire);
  }

  /// Runs one cycle now (lockstep driving; run() calls it after each sleep): the wake-up
  /// latency is measured against next_release_ns(), a call before it counts as 0 latency.
  /// Real-time safe.
  void run_cycle() noexcept;
  /// Release time of the next cycle (after arm() or the first cycle). Real-time safe.
  [[nodiscard]] std::int64_t next_release_ns() const noexcept { return next_release_ns_; }
  [[nodiscard]] bool armed() const noexcept { return armed_; }

  /// Any thread, real-time safe.
  [[nodiscard]] std::uint64_t cycles() const noexcept {
    return cycles_.load(std::memory_order_relaxed);
  }
  /// Beats (executive clock) at the end of every cycle. Any thread.
  [[nodiscard]] const Heartbeat& heartbeat() const noexcept { return heartbeat_; }
  /// The newest summary published by the loop (one reader thread). True when `out` was
  /// updated with a newer one. Real-time safe.
  bool fetch_summary(ExecutiveSummary& out) noexcept;

  // Statistics: read on the driving thread, or after run() returned.
  [[nodiscard]] std::int64_t period_ns() const noexcept { return period_ns_; }
  [[nodiscard]] std::int64_t deadline_ns() const noexcept { return deadline_ns_; }
  [[nodiscard]] std::uint64_t deadline_misses() const noexcept { return deadline_misses_; }
  [[nodiscard]] std::uint64_t late_wakeups() const noexcept { return late_wakeups_; }
  [[nodiscard]] std::uint64_t skipped_periods() const noexcept { return skipped_periods_; }
  /// Allocations on the loop thread inside cycles after warm-up (0 when the hook is absent:
  /// check AllocCounter::hook_installed()).
  [[nodiscard]] std::uint64_t heap_allocs_after_init() const noexcept {
    return allocs_.allocations();
  }
  [[nodiscard]] const LatencyHistogram& wake_latency() const noexcept { return wake_latency_; }
  /// Wake-up to end of the last stage, real time.
  [[nodiscard]] const LatencyHistogram& cycle_time() const noexcept { return cycle_time_; }
  [[nodiscard]] std::size_t stage_count() const noexcept { return stages_.size(); }
  [[nodiscard]] const StageStats& stage(std::size_t i) const noexcept { return stages_[i].stats; }
  /// Clears every statistic (not the schedule). Not while run() runs. Real-time safe.
  void reset_statistics() noexcept;
  /// The summary of the current statistics. Real-time safe, O(stages x histogram size).
  [[nodiscard]] ExecutiveSummary summarize() const noexcept;

 private:
  struct Slot {
    StageStats stats;
    StageFn fn;
  };

  [[nodiscard]] std::int64_t timing_now() const noexcept;

  Clock& clock_;
  const bool clock_is_timing_;  // clock_ reads CLOCK_MONOTONIC: one reading serves both
  std::int64_t period_ns_;
  std::int64_t deadline_ns_;
  ExecutiveOptions options_;
  std::vector<Slot> stages_;  // reserved to kMaxStages at construction

  bool armed_ = false;
  bool started_ = false;
  std::int64_t next_release_ns_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> cycles_{0};
  std::uint64_t deadline_misses_ = 0;
  std::uint64_t late_wakeups_ = 0;
  std::uint64_t skipped_periods_ = 0;
  LatencyHistogram wake_latency_;
  LatencyHistogram cycle_time_;
  AllocCounter allocs_;
  Heartbeat heartbeat_;
  Mailbox<ExecutiveSummary> summary_;
};

}  // namespace incline::rt
