// Proves the "real-time safe" claims of maps/costmap: after init, updates (scrolling, laser
// marking and clearing, the slope filter, expiry, inflation) and queries allocate nothing,
// counted by rt/alloc_guard.h (this binary links incline_rt_alloc_hook).

#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "maps/costmap/local_costmap.h"
#include "rt/alloc_guard.h"

namespace incline::maps {
namespace {

using rt::allocations_in;

TEST(CostmapRealTime, UpdatesDoNotAllocate) {
  ASSERT_TRUE(rt::AllocCounter::hook_installed());
  OccupancyGrid map(GridGeometry{300, 300, 0.05, {}}, cell::kFree);
  GroundSurface g;
  g.geometry = map.geometry();
  std::vector<float> h(g.geometry.size(), 0.0f);
  std::vector<std::uint8_t> k(g.geometry.size(), static_cast<std::uint8_t>(GroundKind::kFloor));
  for (int x = 150; x < 300; ++x) {
    for (int y = 0; y < 300; ++y) {
      h[g.geometry.index({x, y})] = static_cast<float>((x - 150) * 0.05 / 12.0);
      k[g.geometry.index({x, y})] = static_cast<std::uint8_t>(GroundKind::kRamp);
    }
  }
  g.height_m = h;
  g.kind = k;
  LocalCostmapOptions o;
  o.obstacle_timeout_s = 0.5;
  auto cm = std::make_unique<LocalCostmap>();
  ASSERT_TRUE(cm->init(o).ok());
  core::LaserScan scan;
  scan.count = 1081;
  scan.angle_min_rad = static_cast<float>(-0.75 * M_PI);
  scan.angle_increment_rad = static_cast<float>(1.5 * M_PI / 1080);
  for (int i = 0; i < scan.count; ++i) {
    scan.ranges_m[static_cast<std::size_t>(i)] =
        i % 7 == 0 ? core::LaserScan::kInvalid : static_cast<float>(1.0 + 0.002 * i);
  }
  std::uint64_t allocs = 0;
  allocs += allocations_in([&] {
    cm->set_static_map(&map);
    cm->set_ground_surface(&g);
  });
  for (int i = 0; i < 200; ++i) {
    RobotAttitude a;
    a.pose = {5.0 + 0.03 * i, 7.0 + 0.01 * i, 0.01 * i};
    a.pitch_rad = -0.05 * std::sin(0.1 * i);
    allocs += allocations_in([&] {
      const auto r =
          i % 3 == 0 ? cm->update_without_scan(a, 0.025 * i) : cm->update(a, scan, 0.025 * i);
      (void)r;
      (void)cm->cost_at_world(a.pose.x_m + 1.0, a.pose.y_m);
      (void)cm->distance_at_world(a.pose.x_m, a.pose.y_m + 0.5);
    });
    if (i == 100) allocs += allocations_in([&] { cm->set_ground_surface(nullptr); });
  }
  EXPECT_EQ(allocs, 0u);
}

}  // namespace
}  // namespace incline::maps
