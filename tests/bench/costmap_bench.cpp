// Per-cycle cost of the local costmap (maps/costmap): one update = scroll the window, insert a
// full UTM-30LX scan (1,081 beams, 270°) with ray-traced clearing, combine with the static
// map, distance transform and inflation. With and without the slope filter (a ground surface
// under the window), and the window sizes the paper compares.

#include <cmath>
#include <vector>

#include <benchmark/benchmark.h>

#include "maps/costmap/local_costmap.h"

namespace incline::maps {
namespace {

core::LaserScan room_scan() {
  // A 6 m × 5 m room around the robot, simulated analytically (ranges to the walls).
  core::LaserScan s;
  s.count = 1081;
  s.angle_min_rad = static_cast<float>(-0.75 * M_PI);
  s.angle_increment_rad = static_cast<float>(1.5 * M_PI / 1080);
  s.range_min_m = 0.02f;
  s.range_max_m = 30.0f;
  for (int i = 0; i < s.count; ++i) {
    const double a = static_cast<double>(s.angle(i));
    const double c = std::cos(a);
    const double sn = std::sin(a);
    double r = 1e9;
    if (c > 1e-9) r = std::min(r, 3.0 / c);
    if (c < -1e-9) r = std::min(r, -3.0 / c);
    if (sn > 1e-9) r = std::min(r, 2.5 / sn);
    if (sn < -1e-9) r = std::min(r, -2.5 / sn);
    s.ranges_m[static_cast<std::size_t>(i)] = static_cast<float>(r);
  }
  return s;
}

void BM_CostmapUpdate(benchmark::State& state) {
  LocalCostmapOptions o;
  o.width_m = static_cast<double>(state.range(0)) / 10.0;
  o.height_m = static_cast<double>(state.range(1)) / 10.0;
  const bool slope = state.range(2) != 0;
  OccupancyGrid map(GridGeometry{400, 400, 0.05, {}}, cell::kFree);
  GroundSurface g;
  g.geometry = map.geometry();
  std::vector<float> h(g.geometry.size(), 0.0f);
  std::vector<std::uint8_t> k(g.geometry.size(), static_cast<std::uint8_t>(GroundKind::kFloor));
  g.height_m = h;
  g.kind = k;
  LocalCostmap cm;
  if (!cm.init(o).ok()) {
    state.SkipWithError("init failed");
    return;
  }
  cm.set_static_map(&map);
  if (slope) cm.set_ground_surface(&g);
  const auto scan = room_scan();
  RobotAttitude a;
  a.pose = {10.0, 10.0, 0.3};
  double t = 0.0;
  int i = 0;
  for (auto _ : state) {
    a.pose.x_m = 10.0 + 0.01 * (i++ % 20);  // scroll a cell now and then
    const auto r = cm.update(a, scan, t += 0.025);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_CostmapUpdate)
    ->ArgNames({"width_dm", "height_dm", "slope"})
    ->Args({30, 40, 0})
    ->Args({30, 40, 1})
    ->Args({60, 60, 1})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace incline::maps

BENCHMARK_MAIN();
