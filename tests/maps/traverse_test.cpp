#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "maps/grid/map_io.h"
#include "maps/octree/octree_map.h"
#include "maps/traverse/map_outputs.h"
#include "maps/traverse/traversable_map.h"
#include "maps/traverse/traverse_score.h"

#include "tests/maps/octree_sim_frames.h"

namespace incline::maps {
namespace {

namespace fs = std::filesystem;
namespace sim = drivers::sim;
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kRes = 0.05;

// Cell centres a + step / 2, a + 3 step / 2, ... below b, counted (no accumulated rounding).
std::vector<double> centres(double a, double b, double step) {
  std::vector<double> out;
  for (int k = 0; a + (k + 0.5) * step < b; ++k) out.push_back(a + (k + 0.5) * step);
  return out;
}

// An octree written voxel by voxel: per column a ground surface at height h(x, y) (the voxel
// holding the surface occupied, free space above it up to 1.5 m), plus any extra voxels.
class VoxelBuilder {
 public:
  VoxelBuilder() : tree_(kRes) {
    const auto o = OctreeMapOptions{};
    tree_.setOccupancyThres(o.occupancy_threshold);
    tree_.setClampingThresMin(o.clamp_min);
    tree_.setClampingThresMax(o.clamp_max);
  }
  // Ground over [x0, x1) x [y0, y1) at height h(x, y) (NaN: no ground, nothing written).
  void ground(double x0, double y0, double x1, double y1,
              const std::function<double(double, double)>& h, double free_to = 1.5) {
    for (const double y : centres(y0, y1, kRes)) {
      for (const double x : centres(x0, x1, kRes)) {
        const double z = h(x, y);
        if (std::isnan(z)) continue;
        const double top = std::floor((z - 1e-6) / kRes) * kRes;  // bottom of the surface voxel
        set(x, y, top + kRes / 2, true);
        for (const double f : centres(top + kRes, free_to, kRes)) set(x, y, f, false);
      }
    }
  }
  void set(double x, double y, double z, bool occupied) {
    tree_.setNodeValue(
        x, y, z, occupied ? tree_.getClampingThresMaxLog() : tree_.getClampingThresMinLog(), true);
  }
  void box(double x0, double y0, double z0, double x1, double y1, double z1, bool occupied) {
    for (const double z : centres(z0, z1, kRes)) {
      for (const double y : centres(y0, y1, kRes)) {
        for (const double x : centres(x0, x1, kRes)) set(x, y, z, occupied);
      }
    }
  }
  octomap::OcTree& tree() {
    tree_.updateInnerOccupancy();
    return tree_;
  }

