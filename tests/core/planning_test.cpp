// Unit tests of core/planning: the supercover walk, the footprint configuration space (both
// sides of the clearance threshold), components and overlay, the nearest-neighbour index, the
// planners' statuses and Algorithm 1's extension, the smoother, the reference searches and
// the MovingAI reader.

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <fstream>
#include <initializer_list>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "core/planning/crossing_bound.h"
#include "core/planning/footprint_map.h"
#include "core/planning/global_planner.h"
#include "core/planning/grid_line.h"
#include "core/planning/grid_search.h"
#include "core/planning/length_bound.h"
#include "core/planning/movingai_map.h"
#include "core/planning/nearest_index.h"
#include "core/planning/path_smoother.h"
#include "core/planning/random.h"

#include "tests/core/planning_support.h"

namespace incline::core::planning {
namespace {

using core::Point2D;

maps::OccupancyGrid free_grid(int w, int h, double res = 0.05) {
  return maps::OccupancyGrid(maps::GridGeometry{w, h, res, {}}, maps::cell::kFree);
}

FootprintMap make_map(const maps::OccupancyGrid& g, double radius_m) {
  FootprintMap m(FootprintMapOptions{.footprint_radius_m = radius_m});
  EXPECT_EQ(m.set_map(g), MapStatus::kOk);
  return m;
}

// The café's traversable map (footprint 0.32 m) and the named MovingAI maps (point robot), for
// the bound tests. A map that does not load has an empty grid, and `err` says why.
struct MapCase {
  std::string name;
  maps::OccupancyGrid grid;
  double radius_m = 0.0;
};
std::vector<MapCase> cafe_and_movingai(std::initializer_list<const char*> names, std::string& err) {
  std::vector<MapCase> out;
  out.push_back({"cafe", testing::cafe_traversable(&err), 0.32});
  for (const char* name : names) {
    auto g = load_movingai_map(testing::movingai_path(name), 0.05);
    if (!g) err += std::string(" ") + name + ": " + g.error();
    out.push_back({name, g ? std::move(*g) : maps::OccupancyGrid{}, 0.0});
  }
  return out;
}

// Whether the closed segment a-b meets the closed unit square of cell (cx, cy) (Liang-Barsky).
bool touches(const GridPoint& a, const GridPoint& b, int cx, int cy) {
  double t0 = 0.0;
  double t1 = 1.0;
  const double d[2] = {b.u - a.u, b.v - a.v};
  const double p0[2] = {a.u, a.v};
  const double lo[2] = {static_cast<double>(cx), static_cast<double>(cy)};
  for (int k = 0; k < 2; ++k) {
    const double hi = lo[k] + 1.0;
    if (d[k] == 0.0) {
      if (p0[k] < lo[k] || p0[k] > hi) return false;
      continue;
    }
    double ta = (lo[k] - p0[k]) / d[k];
    double tb = (hi - p0[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  return true;
}

// ---- supercover ----------------------------------------------------------------------------

TEST(Supercover, VisitsExactlyTheCellsTheSegmentTouches) {
  Random rng(7);
  int checked = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const GridPoint a{rng.uniform() * 20.0, rng.uniform() * 20.0};
    const GridPoint b{rng.uniform() * 20.0, rng.uniform() * 20.0};
    std::set<std::pair<int, int>> seen;
    double last_t = -1.0;
    bool monotone = true;
    traverse_supercover(a, b, [&](int cx, int cy, double t) {
      seen.insert({cx, cy});
      monotone = monotone && t >= last_t - 1e-12;
      last_t = t;
      return true;
    });
    EXPECT_TRUE(monotone);
    std::set<std::pair<int, int>> expected;
    for (int cy = -1; cy <= 21; ++cy) {
      for (int cx = -1; cx <= 21; ++cx) {
        if (touches(a, b, cx, cy)) expected.insert({cx, cy});
      }
    }
    // Random segments never pass within 1e-9 of a corner, so the sets agree exactly.
    EXPECT_EQ(seen, expected) << "a=(" << a.u << "," << a.v << ") b=(" << b.u << "," << b.v << ")";
    ++checked;
  }
  EXPECT_EQ(checked, 2000);
}

TEST(Supercover, CornerCrossingVisitsBothSideCells) {
  std::vector<std::pair<int, int>> cells;
  traverse_supercover(GridPoint{0.5, 0.5}, GridPoint{2.5, 2.5}, [&](int x, int y, double) {
    cells.emplace_back(x, y);
    return true;
  });
  const std::vector<std::pair<int, int>> expected = {{0, 0}, {1, 0}, {0, 1}, {1, 1},
                                                     {2, 1}, {1, 2}, {2, 2}};
  EXPECT_EQ(cells, expected);
}

TEST(Supercover, AxisAlignedAndSingleCell) {
  std::vector<std::pair<int, int>> cells;
  traverse_supercover(GridPoint{0.5, 3.5}, GridPoint{4.2, 3.5}, [&](int x, int y, double) {
    cells.emplace_back(x, y);
    return true;
  });
  EXPECT_EQ(cells.size(), 5u);
  cells.clear();
  traverse_supercover(GridPoint{2.2, 2.3}, GridPoint{2.7, 2.9}, [&](int x, int y, double) {
    cells.emplace_back(x, y);
    return true;
  });
  ASSERT_EQ(cells.size(), 1u);
  EXPECT_EQ(cells[0], std::make_pair(2, 2));
}

// ---- footprint configuration space -----------------------------------------------------------

TEST(FootprintMap, ClearanceThresholdBothSides) {
  auto g = free_grid(60, 60);
  g.set(20, 20, maps::cell::kOccupied);
  {
    // r = 0.30 m = 6 cells: a cell exactly 6 cells away blocks, 7 cells away is free.
    const auto m = make_map(g, 0.30);
    EXPECT_FALSE(m.cell_free(26, 20));
    EXPECT_TRUE(m.cell_free(27, 20));
    EXPECT_FALSE(m.cell_free(20, 14));
    EXPECT_TRUE(m.cell_free(20, 13));
    EXPECT_FALSE(m.cell_free(24, 24));  // sqrt(32) = 5.66 cells
    EXPECT_TRUE(m.cell_free(25, 24));   // sqrt(41) = 6.40 cells
  }
  {
    // The radius exactly at sqrt(41) cells blocks (25, 24); a hair less frees it.
    const double r41 = std::sqrt(41.0) * 0.05;
    EXPECT_FALSE(make_map(g, r41).cell_free(25, 24));
    EXPECT_TRUE(make_map(g, r41 - 1e-4).cell_free(25, 24));
  }
  {
    // The robot's default radius 0.32 m = 6.4 cells: sqrt(40) = 6.32 blocks, sqrt(41) frees.
    const auto m = make_map(g, 0.32);
    EXPECT_FALSE(m.cell_free(26, 22));  // sqrt(36 + 4) = 6.32
    EXPECT_TRUE(m.cell_free(25, 24));
    EXPECT_EQ(m.classify({26 * 0.05 + 0.025, 22 * 0.05 + 0.025}), PointValidity::kTooClose);
    EXPECT_EQ(m.classify({20 * 0.05 + 0.025, 20 * 0.05 + 0.025}), PointValidity::kOccupied);
    EXPECT_EQ(m.classify({40 * 0.05, 40 * 0.05}), PointValidity::kFree);
  }
}

TEST(FootprintMap, UnknownAndOffMapCountAsBlocked) {
  auto g = free_grid(40, 40);
  g.set(10, 10, maps::cell::kUnknown);
  const auto m0 = make_map(g, 0.0);
  EXPECT_FALSE(m0.cell_free(10, 10));
  EXPECT_TRUE(m0.cell_free(11, 10));
  EXPECT_TRUE(m0.cell_free(0, 0));  // radius 0: border cells are usable
  EXPECT_EQ(m0.classify({10 * 0.05 + 0.01, 10 * 0.05 + 0.01}), PointValidity::kUnknown);
  EXPECT_EQ(m0.classify({-0.01, 0.5}), PointValidity::kOutsideMap);
  EXPECT_EQ(m0.classify({2.0, 0.5}), PointValidity::kOutsideMap);

  // 0.1 m = 2 cells: unknown blocks its disk; the map border blocks like an unknown ring.
  const auto m2 = make_map(g, 0.10);
  EXPECT_FALSE(m2.cell_free(12, 10));
  EXPECT_TRUE(m2.cell_free(13, 10));
  EXPECT_FALSE(m2.cell_free(1, 20));  // 2 cells from the outside ring
  EXPECT_TRUE(m2.cell_free(2, 20));
  EXPECT_FALSE(m2.cell_free(38, 20));
  EXPECT_TRUE(m2.cell_free(37, 20));
}

TEST(FootprintMap, RejectsBadInput) {
  FootprintMap empty;
  EXPECT_EQ(empty.set_map(maps::OccupancyGrid{}), MapStatus::kEmptyMap);
  FootprintMap bad_radius(FootprintMapOptions{.footprint_radius_m = -0.1});
  EXPECT_EQ(bad_radius.set_map(free_grid(4, 4)), MapStatus::kBadRadius);
  auto g = free_grid(4, 4);
  maps::DistanceField other(maps::GridGeometry{5, 4, 0.05, {}});
  FootprintMap m;
  EXPECT_EQ(m.set_map(g, other), MapStatus::kGeometryMismatch);
  // A field that lets unknown through (AMCL's choice) is refused; the planning one is taken.
  g.set(1, 1, maps::cell::kUnknown);
  maps::DistanceField amcl(g.geometry());
  ASSERT_TRUE(amcl.compute(g, {.unknown_is_obstacle = false}));
  EXPECT_EQ(m.set_map(g, amcl), MapStatus::kFieldNotBlocking);
  maps::DistanceField planning(g.geometry());
  ASSERT_TRUE(planning.compute(g, {.unknown_is_obstacle = true}));
  EXPECT_EQ(m.set_map(g, planning), MapStatus::kOk);
  auto bad_res = maps::OccupancyGrid(maps::GridGeometry{4, 4, 0.0, {}}, maps::cell::kFree);
  EXPECT_EQ(m.set_map(bad_res), MapStatus::kBadResolution);
}

TEST(FootprintMap, SegmentCheckCatchesACornerClipThatSamplingMisses) {
  auto g = free_grid(20, 20, 1.0);
  g.set(10, 10, maps::cell::kOccupied);
  const auto m = make_map(g, 0.0);
  // u + v = 20.05: clips the lower-left corner (10, 10) of cell (10, 10) over 0.07 cell.
  const GridPoint a{8.0, 12.05};
  const GridPoint b{11.05, 9.0};
  EXPECT_FALSE(m.segment_free(a, b));
  bool sampled_hit = false;
  for (int k = 0; k <= 10; ++k) {  // every 0.43 cell, as a sampling checker might
    const double t = k / 10.0;
    sampled_hit = sampled_hit || !m.point_free({a.u + t * (b.u - a.u), a.v + t * (b.v - a.v)});
  }
  EXPECT_FALSE(sampled_hit) << "the sampling checker should have missed this clip";
  // 0.05 cell short of the corner is free; exactly through the corner counts as touching.
  EXPECT_TRUE(m.segment_free({8.0, 11.95}, {11.95, 8.0}));
  EXPECT_FALSE(m.segment_free({9.5, 10.5}, {10.5, 9.5}));  // corner (10, 10) exactly
  EXPECT_TRUE(m.segment_free({9.5, 9.5}, {9.5, 15.5}));    // beside the cell
  EXPECT_FALSE(m.segment_free({9.5, 9.5}, {12.5, 12.5}));  // through it
}

TEST(FootprintMap, FirstBlockedGivesTheEntryOfTheObstacle) {
  auto g = free_grid(20, 5, 1.0);
  for (int y = 0; y < 5; ++y) g.set(12, y, maps::cell::kOccupied);
  const auto m = make_map(g, 0.0);
  const GridPoint a{2.5, 2.5};
  const GridPoint b{17.5, 2.5};
  const double t = m.first_blocked(a, b);
  EXPECT_NEAR(t, (12.0 - 2.5) / 15.0, 1e-12);
  const GridPoint before{a.u + (t - 1e-6) * 15.0, 2.5};
  EXPECT_TRUE(m.segment_free(a, before));
  EXPECT_GT(m.first_blocked(a, {11.9, 2.5}), 1.0);
}

TEST(FootprintMap, DistanceFieldJumpsGiveTheExactWalksAnswer) {
  // The segment walk jumps through open space using the distance field; it must return
  // exactly what the plain cell-by-cell supercover walk returns, with and without an overlay.
  std::string err;
  const auto grid = testing::cafe_traversable(&err);
  ASSERT_GT(grid.width(), 0) << err;
  for (const double radius : {0.0, 0.32}) {
    FootprintMap fast(FootprintMapOptions{.footprint_radius_m = radius, .max_skip_cells = 16});
    FootprintMap exact(FootprintMapOptions{.footprint_radius_m = radius, .max_skip_cells = 0});
    ASSERT_EQ(fast.set_map(grid), MapStatus::kOk);
    ASSERT_EQ(exact.set_map(grid), MapStatus::kOk);
    std::vector<Point2D> pts;
    for (double x = 6.0; x <= 7.0; x += 0.05) pts.push_back({x, 6.0});  // a bar
    pts.push_back({3.3, 7.7});                                          // a lone point
    for (int pass = 0; pass < 2; ++pass) {
      Random rng(5 + static_cast<std::uint64_t>(pass));
      int blocked = 0;
      for (int i = 0; i < 20000; ++i) {
        const GridPoint a{rng.uniform() * grid.width(), rng.uniform() * grid.height()};
        const GridPoint b{rng.uniform() * grid.width(), rng.uniform() * grid.height()};
        const double tf = fast.first_blocked(a, b);
        const double te = exact.first_blocked(a, b);
        if (te > 1.0) {
          ASSERT_GT(tf, 1.0) << i;
        } else {
          ++blocked;
          ASSERT_NEAR(tf, te, 1e-9) << i;
        }
      }
      EXPECT_GT(blocked, 1000);
      fast.set_overlay(pts);
      exact.set_overlay(pts);
    }
  }
}

// Two rooms joined by a door of `door_cells` in a wall at x = 30.
maps::OccupancyGrid two_rooms(int door_cells) {
  auto g = free_grid(61, 41);
  for (int y = 0; y < 41; ++y) {
    if (y >= 20 - door_cells / 2 && y < 20 - door_cells / 2 + door_cells) continue;
    g.set(30, y, maps::cell::kOccupied);
  }
  return g;
}

TEST(FootprintMap, ComponentsFollowTheDoorWidthThreshold) {
  // r = 0.2 m = 4 cells: a door cell needs 4+ cells of clearance both ways along the wall; the
  // door of 9 cells leaves exactly one free cell (4 each side), 7 cells leaves none.
  const auto wide = make_map(two_rooms(9), 0.20);
  EXPECT_EQ(wide.component(10, 20), wide.component(50, 20));
  EXPECT_EQ(wide.component_count(), 1);
  const auto narrow = make_map(two_rooms(8), 0.20);
  EXPECT_NE(narrow.component(10, 20), narrow.component(50, 20));
  EXPECT_EQ(narrow.component_count(), 2);
  EXPECT_EQ(narrow.component(30, 20), 0);
  std::size_t sum = 0;
  for (int c = 1; c <= narrow.component_count(); ++c) sum += narrow.component_cells(c).size();
  EXPECT_EQ(sum, narrow.free_cell_count());
}

TEST(FootprintMap, NarrowPassageCellsFollowTheRunLengthThreshold) {
  // Point robot, a wall at column 30 with a door: a door cell's free run along the wall is
  // the door's width, bounded by wall cells at both ends. Threshold 3 cells: a 3-cell door
  // is a narrow passage (its 3 cells exactly), a 4-cell door is not.
  const auto three = make_map(two_rooms(3), 0.0);
  const auto cells = three.narrow_cells();
  ASSERT_EQ(cells.size(), 3u);
  for (const auto c : cells) {
    EXPECT_EQ(c % 61, 30);
    EXPECT_GE(c / 61, 19);
    EXPECT_LE(c / 61, 21);
  }
  EXPECT_TRUE(make_map(two_rooms(4), 0.0).narrow_cells().empty());
  // The threshold is the option: 4 flags the 4-cell door, 0 turns the cells off.
  FootprintMap four(FootprintMapOptions{.footprint_radius_m = 0.0, .narrow_passage_cells = 4});
  ASSERT_EQ(four.set_map(two_rooms(4)), MapStatus::kOk);
  EXPECT_EQ(four.narrow_cells().size(), 4u);
  FootprintMap off(FootprintMapOptions{.footprint_radius_m = 0.0, .narrow_passage_cells = 0});
  ASSERT_EQ(off.set_map(two_rooms(3)), MapStatus::kOk);
  EXPECT_TRUE(off.narrow_cells().empty());
  // A gap that is narrow only diagonally (two blocks touching at a corner) is not flagged:
  // diagonal runs would flag every cell near a room's corner.
  auto diag = free_grid(20, 20);
  diag.set(9, 9, maps::cell::kOccupied);
  diag.set(11, 11, maps::cell::kOccupied);
  EXPECT_TRUE(make_map(diag, 0.0).narrow_cells().empty());
}

TEST(FootprintMap, ComponentLabelsMatchAFloodFillReference) {
  // Labels are numbered by their first cell in row-major order; a plain BFS numbering the same
  // way must agree cell for cell, on maps from nearly empty to nearly full.
  Random rng(21);
  for (const double density : {0.05, 0.3, 0.45, 0.6, 0.9}) {
    auto g = free_grid(53, 37, 1.0);
    for (int y = 0; y < 37; ++y) {
      for (int x = 0; x < 53; ++x) {
        if (rng.uniform() < density) g.set(x, y, maps::cell::kOccupied);
      }
    }
    const auto m = make_map(g, 0.0);
    std::vector<int> ref(53 * 37, 0);
    int next = 0;
    for (int start = 0; start < 53 * 37; ++start) {
      if (!m.cell_free(start % 53, start / 53) || ref[static_cast<std::size_t>(start)] != 0)
        continue;
      ++next;
      std::vector<int> stack = {start};
      ref[static_cast<std::size_t>(start)] = next;
      while (!stack.empty()) {
        const int c = stack.back();
        stack.pop_back();
        const int cx = c % 53;
        const int cy = c / 53;
        const int nb[4][2] = {{cx - 1, cy}, {cx + 1, cy}, {cx, cy - 1}, {cx, cy + 1}};
        for (const auto& q : nb) {
          const int i = q[1] * 53 + q[0];
          if (m.cell_free(q[0], q[1]) && ref[static_cast<std::size_t>(i)] == 0) {
            ref[static_cast<std::size_t>(i)] = next;
            stack.push_back(i);
          }
        }
      }
    }
    ASSERT_EQ(m.component_count(), next) << density;
    std::size_t cells = 0;
    for (int c = 1; c <= next; ++c) {
      for (const auto i : m.component_cells(c)) {
        ASSERT_EQ(ref[static_cast<std::size_t>(i)], c);
        ++cells;
      }
    }
    for (int i = 0; i < 53 * 37; ++i) {
      ASSERT_EQ(m.component(i % 53, i / 53), ref[static_cast<std::size_t>(i)])
          << density << " " << i;
    }
    EXPECT_EQ(cells, m.free_cell_count());
  }
}

TEST(FootprintMap, OverlayMatchesTheStaticMapWithTheSameObstacles) {
  auto g = free_grid(80, 60);
  g.set(5, 5, maps::cell::kOccupied);
  const std::vector<Point2D> pts = {{1.0, 1.0}, {2.02, 1.51}, {3.9, 2.9}, {-1.0, 1.0}};
  auto with = g;
  for (const auto& p : pts) {
    const auto c = g.geometry().world_to_cell(p.x_m, p.y_m);
    if (g.geometry().contains(c)) with.set(c, maps::cell::kOccupied);
  }
  auto overlay = make_map(g, 0.32);
  EXPECT_EQ(overlay.set_overlay(pts), 3);  // the off-map point is ignored
  const auto reference = make_map(with, 0.32);
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 80; ++x) {
      ASSERT_EQ(overlay.cell_free(x, y), reference.cell_free(x, y)) << x << "," << y;
    }
  }
  overlay.clear_overlay();
  EXPECT_TRUE(overlay.cell_free(20, 20));
}

// ---- nearest neighbour ------------------------------------------------------------------------

TEST(NearestIndex, AgreesWithBruteForce) {
  for (const int linear_below : {0, 48}) {
    NearestIndex idx(NearestIndexOptions{.capacity = 3000,
                                         .width = 200.0,
                                         .height = 120.0,
                                         .bucket_size = 10.0,
                                         .linear_scan_below = linear_below});
    Random rng(3);
    std::vector<GridPoint> pts;
    for (int round = 0; round < 3; ++round) {
      idx.clear();
      pts.clear();
      for (int i = 0; i < 1000; ++i) {
        // Integer coordinates make exact ties common: the lowest id must win.
        const GridPoint p{static_cast<double>(rng.below(200)), static_cast<double>(rng.below(120))};
        pts.push_back(p);
        ASSERT_EQ(idx.insert(p), i);
        for (int q = 0; q < 3; ++q) {
          const GridPoint x{rng.uniform() * 230.0 - 15.0, rng.uniform() * 150.0 - 15.0};
          int best = -1;
          double bd = 1e300;
          for (int k = 0; k <= i; ++k) {
            const auto& pk = pts[static_cast<std::size_t>(k)];
            const double d = (pk.u - x.u) * (pk.u - x.u) + (pk.v - x.v) * (pk.v - x.v);
            if (d < bd) {
              bd = d;
              best = k;
            }
          }
          ASSERT_EQ(idx.nearest(x), best) << "round " << round << " i " << i;
        }
      }
    }
  }
}

TEST(NearestIndex, CapacityAndEmpty) {
  NearestIndex idx(NearestIndexOptions{.capacity = 2, .width = 10, .height = 10, .bucket_size = 2});
  EXPECT_EQ(idx.nearest({1, 1}), -1);
  EXPECT_EQ(idx.insert({1, 1}), 0);
  EXPECT_EQ(idx.insert({5, 5}), 1);
  EXPECT_EQ(idx.insert({9, 9}), -1);
  EXPECT_EQ(idx.nearest({8, 8}), 1);
  idx.clear();
  EXPECT_EQ(idx.size(), 0);
  EXPECT_EQ(idx.nearest({8, 8}), -1);
}

// ---- planner statuses -------------------------------------------------------------------------

struct PlannerFixture : ::testing::Test {
  // A 6 m x 4 m room (0.05 m cells) with a wall at x = 3 m, open between y = 2.6 and 3.4 m.
  PlannerFixture() : grid(free_grid(120, 80)), map(FootprintMapOptions{.footprint_radius_m = 0.2}) {
    for (int y = 0; y < 80; ++y) {
      if (y >= 52 && y < 68) continue;
      grid.set(60, y, maps::cell::kOccupied);
    }
    EXPECT_EQ(map.set_map(grid), MapStatus::kOk);
  }
  maps::OccupancyGrid grid;
  FootprintMap map;
};

TEST_F(PlannerFixture, InvalidStartAndGoalCarryTheReason) {
  GlobalPlanner p(PlannerOptions{}, grid.geometry());
  const auto term = Termination::iterations(1000);
  EXPECT_EQ(p.solve(map, {-1.0, 1.0}, {5.0, 1.0}, 1, term), PlanStatus::kInvalidStart);
  EXPECT_EQ(p.stats().start_validity, PointValidity::kOutsideMap);
  EXPECT_EQ(p.solve(map, {3.01, 1.0}, {5.0, 1.0}, 1, term), PlanStatus::kInvalidStart);
  EXPECT_EQ(p.stats().start_validity, PointValidity::kOccupied);
  EXPECT_EQ(p.solve(map, {2.9, 1.0}, {5.0, 1.0}, 1, term), PlanStatus::kInvalidStart);
  EXPECT_EQ(p.stats().start_validity, PointValidity::kTooClose);
  EXPECT_EQ(p.solve(map, {1.0, 1.0}, {5.0, 9.0}, 1, term), PlanStatus::kInvalidGoal);
  EXPECT_EQ(p.stats().goal_validity, PointValidity::kOutsideMap);
  EXPECT_EQ(p.solve(map, {1.0, 1.0}, {3.1, 1.0}, 1, term), PlanStatus::kInvalidGoal);
  EXPECT_EQ(p.stats().goal_validity, PointValidity::kTooClose);
  EXPECT_TRUE(p.path().empty());
}

TEST_F(PlannerFixture, UnknownCellIsAnInvalidGoal) {
  grid.set(100, 20, maps::cell::kUnknown);
  ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
  GlobalPlanner p(PlannerOptions{}, grid.geometry());
  EXPECT_EQ(p.solve(map, {1.0, 1.0}, {100 * 0.05 + 0.02, 20 * 0.05 + 0.02}, 1,
                    Termination::iterations(1000)),
            PlanStatus::kInvalidGoal);
  EXPECT_EQ(p.stats().goal_validity, PointValidity::kUnknown);
}

TEST_F(PlannerFixture, DirectConnectionFirst) {
  GlobalPlanner p(PlannerOptions{}, grid.geometry());
  ASSERT_EQ(p.solve(map, {0.5, 0.5}, {2.5, 3.5}, 1, Termination::iterations(10)), PlanStatus::kOk);
  EXPECT_TRUE(p.stats().direct);
  EXPECT_EQ(p.stats().iterations, 0);
  ASSERT_EQ(p.path().size(), 2u);
  EXPECT_NEAR(p.stats().smoothed_length_m, std::hypot(2.0, 3.0), 1e-9);
}

TEST_F(PlannerFixture, UnreachableIsAnsweredAtOnce) {
  // Close the door with a wall of overlay points: no search, no iterations.
  std::vector<Point2D> door;
  for (double y = 2.55; y < 3.45; y += 0.05) door.push_back({3.02, y});
  for (const auto kind : {PlannerKind::kVssRrt, PlannerKind::kRrt, PlannerKind::kRrtConnect}) {
    GlobalPlanner p(PlannerOptions{.kind = kind}, grid.geometry());
    EXPECT_EQ(p.replan(map, {1.0, 1.0}, {5.0, 1.0}, door, 1, Termination::iterations(1'000'000)),
              PlanStatus::kUnreachable);
    EXPECT_EQ(p.stats().iterations, 0);
    EXPECT_EQ(p.stats().segment_checks, 0);
    // The same query with the door open again is solved.
    EXPECT_EQ(p.replan(map, {1.0, 1.0}, {5.0, 1.0}, {}, 1, Termination::iterations(100000)),
              PlanStatus::kOk);
  }
}

TEST_F(PlannerFixture, TimeoutIterationLimitNodeLimitAndCancel) {
  GlobalPlanner p(PlannerOptions{}, grid.geometry());
  EXPECT_EQ(p.solve(map, {1.0, 0.5}, {5.0, 0.5}, 1, Termination::iterations(0)),
            PlanStatus::kTimeout);
  const Termination tiny_time{1'000'000'000, std::chrono::nanoseconds(1), nullptr};
  EXPECT_EQ(p.solve(map, {1.0, 0.5}, {5.0, 0.5}, 1, tiny_time), PlanStatus::kTimeout);
  std::atomic<bool> cancel{true};
  const Termination cancelled{1'000'000, std::chrono::nanoseconds::zero(), &cancel};
  EXPECT_EQ(p.solve(map, {1.0, 0.5}, {5.0, 0.5}, 1, cancelled), PlanStatus::kCancelled);
  GlobalPlanner small(
      PlannerOptions{.kind = PlannerKind::kRrt, .step_m = 0.05, .max_nodes_per_tree = 8},
      grid.geometry());
  EXPECT_EQ(small.solve(map, {1.0, 0.5}, {5.0, 0.5}, 1, Termination::iterations(100000)),
            PlanStatus::kNodeLimit);
  // A planner sized for another map refuses it.
  GlobalPlanner other(PlannerOptions{}, maps::GridGeometry{10, 10, 0.05, {}});
  EXPECT_EQ(other.solve(map, {1.0, 0.5}, {5.0, 0.5}, 1, Termination::iterations(10)),
            PlanStatus::kNoMap);
}

TEST_F(PlannerFixture, VssFirstExtensionsStopJustBeforeTheWall) {
  // Algorithm 1: the direct segment hits the wall; each tree's first child is the last free
  // point of l_init seen from its end, just before the wall's footprint (here a hair before
  // it: 0.005 m; the default backs off 0.1 m, tested below).
  PlannerOptions o;
  o.obstacle_backoff_m = 0.005;
  GlobalPlanner p(o, grid.geometry());
  const Point2D s{1.0, 1.0};
  const Point2D g{5.0, 1.0};
  ASSERT_EQ(p.solve(map, s, g, 1, Termination::iterations(100000)), PlanStatus::kOk);
  const auto t0 = p.tree_points(0);
  const auto t1 = p.tree_points(1);
  ASSERT_GE(t0.size(), 2u);
  ASSERT_GE(t1.size(), 2u);
  // Blocked for the footprint: cells 56..64 (the wall at 60 plus 4 cells of radius).
  // The walk enters cell 56 at u = 56 (from the start) and cell 64 at u = 65 (from the goal);
  // x_new backs off 0.005 m = 0.1 cell.
  EXPECT_NEAR(t0[1].v, 20.0, 1e-9);
  EXPECT_NEAR(t0[1].u, 55.9, 1e-6);
  EXPECT_NEAR(t1[1].v, 20.0, 1e-9);
  EXPECT_NEAR(t1[1].u, 65.1, 1e-6);
  EXPECT_EQ(p.tree_parents(0)[1], 0);
  // The default: 0.1 m = 2 cells before the entry points.
  GlobalPlanner d(PlannerOptions{}, grid.geometry());
  ASSERT_EQ(d.solve(map, s, g, 1, Termination::iterations(100000)), PlanStatus::kOk);
  EXPECT_NEAR(d.tree_points(0)[1].u, 54.0, 1e-6);
  EXPECT_NEAR(d.tree_points(1)[1].u, 67.0, 1e-6);
}

TEST_F(PlannerFixture, VssDropsAnExtensionShorterThanBackoffPlusMinimum) {
  // From 3.1 cells before the wall's footprint, a 2-cell backoff leaves 1.1 cells (>= the
  // 1-cell minimum: a node); from 2.9 cells it leaves 0.9 (dropped: no node).
  for (const double gap : {3.1, 2.9}) {
    GlobalPlanner p(PlannerOptions{}, grid.geometry());
    const Point2D s{(56.0 - gap) * 0.05, 1.0};
    (void)p.solve(map, s, {5.0, 1.0}, 1, Termination::iterations(0));
    const auto t0 = p.tree_points(0);
    if (gap > 3.0) {
      ASSERT_GE(t0.size(), 2u);
      EXPECT_NEAR(t0[1].u, 54.0, 1e-6);
    } else {
      EXPECT_EQ(t0.size(), 1u);
    }
  }
}

TEST_F(PlannerFixture, VssExtensionsConnectStraightToTheSampleOrStopAtTheObstacle) {
  GlobalPlanner p(PlannerOptions{}, grid.geometry());
  ASSERT_EQ(p.solve(map, {1.0, 1.0}, {5.0, 1.0}, 4, Termination::iterations(100000)),
            PlanStatus::kOk);
  for (int t = 0; t < 2; ++t) {
    const auto pts = p.tree_points(t);
    const auto par = p.tree_parents(t);
    for (std::size_t i = 1; i < pts.size(); ++i) {
      const GridPoint& a = pts[static_cast<std::size_t>(par[i])];
      EXPECT_TRUE(map.segment_free(a, pts[i])) << "tree " << t << " node " << i;
    }
  }
}

TEST_F(PlannerFixture, FixedStepExtensionsNeverExceedSigma) {
  for (const auto kind : {PlannerKind::kRrt, PlannerKind::kRrtConnect}) {
    GlobalPlanner p(PlannerOptions{.kind = kind, .step_m = 0.4}, grid.geometry());
    ASSERT_EQ(p.solve(map, {1.0, 1.0}, {5.0, 1.0}, 2, Termination::iterations(100000)),
              PlanStatus::kOk);
    for (int t = 0; t < 2; ++t) {
      const auto pts = p.tree_points(t);
      const auto par = p.tree_parents(t);
      for (std::size_t i = 1; i < pts.size(); ++i) {
        EXPECT_LE(distance(pts[static_cast<std::size_t>(par[i])], pts[i]), 8.0 + 1e-9);
      }
    }
  }
}

TEST_F(PlannerFixture, SameSeedSamePathDifferentSeedDifferentTrees) {
  for (const auto kind : {PlannerKind::kVssRrt, PlannerKind::kRrt, PlannerKind::kRrtConnect}) {
    GlobalPlanner a(PlannerOptions{.kind = kind}, grid.geometry());
    GlobalPlanner b(PlannerOptions{.kind = kind}, grid.geometry());
    ASSERT_EQ(a.solve(map, {1.0, 1.0}, {5.0, 1.5}, 42, Termination::iterations(100000)),
              PlanStatus::kOk);
    ASSERT_EQ(b.solve(map, {1.0, 1.0}, {5.0, 1.5}, 42, Termination::iterations(100000)),
              PlanStatus::kOk);
    EXPECT_EQ(a.stats().iterations, b.stats().iterations);
    ASSERT_EQ(a.raw_path().size(), b.raw_path().size());
    for (std::size_t i = 0; i < a.raw_path().size(); ++i)
      EXPECT_EQ(a.raw_path()[i], b.raw_path()[i]);
    ASSERT_EQ(a.path().size(), b.path().size());
    for (std::size_t i = 0; i < a.path().size(); ++i) EXPECT_EQ(a.path()[i], b.path()[i]);
    // Another seed grows other trees.
    ASSERT_EQ(b.solve(map, {1.0, 1.0}, {5.0, 1.5}, 43, Termination::iterations(100000)),
              PlanStatus::kOk);
    const bool same =
        a.tree_points(0).size() == b.tree_points(0).size() &&
        std::equal(a.tree_points(0).begin(), a.tree_points(0).end(), b.tree_points(0).begin());
    EXPECT_FALSE(same) << to_string(kind);
  }
}

// ---- narrow passages and replanning ----------------------------------------------------------

// Far-apart queries on a MovingAI map (as the bench draws them), or none without the data.
std::vector<std::pair<GridPoint, GridPoint>> movingai_queries(const FootprintMap& map, int count) {
  std::vector<std::pair<GridPoint, GridPoint>> out;
  const auto cells = map.component_cells(1);
  const int w = map.geometry().width;
  Random rng(2017);
  for (int tries = 0; static_cast<int>(out.size()) < count && tries < 100000; ++tries) {
    const auto a = cells[rng.below(static_cast<std::uint32_t>(cells.size()))];
    const auto b = cells[rng.below(static_cast<std::uint32_t>(cells.size()))];
    const GridPoint ga{(a % w) + 0.5, (a / w) + 0.5};
    const GridPoint gb{(b % w) + 0.5, (b / w) + 0.5};
    if (distance(ga, gb) < 25.0 || map.segment_free(ga, gb)) continue;
    out.emplace_back(ga, gb);
  }
  return out;
}

struct RoomRun {
  std::int64_t iterations = 0;
  std::int64_t extensions = 0;
  std::int64_t blocked = 0;
  std::int64_t retried = 0;
  int ok = 0;
  int runs = 0;
};

RoomRun run_room(const FootprintMap& map, const PlannerOptions& o) {
  RoomRun r;
  GlobalPlanner p(o, map.geometry());
  for (const auto& [a, b] : movingai_queries(map, 4)) {
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
      ++r.runs;
      if (p.solve(map, map.to_world(a), map.to_world(b), seed, Termination::iterations(400000)) !=
          PlanStatus::kOk) {
        continue;
      }
      ++r.ok;
      r.iterations += p.stats().iterations;
      r.extensions += p.stats().extensions;
      r.blocked += p.stats().extensions_blocked;
      r.retried += p.stats().extensions_retried;
      // Every tree edge is a free straight segment, whichever node it grew from.
      for (int t = 0; t < 2; ++t) {
        const auto pts = p.tree_points(t);
        const auto par = p.tree_parents(t);
        for (std::size_t i = 1; i < pts.size(); ++i) {
          EXPECT_TRUE(map.segment_free(pts[static_cast<std::size_t>(par[i])], pts[i]));
        }
      }
    }
  }
  return r;
}

TEST(Planner, RoomMapDoorsNeedFarFewerIterationsWithRetryAndNarrowSamples) {
  // room-64-64-8: 64 rooms of 7x7 cells joined by one-cell doors. With the literal rule ~90 %
  // of extensions are dropped at once (x_near sits against the wall between it and x_rand).
  const auto path = testing::movingai_path("room-64-64-8.map");
  if (!std::ifstream(path)) GTEST_SKIP() << "no shared data at " << path;
  const auto grid = load_movingai_map(path, 0.05);
  ASSERT_TRUE(grid.ok()) << grid.error();
  const auto map = make_map(*grid, 0.0);
  ASSERT_GT(map.narrow_cells().size(), 50u);  // the doors

  PlannerOptions literal;
  literal.extend_candidates = 1;
  literal.narrow_sample_fraction = 0.0;
  const RoomRun lit = run_room(map, literal);
  const RoomRun def = run_room(map, PlannerOptions{});
  ASSERT_EQ(lit.runs, 20);
  EXPECT_EQ(lit.ok, lit.runs);
  EXPECT_EQ(def.ok, def.runs);
  // The literal rule never retries and drops most extensions; the defaults retry.
  EXPECT_EQ(lit.retried, 0);
  EXPECT_GT(lit.blocked * 10, lit.extensions * 8);
  EXPECT_GT(def.retried, 0);
  EXPECT_LT(def.blocked * lit.extensions, lit.blocked * def.extensions);
  // And need well under half the iterations (bench: median 2,500 against 9,100).
  EXPECT_LT(def.iterations * 2, lit.iterations)
      << "defaults " << def.iterations << ", literal " << lit.iterations;
}

TEST_F(PlannerFixture, NarrowSamplesOnlyWhereTheMapHasThemAndOnlyForVss) {
  // The fixture's door is 16 cells wide (8 for the footprint): no narrow-passage cells, so
  // the fraction changes nothing. On a 3-cell door it changes VSS-RRT's trees, never the
  // fixed-step baselines'.
  ASSERT_TRUE(map.narrow_cells().empty());
  const auto same_trees = [](const FootprintMap& m, PlannerKind kind, const Point2D& s,
                             const Point2D& g) {
    PlannerOptions a{.kind = kind};
    a.narrow_sample_fraction = 0.0;
    PlannerOptions b{.kind = kind};
    b.narrow_sample_fraction = 0.5;
    GlobalPlanner pa(a, m.geometry());
    GlobalPlanner pb(b, m.geometry());
    EXPECT_EQ(pa.solve(m, s, g, 9, Termination::iterations(100000)), PlanStatus::kOk);
    EXPECT_EQ(pb.solve(m, s, g, 9, Termination::iterations(100000)), PlanStatus::kOk);
    return std::equal(pa.tree_points(0).begin(), pa.tree_points(0).end(), pb.tree_points(0).begin(),
                      pb.tree_points(0).end());
  };
  EXPECT_TRUE(same_trees(map, PlannerKind::kVssRrt, {1.0, 1.0}, {5.0, 1.0}));
  const auto door = make_map(two_rooms(3), 0.0);
  ASSERT_EQ(door.narrow_cells().size(), 3u);
  const Point2D s{0.3, 0.2};
  const Point2D g{2.7, 0.3};
  EXPECT_FALSE(same_trees(door, PlannerKind::kVssRrt, s, g));
  EXPECT_TRUE(same_trees(door, PlannerKind::kRrt, s, g));
  EXPECT_TRUE(same_trees(door, PlannerKind::kRrtConnect, s, g));
}

TEST_F(PlannerFixture, ReplanToTheSameGoalReusesTheFreePartsOfTheLastPath) {
  const Point2D s{1.0, 1.0};
  const Point2D g{5.0, 1.0};
  const auto term = Termination::iterations(100000);
  const auto along = [](std::span<const Point2D> path, double f) {  // on the first segment
    return Point2D{path[0].x_m + f * (path[1].x_m - path[0].x_m),
                   path[0].y_m + f * (path[1].y_m - path[0].y_m)};
  };
  // An obstacle off the path: the old path is still free from the robot on, no search.
  const std::vector<Point2D> far_box = {{1.0, 3.6}, {1.05, 3.6}, {1.0, 3.65}};
  for (const bool reuse : {true, false}) {
    PlannerOptions o;
    o.replan_reuse_path = reuse;
    o.replan_seed_after_iterations = 0;  // the chains seed the trees before the first iteration
    GlobalPlanner p(o, grid.geometry());
    ASSERT_EQ(p.solve(map, s, g, 1, term), PlanStatus::kOk);
    ASSERT_GE(p.path().size(), 3u);  // through the door
    const double old_len = p.stats().smoothed_length_m;
    const Point2D robot = along(p.path(), 0.5);
    ASSERT_EQ(p.replan(map, robot, g, far_box, 2, term), PlanStatus::kOk);
    if (reuse) {
      EXPECT_GT(p.stats().reused_nodes, 0);
      EXPECT_EQ(p.stats().iterations, 0);
      EXPECT_LT(p.stats().smoothed_length_m, old_len);  // the rest of the old path
    } else {
      EXPECT_EQ(p.stats().reused_nodes, 0);
      EXPECT_GT(p.stats().iterations, 0);
    }
  }
  // A box on the old path after the door: the search starts from the free parts of the old
  // path and the new path avoids the box.
  PlannerOptions at_once;
  at_once.replan_seed_after_iterations = 0;
  GlobalPlanner p(at_once, grid.geometry());
  ASSERT_EQ(p.solve(map, s, g, 1, term), PlanStatus::kOk);
  const std::vector<Point2D> old(p.path().begin(), p.path().end());
  const Point2D mid{0.5 * (old[old.size() - 2].x_m + old.back().x_m),
                    0.5 * (old[old.size() - 2].y_m + old.back().y_m)};
  std::vector<Point2D> box;
  for (double dx = -0.15; dx <= 0.15 + 1e-9; dx += 0.05) {
    for (double dy = -0.15; dy <= 0.15 + 1e-9; dy += 0.05)
      box.push_back({mid.x_m + dx, mid.y_m + dy});
  }
  const Point2D robot = along(p.path(), 0.5);
  ASSERT_EQ(p.replan(map, robot, g, box, 3, term), PlanStatus::kOk);
  EXPECT_GT(p.stats().reused_nodes, 0);
  const auto path = p.path();
  for (std::size_t i = 1; i < path.size(); ++i) {
    EXPECT_TRUE(map.segment_free(map.to_grid(path[i - 1]), map.to_grid(path[i]))) << i;
  }
  // Another goal: nothing to reuse.
  ASSERT_EQ(p.replan(map, robot, {5.0, 3.5}, box, 4, term), PlanStatus::kOk);
  EXPECT_EQ(p.stats().reused_nodes, 0);
  map.clear_overlay();
}

TEST(Planner, CafeReplanAddsTheOldPathAfterTheScratchIterationsAndIsBounded) {
  // issue 9: the robot on its way to the platform, the person blocking its path on the ground
  // floor. From scratch, a replan has to find the ramp again (a long corridor, a small share
  // of the samples) and took up to 1164 iterations (6.7 ms) in task5. With the default
  // replan_seed_after_iterations the search runs from scratch that long (so a replan that
  // joins by then is the same as before: same trees, same path), then the old path's free
  // chains join the trees.
  std::string err;
  const auto grid = testing::cafe_traversable(&err);
  ASSERT_GT(grid.width(), 0) << err;
  FootprintMap map(FootprintMapOptions{.footprint_radius_m = 0.38});  // the robot's + margin
  ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
  const Point2D s{2.5, 0.8};
  const Point2D g{9.8, 8.6};  // task2/task5's goal on the platform
  const auto term = Termination::iterations(1'000'000);
  PlannerOptions scratch_o;
  scratch_o.replan_reuse_path = false;
  // A replan to the same goal never refines (latency first); the from-scratch reference must
  // not either, or its iterations and path would include refinement rounds.
  scratch_o.refine_rounds = 0;
  const PlannerOptions deferred_o;  // the defaults
  const std::int64_t n = deferred_o.replan_seed_after_iterations;
  ASSERT_GT(n, 0);
  GlobalPlanner scratch(scratch_o, map.geometry());
  GlobalPlanner deferred(deferred_o, map.geometry());
  std::int64_t scratch_max = 0;
  int below = 0;
  int above = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    // The first path (no overlay), identical in both planners.
    map.clear_overlay();
    ASSERT_EQ(scratch.solve(map, s, g, 100 + seed, term), PlanStatus::kOk);
    ASSERT_EQ(deferred.solve(map, s, g, 100 + seed, term), PlanStatus::kOk);
    const std::vector<Point2D> old(deferred.path().begin(), deferred.path().end());
    // A 0.4 m box on the old path 4 m from the start, the robot 1.2 m before it.
    double along = 0.0;
    Point2D box_c = old.back();
    Point2D robot = old.front();
    for (std::size_t i = 1; i < old.size(); ++i) {
      const double len = std::hypot(old[i].x_m - old[i - 1].x_m, old[i].y_m - old[i - 1].y_m);
      const auto at = [&](double d) {
        const double f = std::clamp((d - along) / len, 0.0, 1.0);
        return Point2D{old[i - 1].x_m + f * (old[i].x_m - old[i - 1].x_m),
                       old[i - 1].y_m + f * (old[i].y_m - old[i - 1].y_m)};
      };
      if (along <= 2.8 && 2.8 < along + len) robot = at(2.8);
      if (along <= 4.0 && 4.0 < along + len) {
        box_c = at(4.0);
        break;
      }
      along += len;
    }
    std::vector<Point2D> box;
    for (double dx = -0.2; dx <= 0.2 + 1e-9; dx += 0.05) {
      for (double dy = -0.2; dy <= 0.2 + 1e-9; dy += 0.05)
        box.push_back({box_c.x_m + dx, box_c.y_m + dy});
    }
    ASSERT_EQ(scratch.replan(map, robot, g, box, seed, term), PlanStatus::kOk) << seed;
    ASSERT_EQ(deferred.replan(map, robot, g, box, seed, term), PlanStatus::kOk) << seed;
    const auto& st = deferred.stats();
    scratch_max = std::max(scratch_max, scratch.stats().iterations);
    EXPECT_LE(st.iterations, n) << seed;
    if (scratch.stats().iterations <= n) {
      // Joined from scratch within n: nothing added, the same path as before the change.
      ++below;
      EXPECT_EQ(st.seeded_after_iterations, -1) << seed;
      EXPECT_EQ(st.reused_nodes, 0) << seed;
      EXPECT_EQ(st.iterations, scratch.stats().iterations) << seed;
      ASSERT_EQ(deferred.path().size(), scratch.path().size()) << seed;
      for (std::size_t i = 0; i < deferred.path().size(); ++i) {
        EXPECT_EQ(deferred.path()[i].x_m, scratch.path()[i].x_m) << seed;
        EXPECT_EQ(deferred.path()[i].y_m, scratch.path()[i].y_m) << seed;
      }
    } else {
      // Not joined by n: the old path's chains were added after exactly n iterations.
      ++above;
      EXPECT_EQ(st.seeded_after_iterations, n) << seed;
      EXPECT_GT(st.reused_nodes, 0) << seed;
    }
    // Either way every path cell is free for the footprint, around the box.
    const auto path = deferred.path();
    for (std::size_t i = 1; i < path.size(); ++i) {
      EXPECT_TRUE(map.segment_free(map.to_grid(path[i - 1]), map.to_grid(path[i]))) << seed;
    }
  }
  map.clear_overlay();
  // Both sides of the threshold occur, and from scratch the slowest replan is far beyond it.
  EXPECT_GT(below, 0);
  EXPECT_GT(above, 0);
  EXPECT_GT(scratch_max, 2 * n) << "from scratch, slowest replan " << scratch_max;
}

TEST(Planner, ReplanWithoutAnOldPathToTheGoalSearchesFromScratchUnbounded) {
  // replan() to another goal than the last path's: nothing to add, so the search is not cut
  // at replan_seed_after_iterations (and an unreachable goal is still answered at once).
  std::string err;
  const auto grid = testing::cafe_traversable(&err);
  ASSERT_GT(grid.width(), 0) << err;
  FootprintMap map(FootprintMapOptions{.footprint_radius_m = 0.38});
  ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
  PlannerOptions o;
  o.replan_seed_after_iterations = 1;
  GlobalPlanner p(o, map.geometry());
  const auto term = Termination::iterations(1'000'000);
  std::int64_t most = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    ASSERT_EQ(p.replan(map, {2.5, 0.8}, {9.8, 8.6}, {}, seed, term), PlanStatus::kOk);
    EXPECT_EQ(p.stats().seeded_after_iterations, -1);
    EXPECT_EQ(p.stats().reused_nodes, 0);
    most = std::max(most, p.stats().iterations);
    ASSERT_EQ(p.replan(map, {2.5, 0.8}, {9.0, 1.0}, {}, seed, term), PlanStatus::kOk);  // new goal
  }
  EXPECT_GT(most, 1);
  // A box closing the ramp: the platform is unreachable, answered without searching.
  std::vector<Point2D> wall;
  for (double x = 0.0; x <= 14.0; x += 0.05) wall.push_back({x, 7.0});
  EXPECT_EQ(p.replan(map, {2.5, 0.8}, {9.8, 8.6}, wall, 1, term), PlanStatus::kUnreachable);
  EXPECT_EQ(p.stats().iterations, 0);
}

