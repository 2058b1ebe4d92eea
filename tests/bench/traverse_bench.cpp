// Traversable map generation from the café's octree (goal: <= 100 ms), both methods on the
// same octree, and the octree's memory. The octree is built once before timing from the
// simulator's depth frames along the café mapping tour with true poses (every 0.1 m and 10°,
// default insertion options), as the end-to-end test builds it.
//   BM_TraversableMap/0  the paper's layers method (layers = 4, d = 0.05 m, theta = 10°)
//   BM_TraversableMap/1  the height-map method
// Counters: extract_ms (octree -> dense voxel columns) and classify_ms of the last run (wall
// time inside the call); octree nodes and MiB; map cells.

#include <cstdio>
#include <cstdlib>
#include <memory>

#include <benchmark/benchmark.h>

#include "drivers/sim/world.h"
#include "maps/octree/octree_map.h"
#include "maps/traverse/traversable_map.h"

#include "tests/maps/octree_sim_frames.h"

namespace {

using namespace incline;

const maps::OctreeMap& cafe_octree() {
  static const std::unique_ptr<maps::OctreeMap> map = [] {
    auto world = drivers::sim::load_world(maps::testing::source_path("config/worlds/cafe.yaml"));
    if (!world) {
      std::fprintf(stderr, "%s\n", world.error().c_str());
      std::exit(2);
    }
    const maps::testing::SimRenderer renderer(*world);
    auto m = std::make_unique<maps::OctreeMap>();
    const auto poses = maps::testing::tour(maps::testing::cafe_route(), 0.10, 0.17);
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const auto f = renderer.render(poses[i], 1000 + i);
      m->insert(f.points, f.sensor_in_map);
    }
    return m;
  }();
  return *map;
}

void BM_TraversableMap(benchmark::State& state) {
  const auto& map = cafe_octree();
  maps::TraverseOptions o;
  o.method = state.range(0) == 0 ? maps::TraverseMethod::kLayers : maps::TraverseMethod::kHeightMap;
  maps::TraverseStats stats;
  for (auto _ : state) {
    auto t = maps::build_traversable_map(map.tree(), o);
    if (!t) {
      state.SkipWithError(t.error().c_str());
      return;
    }
    stats = t->stats;
    benchmark::DoNotOptimize(t->grid.data().data());
  }
  state.SetLabel(maps::to_string(o.method));
  state.counters["extract_ms"] = stats.extract_ms;
  state.counters["classify_ms"] = stats.classify_ms;
  state.counters["cells"] = stats.cells_free + stats.cells_occupied + stats.cells_unknown;
  state.counters["octree_nodes"] = static_cast<double>(map.num_nodes());
  state.counters["octree_MiB"] = static_cast<double>(map.memory_bytes()) / (1024.0 * 1024.0);
}

}  // namespace

BENCHMARK(BM_TraversableMap)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->MinTime(2.0);

BENCHMARK_MAIN();