 private:
  octomap::OcTree tree_;
};

// Fraction of cells in a world rectangle with reason/occupancy satisfying `pred` (over the
// cells of the rectangle that are not unknown), and how many were not unknown.
struct Count {
  int known = 0;
  int hits = 0;
  [[nodiscard]] double fraction() const { return known == 0 ? -1.0 : double(hits) / known; }
};
Count count(const TraversableMap& t, double x0, double y0, double x1, double y1,
            const std::function<bool(std::int8_t, CellReason)>& pred) {
  Count c;
  const auto& g = t.grid.geometry();
  for (const double y : centres(y0, y1, kRes)) {
    for (const double x : centres(x0, x1, kRes)) {
      const auto cell = g.world_to_cell(x, y);
      if (!g.contains(cell)) continue;
      const std::int8_t v = t.grid.at(cell);
      if (v < 0) continue;
      ++c.known;
      if (pred(v, t.reason[g.index(cell)])) ++c.hits;
    }
  }
  return c;
}
[[maybe_unused]] void dump(const TraversableMap& t, double x0, double y0, double x1, double y1) {
  const auto& g = t.grid.geometry();
  for (int k = 0; y1 - (k + 0.5) * kRes > y0; ++k) {
    const double y = y1 - (k + 0.5) * kRes;
    for (const double x : centres(x0, x1, kRes)) {
      const auto c = g.world_to_cell(x, y);
      std::putchar(g.contains(c) ? "_.sOXdTnES"[static_cast<int>(t.reason[g.index(c)])] : '?');
    }
    std::putchar('\n');
  }
}
bool is_free(std::int8_t v, CellReason) {
  return v == cell::kFree;
}
bool is_blocked(std::int8_t v, CellReason) {
  return v == cell::kOccupied;
}

TraversableMap build(octomap::OcTree& tree, const TraverseOptions& o = {}) {
  auto t = build_traversable_map(tree, o);
  EXPECT_TRUE(t) << t.error();
  return t ? std::move(*t) : TraversableMap{};
}

double flat(double, double) {
  return 0.0;
}

// --- voxel-exact rules -------------------------------------------------------------------

TEST(TraverseOptions, Validation) {
  TraverseOptions o;
  EXPECT_TRUE(o.validate(kRes).empty());
  o.layer_spacing_m = 0.03;
  EXPECT_NE(o.validate(kRes).find("below the octree resolution"), std::string::npos);
  o = {};
  o.layers = 1;
  EXPECT_FALSE(o.validate(kRes).empty());
  o = {};
  o.theta_rad = 0.0;
  EXPECT_FALSE(o.validate(kRes).empty());
  o = {};
  o.max_z_m = o.min_z_m;
  EXPECT_FALSE(o.validate(kRes).empty());
}

TEST(TraversableMap, EmptyOrGroundlessOctreesAreErrors) {
  octomap::OcTree empty(kRes);
  auto e = build_traversable_map(empty);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("empty octree"), std::string::npos) << e.error();
  VoxelBuilder air;
  air.box(0, 0, 0.2, 1, 1, 1.0, false);  // free space only
  auto a = build_traversable_map(air.tree());
  ASSERT_FALSE(a);
  EXPECT_NE(a.error().find("no observed ground"), std::string::npos) << a.error();
}

TEST(TraversableMap, FlatFloorIsFreeAndUnobservedStaysUnknown) {
  VoxelBuilder b;
  b.ground(0, 0, 4, 4, flat);
  b.box(4, 0, 0.2, 6, 4, 1.0, false);  // free air seen beyond, floor never seen: unknown
  const auto t = build(b.tree());
  EXPECT_EQ(count(t, 0.2, 0.2, 3.8, 3.8, is_free).fraction(), 1.0);
  EXPECT_EQ(count(t, 4.0, 0.0, 6.0, 4.0, is_free).known, 0);
  EXPECT_NEAR(t.stats.base_height_m, 0.0, 1e-9);
  EXPECT_NEAR(t.ground.height_at(2.0, 2.0), -0.025, 1e-6);  // centre of the floor's voxel
}

// A planar ramp from the floor to a 0.6 m platform, 3 m wide, rising along +x at `deg`.
VoxelBuilder ramp(double deg, double height = 0.6) {
  VoxelBuilder b;
  const double len = height / std::tan(deg * kDeg);
  b.ground(0, 0, 4 + len + 3, 3,
           [=](double x, double) { return std::clamp((x - 4.0) / len, 0.0, 1.0) * height; });
  return b;
}

// Eqs. (1)-(2) on both sides of theta, and theta is a parameter.
TEST(TraversableMap, SlopeBelowThetaIsTraversableAtOrAboveIsNot) {
  for (const double deg : {4.0, 8.0, 9.0, 11.0, 12.0, 15.0}) {
    auto b = ramp(deg);
    const double len = 0.6 / std::tan(deg * kDeg);
    const auto t = build(b.tree());
    // The ramp's interior, away from its sides, foot and top by 0.3 m.
    const Count c = count(t, 4.3, 0.3, 4 + len - 0.3, 2.7, deg < 10 ? is_free : is_blocked);
    ASSERT_GT(c.known, 100) << deg;
    EXPECT_GE(c.fraction(), 0.97) << deg << "°";
    // The ground grid reports the slope the stacks measured.
    EXPECT_NEAR(static_cast<double>(t.ground.slope_at(4 + len / 2, 1.5)) / kDeg, deg, 1.0) << deg;
    EXPECT_EQ(count(t, 0.5, 0.3, 3.5, 2.7, is_free).fraction(), 1.0) << deg;  // the floor
  }
  // Raise theta above 12°: the 12° ramp becomes traversable, the 15° one stays steep.
  TraverseOptions o;
  o.theta_rad = 13.0 * kDeg;
  auto b12 = ramp(12.0);
  const double l12 = 0.6 / std::tan(12.0 * kDeg);
  EXPECT_GE(count(build(b12.tree(), o), 4.3, 0.3, 4 + l12 - 0.3, 2.7, is_free).fraction(), 0.97);
  auto b15 = ramp(15.0);
  const double l15 = 0.6 / std::tan(15.0 * kDeg);
  EXPECT_GE(count(build(b15.tree(), o), 4.3, 0.3, 4 + l15 - 0.3, 2.7, is_blocked).fraction(), 0.97);
}

TEST(TraversableMap, SlopeSideEdgesAreOccupiedDownToTheFoot) {
  // A 1.2 m wide 1:12 ramp on a floor, to a platform: its long sides are edges all along,
  // including the first layer's run where the ramp is within one voxel of the floor.
  VoxelBuilder b;
  const double len = 0.36 / std::tan(4.76 * kDeg);
  b.ground(0, 0, 4 + len + 3, 4, [=](double x, double y) {
    if (x >= 4 + len) return 0.36;                 // the platform
    if (x < 4 || y < 1.4 || y >= 2.6) return 0.0;  // floor
    return (x - 4.0) / len * 0.36;                 // the ramp
  });
  const auto t = build(b.tree());
  const auto edge = [](std::int8_t v, CellReason) { return v == cell::kOccupied; };
  // Side bands (0.10 m) from the foot (x = 4) to near the platform.
  EXPECT_GE(count(t, 4.0, 1.4, 4 + len - 0.2, 1.5, edge).fraction(), 0.95);
  EXPECT_GE(count(t, 4.0, 2.5, 4 + len - 0.2, 2.6, edge).fraction(), 0.95);
  // The interior is free.
  EXPECT_GE(count(t, 4.0, 1.6, 4 + len, 2.4, is_free).fraction(), 0.97);
}

TEST(TraversableMap, ASlopesSideBesideAFloorContourIsNoStaircase) {
  // The ramp above beside a floor that crosses a voxel boundary (z = 0 is the top of row -1;
  // east of x = 5.05 a 0.15 m strip along the ramp's south side is at 0.03 m, in row 0, as a
  // floor tilted by a few centimetres reads). The ramp climbs from row 1 to row 2 at x = 5.2:
  // west of there its side drops two rows to the floor, east of it it rises two rows from the
  // strip. A drop-top and a rise-foot within a step of each other's height and closer than the
  // footprint's diameter, but side by side along the ramp's side, both falling away from the
  // ramp, not one behind the other as on stairs: the old rule made 223 of the ramp's cells
  // treads and stair tops (the café tilted by 0.2 degrees, TraverseRobustness).
  VoxelBuilder b;
  const double len = 0.36 / std::tan(4.76 * kDeg);
  b.ground(0, 0, 4 + len + 3, 4, [=](double x, double y) {
    if (x >= 4 + len) return 0.36;
    if (x < 4 || y < 1.4 || y >= 2.6) return x >= 5.05 && y >= 1.25 && y < 1.4 ? 0.03 : 0.0;
    return (x - 4.0) / len * 0.36;
  });
  const auto t = build(b.tree());
  const auto stairs = [](std::int8_t, CellReason r) {
    return r == CellReason::kStairs || r == CellReason::kStairTop;
  };
  EXPECT_EQ(count(t, 4.0, 1.0, 4 + len, 3.0, stairs).hits, 0);
  EXPECT_GE(count(t, 4.0, 1.6, 4 + len, 2.4, is_free).fraction(), 0.97);
}

TEST(TraversableMap, DropOffEdgeIsUntraversableOnItsUpperSide) {
  // A 0.3 m platform with no ramp: a drop all round.
  VoxelBuilder b;
  b.ground(0, 0, 6, 6,
           [](double x, double y) { return (x >= 2 && x < 4 && y >= 2 && y < 4) ? 0.3 : 0.0; });
  const auto t = build(b.tree());
  const auto step = [](std::int8_t v, CellReason r) {
    return v == cell::kOccupied && r == CellReason::kStep;
  };
  // The platform's band along its west edge (2.0 .. 2.1) is a drop-off; beyond 0.15 m, free.
  EXPECT_EQ(count(t, 2.0, 2.2, 2.1, 3.8, step).fraction(), 1.0);
  EXPECT_EQ(count(t, 2.15, 2.2, 3.85, 3.8, is_free).fraction(), 1.0);
  // The floor at its foot stays free (from below the drop is a face, blocked by the band).
  EXPECT_EQ(count(t, 1.0, 2.2, 1.95, 3.8, is_free).fraction(), 1.0);
  // A step of one voxel is within max_step (default: one voxel): no drop.
  VoxelBuilder low;
  low.ground(0, 0, 6, 6, [](double x, double) { return x >= 3 ? 0.05 : 0.0; });
  EXPECT_EQ(count(build(low.tree()), 0.5, 0.5, 5.5, 5.5, is_free).fraction(), 1.0);
}

// Stairs of 0.10-0.18 m rise and 0.30 m run: three risers (at x = 3.0, 3.3 and 3.6), the
// third tread flush with the landing, as the simulator's stairs are built.
TEST(TraversableMap, StairsAreUntraversableWithTheirTopLanding) {
  for (const double rise : {0.10, 0.14, 0.18}) {
    VoxelBuilder b;
    b.ground(0, 0, 8, 4, [=](double x, double) {
      if (x < 3.0) return 0.0;
      if (x >= 3.9) return 3 * rise;  // landing
      return (std::floor((x - 3.0) / 0.3) + 1) * rise;
    });
    const auto t = build(b.tree());
    // The treads between risers (3.0 .. 3.6), and the landing's stair_top_band_m (0.35 m) from
    // the top riser.
    EXPECT_EQ(count(t, 3.0, 0.3, 3.6, 3.7, is_blocked).fraction(), 1.0) << rise;
    EXPECT_EQ(count(t, 3.6, 0.3, 3.95, 3.7, is_blocked).fraction(), 1.0) << rise;
    EXPECT_EQ(count(t, 3.0, 0.3, 3.6, 3.7,
                    [](std::int8_t, CellReason r) { return r == CellReason::kStairs; })
                  .fraction(),
              1.0)
        << rise;
    // The landing beyond the stair-top band, and the floor in front, are free.
    EXPECT_EQ(count(t, 4.1, 0.3, 7.5, 3.7, is_free).fraction(), 1.0) << rise;
    EXPECT_EQ(count(t, 0.5, 0.3, 2.95, 3.7, is_free).fraction(), 1.0) << rise;
  }
}

TEST(TraversableMap, ObstaclesBelowRobotHeightAreOccupiedHigherOnesAreNot) {
  VoxelBuilder b;
  b.ground(0, 0, 6, 4, flat, 1.5);
  b.box(1.0, 1.0, 0.70, 2.0, 2.0, 0.75, true);  // a table top at 0.70-0.75 m
  b.box(3.0, 1.0, 1.20, 4.0, 2.0, 1.25, true);  // a shelf at 1.20 m
  auto& tree = b.tree();
  const auto t = build(tree);
  EXPECT_EQ(count(t, 1.0, 1.0, 2.0, 2.0, is_blocked).fraction(), 1.0);
  EXPECT_EQ(count(t, 3.0, 1.0, 4.0, 2.0, is_free).fraction(), 1.0);
  TraverseOptions tall;
  tall.robot_height_m = 1.3;
  EXPECT_EQ(count(build(tree, tall), 3.0, 1.0, 4.0, 2.0, is_blocked).fraction(), 1.0);
}

TEST(TraversableMap, SmallCliffBoundedPatchesAreNarrow) {
  VoxelBuilder b;
  b.ground(0, 0, 4, 4, [](double x, double y) {
    return (x >= 1.5 && x < 1.8 && y >= 1.5 && y < 1.8) ? 0.3 : 0.0;  // a 0.3 m box top
  });
  const auto t = build(b.tree());
  EXPECT_EQ(count(t, 1.5, 1.5, 1.8, 1.8, is_blocked).fraction(), 1.0);
}

TEST(TraversableMap, LayersAreCutBottomToTopAtTheSpacing) {
  auto b = ramp(8.0);
  auto& tree = b.tree();
  TraverseOptions o;
  auto t = build(tree, o);
  // 0.6 m of ground at 0.05 m: 12 levels above the floor, so more than N = 4 layers.
  ASSERT_GE(t.layers.size(), 12u);
  for (std::size_t i = 0; i < t.layers.size(); ++i) {
    EXPECT_NEAR(t.layers[i].z_min_m, 0.05 * static_cast<double>(i), 1e-9);
    EXPECT_NEAR(t.layers[i].z_max_m - t.layers[i].z_min_m, 0.05, 1e-9);
  }
  // Layer 0 (0.00-0.05 m) is free over the floor and occupied where the ramp crosses it.
  const auto& l0 = t.layers[0].grid;
  EXPECT_EQ(l0.at(l0.geometry().world_to_cell(1.0, 1.5)), cell::kFree);
  o.layer_spacing_m = 0.12;  // rounded to 0.10
  t = build(tree, o);
  EXPECT_NEAR(t.stats.layer_spacing_m, 0.10, 1e-9);
  ASSERT_GE(t.layers.size(), 6u);
  EXPECT_NEAR(t.layers[1].z_min_m, 0.10, 1e-9);
  // The 8° ramp stays traversable with coarser layers and with N = 2 (the paper's per-pair α).
  const double len = 0.6 / std::tan(8.0 * kDeg);
  EXPECT_GE(count(t, 4.3, 0.3, 4 + len - 0.3, 2.7, is_free).fraction(), 0.95);
}

TEST(TraversableMap, HeightMapMethodIsSelectable) {
  TraverseOptions o;
  o.method = TraverseMethod::kHeightMap;
  for (const double deg : {4.0, 15.0}) {
    auto b = ramp(deg);
    const double len = 0.6 / std::tan(deg * kDeg);
    const auto t = build(b.tree(), o);
    EXPECT_EQ(t.method, TraverseMethod::kHeightMap);
    EXPECT_TRUE(t.layers.size() >= 4u);
    EXPECT_GE(count(t, 4.4, 0.3, 4 + len - 0.4, 2.7, deg < 10 ? is_free : is_blocked).fraction(),
              0.9)
        << deg;
  }
}

TEST(MapOutputs, WritesTheMapDirectory) {
  auto b = ramp(8.0);
  const auto t = build(b.tree());
  const fs::path dir = fs::temp_directory_path() / "incline_traverse_outputs_test";
  fs::remove_all(dir);
  ASSERT_TRUE(write_map_dir(t, dir.string()));
  auto back = load_map((dir / "traversable.yaml").string());
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->geometry(), t.grid.geometry());
  EXPECT_EQ(back->data(), t.grid.data());
  for (std::size_t i = 0; i < t.layers.size(); ++i) {
    auto l = load_map((dir / ("layer_" + std::to_string(i) + ".yaml")).string());
    ASSERT_TRUE(l) << l.error();
    EXPECT_EQ(l->data(), t.layers[i].grid.data());
  }
  EXPECT_GT(fs::file_size(dir / "map.png"), 1000u);
  fs::remove_all(dir);
}

