// The integrated robot over seeds 1–20 of each café task (issue 9's targets): lockstep loopback
// runs of `incline nav` on the world's true maps (navigation separated from map quality; the
// mapped-map runs are in `incline demo`'s report). One benchmark per task, one iteration of 20
// runs; the counters are the figures of docs/benchmarks.md:
//   success        fraction of runs with outcome reached and no collision / stair entry
//   collisions, stair_entries, deadline_misses, heap_allocs   totals over the 20 runs
//   avg_speed      mean of the runs' average speed (m/s)
//   plan_ms        median first-plan time; replan_med_ms / replan_max_ms over every replan
//                  (task5: after person_1 blocks the path), wall time; replan_cpu_max_ms the
//                  largest in the map/plan thread's CPU time (what load does not inflate)
//   improves, improves_taken, improve_cpu_max_ms   the anytime improvements after replans
//                  (not in the replan figures: the robot does not wait for them)
// A table per task is also printed on stderr. INCLINE_NAV_SEEDS=N runs seeds 1..N instead;
// INCLINE_NAV_MAP=DIR runs on that map directory instead of the true maps (e.g. the map the
// demo's mapping tour built: out/demo/map).

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/controller/map_bundle.h"
#include "core/controller/nav_run.h"
#include "drivers/sim/task.h"
#include "rt/alloc_guard.h"

namespace {

using namespace incline;
using namespace incline::core::controller;
namespace service = incline::core::service;
namespace fs = std::filesystem;

const std::string kTasks = std::string(INCLINE_SOURCE_DIR) + "/config/tasks/";

const MapBundle& run_maps() {
  static const MapBundle maps = [] {
    if (const char* d = std::getenv("INCLINE_NAV_MAP")) {
      auto b = load_map_bundle(d);
      if (!b) {
        std::fprintf(stderr, "INCLINE_NAV_MAP: %s\n", b.error().c_str());
        std::abort();
      }
      return std::move(*b);
    }
    const std::string dir = (fs::temp_directory_path() / "incline_nav_seeds_truth").string();
    auto task = drivers::sim::load_task(kTasks + "task1_ground.yaml");
    if (!task) std::abort();
    if (!write_truth_map_dir(task->world, dir)) std::abort();
    auto b = load_map_bundle(dir);
    if (!b) std::abort();
    return std::move(*b);
  }();
  return maps;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void BM_TaskSeeds(benchmark::State& state, const std::string& name) {
  int seeds = 20;
  if (const char* s = std::getenv("INCLINE_NAV_SEEDS")) seeds = std::max(1, std::atoi(s));
  auto task = drivers::sim::load_task(kTasks + name + ".yaml");
  if (!task) {
    state.SkipWithError(task.error().c_str());
    return;
  }
  for (auto _ : state) {
    int ok = 0;
    std::uint64_t collisions = 0, stairs = 0, misses = 0, allocs = 0;
    std::vector<double> speeds, first_ms, replan_ms, replan_cpu_ms;
    std::uint64_t improves = 0, improves_taken = 0;
    double improve_cpu_max_ms = 0.0;
    std::fprintf(stderr, "%s: seed outcome time_s distance_m speed_mps replans\n", name.c_str());
    for (int seed = 1; seed <= seeds; ++seed) {
      task->seed = static_cast<std::uint64_t>(seed);
      NavRunOptions o;
      auto r = run_navigation(*task, run_maps(), o);
      if (!r) {
        state.SkipWithError(r.error().c_str());
        return;
      }
      const auto& rep = r->report;
      ok += service::report_success(rep) ? 1 : 0;
      collisions += rep.safety.collisions;
      stairs += rep.safety.stair_entries;
      misses += rep.rt.deadline_misses;
      allocs += rep.rt.heap_allocs_after_init;
      speeds.push_back(rep.avg_speed_mps);
      bool first = true;
      for (const auto& p : r->plans) {
        if (p.improve) {
          ++improves;
          improves_taken += p.verdict == ImproveVerdict::kTaken ? 1 : 0;
          improve_cpu_max_ms = std::max(improve_cpu_max_ms, p.cpu_ms);
          continue;
        }
        if (!p.replan && first) {
          first_ms.push_back(p.time_ms);
          first = false;
        } else if (p.replan) {
          replan_ms.push_back(p.time_ms);
          replan_cpu_ms.push_back(p.cpu_ms);
        }
      }
      std::fprintf(stderr, "%s: %2d %-10s %6.1f %6.2f %5.2f %llu\n", name.c_str(), seed,
                   service::to_string(rep.outcome), rep.time_s, rep.distance_m, rep.avg_speed_mps,
                   static_cast<unsigned long long>(rep.planning.replans));
    }
    double mean_speed = 0.0;
    for (double v : speeds) mean_speed += v;
    mean_speed /= static_cast<double>(speeds.size());
    state.counters["runs"] = seeds;
    state.counters["success"] = static_cast<double>(ok) / seeds;
    state.counters["collisions"] = static_cast<double>(collisions);
    state.counters["stair_entries"] = static_cast<double>(stairs);
    state.counters["avg_speed"] = mean_speed;
    state.counters["plan_ms"] = median(first_ms);
    state.counters["replans"] = static_cast<double>(replan_ms.size());
    state.counters["replan_med_ms"] = median(replan_ms);
    state.counters["replan_max_ms"] =
        replan_ms.empty() ? 0.0 : *std::max_element(replan_ms.begin(), replan_ms.end());
    state.counters["replan_cpu_max_ms"] =
        replan_cpu_ms.empty() ? 0.0 : *std::max_element(replan_cpu_ms.begin(), replan_cpu_ms.end());
    state.counters["improves"] = static_cast<double>(improves);
    state.counters["improves_taken"] = static_cast<double>(improves_taken);
    state.counters["improve_cpu_max_ms"] = improve_cpu_max_ms;
    state.counters["deadline_misses"] = static_cast<double>(misses);
    state.counters["heap_allocs"] = static_cast<double>(allocs);
    state.counters["alloc_guard"] = rt::AllocCounter::hook_installed() ? 1 : 0;
  }
}

BENCHMARK_CAPTURE(BM_TaskSeeds, task1_ground, std::string("task1_ground"))
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_TaskSeeds, task2_platform, std::string("task2_platform"))
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_TaskSeeds, task3_far_platform, std::string("task3_far_platform"))
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_TaskSeeds, task4_stairs, std::string("task4_stairs"))
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
BENCHMARK_CAPTURE(BM_TaskSeeds, task5_person, std::string("task5_person"))
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