TEST(Planner, RefinementNeverLengthensAndFixesADetour) {
  // North of the glass pane to just south of table 1: the first path often wraps table 2 (a
  // detour RRT keeps, smoothing cannot change the side of an obstacle a path passes).
  std::string err;
  const auto grid = testing::cafe_traversable(&err);
  ASSERT_GT(grid.width(), 0) << err;
  FootprintMap map(FootprintMapOptions{.footprint_radius_m = 0.32});
  ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
  const Point2D s{0.8, 8.5};
  const Point2D g{3.0, 2.2};
  const double optimum = grid_search(map, s, g, GridSearchKind::kThetaStar).length_m;
  PlannerOptions first_options;
  first_options.refine_rounds = 0;
  GlobalPlanner first(first_options, grid.geometry());
  PlannerOptions refine_options;
  refine_options.refine_rounds = 4;
  refine_options.refine_target_ratio = 0.0;  // every round, whatever the bound
  GlobalPlanner refined(refine_options, grid.geometry());
  testing::PathValidator validator(grid, 0.32);
  int detours_first = 0;
  int detours_refined = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    ASSERT_EQ(first.solve(map, s, g, seed, Termination::iterations(20000)), PlanStatus::kOk);
    ASSERT_EQ(refined.solve(map, s, g, seed, Termination::iterations(20000)), PlanStatus::kOk);
    // The refined planner's first round is the first planner's search: never longer.
    EXPECT_EQ(refined.stats().iterations_first, first.stats().iterations);
    EXPECT_LE(refined.stats().smoothed_length_m, first.stats().smoothed_length_m + 1e-9);
    EXPECT_GE(refined.stats().refine_rounds, 1);
    EXPECT_EQ(validator.check(map, refined.path(), s, g), "");
    detours_first += first.stats().smoothed_length_m > 1.10 * optimum;
    detours_refined += refined.stats().smoothed_length_m > 1.10 * optimum;
  }
  EXPECT_GT(detours_first, 0) << "the query no longer shows the detour this test is about";
  EXPECT_LT(detours_refined, detours_first);
}

