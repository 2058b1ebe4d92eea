// End to end on the reference café: depth frames rendered by the simulator along the mapping
// tour with true poses -> octree -> layers -> traversable map, scored against the world's truth
// with the targets. Labelled slow (a few hundred frames).

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/wait.h>

#include "drivers/sim/world.h"
#include "maps/octree/octree_map.h"
#include "maps/traverse/traversable_map.h"
#include "maps/traverse/traverse_score.h"

#include "tests/maps/octree_sim_frames.h"

namespace incline::maps {
namespace {

namespace fs = std::filesystem;

void print(const char* method, const TraverseScore& s) {
  std::printf(
      "%s: observed %.3f stairs_untraversable %.3f ramp_traversable %.3f ramp_edges_occupied "
      "%.3f floor_free %.3f obstacles_occupied %.3f\n",
      method, s.observed, s.stairs_untraversable.fraction(), s.ramp_traversable.fraction(),
      s.ramp_edges_occupied.fraction(), s.floor_free.fraction(), s.obstacles_occupied.fraction());
}

TEST(CafeEndToEnd, TraversableMapMeetsTheTargets) {
  auto world = drivers::sim::load_world(testing::source_path("config/worlds/cafe.yaml"));
  ASSERT_TRUE(world) << world.error();
  const testing::SimRenderer renderer(*world);
  OctreeMap map;
  const auto poses = testing::tour(testing::cafe_route(), 0.10, 0.17);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto f = renderer.render(poses[i], 1000 + i);
    ASSERT_EQ(map.insert(f.points, f.sensor_in_map).status, InsertStatus::kOk);
  }
  std::printf("%zu frames, octree %zu nodes, %.2f MiB\n", poses.size(), map.num_nodes(),
              static_cast<double>(map.memory_bytes()) / (1024.0 * 1024.0));
  TraverseOptions o;
  auto t = build_traversable_map(map.tree(), o);
  ASSERT_TRUE(t) << t.error();
  const auto s = score_traversable_map(t->grid, *world, o.theta_rad);
  print("layers", s);
  EXPECT_GE(s.observed, 0.6);
  EXPECT_GT(s.stairs_untraversable.observed, 200u);
  EXPECT_EQ(s.stairs_untraversable.fraction(), 1.0);
  EXPECT_GE(s.ramp_traversable.fraction(), 0.95);
  EXPECT_GE(s.ramp_edges_occupied.fraction(), 0.9);
  EXPECT_GE(s.floor_free.fraction(), 0.98);
  EXPECT_GE(s.obstacles_occupied.fraction(), 0.95);
  EXPECT_GT(s.obstacles_occupied.observed, 200u);

  // The comparison method on the same octree (reported, not held to the targets).
  o.method = TraverseMethod::kHeightMap;
  auto h = build_traversable_map(map.tree(), o);
  ASSERT_TRUE(h) << h.error();
  print("heightmap", score_traversable_map(h->grid, *world, o.theta_rad));

  // The same octree through `incline traverse --score --json`: the keys, the same
  // figures as the library's.
  const fs::path dir = fs::temp_directory_path() / "incline_traverse_cafe_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string bt = (dir / "cafe.bt").string();
  ASSERT_TRUE(map.save_bt(bt));
  const std::string out = (dir / "stdout.json").string();
  const std::string cmd = std::string(INCLINE_BINARY) + " traverse " + bt + " --out " +
                          (dir / "map").string() + " --score " +
                          testing::source_path("config/worlds/cafe.yaml") + " --json >" + out +
                          " 2>" + (dir / "stderr.txt").string();
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << cmd;
  std::ifstream in(out);
  const auto j = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(j.at("observed").get<double>(), s.observed);
  EXPECT_DOUBLE_EQ(j.at("stairs_untraversable").get<double>(), s.stairs_untraversable.fraction());
  EXPECT_DOUBLE_EQ(j.at("ramp_traversable").get<double>(), s.ramp_traversable.fraction());
  EXPECT_DOUBLE_EQ(j.at("ramp_edges_occupied").get<double>(), s.ramp_edges_occupied.fraction());
  EXPECT_TRUE(j.contains("steep_untraversable"));  // the café has no steep ramp: null
  EXPECT_DOUBLE_EQ(j.at("floor_free").get<double>(), s.floor_free.fraction());
  EXPECT_DOUBLE_EQ(j.at("obstacles_occupied").get<double>(), s.obstacles_occupied.fraction());
  for (const char* f : {"octree.bt", "traversable.pgm", "traversable.yaml", "layer_0.yaml",
                        "layer_7.yaml", "map.png"}) {
    EXPECT_TRUE(fs::exists(dir / "map" / f)) << f;
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace incline::maps
