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
//   reroutes, reroutes_taken, reroute_cpu_max_ms   the requests for a way round a person
//                  (navigator.reroute_for_movers; not improvements, not replans: the robot
//                  drives or yields meanwhile)
//   route_bound_mps        mean over the runs of the best average speed the route the robot
//                  drove allows (its true trajectory; core/planning/route_time.h: the run's
//                  band controller limits, the turns in place at start and goal included)
//   route_bound_noturn_mps the same if the turns at the ends were free (length / drive time)
//   speed_of_bound mean of avg_speed / route_bound_mps: 1 would be a perfect robot
//   route_bound_errors     runs whose route could not be timed (no horizontal motion, ...)
//   route_bound_rate_only_mps  route_bound_mps with the turns limited by the yaw rate alone
//                  (turn_rate_fraction 1, no lateral acceleration limit): how much of the
//                  bound the two comfort limits of the curvature cap decide
// A table per task is also printed on stderr. INCLINE_NAV_SEEDS=N runs N seeds instead, from
// INCLINE_NAV_FIRST_SEED (default 1);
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
#include "core/controller/options.h"
#include "core/planning/route_time.h"
#include "drivers/sim/task.h"
#include "rt/alloc_guard.h"

namespace {

using namespace incline;
using namespace incline::core::controller;
namespace service = incline::core::service;
namespace planning = incline::core::planning;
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

/// The route-time limits of the run's band controller (config → controller_options(), as the
/// run maps them). The lateral acceleration and turn-rate fraction have no counterpart in the
/// controller's options: route_time's defaults (1.0 m/s², 0.8).
planning::RouteTimeOptions route_limits(const NavRunOptions& run) {
  const auto ctl = controller_options(run.config, Mode::kNavigate).local_planner.control;
  planning::RouteTimeOptions o;
  o.max_speed_mps = ctl.max_speed_mps;
  o.max_accel_mps2 = ctl.max_accel_mps2;
  o.max_decel_mps2 = ctl.max_decel_mps2;
  o.max_yaw_rate_radps = ctl.max_turn_rate_radps;
  o.max_yaw_accel_radps2 = ctl.max_turn_accel_radps2;
  o.max_slope_rad = ctl.max_slope_rad;
  o.slope_speed_factor = ctl.slope_speed_factor;
  return o;
}

/// The least time for the route the robot drove: its true trajectory over the report's window
/// (the first control cycle to the last goal reached), from the true start heading to the last
/// goal's heading (within its tolerance). Intermediate goals' stops are not counted.
planning::RouteTime driven_route_time(const NavRunResult& r,
                                      const drivers::sim::NavigationSpec& nav,
                                      const planning::RouteTimeOptions& o) {
  std::vector<planning::RoutePoint> route;
  route.reserve(r.trace.size());
  const double t_end = r.trace.empty() ? 0.0 : r.trace.front().t_s + r.report.time_s + 1e-9;
  for (const auto& s : r.trace) {
    if (s.t_s > t_end) break;
    route.push_back({s.truth.x_m, s.truth.y_m, s.truth.z_m});
  }
  planning::RouteEnds ends;
  ends.start_yaw_rad = r.trace.empty() ? 0.0 : r.trace.front().truth.yaw_rad;
  ends.goal_yaw_rad = nav.goals.back().pose.yaw_rad;
  ends.goal_yaw_tolerance_rad = nav.goals.back().tolerance_yaw_rad;
  return planning::route_time(route, ends, o);
}

double mean(const std::vector<double>& v) {
  double m = 0.0;
  for (double x : v) m += x;
  return v.empty() ? 0.0 : m / static_cast<double>(v.size());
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
  int first_seed = 1;
  if (const char* s = std::getenv("INCLINE_NAV_FIRST_SEED")) first_seed = std::max(1, std::atoi(s));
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
    std::uint64_t reroutes = 0, reroutes_taken = 0;
    double reroute_cpu_max_ms = 0.0;
    std::vector<double> bounds, bounds_noturn, of_bound, bounds_rate;
    std::vector<double> loc_rms_m, loc_rms_yaw_deg;  // per run, against the world's truth
    int bound_errors = 0;
    std::fprintf(stderr,
                 "%s: seed outcome time_s distance_m speed_mps replans | bound_mps noturn_mps "
                 "drive_s start_turn_s goal_turn_s min_cap_mps rate_only_mps rise_m\n",
                 name.c_str());
    const planning::RouteTimeOptions limits = route_limits(NavRunOptions{});
    planning::RouteTimeOptions rate_only = limits;
    rate_only.turn_rate_fraction = 1.0;
    rate_only.max_lateral_accel_mps2 = 1e6;
    for (int seed = first_seed; seed < first_seed + seeds; ++seed) {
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
      loc_rms_m.push_back(rep.localization.rms_xy_m);
      loc_rms_yaw_deg.push_back(rep.localization.rms_yaw_rad * 180.0 / 3.141592653589793);
      bool first = true;
      for (const auto& p : r->plans) {
        if (p.reroute) {
          ++reroutes;
          reroutes_taken += p.verdict == ImproveVerdict::kTaken ? 1 : 0;
          reroute_cpu_max_ms = std::max(reroute_cpu_max_ms, p.cpu_ms);
          continue;
        }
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
      const planning::RouteTime rt = driven_route_time(*r, *task->navigation, limits);
      const planning::RouteTime rt_rate = driven_route_time(*r, *task->navigation, rate_only);
      double z_lo = 0.0, z_hi = 0.0;  // the climb, to see the ramp in the route
      for (std::size_t i = 0; i < r->trace.size(); ++i) {
        const double z = r->trace[i].truth.z_m;
        z_lo = i == 0 ? z : std::min(z_lo, z);
        z_hi = i == 0 ? z : std::max(z_hi, z);
      }
      if (rt.ok()) {
        bounds.push_back(rt.bound_mps);
        bounds_rate.push_back(rt_rate.bound_mps);
        bounds_noturn.push_back(rt.bound_noturn_mps);
        of_bound.push_back(rep.avg_speed_mps / rt.bound_mps);
      } else {
        ++bound_errors;
        std::fprintf(stderr, "%s: seed %d: route bound: %s\n", name.c_str(), seed,
                     planning::to_string(rt.status));
      }
      std::fprintf(stderr,
                   "%s: %2d %-10s %6.1f %6.2f %5.2f %llu | %5.3f %5.3f %6.2f %5.2f %5.2f %5.3f "
                   "%5.3f %5.2f\n",
                   name.c_str(), seed, service::to_string(rep.outcome), rep.time_s, rep.distance_m,
                   rep.avg_speed_mps, static_cast<unsigned long long>(rep.planning.replans),
                   rt.bound_mps, rt.bound_noturn_mps, rt.drive_s, rt.start_turn_s, rt.goal_turn_s,
                   rt.min_cap_mps, rt_rate.bound_mps, z_hi - z_lo);
    }
    const double mean_speed = mean(speeds);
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
    state.counters["reroutes"] = static_cast<double>(reroutes);
    state.counters["reroutes_taken"] = static_cast<double>(reroutes_taken);
    state.counters["reroute_cpu_max_ms"] = reroute_cpu_max_ms;
    state.counters["route_bound_mps"] = mean(bounds);
    state.counters["route_bound_noturn_mps"] = mean(bounds_noturn);
    state.counters["speed_of_bound"] = mean(of_bound);
    state.counters["route_bound_errors"] = bound_errors;
    state.counters["route_bound_rate_only_mps"] = mean(bounds_rate);
    state.counters["deadline_misses"] = static_cast<double>(misses);
    state.counters["loc_rms_m"] = mean(loc_rms_m);
    state.counters["loc_rms_max_m"] =
        loc_rms_m.empty() ? 0.0 : *std::max_element(loc_rms_m.begin(), loc_rms_m.end());
    state.counters["loc_rms_yaw_deg"] = mean(loc_rms_yaw_deg);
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

// Task 5 from other starts (config/tasks/people/): the person met at other points of its walk.
#define INCLINE_PEOPLE_TASK(v)                                                 \
  BENCHMARK_CAPTURE(BM_TaskSeeds, people_##v, std::string("people/task5_" #v)) \
      ->Iterations(1)                                                          \
      ->Unit(benchmark::kSecond)
INCLINE_PEOPLE_TASK(se7);
INCLINE_PEOPLE_TASK(se85);
INCLINE_PEOPLE_TASK(se10);
INCLINE_PEOPLE_TASK(e36);
INCLINE_PEOPLE_TASK(e32);
INCLINE_PEOPLE_TASK(e44);
INCLINE_PEOPLE_TASK(w12);
INCLINE_PEOPLE_TASK(line65);
// Someone walking up the ramp ahead of the robot, too narrow to pass (the slope's free-way rule;
// tests/bench/scenarios/: not one of the product's tasks).
BENCHMARK_CAPTURE(BM_TaskSeeds, people_ramp_follow,
                  std::string("../../tests/bench/scenarios/ramp_follow"))
    ->Iterations(1)
    ->Unit(benchmark::kSecond);
// ... and someone coming down it towards the robot: a known failure, kept here so that it shows
// (tests/bench/scenarios/ramp_headon.yaml).
BENCHMARK_CAPTURE(BM_TaskSeeds, people_ramp_headon,
                  std::string("../../tests/bench/scenarios/ramp_headon"))
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