TEST(LengthBound, NeverAboveTheOptimumAndTightenedCloseToIt) {
  // Random pairs of the café (footprint 0.32 m) and of the room and random MovingAI maps (point
  // robot): the landmark bound and the tightened one never exceed Theta*'s length (itself at
  // or above the optimum), and the tightened one, searched to the end, comes within the
  // 16-move grid's stretch and the end points' offsets of it.
  std::string err;
  const auto cases = cafe_and_movingai({"room-64-64-8.map", "random-64-64-10.map"}, err);
  for (const auto& c : cases) ASSERT_GT(c.grid.width(), 0) << c.name << ":" << err;
  for (const auto& c : cases) {
    const FootprintMap map = make_map(c.grid, c.radius_m);
    LengthBound bound(LengthBoundOptions{.max_expansions = 1 << 30}, c.grid.geometry());
    EXPECT_FALSE(bound.matches(map));
    ASSERT_TRUE(bound.build(map));
    EXPECT_TRUE(bound.matches(map));
    EXPECT_EQ(bound.landmark_count(), LengthBoundOptions{}.landmarks);
    const auto comp = testing::largest_component_cells(map);
    Random rng(7);
    const int w = c.grid.width();
    int tight = 0;
    for (int i = 0; i < 40; ++i) {
      const auto [a, b] = testing::random_pair_in(comp, w, rng);
      const auto ref =
          grid_search(map, map.to_world(a), map.to_world(b), GridSearchKind::kThetaStar);
      ASSERT_TRUE(ref.found);
      const double theta = ref.length_m / map.resolution_m();
      const double lb = bound.lower_bound(a, b);
      EXPECT_GE(lb, distance(a, b) - 1e-9);
      EXPECT_LE(lb, theta + 1e-6) << i << " on " << c.grid.width() << "x" << c.grid.height();
      const double full = bound.tighten(a, b, 1e30);  // to the goal cell
      EXPECT_GE(full, lb);
      EXPECT_LE(full, theta + 1e-6) << i;
      tight += full >= 0.95 * theta - 2.0;
    }
    EXPECT_EQ(tight, 40);
  }
}