// --- rendered synthetic worlds, scored against their truth -----------------------------

struct Mapped {
  OctreeMap map;
  TraversableMap t;
  TraverseScore score;
};

Mapped map_world(const sim::World& w, const std::vector<Eigen::Vector2d>& route,
                 const TraverseOptions& o = {}) {
  const testing::SimRenderer renderer(w);
  Mapped m;
  for (const auto& f : renderer.render_tour(testing::tour(route, 0.15, 0.35), 1)) {
    EXPECT_EQ(m.map.insert(f.points, f.sensor_in_map).status, InsertStatus::kOk);
  }
  auto t = build_traversable_map(m.map.tree(), o);
  EXPECT_TRUE(t) << t.error();
  if (t) m.t = std::move(*t);
  m.score = score_traversable_map(m.t.grid, w, o.theta_rad);
  const auto f = [](const ClassScore& c) { return c.fraction(); };
  std::printf(
      "%s: observed %.3f stairs %.3f ramp %.3f (%u) edges %.3f (%u) steep %.3f (%u) "
      "floor %.3f (%u) obstacles %.3f (%u)\n",
      w.name.c_str(), m.score.observed, f(m.score.stairs_untraversable),
      f(m.score.ramp_traversable), m.score.ramp_traversable.observed,
      f(m.score.ramp_edges_occupied), m.score.ramp_edges_occupied.observed,
      f(m.score.steep_untraversable), m.score.steep_untraversable.observed, f(m.score.floor_free),
      m.score.floor_free.observed, f(m.score.obstacles_occupied),
      m.score.obstacles_occupied.observed);
  return m;
}

