#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cstdio>
#include <cstdlib>
#include <map>

#include "drivers/sim/world_truth.h"
#include "maps/octree/octree_map.h"
#include "maps/traverse/map_outputs.h"
#include "maps/traverse/traverse_score.h"
#include "maps/traverse/traversable_map.h"
#include "tests/maps/octree_world_scene.h"

namespace incline::maps {
namespace {

TEST(TraverseDev, Cafe) {
  auto world = drivers::sim::load_world(std::string(INCLINE_SOURCE_DIR) + "/config/worlds/cafe.yaml");
  ASSERT_TRUE(world) << world.error();
  const auto scene = testing::scene_from_world(*world);
  testing::Camera cam;
  const auto poses = testing::tour_camera_poses(*world, cam, testing::cafe_route(), 0.1, 0.17);
  std::mt19937 rng(1);
  OctreeMapOptions mo;
  if (const char* e = std::getenv("DEV_MARGIN")) mo.free_space_margin_m = std::atof(e);
  if (const char* e = std::getenv("DEV_DISC")) mo.endpoints = static_cast<OctreeMapOptions::Endpoints>(std::atoi(e));
  OctreeMap map(mo);
  for (const auto& p : poses) map.insert(testing::render(scene, cam, p, rng), p);
  std::printf("frames %zu nodes %zu mem %.1f MiB\n", poses.size(), map.num_nodes(), static_cast<double>(map.memory_bytes()) / 1048576.0);
  ASSERT_TRUE(map.save_bt("/tmp/mapscratch/cafe.bt"));
  auto t = build_traversable_map(map.tree());
  ASSERT_TRUE(t) << t.error();
  ASSERT_TRUE(write_map_dir(*t, "/tmp/mapscratch/cafe_out"));
  {
    TraversableMap c = *t;
    c.layers.clear();
    ASSERT_TRUE(write_traverse_png(c, "/tmp/mapscratch/why.png"));
  }
  int shown = 0;
  for (int y = 0; y < t->grid.height() && shown < 12; ++y) for (int x = 0; x < t->grid.width() && shown < 12; ++x) {
    double wx, wy; t->grid.geometry().cell_to_world({x, y}, wx, wy);
    if (wx > 4.2 && wx < 5.4 && wy > 4.8 && wy < 7 && t->reason[t->grid.geometry().index({x,y})] == CellReason::kObstacle) { std::printf("obst %.3f %.3f\n", wx, wy); ++shown; x += 7; }
  }
  for (int method = 0; method < 2; ++method) {
    TraverseOptions to;
    to.method = method == 0 ? TraverseMethod::kLayers : TraverseMethod::kHeightMap;
    auto tm = build_traversable_map(map.tree(), to);
    ASSERT_TRUE(tm);
    const auto sc = score_traversable_map(tm->grid, *world, to.theta_rad);
    std::printf("%s: observed %.3f stairs %.3f (%u) ramp %.3f (%u) edges %.3f (%u) steep %.3f floor %.3f (%u) obst %.3f (%u)  %.1f+%.1f ms\n",
      to_string(to.method), sc.observed, sc.stairs_untraversable.fraction(), sc.stairs_untraversable.observed,
      sc.ramp_traversable.fraction(), sc.ramp_traversable.observed, sc.ramp_edges_occupied.fraction(), sc.ramp_edges_occupied.observed,
      sc.steep_untraversable.fraction(), sc.floor_free.fraction(), sc.floor_free.observed, sc.obstacles_occupied.fraction(), sc.obstacles_occupied.observed,
      tm->stats.extract_ms, tm->stats.classify_ms);
  }
  if (const char* e = std::getenv("DEV_WIN")) {
    double x0, y0, x1, y1;
    std::sscanf(e, "%lf,%lf,%lf,%lf", &x0, &y0, &x1, &y1);
    const auto& g = t->grid.geometry();
    for (double y = y1 - 0.025; y > y0; y -= 0.05) {
      for (double x = x0 + 0.025; x < x1; x += 0.05) {
        const auto c = g.world_to_cell(x, y);
        if (!g.contains(c)) { std::putchar('?'); continue; }
        const char* codes = "_.sOXdTnES";
        std::putchar(codes[static_cast<int>(t->reason[g.index(c)])]);
      }
      std::printf("   ");
      for (double x = x0 + 0.025; x < x1; x += 0.05) {
        const auto c = g.world_to_cell(x, y);
        const float h = g.contains(c) ? t->ground.height_m[g.index(c)] : NAN;
        std::putchar(std::isnan(h) ? ' ' : static_cast<char>('0' + std::min(35, std::max(0, static_cast<int>(std::lround(static_cast<double>(h) / 0.05))))));
      }
      std::putchar('\n');
    }
  }
  std::map<int, int> hist;
  for (float h : t->ground.height_m) if (!std::isnan(h)) hist[static_cast<int>(std::lround(h * 100))]++;
  for (auto [k, v] : hist) if (v > 50) std::printf("h %d cm: %d\n", k, v);
  ASSERT_TRUE(t) << t.error();
  std::printf("geom %d x %d origin %.3f %.3f\n", t->grid.width(), t->grid.height(), t->grid.geometry().origin.x_m, t->grid.geometry().origin.y_m);
  std::printf("extract %.1f ms classify %.1f ms base %.3f layers %zu\n", t->stats.extract_ms, t->stats.classify_ms, t->stats.base_height_m, t->layers.size());
}

}  // namespace
}  // namespace incline::maps