TEST(LengthBound, FollowsTheStaticMapNotTheOverlay) {
  auto grid = free_grid(40, 20);
  FootprintMap map = make_map(grid, 0.0);
  LengthBound bound(LengthBoundOptions{}, grid.geometry());
  ASSERT_TRUE(bound.build(map));
  const std::uint64_t rev = map.revision();
  // An overlay only lengthens paths: the bound stays valid and still matches.
  const std::vector<Point2D> wall{{1.0, 0.1}, {1.0, 0.3}, {1.0, 0.5}};
  map.set_overlay(wall);
  EXPECT_EQ(map.revision(), rev);
  EXPECT_TRUE(bound.matches(map));
  // A new static map does not match any more, even in the same object.
  for (int y = 0; y < 18; ++y) grid.set(20, y, maps::cell::kOccupied);
  ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
  EXPECT_NE(map.revision(), rev);
  EXPECT_FALSE(bound.matches(map));
  // Rebuilt: the wall from y = 0 to 18 makes the way from (10, 1) to (30, 1) go round its end.
  ASSERT_TRUE(bound.build(map));
  const GridPoint a{10.5, 1.5};
  const GridPoint b{30.5, 1.5};
  EXPECT_GT(bound.lower_bound(a, b), 1.5 * distance(a, b));
  const double theta =
      grid_search(map, map.to_world(a), map.to_world(b), GridSearchKind::kThetaStar).length_m /
      map.resolution_m();
  EXPECT_LE(bound.lower_bound(a, b), theta);
}

