// OMPL-style statistical harness: one loop runs every planner over the same maps, queries and
// seeds, and checks the success rate, that every path cell is free for the footprint (with a
// checker independent of the planners'), that smoothing never lengthens, that unreachable
// queries are answered at once with the right status, and that the ramp's clearance decides
// reachability on both sides of its threshold. Budgets are iteration counts, not time, so the
// outcome is the same on a loaded machine and under sanitizers.

#include <algorithm>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "core/planning/footprint_map.h"
#include "core/planning/global_planner.h"
#include "core/planning/movingai_map.h"
#include "core/planning/random.h"

#include "tests/core/planning_support.h"

namespace incline::core::planning {
namespace {

using core::Point2D;
using testing::Query;

struct Case {
  std::string name;
  maps::OccupancyGrid grid;
  double radius_m = 0.0;
  std::vector<Query> queries;
  // Rooms joined by one-cell doors are the classic narrow-passage worst case of every RRT:
  // they get a larger iteration budget (and node pools to match).
  std::int64_t iterations = 20000;
};

struct PlannerConfig {
  std::string label;
  PlannerOptions options;
};

std::vector<PlannerConfig> planners() {
  return {
      {"vss-rrt", PlannerOptions{.kind = PlannerKind::kVssRrt}},
      {"rrt(1.0 m)", PlannerOptions{.kind = PlannerKind::kRrt, .step_m = 1.0}},
      {"rrt-connect(0.5 m)", PlannerOptions{.kind = PlannerKind::kRrtConnect, .step_m = 0.5}},
  };
}

std::vector<Case> cases() {
  std::vector<Case> out;
  std::string err;
  Case cafe{"cafe", testing::cafe_traversable(&err), 0.32, testing::cafe_queries()};
  EXPECT_GT(cafe.grid.width(), 0) << err;
  out.push_back(std::move(cafe));
  for (const auto& name : testing::movingai_names()) {
    const auto path = testing::movingai_path(name);
    if (!std::ifstream(path)) continue;
    auto g = load_movingai_map(path, 0.05);
    EXPECT_TRUE(g.ok()) << g.error();
    if (!g.ok()) continue;
    FootprintMap m(FootprintMapOptions{.footprint_radius_m = 0.0});
    EXPECT_EQ(m.set_map(*g), MapStatus::kOk);
    Case c{name, std::move(*g), 0.0, {}, name.rfind("room", 0) == 0 ? 200000 : 20000};
    c.queries = testing::random_queries(m, 8, 11, 0.4 * c.grid.width());
    out.push_back(std::move(c));
  }
  return out;
}

TEST(PlannerHarness, EveryPlannerSolvesEveryQueryWithValidPaths) {
  const auto all = cases();
  ASSERT_FALSE(all.empty());
  if (all.size() == 1) std::printf("note: no shared MovingAI maps; running on the café only\n");
  constexpr int kSeeds = 4;
  for (const auto& c : all) {
    FootprintMap map(FootprintMapOptions{.footprint_radius_m = c.radius_m});
    ASSERT_EQ(map.set_map(c.grid), MapStatus::kOk) << c.name;
    testing::PathValidator validator(c.grid, c.radius_m);
    ASSERT_FALSE(c.queries.empty()) << c.name;
    for (const auto& q : c.queries) {
      ASSERT_EQ(map.classify(q.start), PointValidity::kFree) << c.name << " " << q.label;
      ASSERT_EQ(map.classify(q.goal), PointValidity::kFree) << c.name << " " << q.label;
    }
    for (auto pc : planners()) {
      pc.options.max_nodes_per_tree = static_cast<int>(std::max<std::int64_t>(20000, c.iterations));
      GlobalPlanner planner(pc.options, c.grid.geometry());
      int runs = 0;
      int ok = 0;
      for (const auto& q : c.queries) {
        for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
          ++runs;
          const auto s =
              planner.solve(map, q.start, q.goal, seed, Termination::iterations(c.iterations));
          if (s != PlanStatus::kOk) {
            ADD_FAILURE() << c.name << " " << pc.label << " '" << q.label << "' seed " << seed
                          << ": " << to_string(s);
            continue;
          }
          ++ok;
          const auto& st = planner.stats();
          EXPECT_EQ(validator.check(map, planner.path(), q.start, q.goal), "")
              << c.name << " " << pc.label << " '" << q.label << "' seed " << seed;
          EXPECT_EQ(validator.check(map, planner.raw_path(), q.start, q.goal), "")
              << c.name << " " << pc.label << " '" << q.label << "' seed " << seed << " (raw)";
          EXPECT_LE(st.smoothed_length_m, st.raw_length_m + 1e-9);
        }
      }
      EXPECT_EQ(ok, runs) << c.name << " " << pc.label << ": success rate "
                          << static_cast<double>(ok) / runs;
    }
  }
}

TEST(PlannerHarness, UnreachableGoalsAreAnsweredAtOnce) {
  // Every map, split in two by an overlay wall across its middle column (as a closed door
  // seen by the costmap would): a query across it is unreachable, answered with no search.
  for (const auto& c : cases()) {
    FootprintMap map(FootprintMapOptions{.footprint_radius_m = c.radius_m});
    ASSERT_EQ(map.set_map(c.grid), MapStatus::kOk);
    const auto& geo = c.grid.geometry();
    std::vector<Point2D> wall;
    for (int y = 0; y < geo.height; ++y) {
      wall.push_back(map.to_world({geo.width / 2 + 0.5, y + 0.5}));
    }
    map.set_overlay(wall);
    ASSERT_GE(map.component_count(), 2) << c.name;
    const int w = geo.width;
    const auto a = map.component_cells(1)[0];
    std::int32_t b = -1;
    for (std::int32_t k = 2; k <= map.component_count() && b < 0; ++k) {
      // A cell on the other side of the wall.
      for (const auto i : map.component_cells(k)) {
        if ((i % w > w / 2) != (a % w > w / 2)) {
          b = i;
          break;
        }
      }
    }
    ASSERT_GE(b, 0) << c.name;
    const Point2D pa = map.to_world({(a % w) + 0.5, (a / w) + 0.5});
    const Point2D pb = map.to_world({(b % w) + 0.5, (b / w) + 0.5});
    for (const auto& pc : planners()) {
      GlobalPlanner planner(pc.options, c.grid.geometry());
      EXPECT_EQ(planner.solve(map, pa, pb, 1, Termination::iterations(1'000'000)),
                PlanStatus::kUnreachable)
          << c.name << " " << pc.label;
      EXPECT_EQ(planner.stats().iterations, 0);
      EXPECT_EQ(planner.stats().samples, 0);
      EXPECT_EQ(planner.stats().segment_checks, 0);
    }
  }
}

TEST(PlannerHarness, RampClearanceDecidesReachabilityOfThePlatform) {
  // The ramp's traversable interior is 1.0 m wide (20 cells between its edge bands): its
  // middle cells are 0.50 m from the bands. A footprint of 0.49 m fits, 0.50 m does not, and
  // the ramp is the only way up.
  std::string err;
  const auto grid = testing::cafe_traversable(&err);
  ASSERT_GT(grid.width(), 0) << err;
  const Point2D ground{1.0, 1.0};
  const Point2D platform{11.5, 8.0};
  {
    FootprintMap map(FootprintMapOptions{.footprint_radius_m = 0.49});
    ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
    GlobalPlanner planner(PlannerOptions{}, grid.geometry());
    ASSERT_EQ(planner.solve(map, ground, platform, 1, Termination::iterations(200000)),
              PlanStatus::kOk);
    testing::PathValidator validator(grid, 0.49);
    EXPECT_EQ(validator.check(map, planner.path(), ground, platform), "");
  }
  {
    FootprintMap map(FootprintMapOptions{.footprint_radius_m = 0.50});
    ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
    GlobalPlanner planner(PlannerOptions{}, grid.geometry());
    EXPECT_EQ(planner.solve(map, ground, platform, 1, Termination::iterations(200000)),
              PlanStatus::kUnreachable);
    EXPECT_EQ(planner.stats().iterations, 0);
  }
}

TEST(PlannerHarness, ReplanAroundAnObstacleOnThePath) {
  std::string err;
  const auto grid = testing::cafe_traversable(&err);
  ASSERT_GT(grid.width(), 0) << err;
  FootprintMap map(FootprintMapOptions{.footprint_radius_m = 0.32});
  ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
  GlobalPlanner planner(PlannerOptions{}, grid.geometry());
  const Point2D start{1.0, 1.0};
  const Point2D goal{12.0, 1.0};
  ASSERT_EQ(planner.solve(map, start, goal, 1, Termination::iterations(20000)), PlanStatus::kOk);
  ASSERT_EQ(planner.path().size(), 2u);  // the south wall side is open: a straight line
  // A 0.6 m box seen on the line at x = 6.5: the new path must go around it.
  std::vector<Point2D> box;
  for (double x = 6.2; x <= 6.8; x += 0.05) {
    for (double y = 0.7; y <= 1.3; y += 0.05) box.push_back({x, y});
  }
  auto with_box = grid;
  for (const auto& p : box)
    with_box.set(grid.geometry().world_to_cell(p.x_m, p.y_m), maps::cell::kOccupied);
  testing::PathValidator validator(with_box, 0.32);
  const Point2D moved{2.0, 1.0};
  ASSERT_EQ(planner.replan(map, moved, goal, box, 2, Termination::iterations(20000)),
            PlanStatus::kOk);
  EXPECT_GT(planner.path().size(), 2u);
  EXPECT_EQ(validator.check(map, planner.path(), moved, goal), "");
  EXPECT_GE(planner.stats().overlay_ms, 0.0);
  // Clearing the overlay restores the straight line.
  ASSERT_EQ(planner.replan(map, moved, goal, {}, 3, Termination::iterations(20000)),
            PlanStatus::kOk);
  EXPECT_EQ(planner.path().size(), 2u);
}

}  // namespace
}  // namespace incline::core::planning