// The café's targets (traverse_cafe_test) are floor_free >= 0.98; in these halls, mapped from
// routes 1 m from the walls, the floor along the walls and at the foot of platforms is seen
// only at grazing angles and measures 0.939-0.985 (see docs/benchmarks.md, issue 5): held here
// at 0.93, a regression bound, not the café target.
constexpr double kHallFloorFree = 0.93;

Mapped ramp_scene(double deg) {
  sim::World w = testing::hall(12.0, 6.0);
  w.name = "ramp " + std::to_string(static_cast<int>(deg)) + " deg";
  const double h = 0.30;
  const double len = h / std::tan(deg * kDeg);
  w.primitives.push_back(testing::prim("platform", sim::Box{{8.0, 0.1, 0}, {11.9, 5.9, h}, 0}));
  w.primitives.push_back(
      testing::prim("ramp", sim::Ramp{{8.0 - len, 3.0}, {8.0, 3.0}, 1.2, 0.0, h}));
  // Along both sides of the ramp, then at its foot looking up it (and up it when climbable).
  std::vector<Eigen::Vector2d> route = {
      {1.0, 1.0}, {8.0 - len - 1.2, 1.0}, {8.0 - len - 1.2, 5.0}, {1.0, 5.0},
      {1.0, 3.0}, {8.0 - len - 0.6, 3.0}};
  if (deg < 10) route.push_back({10.0, 3.0});
  return map_world(w, route);
}

