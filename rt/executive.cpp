#include "rt/executive.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

namespace incline::rt {

namespace {
constexpr std::int64_t kNsPerUs = 1000;
}

std::string_view to_string(AddStageStatus s) noexcept {
  switch (s) {
    case AddStageStatus::kOk:
      return "ok";
    case AddStageStatus::kFull:
      return "too many stages";
    case AddStageStatus::kRunning:
      return "the loop is running; stages are fixed";
    case AddStageStatus::kEmptyName:
      return "empty stage name";
    case AddStageStatus::kDuplicateName:
      return "duplicate stage name";
    case AddStageStatus::kBadRate:
      return "every_n_cycles must be >= 1 and phase < every_n_cycles";
    case AddStageStatus::kBadBudget:
      return "budget_us must be >= 0";
    case AddStageStatus::kNoFunction:
      return "no stage function";
  }
  return "unknown";
}

Executive::Executive(const ExecutiveOptions& options, Clock& clock)
    : clock_(clock),
      clock_is_timing_(clock.is_system_monotonic()),
      period_ns_(options.period_us * kNsPerUs),
      deadline_ns_((options.deadline_us == 0 ? options.period_us : options.deadline_us) * kNsPerUs),
      options_(options) {
  if (options.period_us <= 0 || options.period_us > 60'000'000) {
    throw std::invalid_argument("executive: period_us must be in 1..60000000, got " +
                                std::to_string(options.period_us));
  }
  if (options.deadline_us < 0 || options.deadline_us > options.period_us) {
    throw std::invalid_argument("executive: deadline_us must be in 0..period_us, got " +
                                std::to_string(options.deadline_us));
  }
  stages_.reserve(kMaxStages);
}

AddStageStatus Executive::add_stage(StageOptions options, StageFn fn) {
  if (started_) return AddStageStatus::kRunning;
  if (stages_.size() >= kMaxStages) return AddStageStatus::kFull;
  if (options.name.empty()) return AddStageStatus::kEmptyName;
  if (options.every_n_cycles == 0 || options.phase >= options.every_n_cycles) {
    return AddStageStatus::kBadRate;
  }
  if (options.budget_us < 0) return AddStageStatus::kBadBudget;
  if (!fn) return AddStageStatus::kNoFunction;
  for (const auto& s : stages_) {
    if (s.stats.name == options.name) return AddStageStatus::kDuplicateName;
  }
  Slot& slot = stages_.emplace_back();
  slot.stats.name = std::move(options.name);
  slot.stats.every_n_cycles = options.every_n_cycles;
  slot.stats.phase = options.phase;
  slot.stats.budget_ns = options.budget_us * kNsPerUs;
  slot.fn = std::move(fn);
  return AddStageStatus::kOk;
}

void Executive::arm(std::int64_t first_release_ns) noexcept {
  next_release_ns_ = first_release_ns;
  armed_ = true;
}

std::int64_t Executive::timing_now() const noexcept {
  return MonotonicClock::read();
}

void Executive::run(std::uint64_t max_cycles) noexcept {
  started_ = true;
  if (!armed_) arm(clock_.now_ns() + period_ns_);
  for (std::uint64_t n = 0; max_cycles == 0 || n < max_cycles; ++n) {
    if (stop_requested()) break;
    clock_.sleep_until_ns(next_release_ns_);
    run_cycle();
  }
}

void Executive::run_cycle() noexcept {
  started_ = true;
  const std::int64_t wake_ns = clock_.now_ns();
  if (!armed_) arm(wake_ns);
  const std::int64_t release_ns = next_release_ns_;
  const std::int64_t deadline_ns = release_ns + deadline_ns_;
  const std::uint64_t cycle = cycles_.load(std::memory_order_relaxed);
  wake_latency_.record(std::max<std::int64_t>(0, wake_ns - release_ns));

  bool missed = wake_ns > deadline_ns;
  if (missed) ++late_wakeups_;

  const CycleInfo info{cycle, release_ns, wake_ns, deadline_ns, period_ns_};
  const bool counting = options_.count_allocations && cycle >= options_.warmup_cycles;
  AllocCounter* const outer = AllocCounter::current();
  if (counting) allocs_.attach_current_thread();

  const std::int64_t start_ns = clock_is_timing_ ? wake_ns : timing_now();
  std::int64_t t_prev = start_ns;
  for (Slot& s : stages_) {
    StageStats& st = s.stats;
    if (cycle % st.every_n_cycles != st.phase) continue;
    s.fn(info);
    const std::int64_t t = timing_now();
    const std::int64_t dur = t - t_prev;
    t_prev = t;
    st.duration.record(dur);
    ++st.runs;
    if (st.budget_ns > 0 && dur > st.budget_ns) ++st.overruns;
    const std::int64_t now_ns = clock_is_timing_ ? t : clock_.now_ns();
    if (!missed && now_ns > deadline_ns) {
      ++st.deadline_misses;
      missed = true;
    }
  }

  if (counting) {
    if (outer != nullptr) {
      outer->attach_current_thread();
    } else {
      AllocCounter::detach_current_thread();
    }
  }
  cycle_time_.record(t_prev - start_ns);
  if (missed) ++deadline_misses_;

  // Next release: the next grid point, or after an overrun the first one after now.
  const std::int64_t end_ns = clock_is_timing_ ? t_prev : clock_.now_ns();
  std::int64_t periods = 1;
  if (end_ns > release_ns + period_ns_) {
    periods = (end_ns - release_ns + period_ns_ - 1) / period_ns_;
    skipped_periods_ += static_cast<std::uint64_t>(periods - 1);
  }
  next_release_ns_ = release_ns + periods * period_ns_;

  cycles_.store(cycle + 1, std::memory_order_relaxed);
  heartbeat_.beat(end_ns);
  if (options_.summary_every_cycles != 0 && (cycle + 1) % options_.summary_every_cycles == 0) {
    summary_.write_buffer() = summarize();
    summary_.publish();
  }
}

bool Executive::fetch_summary(ExecutiveSummary& out) noexcept {
  if (!summary_.fetch()) return false;
  out = summary_.read_buffer();
  return true;
}

void Executive::reset_statistics() noexcept {
  deadline_misses_ = 0;
  late_wakeups_ = 0;
  skipped_periods_ = 0;
  wake_latency_.reset();
  cycle_time_.reset();
  allocs_.reset();
  for (Slot& s : stages_) {
    s.stats.runs = 0;
    s.stats.deadline_misses = 0;
    s.stats.overruns = 0;
    s.stats.duration.reset();
  }
}

ExecutiveSummary Executive::summarize() const noexcept {
  ExecutiveSummary s;
  s.cycles = cycles();
  s.deadline_misses = deadline_misses_;
  s.late_wakeups = late_wakeups_;
  s.skipped_periods = skipped_periods_;
  s.heap_allocs_after_init = heap_allocs_after_init();
  s.next_release_ns = next_release_ns_;
  s.wake_latency = wake_latency_.summary();
  s.cycle_time = cycle_time_.summary();
  s.stage_count = stages_.size();
  for (std::size_t i = 0; i < stages_.size(); ++i) {
    const StageStats& st = stages_[i].stats;
    s.stages[i] = {st.runs, st.deadline_misses, st.overruns, st.duration.summary()};
  }
  return s;
}

}  // namespace incline::rt
