// The planner does not allocate per query: after construction and one warm-up query, solve()
// and replan() (overlay, relabelling, search, smoothing) make zero heap allocations, for every
// planner kind and every outcome. Counted by the rt/ allocation guard (operator new in normal
// builds, the sanitizer allocator hooks under ASan/TSan).

#include <vector>

#include <gtest/gtest.h>

#include "core/planning/footprint_map.h"
#include "core/planning/global_planner.h"
#include "rt/alloc_guard.h"

#include "tests/core/planning_support.h"

namespace incline::core::planning {
namespace {

// A namespace-scope sink: clang at -O2 elides a new/delete pair whose pointer never escapes
// (allowed since C++14), and the counter would then see nothing.
std::vector<int>* g_sink = nullptr;

TEST(PlannerAllocations, CounterSeesAllocations) {
  ASSERT_TRUE(rt::AllocCounter::hook_installed());
  rt::AllocCounter counter;
  {
    rt::AllocScope scope(counter);
    g_sink = new std::vector<int>(100);
  }
  delete g_sink;
  g_sink = nullptr;
  EXPECT_GE(counter.allocations(), 2u);
}

TEST(PlannerAllocations, NoneAfterWarmUp) {
  ASSERT_TRUE(rt::AllocCounter::hook_installed());
  std::string err;
  const auto grid = testing::cafe_traversable(&err);
  ASSERT_GT(grid.width(), 0) << err;
  FootprintMap map(FootprintMapOptions{.footprint_radius_m = 0.32});
  ASSERT_EQ(map.set_map(grid), MapStatus::kOk);
  const auto queries = testing::cafe_queries();
  std::vector<Point2D> box;
  for (double x = 6.2; x <= 6.8; x += 0.05) {
    for (double y = 0.7; y <= 1.3; y += 0.05) box.push_back({x, y});
  }
  for (const auto kind : {PlannerKind::kVssRrt, PlannerKind::kRrt, PlannerKind::kRrtConnect}) {
    GlobalPlanner planner(PlannerOptions{.kind = kind}, grid.geometry());
    // Warm-up: one query (pages in the pools and buffers).
    ASSERT_EQ(
        planner.solve(map, queries[0].start, queries[0].goal, 1, Termination::iterations(20000)),
        PlanStatus::kOk);
    rt::AllocCounter counter;
    int ok = 0;
    counter.attach_current_thread();
    // The length bound is rebuilt in place (sized at construction), then the queries refine
    // against it (landmark bounds, the bounded A*, refinement rounds).
    const bool prepared = planner.prepare(map);
    int grid_kept = 0;  // refinement's grid path (LengthBound::shortest_path) taken
    for (std::size_t i = 0; i < queries.size(); ++i) {
      const auto& q = queries[i];
      ok += planner.solve(map, q.start, q.goal, i + 1, Termination::iterations(20000)) ==
            PlanStatus::kOk;
      grid_kept += planner.stats().grid_path == 2;
    }
    // The detour query of the planning tests, seeds whose first path wraps the wrong way.
    for (std::uint64_t seed = 1; seed <= 8; ++seed) {
      ok += planner.solve(map, {0.8, 8.5}, {3.0, 2.2}, seed, Termination::iterations(20000)) ==
            PlanStatus::kOk;
      grid_kept += planner.stats().grid_path == 2;
    }
    // A path to the replans' goal first, so that the replans reuse it.
    ok += planner.solve(map, {1.0, 1.0}, {12.0, 1.0}, 4, Termination::iterations(20000)) ==
          PlanStatus::kOk;
    ok += planner.replan(map, {2.0, 1.0}, {12.0, 1.0}, box, 5, Termination::iterations(20000)) ==
          PlanStatus::kOk;
    ok += planner.replan(map, {2.0, 1.0}, {12.0, 1.0}, {}, 6, Termination::iterations(20000)) ==
          PlanStatus::kOk;
    // Failures take the same path through the buffers.
    const auto invalid =
        planner.solve(map, {-1.0, 0.0}, {1.0, 1.0}, 1, Termination::iterations(10));
    const auto timeout = planner.solve(map, {1.0, 1.0}, {11.5, 8.0}, 1, Termination::iterations(3));
    rt::AllocCounter::detach_current_thread();  // before any gtest macro (they allocate)
    EXPECT_TRUE(prepared);
    // (On these queries the fixed-step RRT's paths happen to be vouched for or not improved.)
    if (kind != PlannerKind::kRrt) {
      EXPECT_GT(grid_kept, 0) << to_string(kind);
    }
    EXPECT_EQ(invalid, PlanStatus::kInvalidStart);
    EXPECT_EQ(timeout, PlanStatus::kTimeout);
    const auto allocations = counter.allocations();
    EXPECT_EQ(allocations, 0u) << to_string(kind);
    EXPECT_EQ(ok, static_cast<int>(queries.size()) + 8 + 3) << to_string(kind);
  }
}

}  // namespace
}  // namespace incline::core::planning