TEST(TraverseScenes, RampsOfFourTwelveAndFifteenDegrees) {
  for (const double deg : {4.0, 12.0, 15.0}) {
    const auto m = ramp_scene(deg);
    if (deg < 10) {
      EXPECT_GE(m.score.ramp_traversable.fraction(), 0.95) << deg << "°";
      EXPECT_GT(m.score.ramp_traversable.observed, 50u);
      EXPECT_EQ(m.score.steep_untraversable.observed, 0u);
    } else {
      EXPECT_GE(m.score.steep_untraversable.fraction(), 0.95) << deg << "°";
      EXPECT_GT(m.score.steep_untraversable.observed, 50u);
      EXPECT_EQ(m.score.ramp_traversable.observed, 0u);
    }
    EXPECT_GE(m.score.ramp_edges_occupied.fraction(), 0.9) << deg << "°";
    EXPECT_GE(m.score.floor_free.fraction(), kHallFloorFree) << deg << "°";
  }
}

// The 8° ramp (below theta = 10° by 2°): its low sides, where the side drop grows from one step
// to two, once read as stairs and steep, and the side band was then measured from inside them
// (ramp_traversable 0.915); measured 1.000, edges 0.988, floor 0.976.
TEST(TraverseScenes, RampOfEightDegreesIsTraversable) {
  const auto m = ramp_scene(8.0);
  EXPECT_GE(m.score.ramp_traversable.fraction(), 0.95);
  EXPECT_GE(m.score.ramp_edges_occupied.fraction(), 0.9);
  EXPECT_GE(m.score.floor_free.fraction(), kHallFloorFree);
}

