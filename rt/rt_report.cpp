#include "rt/rt_report.h"

#include <cmath>

#include "rt/alloc_guard.h"

namespace incline::rt {

namespace {
double us(std::int64_t ns) {
  return std::round(static_cast<double>(ns) / 10.0) / 100.0;
}
double us(double ns) {
  return std::round(ns / 10.0) / 100.0;
}
}  // namespace

nlohmann::json latency_json_us(const LatencySummary& s) {
  return {
      {"p50", us(s.p50_ns)}, {"p99", us(s.p99_ns)}, {"p999", us(s.p999_ns)}, {"max", us(s.max_ns)}};
}

nlohmann::json rt_report_json(const Executive& executive) {
  nlohmann::json j;
  j["period_us"] = executive.period_ns() / 1000;
  j["cycles"] = executive.cycles();
  j["deadline_misses"] = executive.deadline_misses();
  j["heap_allocs_after_init"] = executive.heap_allocs_after_init();
  j["alloc_guard"] = AllocCounter::hook_installed();
  j["late_wakeups"] = executive.late_wakeups();
  j["skipped_periods"] = executive.skipped_periods();
  j["wake_latency_us"] = latency_json_us(executive.wake_latency().summary());
  j["cycle_time_us"] = latency_json_us(executive.cycle_time().summary());
  nlohmann::json stages = nlohmann::json::object();
  for (std::size_t i = 0; i < executive.stage_count(); ++i) {
    const StageStats& st = executive.stage(i);
    const LatencySummary s = st.duration.summary();
    stages[st.name] = {{"p50_us", us(s.p50_ns)},
                       {"p99_us", us(s.p99_ns)},
                       {"p999_us", us(s.p999_ns)},
                       {"max_us", us(s.max_ns)},
                       {"mean_us", us(s.mean_ns)},
                       {"runs", st.runs},
                       {"deadline_misses", st.deadline_misses},
                       {"overruns", st.overruns}};
  }
  j["stages"] = std::move(stages);
  return j;
}

}  // namespace incline::rt
