// `incline traverse OCTREE.bt --out MAPDIR [--layers N] [--layer-spacing M] [--theta-deg T]
//  [--method layers|heightmap] [--score WORLD.yaml] [--json]`: octree → multi-layer maps →
// traversable map (../shared/spec/cli.md). Writes MAPDIR/octree.bt, layer_<i>.pgm/.yaml,
// traversable.pgm/.yaml and map.png. --score compares the map cell by cell with the world's
// ground truth. A corrupt, truncated or empty octree, a resolution out of range, bad options or
// a bad world file exit 2 with one line naming the file; outputs that cannot be written exit 1.

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <numbers>
#include <string>
#include <system_error>

#include <nlohmann/json.hpp>
#include <octomap/OcTree.h>

#include "core/app/command.h"
#include "drivers/sim/world.h"
#include "maps/octree/octree_map.h"
#include "maps/traverse/map_outputs.h"
#include "maps/traverse/traversable_map.h"
#include "maps/traverse/traverse_score.h"

namespace incline::core::app {

namespace {

struct TraverseArgs {
  std::string octree;
  std::string out;
  int layers = 4;
  double layer_spacing_m = 0.0;
  double theta_deg = 10.0;
  std::string method = "layers";
  std::string score_world;
  bool json = false;
};

nlohmann::json fraction_json(const maps::ClassScore& c) {
  const double f = c.fraction();
  return std::isnan(f) ? nlohmann::json(nullptr) : nlohmann::json(f);
}

void print_class(const char* name, const maps::ClassScore& c) {
  const double f = c.fraction();
  if (std::isnan(f)) {
    std::fprintf(stderr, "  %-22s   n/a  (none of %u cells observed)\n", name, c.cells);
  } else {
    std::fprintf(stderr, "  %-22s %6.3f (%u of %u observed cells, %u in the world)\n", name, f,
                 c.right, c.observed, c.cells);
  }
}

int run_traverse(const TraverseArgs& a) {
  namespace fs = std::filesystem;
  auto map = maps::load_octree(a.octree);
  if (!map) throw InputError(map.error());
  maps::TraverseOptions opt;
  opt.layers = a.layers;
  opt.layer_spacing_m = a.layer_spacing_m;
  opt.theta_rad = a.theta_deg * std::numbers::pi / 180.0;
  opt.method =
      a.method == "heightmap" ? maps::TraverseMethod::kHeightMap : maps::TraverseMethod::kLayers;
  if (const auto why = opt.validate(map->tree().getResolution()); !why.empty()) {
    throw InputError(why);
  }
  std::optional<drivers::sim::World> world;
  if (!a.score_world.empty()) {
    auto w = drivers::sim::load_world(a.score_world);
    if (!w) throw InputError(w.error());
    world = std::move(*w);
  }
  auto result = maps::build_traversable_map(map->tree(), opt);
  if (!result) throw InputError(a.octree + ": " + result.error());
  const maps::TraversableMap& t = *result;

  std::error_code ec;
  fs::create_directories(a.out, ec);
  if (ec) {
    std::fprintf(stderr, "incline traverse: %s: cannot create directory (%s)\n", a.out.c_str(),
                 ec.message().c_str());
    return kExitFailed;
  }
  const std::string bt = (fs::path(a.out) / "octree.bt").string();
  // Re-written rather than copied: the same tree, and --out may name the input's own folder.
  if (fs::weakly_canonical(bt, ec) != fs::weakly_canonical(a.octree, ec)) {
    if (auto ok = map->save_bt(bt); !ok) {
      std::fprintf(stderr, "incline traverse: %s\n", ok.error().c_str());
      return kExitFailed;
    }
  }
  if (auto ok = maps::write_map_dir(t, a.out); !ok) {
    std::fprintf(stderr, "incline traverse: %s\n", ok.error().c_str());
    return kExitFailed;
  }

  const double ms = t.stats.extract_ms + t.stats.classify_ms;
  std::fprintf(stderr,
               "%s: %d x %d cells at %.3f m, floor at %.3f m, %zu layers %.3f m apart, "
               "method %s, theta %.1f deg\n",
               a.octree.c_str(), t.grid.width(), t.grid.height(), t.grid.resolution(),
               t.stats.base_height_m, t.layers.size(), t.stats.layer_spacing_m,
               maps::to_string(t.method), a.theta_deg);
  std::fprintf(stderr, "  free %d, untraversable %d, unknown %d cells; %.1f ms (%.1f extract)\n",
               t.stats.cells_free, t.stats.cells_occupied, t.stats.cells_unknown, ms,
               t.stats.extract_ms);
  std::fprintf(stderr, "  octree: %zu nodes, %.2f MiB\n", map->num_nodes(),
               static_cast<double>(map->memory_bytes()) / (1024.0 * 1024.0));
  std::fprintf(stderr, "wrote %s/{octree.bt, traversable.*, layer_*.*, map.png}\n", a.out.c_str());

  nlohmann::json j;
  if (world) {
    const maps::TraverseScore s = maps::score_traversable_map(t.grid, *world, opt.theta_rad);
    std::fprintf(stderr, "score against %s:\n  %-22s %6.3f (%u of %u floor cells)\n",
                 a.score_world.c_str(), "observed", s.observed, s.floor_area_observed,
                 s.floor_area_cells);
    print_class("stairs_untraversable", s.stairs_untraversable);
    print_class("ramp_traversable", s.ramp_traversable);
    print_class("ramp_edges_occupied", s.ramp_edges_occupied);
    print_class("steep_untraversable", s.steep_untraversable);
    print_class("floor_free", s.floor_free);
    print_class("obstacles_occupied", s.obstacles_occupied);
    j["observed"] = s.observed;
    j["stairs_untraversable"] = fraction_json(s.stairs_untraversable);
    j["ramp_traversable"] = fraction_json(s.ramp_traversable);
    j["ramp_edges_occupied"] = fraction_json(s.ramp_edges_occupied);
    j["steep_untraversable"] = fraction_json(s.steep_untraversable);
    j["floor_free"] = fraction_json(s.floor_free);
    j["obstacles_occupied"] = fraction_json(s.obstacles_occupied);
    nlohmann::json cells;
    const auto add = [&](const char* name, const maps::ClassScore& c) {
      cells[name] = {{"cells", c.cells}, {"observed", c.observed}, {"right", c.right}};
    };
    add("stairs_untraversable", s.stairs_untraversable);
    add("ramp_traversable", s.ramp_traversable);
    add("ramp_edges_occupied", s.ramp_edges_occupied);
    add("steep_untraversable", s.steep_untraversable);
    add("floor_free", s.floor_free);
    add("obstacles_occupied", s.obstacles_occupied);
    j["score_cells"] = cells;
    j["world"] = a.score_world;
  }
  if (a.json) {
    j["octree"] = a.octree;
    j["out"] = a.out;
    j["method"] = maps::to_string(t.method);
    j["resolution_m"] = t.grid.resolution();
    j["layers"] = t.layers.size();
    j["layer_spacing_m"] = t.stats.layer_spacing_m;
    j["stack_layers"] = opt.layers;
    j["theta_deg"] = a.theta_deg;
    j["floor_height_m"] = t.stats.base_height_m;
    j["cells"] = {{"free", t.stats.cells_free},
                  {"untraversable", t.stats.cells_occupied},
                  {"unknown", t.stats.cells_unknown}};
    j["time_ms"] = ms;
    j["extract_ms"] = t.stats.extract_ms;
    j["octree_nodes"] = map->num_nodes();
    j["octree_memory_bytes"] = map->memory_bytes();
    std::cout << j.dump() << std::endl;
  }
  return kExitOk;
}

}  // namespace

Command register_traverse(CLI::App& parent) {
  auto args = std::make_shared<TraverseArgs>();
  CLI::App* sub = parent.add_subcommand(
      "traverse", "Octree -> multi-layer maps -> traversable map (the paper's Sec. IV-B)");
  sub->add_option("OCTREE", args->octree, "OctoMap .bt file")->required();
  sub->add_option("--out", args->out,
                  "Map directory: octree.bt, layer_<i>.pgm/.yaml, traversable.pgm/.yaml, map.png")
      ->required();
  sub->add_option("--layers", args->layers,
                  "N: layers per stack over which the slope is measured (default 4)")
      ->check(CLI::Range(2, 64));
  sub->add_option("--layer-spacing", args->layer_spacing_m,
                  "d: distance between layers in metres (default and minimum: the octree's "
                  "resolution; rounded to a multiple of it)")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--theta-deg", args->theta_deg,
                  "Steepest climbable slope in degrees (default 10)")
      ->check(CLI::Range(0.5, 60.0));
  sub->add_option("--method", args->method, "layers (the paper's) or heightmap (comparison)")
      ->check(CLI::IsMember({"layers", "heightmap"}));
  sub->add_option("--score", args->score_world,
                  "Compare cell by cell with this world's ground truth and print the scores");
  sub->add_flag("--json", args->json, "Print the result as one JSON object on stdout");
  return {sub, [args] { return run_traverse(*args); }};
}

}  // namespace incline::core::app