TEST(TraverseScenes, StairsOfTenToEighteenCentimetres) {
  for (const double rise : {0.10, 0.14, 0.18}) {
    sim::World w = testing::hall(10.0, 6.0);
    w.name = "stairs rise " + std::to_string(static_cast<int>(std::lround(rise * 100))) + " cm";
    w.primitives.push_back(
        testing::prim("landing", sim::Box{{6.0, 0.1, 0}, {9.9, 5.9, 3 * rise}, 0}));
    w.primitives.push_back(
        testing::prim("stairs", sim::Stairs{{5.1, 3.0}, {6.0, 3.0}, 1.2, 3, 0.0, 3 * rise}));
    const auto m =
        map_world(w, {{1.0, 1.0}, {4.0, 1.0}, {4.0, 5.0}, {1.0, 5.0}, {1.0, 3.0}, {4.3, 3.0}});
    EXPECT_EQ(m.score.stairs_untraversable.fraction(), 1.0) << rise;
    EXPECT_GT(m.score.stairs_untraversable.observed, 100u) << rise;
    EXPECT_GE(m.score.floor_free.fraction(), kHallFloorFree) << rise;
  }
}

sim::World tables_world() {
  sim::World w = testing::hall(10.0, 8.0);
  w.name = "tables and a raised area";
  w.primitives.push_back(testing::prim("t1", sim::Table{{4.0, 2.5}, 0.8, 0.8, 0.75, 0.04, 0.03}));
  w.primitives.push_back(testing::prim("t2", sim::Table{{4.0, 5.5}, 1.2, 0.7, 0.72, 0.03, 0.025}));
  w.primitives.push_back(testing::prim("shelf", sim::Box{{7.0, 0.1, 0}, {9.9, 3.0, 0.30}, 0}));
  return w;
}
const std::vector<Eigen::Vector2d> kTablesRoute = {{1.0, 1.0}, {6.0, 1.0}, {6.0, 7.0},
                                                   {1.0, 7.0}, {1.0, 4.0}, {6.0, 4.0}};