TEST(Planner, DefaultRefinementKeepsTheCafeDetourQueryWithinTenPercent) {
  // The query of RefinementNeverLengthensAndFixesADetour, with the defaults: the first paths
  // that wrap table 2 are refined until the bound vouches for them, the others are not.
  std::string err;
  const auto grid = testing::cafe_traversable(&err);
  ASSERT_GT(grid.width(), 0) << err;
  FootprintMap map(FootprintMapOptions{.footprint_radius_m = 0.32});
  ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
  const Point2D s{0.8, 8.5};
  const Point2D g{3.0, 2.2};
  const double optimum = grid_search(map, s, g, GridSearchKind::kThetaStar).length_m;
  PlannerOptions first_options;
  first_options.refine_rounds = 0;  // the planner before bound-tested refinement
  GlobalPlanner first(first_options, grid.geometry());
  GlobalPlanner planner(PlannerOptions{}, grid.geometry());
  ASSERT_TRUE(planner.prepare(map));
  testing::PathValidator validator(grid, 0.32);
  int detours_first = 0;
  int refined = 0;
  const Termination term = Termination::iterations(20000);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    ASSERT_EQ(first.solve(map, s, g, seed, term), PlanStatus::kOk);
    ASSERT_EQ(planner.solve(map, s, g, seed, term), PlanStatus::kOk);
    const double len = planner.stats().smoothed_length_m;
    detours_first += first.stats().smoothed_length_m > 1.10 * optimum;
    refined += planner.stats().refine_rounds > 0;
    EXPECT_LE(len, 1.10 * optimum) << "seed " << seed;
    EXPECT_LE(planner.stats().lower_bound_m, optimum + 1e-9);
    EXPECT_EQ(validator.check(map, planner.path(), s, g), "");
    // Refinement stopped because the bound vouches for the path, or after every round.
    if (planner.stats().refine_rounds < PlannerOptions{}.refine_rounds) {
      EXPECT_LE(len, PlannerOptions{}.refine_target_ratio * planner.stats().lower_bound_m + 1e-9);
    }
  }
  EXPECT_GT(detours_first, 0) << "the query no longer shows the detour this test is about";
  EXPECT_LT(refined, 20) << "the bound should vouch for the first paths that are good";
}

