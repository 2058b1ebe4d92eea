// `incline map TASK.yaml --out MAPDIR [--true-poses]`: the loopback mapping tour
// (../shared/spec/cli.md). Also `--ground-truth`: no tour, the world's TRUE maps written as a
// map directory (traversable map from the world's ground truth, laser map, ground surface), to
// evaluate navigation on a perfect map.

#include <cstdio>
#include <memory>
#include <string>

#include "core/app/command.h"
#include "core/controller/map_bundle.h"
#include "drivers/sim/task.h"

namespace incline::core::app {
namespace {

struct MapArgs {
  std::string task;
  std::string out;
  bool true_poses = false;
  bool ground_truth = false;
  bool json = false;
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
  throw std::runtime_error("the mapping tour needs the octree mapping module (maps/octree)");
}

}  // namespace

Command register_map(CLI::App& parent) {
  auto a = std::make_shared<MapArgs>();
  CLI::App* sub = parent.add_subcommand(
      "map", "Loopback mapping tour: 2D SLAM + RGB-D clouds into the octree, then the layers and "
             "the traversable map");
  sub->add_option("task", a->task, "Task file with a mapping section")->required();
  sub->add_option("--out", a->out, "Map directory to write")->required();
  sub->add_flag("--true-poses", a->true_poses,
                "Place the clouds with the simulator's true poses instead of SLAM (evaluation)");
  sub->add_flag("--ground-truth", a->ground_truth,
                "No tour: write the world's true maps (evaluation)");
  sub->add_flag("--json", a->json, "Print the mapping statistics as one JSON object on stdout");
  return {sub, [a] { return run_map(*a); }};
}

}  // namespace incline::core::app