TEST(TraverseScenes, TablesAndDropOffs) {
  const auto m = map_world(tables_world(), kTablesRoute);
  // t1, the café's table (top 0.71-0.75 m, within one voxel row), seen from below by the
  // camera at 0.55 m: its footprint is untraversable.
  const auto t1 = count(m.t, 3.65, 2.15, 4.35, 2.85, is_blocked);
  EXPECT_GT(t1.known, 150);
  EXPECT_GE(t1.fraction(), 0.95);
  EXPECT_GE(m.score.floor_free.fraction(), 0.98);
  // The raised area's edge facing the robot (x = 7.0) is a drop-off on its upper side.
  const auto drop = count(m.t, 7.0, 0.5, 7.1, 2.5, is_blocked);
  EXPECT_GT(drop.known, 20);
  EXPECT_EQ(drop.fraction(), 1.0);
}

// t2's top (0.69-0.72 m) straddles the voxel rows at 0.70 m; the rays that rise to its underside
// at a few degrees run in the row below it and clear much of its south half, and the columns
// between its sparse hits are observed only near the floor: the overhang closing treats them as
// under the top (obstacles_occupied 0.865 when it required the columns' observation to end
// within a row of the top; measured 0.962).
TEST(TraverseScenes, TableTopAcrossAVoxelBoundaryIsOccupied) {
  const auto m = map_world(tables_world(), kTablesRoute);
  EXPECT_GE(m.score.obstacles_occupied.fraction(), 0.95);
  EXPECT_GT(m.score.obstacles_occupied.observed, 300u);
}

}  // namespace
}  // namespace incline::maps
