// `incline profile`: latency profiling of the control loop running for real: the executive
// on CLOCK_MONOTONIC, on a SCHED_FIFO thread pinned to one CPU. With --load none or cpu it runs
// a synthetic per-stage workload shaped like the real control cycle (cpu: a busy thread on the
// other CPU); with --load mapping it runs the real control stages in mapping mode against the
// loopback café while the map/plan thread does the real mapping work (2D SLAM, OctoMap
// insertion, the traversable map; core/controller/mapping_profile.h). Prints per-stage and
// wake-up latency percentiles and deadline misses (a table on stderr; with --json the
// report's "rt" object on stdout).

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include "core/app/cli_util.h"
#include "core/app/command.h"
#include "core/controller/mapping_profile.h"
#include "core/service/config.h"
#include "drivers/sim/task.h"
#include "rt/alloc_guard.h"
#include "rt/clock.h"
#include "rt/executive.h"
#include "rt/rt_report.h"
#include "rt/synthetic_load.h"
#include "rt/thread.h"

namespace incline::core::app {

namespace {

struct ProfileArgs {
  double seconds = 10.0;
  std::int64_t period_us = 10'000;
  std::string load = "none";
  int priority = 80;
  int cpu = -1;  // -1: the last CPU
  double work_scale = 1.0;
  bool json = false;
  std::string tour = "config/tasks/mapping_tour.yaml";  // --load mapping
  std::string config;                                   // --load mapping; empty: defaults
};

// ---- Background loads (--load) for the synthetic stages. Each runs off the control CPU until
// stopped. To add one, write a class deriving from BackgroundLoad and add a line to kLoads.
// ("mapping" is not one of them: it runs the real control stages; see run_mapping().)

struct LoadContext {
  int control_cpu = -1;  // the CPU the control loop is pinned to (-1: none)
  int other_cpu = -1;    // a CPU for the load (-1: let the kernel choose)
};

class BackgroundLoad {
 public:
  virtual ~BackgroundLoad() = default;
  virtual void stop() = 0;
};

class NoLoad final : public BackgroundLoad {
 public:
  void stop() override {}
};

// A busy thread on the other CPU: floating-point work and a streaming walk over 8 MiB (more
// than the last-level cache), so it competes for the core, the caches and memory bandwidth.
class CpuLoad final : public BackgroundLoad {
 public:
  explicit CpuLoad(const LoadContext& ctx) {
    thread_ = std::thread([this, cpu = ctx.other_cpu] {
      rt::RtThreadOptions o;
      o.name = "incline-load";
      o.cpu = cpu;
      o.prefault_stack_bytes = 0;
      (void)rt::setup_current_thread(o);
      std::vector<double> buffer(std::size_t{1} << 20, 1.0);
      double acc = 0.0;
      std::size_t i = 0;
      while (!stop_.load(std::memory_order_relaxed)) {
        for (int k = 0; k < 4096; ++k, i = (i + 8) % buffer.size()) {
          buffer[i] = buffer[i] * 1.0000001 + std::sqrt(acc + static_cast<double>(k));
          acc += buffer[i] * 1e-9;
        }
      }
      sink_.store(acc, std::memory_order_relaxed);
    });
  }
  ~CpuLoad() override { stop(); }
  CpuLoad(const CpuLoad&) = delete;
  CpuLoad& operator=(const CpuLoad&) = delete;
  void stop() override {
    stop_.store(true);
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::atomic<double> sink_{0.0};
  std::thread thread_;
};

struct LoadKind {
  const char* name;
  std::unique_ptr<BackgroundLoad> (*make)(const LoadContext&);
};

const LoadKind kLoads[] = {
    {"none",
     [](const LoadContext&) -> std::unique_ptr<BackgroundLoad> {
       return std::make_unique<NoLoad>();
     }},
    {"cpu",
     [](const LoadContext& c) -> std::unique_ptr<BackgroundLoad> {
       return std::make_unique<CpuLoad>(c);
     }},
};

constexpr const char* kMappingLoad = "mapping";

std::string load_names() {
  std::string out = kMappingLoad;
  for (const auto& l : kLoads) {
    if (!out.empty()) out += ", ";
    out += l.name;
  }
  return out;
}

// ---- Output ---------------------------------------------------------------------------------

void print_row(const char* name, const rt::LatencySummary& s, const std::string& extra) {
  const auto us = [](std::int64_t ns) { return static_cast<double>(ns) / 1000.0; };
  (void)std::fprintf(stderr, "  %-16s %9.1f %9.1f %9.1f %9.1f %9.1f  %s\n", name, us(s.p50_ns),
                     us(s.p99_ns), us(s.p999_ns), us(s.max_ns), s.mean_ns / 1000.0, extra.c_str());
}

void print_table(const ProfileArgs& a, const rt::Executive& exec, const rt::RtSetupResult& setup,
                 double elapsed_s) {
  (void)std::fprintf(
      stderr,
      "incline profile: %.1f s, period %lld us (%.1f Hz), load %s, control thread on "
      "CPU %d\n",
      elapsed_s, static_cast<long long>(a.period_us), 1e6 / static_cast<double>(a.period_us),
      a.load.c_str(), a.cpu);
  (void)std::fprintf(
      stderr, "  real-time: SCHED_FIFO %d %s, affinity %s, mlockall %s\n", a.priority,
      a.priority == 0 ? "(not requested)" : (setup.fifo_granted ? "granted" : "NOT granted"),
      setup.affinity_granted ? "granted" : "NOT granted",
      setup.memory_locked
          ? "granted"
          : (setup.lock_skipped_sanitizer ? "skipped (sanitizer build)" : "NOT granted"));
  (void)std::fprintf(
      stderr,
      "  cycles %llu, deadline misses %llu (late wake-ups %llu), skipped periods %llu, "
      "heap allocations after init %llu%s\n",
      static_cast<unsigned long long>(exec.cycles()),
      static_cast<unsigned long long>(exec.deadline_misses()),
      static_cast<unsigned long long>(exec.late_wakeups()),
      static_cast<unsigned long long>(exec.skipped_periods()),
      static_cast<unsigned long long>(exec.heap_allocs_after_init()),
      rt::AllocCounter::hook_installed() ? "" : " (allocation guard not linked)");
  (void)std::fprintf(stderr, "  %-16s %9s %9s %9s %9s %9s  %s\n", "us", "p50", "p99", "p99.9",
                     "max", "mean", "runs / misses");
  print_row("wake-up latency", exec.wake_latency().summary(), "");
  print_row("cycle", exec.cycle_time().summary(), "");
  for (std::size_t i = 0; i < exec.stage_count(); ++i) {
    const auto& st = exec.stage(i);
    print_row(st.name.c_str(), st.duration.summary(),
              std::to_string(st.runs) + " / " + std::to_string(st.deadline_misses));
  }
}

void print_mapping(const controller::MappingProfileResult& m) {
  (void)std::fprintf(
      stderr,
      "  mapper (other CPU): %llu scans into SLAM (%d nodes, %.2f s CPU), %llu clouds into the "
      "octree (%llu skipped, %llu dropped, %.2f s CPU), %d traversable maps (%.2f s CPU, max "
      "%.1f ms); tour %.1f m%s; scans dropped %llu\n",
      static_cast<unsigned long long>(m.scans), m.slam_nodes, m.slam_cpu_s,
      static_cast<unsigned long long>(m.clouds_inserted),
      static_cast<unsigned long long>(m.clouds_skipped),
      static_cast<unsigned long long>(m.clouds_dropped), m.octree_cpu_s, m.traverse_builds,
      m.traverse_cpu_s, m.traverse_max_ms, m.tour_distance_m, m.tour_finished ? " (finished)" : "",
      static_cast<unsigned long long>(m.scans_dropped));
}

nlohmann::json setup_json(const ProfileArgs& a, const rt::RtSetupResult& setup) {
  return {{"fifo_priority", a.priority},
          {"fifo_granted", setup.fifo_granted},
          {"cpu", a.cpu},
          {"affinity_granted", setup.affinity_granted},
          {"mlockall", setup.memory_locked}};
}

// The real control stages in mapping mode while the map/plan thread maps (see the file comment).
int run_mapping(const ProfileArgs& a, const LoadContext& ctx) {
  controller::MappingProfileOptions mo;
  if (!a.config.empty()) {
    auto c = service::load_config(a.config);
    if (!c) throw InputError(c.error());
    mo.config = c->config;
  }
  auto tour = drivers::sim::load_task(a.tour);
  if (!tour) throw InputError(tour.error());
  if (!tour->mapping) throw InputError(a.tour + ": the task has no mapping section");
  mo.seconds = a.seconds;
  mo.period_us = a.period_us;
  mo.fifo_priority = a.priority;
  mo.control_cpu = ctx.control_cpu;
  mo.map_cpu = ctx.other_cpu;
  Progress progress("profile", 1.0);
  mo.progress = [&](double f) { progress.update(f); };
  nlohmann::json j;
  auto r = controller::run_mapping_profile(
      *tour, mo, [&](const rt::Executive& exec, const controller::MappingProfileResult& m) {
        progress.finish();
        print_table(a, exec, m.setup, m.elapsed_s);
        print_mapping(m);
        if (a.json) {
          j = rt::rt_report_json(exec);
          j["seconds"] = a.seconds;
          j["load"] = a.load;
          j["stages_kind"] = "real";
          j["rt_setup"] = setup_json(a, m.setup);
          j["mapper"] = {{"scans", m.scans},
                         {"slam_nodes", m.slam_nodes},
                         {"slam_cpu_s", m.slam_cpu_s},
                         {"clouds_inserted", m.clouds_inserted},
                         {"clouds_skipped", m.clouds_skipped},
                         {"clouds_dropped", m.clouds_dropped},
                         {"octree_cpu_s", m.octree_cpu_s},
                         {"traverse_builds", m.traverse_builds},
                         {"traverse_cpu_s", m.traverse_cpu_s},
                         {"traverse_max_ms", m.traverse_max_ms},
                         {"scans_dropped", m.scans_dropped},
                         {"tour_distance_m", m.tour_distance_m},
                         {"tour_finished", m.tour_finished}};
        }
      });
  if (!r) throw std::runtime_error(r.error());
  if (a.json) std::cout << j.dump() << '\n';
  return kExitOk;
}

int run_profile(const ProfileArgs& args_in) {
  ProfileArgs a = args_in;
  if (!(a.seconds > 0.0) || a.seconds > 3600.0) {
    throw InputError("--seconds must be in (0, 3600], got " + std::to_string(a.seconds));
  }
  if (a.period_us < 100 || a.period_us > 1'000'000) {
    throw InputError("--period-us must be in [100, 1000000], got " + std::to_string(a.period_us));
  }
  if (a.priority < 0 || a.priority > 99) {
    throw InputError("--priority must be in [0, 99] (0: no SCHED_FIFO), got " +
                     std::to_string(a.priority));
  }
  if (!(a.work_scale >= 0.0) || a.work_scale > 100.0) {
    throw InputError("--work-scale must be in [0, 100], got " + std::to_string(a.work_scale));
  }
  const LoadKind* kind = nullptr;
  for (const auto& l : kLoads) {
    if (a.load == l.name) kind = &l;
  }
  if (kind == nullptr && a.load != kMappingLoad) {
    throw InputError("--load " + a.load + ": unknown load; choose one of: " + load_names());
  }
  const int ncpu = static_cast<int>(std::max(1L, sysconf(_SC_NPROCESSORS_ONLN)));
  if (a.cpu < -1 || a.cpu >= ncpu) {
    throw InputError("--cpu must be in [0, " + std::to_string(ncpu - 1) + "], got " +
                     std::to_string(a.cpu));
  }
  if (a.cpu == -1) a.cpu = ncpu - 1;
  LoadContext ctx;
  ctx.control_cpu = a.cpu;
  ctx.other_cpu = ncpu > 1 ? (a.cpu == 0 ? 1 : 0) : -1;
  if (kind == nullptr) return run_mapping(a, ctx);

  const auto cycles =
      static_cast<std::uint64_t>(std::llround(a.seconds * 1e6 / static_cast<double>(a.period_us)));
  rt::MonotonicClock clock;
  rt::ExecutiveOptions eo;
  eo.period_us = a.period_us;
  eo.warmup_cycles = 10;
  eo.summary_every_cycles = 0;
  rt::Executive exec(eo, clock);
  rt::SyntheticLoadOptions so;
  so.work_scale = a.work_scale;
  rt::SyntheticLoad work(so);
  if (const auto s = work.register_stages(exec); s != rt::AddStageStatus::kOk) {
    throw std::runtime_error("registering the synthetic stages: " + std::string(to_string(s)));
  }

  auto load = kind->make(ctx);
  rt::RtThreadOptions to;
  to.name = "incline-ctl";
  to.fifo_priority = a.priority;
  to.cpu = a.cpu;
  to.lock_memory = true;
  const auto t0 = std::chrono::steady_clock::now();
  rt::RtThread control(to, [&] { exec.run(cycles); });
  const rt::RtSetupResult setup = control.setup();
  Progress progress("profile", static_cast<double>(cycles));
  while (exec.cycles() < cycles) {
    progress.update(static_cast<double>(exec.cycles()));
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  control.join();
  progress.finish();
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  load->stop();

  print_table(a, exec, setup, elapsed);
  if (a.json) {
    auto j = rt::rt_report_json(exec);
    j["seconds"] = a.seconds;
    j["load"] = a.load;
    j["stages_kind"] = "synthetic";
    j["rt_setup"] = setup_json(a, setup);
    std::cout << j.dump() << '\n';
  }
  return kExitOk;
}

}  // namespace

Command register_profile(CLI::App& parent) {
  auto args = std::make_shared<ProfileArgs>();
  CLI::App* sub = parent.add_subcommand(
      "profile",
      "Latency profiling of the control loop running for real (real clock, SCHED_FIFO thread; "
      "synthetic stages with --load none/cpu, the real mapping-mode stages against the loopback "
      "cafe while the mapper works with --load mapping): per-stage and wake-up latency, "
      "deadline misses");
  sub->add_option("--seconds", args->seconds, "How long to run (s)")->capture_default_str();
  sub->add_option("--period-us", args->period_us, "Control period (us)")->capture_default_str();
  sub->add_option("--load", args->load, "Background load on the other CPU: " + load_names())
      ->capture_default_str();
  sub->add_option("--priority", args->priority, "SCHED_FIFO priority of the loop (0: none)")
      ->capture_default_str();
  sub->add_option("--cpu", args->cpu, "CPU for the loop (default: the last one)");
  sub->add_option("--work-scale", args->work_scale, "Multiplies the synthetic stage work")
      ->capture_default_str();
  sub->add_option("--tour", args->tour,
                  "--load mapping: the task whose mapping route the tele-operator drives")
      ->capture_default_str();
  sub->add_option("--config", args->config,
                  "--load mapping: robot configuration (default: built-in defaults)");
  sub->add_flag("--json", args->json, "Print the report's \"rt\" object on stdout");
  return {sub, [args] { return run_profile(*args); }};
}

}  // namespace incline::core::app