TEST(Planner, BoundSparesRefinementWhereTheFirstPathIsGood) {
  // Round table 1: the first paths are within 2 % of the optimum. The crossing bound vouches
  // for them at once (no A*, with or without prepare()); without it, the landmark bound and its
  // bounded A* do (cells expanded); with only the straight line (no prepare(), no crossing
  // bound), every one refines (the way round the table is 25 % longer than the straight line).
  std::string err;
  const auto grid = testing::cafe_traversable(&err);
  ASSERT_GT(grid.width(), 0) << err;
  FootprintMap map(FootprintMapOptions{.footprint_radius_m = 0.32});
  ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
  const Point2D s{3.8, 3.0};
  const Point2D g{2.2, 3.0};
  PlannerOptions no_crossing;
  no_crossing.crossing_bound = false;
  GlobalPlanner prepared(PlannerOptions{}, grid.geometry());
  GlobalPlanner landmarks(no_crossing, grid.geometry());
  ASSERT_TRUE(prepared.prepare(map));
  ASSERT_TRUE(landmarks.prepare(map));
  GlobalPlanner unprepared(PlannerOptions{}, grid.geometry());
  GlobalPlanner straight(no_crossing, grid.geometry());
  const Termination term = Termination::iterations(20000);
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    ASSERT_EQ(prepared.solve(map, s, g, seed, term), PlanStatus::kOk);
    EXPECT_EQ(prepared.stats().refine_rounds, 0) << "seed " << seed;
    EXPECT_EQ(prepared.stats().grid_path, 0) << "seed " << seed;
    EXPECT_EQ(prepared.stats().bound_tests, 1) << "seed " << seed;
    EXPECT_EQ(prepared.stats().bound_expansions, 0);
    ASSERT_EQ(unprepared.solve(map, s, g, seed, term), PlanStatus::kOk);
    EXPECT_EQ(unprepared.stats().refine_rounds, 0) << "seed " << seed;
    EXPECT_EQ(unprepared.stats().bound_tests, 1) << "seed " << seed;
    ASSERT_EQ(landmarks.solve(map, s, g, seed, term), PlanStatus::kOk);
    EXPECT_EQ(landmarks.stats().refine_rounds, 0) << "seed " << seed;
    EXPECT_EQ(landmarks.stats().grid_path, 0) << "seed " << seed;
    EXPECT_GT(landmarks.stats().bound_expansions, 0);
    ASSERT_EQ(straight.solve(map, s, g, seed, term), PlanStatus::kOk);
    EXPECT_GT(straight.stats().refine_rounds, 0) << "seed " << seed;
    EXPECT_EQ(straight.stats().bound_expansions, 0);
    // The same first search: each bound is at least the next weaker one's.
    EXPECT_GE(prepared.stats().lower_bound_m, unprepared.stats().lower_bound_m - 1e-9);
  }
}

// ---- smoother and reference searches -----------------------------------------------------------

TEST_F(PlannerFixture, SmoothedPathIsFreeShorterAndNearTheOptimum) {
  const Point2D s{1.0, 0.5};
  const Point2D g{5.0, 0.5};
  const auto ref = grid_search(map, s, g, GridSearchKind::kThetaStar);
  ASSERT_TRUE(ref.found);
  testing::PathValidator validator(grid, 0.2);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    GlobalPlanner p(PlannerOptions{}, grid.geometry());
    ASSERT_EQ(p.solve(map, s, g, seed, Termination::iterations(100000)), PlanStatus::kOk);
    EXPECT_LE(p.stats().smoothed_length_m, p.stats().raw_length_m + 1e-9);
    EXPECT_EQ(validator.check(map, p.path(), s, g), "");
    EXPECT_EQ(validator.check(map, p.raw_path(), s, g), "");
    // Through the single door the smoothed path is within 2 % of Theta*.
    EXPECT_LE(p.stats().smoothed_length_m, 1.02 * ref.length_m) << "seed " << seed;
  }
}

