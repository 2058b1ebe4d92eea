// Per-cycle cost of the local planner (core/local_planner) on the 3 m × 4 m local costmap: the
// elastic band's update (follow, connect, deform, refine) and the whole LocalPlanner step
// (band + controller), in free space and next to an obstacle that bends the band; and the band's
// update on the clearance with the tracked movers' way swept in (mover_clearance.h), for one
// mover and for the tracker's most (every clearance query then reads each mover).

#include <array>
#include <cmath>
#include <span>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/local_planner/local_planner.h"
#include "core/local_planner/mover_clearance.h"
#include "maps/costmap/local_costmap.h"

namespace incline::core {
namespace {

struct Scene {
  maps::OccupancyGrid map{maps::GridGeometry{400, 200, 0.05, {}}, maps::cell::kFree};
  maps::LocalCostmap costmap;
  std::vector<Point2D> path;
  explicit Scene(bool obstacle) {
    for (int x = 0; x < 400; ++x) {
      for (int y = 0; y < 200; ++y) {
        const bool wall = y < 40 || y > 160;
        const bool box = obstacle && x >= 96 && x < 104 && y >= 40 && y < 96;
        if (wall || box) map.set(x, y, maps::cell::kOccupied);
      }
    }
    (void)costmap.init({});
    costmap.set_static_map(&map);
    for (int i = 0; i <= 150; ++i) path.push_back({1.0 + 0.1 * i, 5.0});
  }
};

// The band's update on `c` with the robot at (3.5, 5), after 20 updates to settle it.
void time_band_update(benchmark::State& state, Scene& s, const ClearanceMap& c) {
  ElasticBand band;
  (void)band.init({});
  maps::RobotAttitude a;
  a.pose = {3.5, 5.0, 0.0};
  s.costmap.update_without_scan(a, 0.0);
  (void)band.set_path(s.path, a.pose, c);
  for (int i = 0; i < 20; ++i) band.update(a.pose, c);
  for (auto _ : state) {
    const auto st = band.update(a.pose, c);
    benchmark::DoNotOptimize(st);
  }
  state.counters["bubbles"] = band.size();
}

void BM_BandUpdate(benchmark::State& state) {
  Scene s(state.range(0) != 0);
  time_band_update(state, s, CostmapClearance(s.costmap));
}
BENCHMARK(BM_BandUpdate)->ArgName("obstacle")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// `n` movers walking along the corridor 1.3 m beside the path, 0.6 m apart (1 s of way: 0.8 m).
std::array<TrackedObstacle, ObstacleTracker::kMaxTracks> corridor_movers(std::size_t n) {
  std::array<TrackedObstacle, ObstacleTracker::kMaxTracks> movers{};
  for (std::size_t i = 0; i < n; ++i) {
    movers[i].position = {4.0 + 0.6 * static_cast<double>(i), 3.7};
    movers[i].velocity = {0.8, 0.0};
    movers[i].radius_m = 0.25;
    movers[i].moving = true;
  }
  return movers;
}

void BM_BandUpdateSwept(benchmark::State& state) {
  Scene s(false);
  const CostmapClearance base(s.costmap);
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto movers = corridor_movers(n);
  time_band_update(
      state, s, SweptMoverClearance(base, std::span<const TrackedObstacle>(movers.data(), n), 1.0));
}
BENCHMARK(BM_BandUpdateSwept)
    ->ArgName("movers")
    ->Arg(0)
    ->Arg(1)
    ->Arg(ObstacleTracker::kMaxTracks)
    ->Unit(benchmark::kMicrosecond);

// The same with the robot's arrival (local_planner.mover_sweep_arrival): the robot at the band's
// start rolling at 0.8 m/s; every clearance query adds an arrival time.
void BM_BandUpdateSweptArrival(benchmark::State& state) {
  Scene s(false);
  const CostmapClearance base(s.costmap);
  const auto n = static_cast<std::size_t>(state.range(0));
  const auto movers = corridor_movers(n);
  const RobotArrival arrival{{3.5, 5.0}, 0.8, 1.0, 0.5, 0.6};
  time_band_update(
      state, s,
      SweptMoverClearance(base, std::span<const TrackedObstacle>(movers.data(), n), 1.0, &arrival));
}
BENCHMARK(BM_BandUpdateSweptArrival)
    ->ArgName("movers")
    ->Arg(1)
    ->Arg(ObstacleTracker::kMaxTracks)
    ->Unit(benchmark::kMicrosecond);

void BM_LocalPlannerStep(benchmark::State& state) {
  Scene s(state.range(0) != 0);
  LocalPlanner lp;
  (void)lp.init({});
  const CostmapClearance c(s.costmap);
  maps::RobotAttitude a;
  a.pose = {3.5, 5.0, 0.0};
  s.costmap.update_without_scan(a, 0.0);
  (void)lp.set_plan(s.path, 0.0, a.pose, c);
  VelocityCommand cur{0.5, 0.0};
  for (int i = 0; i < 20; ++i) lp.step(a.pose, cur, c, 0.0, 0.01);
  for (auto _ : state) {
    const auto out = lp.step(a.pose, cur, c, 0.0, 0.01);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_LocalPlannerStep)->ArgName("obstacle")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace incline::core

BENCHMARK_MAIN();
