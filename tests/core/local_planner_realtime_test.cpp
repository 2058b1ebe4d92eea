// Proves the "real-time safe" claims of core/local_planner: after init, set_plan, every
// LocalPlanner step (following, blocked paths, broken bands, goal), the controller and the
// rotation recovery allocate nothing, counted by rt/alloc_guard.h (this binary links
// incline_rt_alloc_hook). The clearance comes from the real local costmap.

#include <array>
#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "core/local_planner/local_planner.h"
#include "core/local_planner/rotation_recovery.h"
#include "maps/costmap/local_costmap.h"
#include "rt/alloc_guard.h"

namespace incline::core {
namespace {

using rt::allocations_in;

TEST(LocalPlannerRealTime, PlanningAndControlDoNotAllocate) {
  ASSERT_TRUE(rt::AllocCounter::hook_installed());
  // A corridor map under the costmap; a box appears on the path half way.
  maps::OccupancyGrid map(maps::GridGeometry{300, 120, 0.05, {}}, maps::cell::kFree);
  for (int x = 0; x < 300; ++x) {
    for (int y = 0; y < 120; ++y) {
      if (y < 30 || y > 90) map.set(x, y, maps::cell::kOccupied);
    }
  }
  auto cm = std::make_unique<maps::LocalCostmap>();
  ASSERT_TRUE(cm->init({}).ok());
  cm->set_static_map(&map);
  const CostmapClearance clearance(*cm);
  auto lp = std::make_unique<LocalPlanner>();
  ASSERT_TRUE(lp->init({}).ok());
  std::vector<Point2D> path;
  for (int i = 0; i <= 120; ++i) path.push_back({1.0 + 0.1 * i, 3.0});
  Pose2D p{1.0, 3.0, 0.5};
  maps::RobotAttitude a;
  a.pose = p;
  cm->update_without_scan(a, 0.0);
  std::uint64_t allocs = 0;
  allocs += allocations_in([&] { (void)lp->set_plan(path, 0.0, p, clearance); });
  VelocityCommand cur;
  const double dt = 0.01;
  std::array<bool, 8> seen{};
  for (int i = 0; i < 2500; ++i) {
    if (i == 800) {  // an obstacle onto the path (the static map stands in for the laser)
      for (int x = 140; x < 146; ++x) {
        for (int y = 30; y < 70; ++y) map.set(x, y, maps::cell::kOccupied);
      }
    }
    a.pose = p;
    allocs += allocations_in([&] {
      cm->update_without_scan(a, i * dt);
      const auto out = lp->step(p, cur, clearance, 0.02, dt);
      cur = out.cmd;
      seen[static_cast<std::size_t>(out.status)] = true;
    });
    p.x_m += cur.linear_mps * dt * std::cos(p.yaw_rad);
    p.y_m += cur.linear_mps * dt * std::sin(p.yaw_rad);
    p.yaw_rad = normalize_angle(p.yaw_rad + cur.angular_radps * dt);
  }
  allocs += allocations_in([&] { lp->clear(); });
  RotationRecovery rec;
  allocs += allocations_in([&] {
    rec.start(p.yaw_rad);
    for (int i = 0; i < 100; ++i) cur = rec.step(p.yaw_rad + 0.01 * i, i > 90, cur, dt).cmd;
  });
  EXPECT_EQ(allocs, 0u);
  // The run went through the states it claims to cover.
  EXPECT_TRUE(seen[static_cast<std::size_t>(LocalPlannerStatus::kTurningInPlace)]);
  EXPECT_TRUE(seen[static_cast<std::size_t>(LocalPlannerStatus::kFollowing)]);
  EXPECT_TRUE(seen[static_cast<std::size_t>(LocalPlannerStatus::kPathBlocked)]);
}

}  // namespace
}  // namespace incline::core
