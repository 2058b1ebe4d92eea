// `incline nav TASK.yaml --map MAPDIR --report FILE [--realtime] [--png FILE]`: a loopback
// navigation run (../shared/spec/cli.md): the simulated world of the task, the real drivers,
// the control loop and the map/plan thread; writes the run report of
// ../shared/spec/tasks-and-reports.md and, with --png, a picture of the run.
// Exit 0 when the run succeeded (every goal reached, no collision, no stair entry), 1 when it
// did not, 2 for bad arguments or bad input files.

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "core/app/command.h"
#include "core/controller/map_bundle.h"
#include "core/controller/nav_run.h"
#include "core/controller/run_picture.h"
#include "core/local_planner/keep_clear.h"
#include "core/service/config.h"
#include "drivers/sim/task.h"

namespace incline::core::app {
namespace {

struct NavArgs {
  std::string task;
  std::string map;
  std::string report;
  std::string png;
  std::string config;
  std::string trace;
  std::uint64_t seed = 0;
  bool realtime = false;
  bool json = false;
  bool quiet = false;
};

int run_nav(const NavArgs& a) {
  auto task = drivers::sim::load_task(a.task);
  if (!task) throw InputError(task.error());
  if (!task->navigation) throw InputError(a.task + ": the task has no navigation section");
  if (a.seed != 0) task->seed = a.seed;
  auto maps = controller::load_map_bundle(a.map);
  if (!maps) throw InputError(maps.error());
  controller::NavRunOptions o;
  if (!a.config.empty()) {
    auto c = service::load_config(a.config);
    if (!c) throw InputError(c.error());
    o.config = c->config;
  }
  o.realtime = a.realtime;
  if (!a.quiet) {
    o.log = [](const std::string& line) { (void)std::fprintf(stderr, "%s\n", line.c_str()); };
  }
  if (maps->laser_from_traversable) {
    (void)std::fprintf(stderr,
                       "incline nav: %s has no laser.yaml; AMCL localizes in the traversable map\n",
                       a.map.c_str());
  }
  auto res = controller::run_navigation(*task, *maps, o);
  if (!res) throw std::runtime_error(res.error());
  if (auto w = controller::write_run_report(a.report, *res); !w) {
    throw std::runtime_error(w.error());
  }
  if (!a.png.empty()) {
    if (auto p = controller::write_run_picture(a.png, *task, *maps, *res); !p) {
      throw std::runtime_error(p.error());
    }
  }
  if (!a.trace.empty()) {
    std::FILE* f = std::fopen(a.trace.c_str(), "w");
    if (f == nullptr) throw std::runtime_error("cannot write the trace '" + a.trace + "'");
    (void)std::fprintf(
        f,
        "t_s est_x est_y est_yaw true_x true_y true_z true_yaw v w state safety_stop "
        "local clearance keep movers mover path_mover\n");
    for (const auto& s : res->trace) {
      (void)std::fprintf(
          f, "%.3f %.3f %.3f %.3f %.3f %.3f %.3f %.3f %.3f %.3f %s %d %d %.2f %s %d %u %u\n", s.t_s,
          s.estimate.x_m, s.estimate.y_m, s.estimate.yaw_rad, s.truth.x_m, s.truth.y_m, s.truth.z_m,
          s.truth.yaw_rad, s.v_mps, s.w_radps, navigator::to_string(s.state),
          s.stopped_by_safety ? 1 : 0, s.local_status, s.clearance_m,
          to_string(static_cast<KeepClearState>(s.keep_clear_state)), s.movers,
          static_cast<unsigned>(s.mover_id), static_cast<unsigned>(s.path_mover_id));
    }
    const bool failed = std::ferror(f) != 0;
    if (std::fclose(f) != 0 || failed) {
      throw std::runtime_error("cannot write the trace '" + a.trace + "'");
    }
  }
  const auto& r = res->report;
  const bool ok = service::report_success(r);
  (void)std::fprintf(
      stderr,
      "incline nav: %s seed %llu: %s (%s) in %.1f s, %.2f m at %.2f m/s; plans %llu "
      "(median %.2f ms, %llu replans); collisions %llu, stair entries %llu; "
      "localization RMS %.3f m / %.2f deg; deadline misses %llu, heap allocations "
      "after init %llu; wall %.1f s\n",
      r.task.c_str(), static_cast<unsigned long long>(r.seed), ok ? "success" : "FAILED",
      service::to_string(r.outcome), r.time_s, r.distance_m, r.avg_speed_mps,
      static_cast<unsigned long long>(r.planning.count), r.planning.median_ms,
      static_cast<unsigned long long>(r.planning.replans),
      static_cast<unsigned long long>(r.safety.collisions),
      static_cast<unsigned long long>(r.safety.stair_entries), r.localization.rms_xy_m,
      r.localization.rms_yaw_rad * 180.0 / 3.141592653589793,
      static_cast<unsigned long long>(r.rt.deadline_misses),
      static_cast<unsigned long long>(r.rt.heap_allocs_after_init), res->wall_s);
  if (a.json) std::cout << res->json.dump() << '\n';
  return ok ? kExitOk : kExitFailed;
}

}  // namespace

Command register_nav(CLI::App& parent) {
  auto a = std::make_shared<NavArgs>();
  CLI::App* sub = parent.add_subcommand(
      "nav", "Loopback navigation run of a task on a map directory: writes the run report");
  sub->add_option("task", a->task, "Task file (config/tasks/*.yaml)")->required();
  sub->add_option("--map", a->map, "Map directory (traversable.yaml, laser.yaml, ...)")->required();
  sub->add_option("--report", a->report, "Run report (JSON) to write")->required();
  sub->add_option("--png", a->png, "Picture of the run to write (PNG)");
  sub->add_flag("--realtime", a->realtime,
                "Real time on CLOCK_MONOTONIC with the simulator in its own thread (default: "
                "lockstep simulated time)");
  sub->add_option("--seed", a->seed, "Seed instead of the task file's (every random draw)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--config", a->config, "Robot configuration (default: built-in defaults)");
  sub->add_option("--trace", a->trace,
                  "Per-cycle trace to write (text: time, estimate, truth, command, state, band, "
                  "keep-clear filter)");
  sub->add_flag("--json", a->json, "Also print the report as one JSON object on stdout");
  sub->add_flag("--quiet", a->quiet, "No log lines on stderr (the summary line stays)");
  return {sub, [a] { return run_nav(*a); }};
}

}  // namespace incline::core::app
