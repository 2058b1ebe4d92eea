// `incline demo [--out DIR]` (../shared/spec/cli.md): the main job on the embedded default
// (loopback, café): the mapping tour (2D SLAM + octree + traversable map), then the
// navigation tasks of config/tasks/ on that map, and DIR/report.md with a table like the
// paper's Table I plus success, collisions, stair entries, localization RMS and deadline
// misses, the JSON reports and the pictures. For reference the same tasks also run on the
// world's TRUE maps (DIR/truth/), which separates navigation from map quality.
// Exit 0 when the tour finished and every task succeeded on the mapped map, else 1.

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "core/app/command.h"
#include "core/controller/map_bundle.h"
#include "core/controller/map_run.h"
#include "core/controller/nav_run.h"
#include "core/controller/run_picture.h"
#include "core/service/config.h"
#include "drivers/sim/task.h"

namespace incline::core::app {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string out = "out/demo";
  std::string tasks = "config/tasks";
  std::string config;
  bool skip_truth = false;
};

const std::vector<std::string> kTasks{"task1_ground", "task2_platform", "task3_far_platform",
                                      "task4_stairs", "task5_person"};

struct Row {
  std::string task;
  bool ran = false;
  std::string error;
  controller::NavRunResult res;
};

std::vector<Row> run_tasks(const DemoArgs& a, const controller::MapBundle& maps,
                           const std::string& dir, const service::Config& config) {
  std::vector<Row> rows;
  for (const auto& name : kTasks) {
    Row row;
    row.task = name;
    auto task = drivers::sim::load_task(a.tasks + "/" + name + ".yaml");
    if (!task) throw InputError(task.error());
    controller::NavRunOptions o;
    o.config = config;
    auto r = controller::run_navigation(*task, maps, o);
    if (!r) {
      row.error = r.error();
      rows.push_back(std::move(row));
      continue;
    }
    row.ran = true;
    row.res = std::move(*r);
    const std::string base = dir + "/" + name;
    if (auto w = controller::write_run_report(base + ".json", row.res); !w) {
      throw std::runtime_error(w.error());
    }
    if (auto p = controller::write_run_picture(base + ".png", *task, maps, row.res); !p) {
      throw std::runtime_error(p.error());
    }
    const auto& rep = row.res.report;
    std::fprintf(stderr, "incline demo: %-20s %-8s %s  %.1f s  %.2f m  %.2f m/s\n", name.c_str(),
                 service::report_success(rep) ? "success" : "FAILED",
                 service::to_string(rep.outcome), rep.time_s, rep.distance_m, rep.avg_speed_mps);
    rows.push_back(std::move(row));
  }
  return rows;
}

void table(std::ofstream& md, const std::vector<Row>& rows, const std::string& pic_prefix) {
  md << "| task | success | outcome | planning time (ms, first / median) | distance (m) | "
        "time (s) | avg speed (m/s) | replans | collisions | stair entries | localization RMS "
        "(cm / deg) | deadline misses | heap allocs after init |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  char buf[512];
  for (const auto& r : rows) {
    if (!r.ran) {
      md << "| " << r.task << " | no | error: " << r.error << " |||||||||||\n";
      continue;
    }
    const auto& p = r.res.report;
    const double first = r.res.json["planning"].value("first_plan_ms", 0.0);
    std::snprintf(buf, sizeof buf,
                  "| %s | %s | %s | %.2f / %.2f | %.2f | %.1f | %.2f | %llu | %llu | %llu | "
                  "%.1f / %.2f | %llu | %llu |\n",
                  r.task.c_str(), service::report_success(p) ? "yes" : "**no**",
                  service::to_string(p.outcome), first, p.planning.median_ms, p.distance_m,
                  p.time_s, p.avg_speed_mps, static_cast<unsigned long long>(p.planning.replans),
                  static_cast<unsigned long long>(p.safety.collisions),
                  static_cast<unsigned long long>(p.safety.stair_entries),
                  p.localization.rms_xy_m * 100.0, p.localization.rms_yaw_rad * 57.29577951308232,
                  static_cast<unsigned long long>(p.rt.deadline_misses),
                  static_cast<unsigned long long>(p.rt.heap_allocs_after_init));
    md << buf;
  }
  md << "\n";
  for (const auto& r : rows) {
    if (r.ran) md << "![" << r.task << "](" << pic_prefix << r.task << ".png)\n";
  }
  md << "\n";
}