TEST(PathSmoother, KeepsEndpointsAndNeverLengthens) {
  auto g = free_grid(100, 100, 1.0);
  for (int y = 20; y < 80; ++y) g.set(50, y, maps::cell::kOccupied);
  const auto m = make_map(g, 0.0);
  // A zig-zag around the wall's lower end.
  std::vector<GridPoint> path = {{10.5, 50.5}, {30.5, 30.5}, {40.5, 10.5},
                                 {60.5, 12.5}, {70.5, 30.5}, {90.5, 50.5}};
  for (std::size_t i = 1; i < path.size(); ++i) ASSERT_TRUE(m.segment_free(path[i - 1], path[i]));
  const double before = polyline_length(path);
  PathSmoother smoother(SmootherOptions{}, 64);
  const int n = smoother.smooth(m, path.data(), static_cast<int>(path.size()));
  path.resize(static_cast<std::size_t>(n));
  EXPECT_EQ(path.front(), (GridPoint{10.5, 50.5}));
  EXPECT_EQ(path.back(), (GridPoint{90.5, 50.5}));
  for (std::size_t i = 1; i < path.size(); ++i) EXPECT_TRUE(m.segment_free(path[i - 1], path[i]));
  const double after = polyline_length(path);
  EXPECT_LT(after, before);
  // The taut path wraps the wall's end corner (50, 20): two straight legs.
  const double taut =
      std::hypot(50.0 - 10.5, 50.5 - 20.0) + 1.0 + std::hypot(90.5 - 51.0, 50.5 - 20.0);
  EXPECT_LE(after, taut * 1.01);
}

TEST(GridSearch, OpenMapDistances) {
  const auto g = free_grid(50, 50, 0.1);
  const auto m = make_map(g, 0.0);
  const Point2D s{0.55, 0.55};
  const Point2D goal{3.55, 1.55};
  const auto a8 = grid_search(m, s, goal, GridSearchKind::kAstar8);
  ASSERT_TRUE(a8.found);
  EXPECT_NEAR(a8.length_m, (10 * std::sqrt(2.0) + 20) * 0.1, 1e-9);  // octile
  const auto th = grid_search(m, s, goal, GridSearchKind::kThetaStar);
  ASSERT_TRUE(th.found);
  EXPECT_NEAR(th.length_m, std::hypot(3.0, 1.0), 1e-9);
}

TEST_F(PlannerFixture, GridSearchFindsNothingAcrossAClosedWall) {
  std::vector<Point2D> door;
  for (double y = 2.55; y < 3.45; y += 0.05) door.push_back({3.02, y});
  map.set_overlay(door);
  EXPECT_FALSE(grid_search(map, {1.0, 1.0}, {5.0, 1.0}, GridSearchKind::kThetaStar).found);
  EXPECT_FALSE(grid_search(map, {1.0, 1.0}, {5.0, 1.0}, GridSearchKind::kAstar8).found);
}

// ---- MovingAI reader ---------------------------------------------------------------------------

std::string write_temp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + name;
  std::ofstream(path) << text;
  return path;
}

TEST(MovingAi, ReadsAndFlipsRows) {
  const auto path = write_temp("ok.map", "type octile\nheight 2\nwidth 3\nmap\n.@.\n..T\n");
  const auto g = load_movingai_map(path, 0.05);
  ASSERT_TRUE(g.ok()) << g.error();
  EXPECT_EQ(g->width(), 3);
  EXPECT_EQ(g->height(), 2);
  EXPECT_EQ(g->at(1, 1), maps::cell::kOccupied);  // file's top row is grid row 1
  EXPECT_EQ(g->at(0, 1), maps::cell::kFree);
  EXPECT_EQ(g->at(2, 0), maps::cell::kOccupied);
  EXPECT_EQ(g->at(1, 0), maps::cell::kFree);
}

TEST(MovingAi, MalformedFilesNameFileAndLine) {
  const auto bad_width = write_temp("w.map", "type octile\nheight 2\nwidth 3\nmap\n...\n..\n");
  auto g = load_movingai_map(bad_width);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find("w.map:6:"), std::string::npos) << g.error();
  const auto bad_char = write_temp("c.map", "type octile\nheight 1\nwidth 3\nmap\n.x.\n");
  g = load_movingai_map(bad_char);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find("c.map:5:"), std::string::npos) << g.error();
  const auto short_rows = write_temp("s.map", "type octile\nheight 3\nwidth 1\nmap\n.\n");
  EXPECT_FALSE(load_movingai_map(short_rows).ok());
  const auto bad_header = write_temp("h.map", "type octile\nheight -2\nwidth 3\nmap\n");
  g = load_movingai_map(bad_header);
  ASSERT_FALSE(g.ok());
  EXPECT_NE(g.error().find("h.map:2:"), std::string::npos) << g.error();
  EXPECT_FALSE(load_movingai_map(::testing::TempDir() + "missing.map").ok());
}

TEST(MovingAi, SharedMapsLoad) {
  for (const auto& name : testing::movingai_names()) {
    const auto path = testing::movingai_path(name);
    if (!std::ifstream(path)) GTEST_SKIP() << "no shared data at " << path;
    const auto g = load_movingai_map(path);
    ASSERT_TRUE(g.ok()) << g.error();
    EXPECT_GT(g->width(), 0);
  }
}

TEST(Planner, SameGoalReplansRefineOnlyWhenAskedTo) {
  // replan_refine_rounds: 0 by default (a replan's latency first); 1 lets a replan whose path
  // the bound cannot vouch for run one refinement round, never lengthening the path.
  std::string err;
  const auto grid = testing::cafe_traversable(&err);
  ASSERT_GT(grid.width(), 0) << err;
  FootprintMap map(FootprintMapOptions{.footprint_radius_m = 0.32});
  ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
  const Point2D s{0.8, 8.5};  // the detour query of RefinementNeverLengthensAndFixesADetour
  const Point2D g{3.0, 2.2};
  const auto term = Termination::iterations(100'000);
  PlannerOptions base;
  base.refine_rounds = 0;  // first paths keep their detours, so the replans have work to do
  PlannerOptions asked = base;
  asked.replan_refine_rounds = 1;
  ASSERT_EQ(PlannerOptions{}.replan_refine_rounds, 0);
  GlobalPlanner plain(base, grid.geometry());
  GlobalPlanner refining(asked, grid.geometry());
  ASSERT_TRUE(plain.prepare(map));
  ASSERT_TRUE(refining.prepare(map));
  int refined = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    ASSERT_EQ(plain.solve(map, s, g, seed, term), PlanStatus::kOk);
    ASSERT_EQ(refining.solve(map, s, g, seed, term), PlanStatus::kOk);
    ASSERT_EQ(plain.replan(map, s, g, {}, seed + 50, term), PlanStatus::kOk);
    ASSERT_EQ(refining.replan(map, s, g, {}, seed + 50, term), PlanStatus::kOk);
    EXPECT_EQ(plain.stats().refine_rounds, 0) << seed;
    EXPECT_EQ(plain.stats().grid_path, 0) << seed;
    EXPECT_LE(refining.stats().refine_rounds, 1) << seed;
    // Refinement: the grid path first, a round only when that leaves the path unvouched.
    refined += refining.stats().refine_rounds + (refining.stats().grid_path > 0 ? 1 : 0);
    EXPECT_LE(refining.stats().smoothed_length_m, plain.stats().smoothed_length_m + 1e-9) << seed;
  }
  EXPECT_GT(refined, 0);  // the detours happen, and the option acts on them
}

TEST(LengthBound, ShortestPathResumesTheTightenedSearchAndIsFreeOnTheMap) {
  // The grid path of LengthBound::shortest_path: every segment free on the map, its length
  // the grid distance (>= the bound it leaves, within the 16-move stretch of Theta*), the same
  // whether it resumes a tighten() of the same ends or searches afresh.
  std::string err;
  const auto cases = cafe_and_movingai({"room-64-64-8.map", "random-64-64-10.map"}, err);
  for (const auto& c : cases) ASSERT_GT(c.grid.width(), 0) << c.name << ":" << err;
  std::vector<GridPoint> resumed(20000);
  std::vector<GridPoint> fresh(20000);
  for (const auto& c : cases) {
    const FootprintMap map = make_map(c.grid, c.radius_m);
    LengthBound bound(LengthBoundOptions{}, c.grid.geometry());
    ASSERT_TRUE(bound.build(map));
    const auto comp = testing::largest_component_cells(map);
    Random rng(11);
    const int w = c.grid.width();
    for (int i = 0; i < 25; ++i) {
      const auto [a, b] = testing::random_pair_in(comp, w, rng);
      const double theta =
          grid_search(map, map.to_world(a), map.to_world(b), GridSearchKind::kThetaStar).length_m /
          map.resolution_m();
      // Stopped early (a bound just above the straight line), then resumed to the goal.
      (void)bound.tighten(a, b, distance(a, b) + 1.0);
      const int n1 = bound.shortest_path(a, b, resumed.data(), static_cast<int>(resumed.size()));
      const double after = bound.search_bound();
      // A search between other ends in between: the next one starts afresh.
      (void)bound.tighten(b, a, 1e30);
      const int n2 = bound.shortest_path(a, b, fresh.data(), static_cast<int>(fresh.size()));
      ASSERT_GE(n1, 2) << i;
      ASSERT_EQ(n1, n2) << i;
      for (int k = 0; k < n1; ++k) {
        EXPECT_EQ(resumed[static_cast<std::size_t>(k)], fresh[static_cast<std::size_t>(k)]) << i;
      }
      EXPECT_EQ(resumed[0], a);
      EXPECT_EQ(resumed[static_cast<std::size_t>(n1 - 1)], b);
      for (int k = 1; k < n1; ++k) {
        EXPECT_TRUE(map.segment_free(resumed[static_cast<std::size_t>(k - 1)],
                                     resumed[static_cast<std::size_t>(k)]))
            << i << " segment " << k;
      }
      const double len = polyline_length({resumed.data(), static_cast<std::size_t>(n1)});
      EXPECT_LE(after, theta + 1e-6) << i;
      EXPECT_GE(len, after) << i;
      // Near the any-angle optimum, not within kGridStretch everywhere: next to obstacles the
      // grid steps around (measured up to 1.09 with the ends' offsets on these maps).
      EXPECT_LE(len, 1.10 * theta + 2.0) << i;
      // Too small a buffer: no path rather than a cut one.
      EXPECT_EQ(bound.shortest_path(a, b, fresh.data(), n1 - 1), 0) << i;
    }
  }
}

