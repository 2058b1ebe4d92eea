// `incline map TASK.yaml --out MAPDIR [--true-poses]`: the loopback mapping tour
// (../shared/spec/cli.md). Also `--ground-truth`: no tour, the world's TRUE maps written as a
// map directory (traversable map from the world's ground truth, laser map, ground surface), to
// evaluate navigation on a perfect map.

#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "core/app/command.h"
#include "core/controller/map_bundle.h"
#include "core/controller/map_run.h"
#include "core/service/config.h"
#include "drivers/sim/task.h"

namespace incline::core::app {
namespace {

struct MapArgs {
  std::string task;
  std::string out;
  bool true_poses = false;
  bool ground_truth = false;
  bool json = false;
  bool quiet = false;
  std::string config;
};

int run_map(const MapArgs& a) {
  auto task = drivers::sim::load_task(a.task);
  if (!task) throw InputError(task.error());
  if (a.ground_truth) {
    if (auto r = controller::write_truth_map_dir(task->world, a.out); !r) {
      throw std::runtime_error(r.error());
    }
    std::fprintf(stderr, "incline map: the true maps of %s written to %s\n",
                 task->world.name.c_str(), a.out.c_str());
    return kExitOk;
  }
  if (!task->mapping) throw InputError(a.task + ": the task has no mapping section");
  controller::MapRunOptions o;
  if (!a.config.empty()) {
    auto c = service::load_config(a.config);
    if (!c) throw InputError(c.error());
    o.config = c->config;
  }
  o.true_poses = a.true_poses;
  if (!a.quiet) o.log = [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); };
  auto res = controller::run_mapping(*task, a.out, o);
  if (!res) throw std::runtime_error(res.error());
  const auto& s = res->stats;
  std::fprintf(stderr,
               "incline map: %s: tour %s, %.1f s, %.1f m; SLAM %d nodes, %d loops, RMS %.3f m "
               "against the truth; %llu clouds into the octree; traversable map in %.0f ms; "
               "wall %.1f s; maps in %s\n",
               task->name.c_str(), res->finished ? "finished" : "NOT finished",
               s["tour_s"].get<double>(), s["distance_m"].get<double>(),
               s["slam"]["nodes"].get<int>(), s["slam"]["loops_accepted"].get<int>(),
               s["slam"]["rms_xy_m"].get<double>(),
               static_cast<unsigned long long>(s["octree"]["frames_inserted"].get<std::uint64_t>()),
               s["traversable"]["ms"].get<double>(), s["wall_s"].get<double>(), a.out.c_str());
  if (a.json) std::cout << s.dump() << '\n';
  return res->finished ? kExitOk : kExitFailed;
}

}  // namespace

Command register_map(CLI::App& parent) {
  auto a = std::make_shared<MapArgs>();
  CLI::App* sub = parent.add_subcommand(
      "map",
      "Loopback mapping tour: 2D SLAM + RGB-D clouds into the octree, then the layers and "
      "the traversable map");
  sub->add_option("task", a->task, "Task file with a mapping section")->required();
  sub->add_option("--out", a->out, "Map directory to write")->required();
  sub->add_flag("--true-poses", a->true_poses,
                "Place the clouds with the simulator's true poses instead of SLAM (evaluation)");
  sub->add_flag("--ground-truth", a->ground_truth,
                "No tour: write the world's true maps (evaluation)");
  sub->add_option("--config", a->config, "Robot configuration (default: built-in defaults)");
  sub->add_flag("--quiet", a->quiet, "No log lines on stderr (the summary line stays)");
  sub->add_flag("--json", a->json, "Print the mapping statistics as one JSON object on stdout");
  return {sub, [a] { return run_map(*a); }};
}

}  // namespace incline::core::app