int run_demo(const DemoArgs& a) {
  const auto wall0 = std::chrono::steady_clock::now();
  service::Config config;
  if (!a.config.empty()) {
    auto c = service::load_config(a.config);
    if (!c) throw InputError(c.error());
    config = c->config;
  }
  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) throw InputError(a.out + ": cannot create: " + ec.message());

  // 1. The mapping tour.
  auto tour = drivers::sim::load_task(a.tasks + "/mapping_tour.yaml");
  if (!tour) throw InputError(tour.error());
  controller::MapRunOptions mo;
  mo.config = config;
  const std::string map_dir = a.out + "/map";
  std::fprintf(stderr, "incline demo: mapping tour of %s ...\n", tour->world.name.c_str());
  auto mapped = controller::run_mapping(*tour, map_dir, mo);
  if (!mapped) throw std::runtime_error(mapped.error());
  const auto& ms = mapped->stats;
  std::fprintf(stderr, "incline demo: map done (%.1f s wall): SLAM RMS %.3f m, %s\n",
               ms["wall_s"].get<double>(), ms["slam"]["rms_xy_m"].get<double>(), map_dir.c_str());
  auto maps = controller::load_map_bundle(map_dir);
  if (!maps) throw std::runtime_error(maps.error());

  // 2. The tasks on the mapped map.
  const auto rows = run_tasks(a, *maps, a.out, config);

  // 3. Reference: the same tasks on the world's true maps.
  std::vector<Row> truth_rows;
  if (!a.skip_truth) {
    const std::string tdir = a.out + "/truth";
    if (auto w = controller::write_truth_map_dir(tour->world, tdir + "/map"); !w) {
      throw std::runtime_error(w.error());
    }
    auto tmaps = controller::load_map_bundle(tdir + "/map");
    if (!tmaps) throw std::runtime_error(tmaps.error());
    std::fprintf(stderr, "incline demo: reference runs on the true maps ...\n");
    truth_rows = run_tasks(a, *tmaps, tdir, config);
  }
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  // 4. report.md
  {
    std::ofstream md(a.out + "/report.md", std::ios::trunc);
    if (!md) throw std::runtime_error("cannot write " + a.out + "/report.md");
    md << "# incline demo: the café in loopback mode\n\n"
       << "Lockstep simulated time, the real drivers (Segway over loopback CAN, Hokuyo over "
          "loopback SCIP), the control loop at 100 Hz (AMCL, Elastic Band, navigator, safety), "
          "VSS-RRT on the traversable map. Seeds as in the task files. Planning times are CPU "
          "wall time of the planner on this machine (noisy under load). Wall time of the whole "
          "demo: "
       << static_cast<int>(wall_s) << " s.\n\n";
    md << "## Mapping tour\n\n"
       << "`incline map " << a.tasks << "/mapping_tour.yaml --out " << map_dir << "`: tour "
       << (mapped->finished ? "finished" : "NOT finished") << ", " << ms["tour_s"].get<double>()
       << " s simulated, " << ms["distance_m"].get<double>() << " m; 2D SLAM "
       << ms["slam"]["nodes"].get<int>() << " nodes, " << ms["slam"]["loops_accepted"].get<int>()
       << " loop closures, RMS error against the "
       << "truth " << ms["slam"]["rms_xy_m"].get<double>() * 100.0 << " cm; "
       << ms["octree"]["frames_inserted"].get<std::uint64_t>() << " depth clouds in the octree; "
       << "traversable map in " << ms["traversable"]["ms"].get<double>() << " ms; collisions "
       << ms["collisions"].get<int>() << ", stair entries " << ms["stair_entries"].get<int>()
       << ".\n\n![map](map/map.png)\n\n";
    md << "## Navigation on the mapped map (Table I)\n\n";
    table(md, rows, "");
    if (!truth_rows.empty()) {
      md << "## Reference: navigation on the world's true maps\n\n"
         << "The same tasks on the traversable map rasterised from the world file (no mapping "
            "error): what the navigation stack does when the map is right.\n\n";
      table(md, truth_rows, "truth/");
    }
  }
  bool all_ok = mapped->finished;
  for (const auto& r : rows) all_ok = all_ok && r.ran && service::report_success(r.res.report);
  std::fprintf(stderr, "incline demo: %s; report %s/report.md (wall %.0f s)\n",
               all_ok ? "every task succeeded" : "NOT every task succeeded", a.out.c_str(), wall_s);
  return all_ok ? kExitOk : kExitFailed;
}

}  // namespace

Command register_demo(CLI::App& parent) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* sub = parent.add_subcommand(
      "demo",
      "Map the café on the tour, derive the traversable map, run the navigation tasks, "
      "write DIR/report.md, the JSON reports and the pictures");
  sub->add_option("--out", a->out, "Output directory (default out/demo)");
  sub->add_option("--tasks", a->tasks, "Folder of the task files (default config/tasks)");
  sub->add_option("--config", a->config, "Robot configuration (default: built-in defaults)");
  sub->add_flag("--no-truth", a->skip_truth, "Skip the reference runs on the true maps");
  return {sub, [a] { return run_demo(*a); }};
}

}  // namespace incline::core::app