TEST(Planner, EveryMovingAiQueryWithinTenPercentOfThetaStar) {
  // The bench's random far-apart queries on the two maps whose first paths take the wrong
  // side of obstacles: with the defaults every run is within 1.10 of Theta*; with refinement
  // rounds alone (no grid path) some stay above, as the bench showed (1.575 and 1.744). Same
  // seed, same path.
  for (const char* name : {"random-64-64-10.map", "room-64-64-8.map"}) {
    auto g = load_movingai_map(testing::movingai_path(name), 0.05);
    ASSERT_TRUE(static_cast<bool>(g)) << name;
    const FootprintMap map = make_map(*g, 0.0);
    const auto queries = testing::random_far_queries(map, 20, 2017);
    ASSERT_EQ(queries.size(), 20u);
    GlobalPlanner planner(PlannerOptions{}, g->geometry());
    PlannerOptions rounds_only;
    rounds_only.refine_grid_path = false;
    GlobalPlanner rounds(rounds_only, g->geometry());
    ASSERT_TRUE(planner.prepare(map));
    ASSERT_TRUE(rounds.prepare(map));
    testing::PathValidator validator(*g, 0.0);
    const Termination term = Termination::iterations(200000);
    int above_rounds = 0;
    int grid_kept = 0;
    double worst = 0.0;
    for (const auto& q : queries) {
      const double theta = grid_search(map, q.start, q.goal, GridSearchKind::kThetaStar).length_m;
      for (std::uint64_t seed = 1; seed <= 10; ++seed) {
        ASSERT_EQ(planner.solve(map, q.start, q.goal, seed, term), PlanStatus::kOk);
        const double len = planner.stats().smoothed_length_m;
        worst = std::max(worst, len / theta);
        EXPECT_LE(len, 1.10 * theta) << name << " seed " << seed;
        EXPECT_EQ(validator.check(map, planner.path(), q.start, q.goal), "");
        grid_kept += planner.stats().grid_path == 2;
        if (seed == 1) {
          const std::vector<Point2D> first(planner.path().begin(), planner.path().end());
          ASSERT_EQ(planner.solve(map, q.start, q.goal, seed, term), PlanStatus::kOk);
          ASSERT_EQ(planner.path().size(), first.size());
          for (std::size_t k = 0; k < first.size(); ++k) {
            EXPECT_EQ(planner.path()[k], first[k]);
          }
        }
        ASSERT_EQ(rounds.solve(map, q.start, q.goal, seed, term), PlanStatus::kOk);
        EXPECT_EQ(rounds.stats().grid_path, 0);
        above_rounds += rounds.stats().smoothed_length_m > 1.10 * theta;
      }
    }
    EXPECT_GT(grid_kept, 0) << name;
    EXPECT_GT(above_rounds, 0) << name << ": rounds alone no longer miss; worst " << worst;
  }
}

TEST(Planner, GridPathBlockedByAnOverlayLeavesItToTheRounds) {
  // A wall with a gap at each end; the bottom way is the short one. An overlay walls off the
  // bottom gap's approach (a pocket left of it, away from the straight line, so that the
  // crossing bound still sees the bottom way open): the landmark bound (static map) cannot
  // vouch for the only path left, the grid path goes through the pocket and is refused, and
  // the rounds run instead.
  auto grid = free_grid(40, 40);
  for (int y = 3; y <= 36; ++y) grid.set(20, y, maps::cell::kOccupied);
  FootprintMap map = make_map(grid, 0.0);
  GlobalPlanner planner(PlannerOptions{}, grid.geometry());
  ASSERT_TRUE(planner.prepare(map));
  const Point2D s{5.5 * 0.05, 10.5 * 0.05};
  const Point2D g{35.5 * 0.05, 10.5 * 0.05};
  const Termination term = Termination::iterations(100000);
  testing::PathValidator validator(grid, 0.0);
  const double bottom = grid_search(map, s, g, GridSearchKind::kThetaStar).length_m;
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    ASSERT_EQ(planner.solve(map, s, g, seed, term), PlanStatus::kOk);
    EXPECT_LE(planner.stats().smoothed_length_m, 1.10 * bottom) << seed;
    EXPECT_NE(planner.stats().grid_path, 1) << seed;  // not tried, or kept
  }
  std::vector<Point2D> pocket;
  for (int x = 10; x <= 19; ++x) pocket.push_back({(x + 0.5) * 0.05, 3.5 * 0.05});
  for (int y = 0; y <= 2; ++y) pocket.push_back({10.5 * 0.05, (y + 0.5) * 0.05});
  map.set_overlay(pocket);
  ASSERT_EQ(map.component(map.to_grid(s)), map.component(map.to_grid(g)));
  ASSERT_GT(grid_search(map, s, g, GridSearchKind::kThetaStar).length_m, 1.5 * bottom);
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    ASSERT_EQ(planner.solve(map, s, g, seed, term), PlanStatus::kOk);
    EXPECT_EQ(planner.stats().grid_path, 1) << seed;
    EXPECT_EQ(planner.stats().refine_rounds, PlannerOptions{}.refine_rounds) << seed;
    EXPECT_EQ(validator.check(map, planner.path(), s, g), "") << seed;
    EXPECT_GT(planner.stats().smoothed_length_m, 1.4 * bottom) << seed;  // over the top
  }
}

TEST(CrossingBound, ExactRoundAWallEndAndTheStraightLineWhenFree) {
  // A wall x in [20, 21), y in [0, 16) cells between a and b at y = 10.5: the way round its
  // top end passes the corners (20, 16) and (21, 16); the crossing at the middle of the blocked
  // part must be at least 5.5 cells up (below, the wall reaches the map's edge).
  auto grid = free_grid(40, 30);
  for (int y = 0; y < 16; ++y) grid.set(20, y, maps::cell::kOccupied);
  const FootprintMap map = make_map(grid, 0.0);
  const GridPoint a{10.5, 10.5};
  const GridPoint b{30.5, 10.5};
  const double optimum = 2.0 * std::hypot(9.5, 5.5) + 1.0;
  const double expected = 2.0 * std::hypot(10.0, 5.5);  // at x = 10 cells from a, r = 5.5
  EXPECT_NEAR(crossing_bound(map, a, b, 1e9), expected, 1e-9);
  EXPECT_LE(crossing_bound(map, a, b, 1e9), optimum);
  // Asked for less: it may stop early, never below what was asked when it can show that.
  EXPECT_GE(crossing_bound(map, a, b, 21.0), 21.0);
  // A free line: the straight line, whatever was asked.
  const GridPoint c{10.5, 20.5};
  const GridPoint d{30.5, 20.5};
  EXPECT_DOUBLE_EQ(crossing_bound(map, c, d, 1e9), distance(c, d));
  // One cell lower the wall no longer blocks the line from c' to d': straight line again.
  EXPECT_DOUBLE_EQ(crossing_bound(map, {10.5, 16.5}, {30.5, 16.5}, 1e9), 20.0);
  EXPECT_GT(crossing_bound(map, {10.5, 15.5}, {30.5, 15.5}, 1e9), 20.0);
}

TEST(CrossingBound, NeverAboveThetaStarOnTheCafeAndMovingAiMaps) {
  std::string err;
  const auto cases =
      cafe_and_movingai({"room-64-64-8.map", "random-64-64-10.map", "maze-32-32-4.map"}, err);
  for (const auto& c : cases) ASSERT_GT(c.grid.width(), 0) << c.name << ":" << err;
  for (const auto& c : cases) {
    const FootprintMap map = make_map(c.grid, c.radius_m);
    const auto comp = testing::largest_component_cells(map);
    Random rng(5);
    const int w = c.grid.width();
    int above_straight = 0;
    for (int i = 0; i < 60; ++i) {
      const auto [a, b] = testing::random_pair_in(comp, w, rng);
      const double theta =
          grid_search(map, map.to_world(a), map.to_world(b), GridSearchKind::kThetaStar).length_m /
          map.resolution_m();
      const double cb_full = crossing_bound(map, a, b, 1e9);
      EXPECT_GE(cb_full, distance(a, b) - 1e-9);
      EXPECT_LE(cb_full, theta + 1e-6) << i << " on " << c.grid.width() << "x" << c.grid.height();
      above_straight += cb_full > distance(a, b) + 1e-6;
    }
    EXPECT_GT(above_straight, 0);  // it does bound something on every map
  }
}

TEST(CrossingBound, PositionsTogetherRoundADiskBeatOnePosition) {
  // A disk of radius 10 cells between a and b, each 12 cells from its centre: one position
  // gives the chord over the top (2 sqrt(12² + 10²) = 31.2), all of them together the taut
  // string over the disk's top, closer to the way round it (Theta*).
  auto grid = free_grid(60, 60);
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < 60; ++x) {
      if (std::hypot(x + 0.5 - 30.0, y + 0.5 - 30.0) <= 10.0) grid.set(x, y, maps::cell::kOccupied);
    }
  }
  const FootprintMap map = make_map(grid, 0.0);
  const GridPoint a{18.0, 30.0};
  const GridPoint b{42.0, 30.0};
  const double theta =
      grid_search(map, map.to_world(a), map.to_world(b), GridSearchKind::kThetaStar).length_m /
      map.resolution_m();
  const double one = crossing_bound(map, a, b, 1e9, 1);
  const double many = crossing_bound(map, a, b, 1e9, 8);
  EXPECT_NEAR(one, 2.0 * std::hypot(12.0, 10.0), 0.6);  // the run ends on the cell grid
  EXPECT_GT(many, one + 1.0);
  EXPECT_LE(many, theta + 1e-6);
  // Measured 0.94 of Theta*: 8 positions inscribe a polygon in the arc (one gives 0.89).
  EXPECT_GE(many, 0.93 * theta);
  EXPECT_LT(one, 0.90 * theta);
}

TEST(LengthBound, ShortestPathGivesUpBeyondItsExpansions) {
  // Round the end of a long wall: the grid path needs a few hundred expansions; with 20 it
  // is not found (the planner then leaves it to the RRT rounds), with the default it is.
  auto grid = free_grid(60, 40);
  for (int y = 0; y < 36; ++y) grid.set(30, y, maps::cell::kOccupied);
  const FootprintMap map = make_map(grid, 0.0);
  const GridPoint a{10.5, 5.5};
  const GridPoint b{50.5, 5.5};
  std::vector<GridPoint> out(4096);
  LengthBound few(LengthBoundOptions{.max_path_expansions = 20}, grid.geometry());
  LengthBound enough(LengthBoundOptions{}, grid.geometry());
  ASSERT_TRUE(few.build(map));
  ASSERT_TRUE(enough.build(map));
  EXPECT_EQ(few.shortest_path(a, b, out.data(), static_cast<int>(out.size())), 0);
  EXPECT_LE(few.expansions(), 20);
  const int n = enough.shortest_path(a, b, out.data(), static_cast<int>(out.size()));
  ASSERT_GE(n, 3);
  EXPECT_GT(enough.expansions(), 20);
  EXPECT_LE(enough.expansions(), LengthBoundOptions{}.max_path_expansions);
}

}  // namespace
}  // namespace incline::core::planning
