// Per-update cost of AMCL (core/localization): the control thread runs one filter update per
// laser scan that passes the motion gates. Goal: <= 0.5 ms for 2,000 particles x 60 beams on
// one core. Also the parts (motion, sensor, resampling, estimate) and the comparison with a
// resampler that searches the cumulative weights for every draw, as ROS amcl's does (O(n·m)).

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "core/localization/amcl.h"
#include "core/localization/log_localizer.h"
#include "core/localization/low_variance_resampler.h"
#include "maps/carmen/carmen_log.h"

#include "tests/core/localization_test_util.h"

namespace incline::core {
namespace {

// A converged filter in the synthetic room, updated on every call: motion + sensor update,
// resampling every second update, the clustered estimate. `combination` 0: product, 1: cubes.
void BM_AmclUpdate(benchmark::State& state) {
  const auto map = testing::make_room();
  AmclOptions o;
  o.min_particles = o.max_particles = static_cast<int>(state.range(0));
  o.max_beams = static_cast<int>(state.range(1));
  o.combination = state.range(2) == 0 ? BeamCombination::kProduct : BeamCombination::kSumOfCubes;
  Amcl amcl;
  if (!amcl.init(map, o).ok()) {
    state.SkipWithError("init failed");
    return;
  }
  const Pose2D truth{3.0, 4.0, 0.3};
  amcl.set_pose(truth, Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal());
  Rng rng(1);
  LaserScan scan;
  testing::simulate_scan(map, truth, scan, rng, 0.01, 1081, 4.71238898038469);  // UTM-30LX
  Pose2D odom{};
  for (int i = 0; i < 10; ++i) amcl.update(odom, scan, true);
  int k = 0;
  for (auto _ : state) {
    // Jitter the odometry by a few mm so the motion model samples real noise.
    odom.x_m = (k & 1) ? 0.003 : 0.0;
    ++k;
    const auto r = amcl.update(odom, scan, true);
    benchmark::DoNotOptimize(r);
  }
  state.counters["particles"] = amcl.particle_count();
}
BENCHMARK(BM_AmclUpdate)
    ->ArgNames({"particles", "beams", "cubes"})
    ->Args({2000, 60, 0})
    ->Args({2000, 60, 1})
    ->Args({500, 60, 0})
    ->Args({5000, 60, 0})
    ->Args({2000, 180, 0})
    ->Unit(benchmark::kMicrosecond);

// The same on a spread-out set (global localization): tempering and many clusters.
void BM_AmclUpdateGlobal(benchmark::State& state) {
  const auto map = testing::make_room();
  AmclOptions o;
  o.min_particles = o.max_particles = 2000;
  Amcl amcl;
  if (!amcl.init(map, o).ok()) {
    state.SkipWithError("init failed");
    return;
  }
  Rng rng(1);
  LaserScan scan;
  testing::simulate_scan(map, {3.0, 4.0, 0.3}, scan, rng, 0.01, 1081, 4.71238898038469);
  for (auto _ : state) {
    state.PauseTiming();
    amcl.global_localization();
    state.ResumeTiming();
    const auto r = amcl.update({}, scan, true);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_AmclUpdateGlobal)->Unit(benchmark::kMicrosecond);

// Low-variance resampling (ours) against per-draw linear search of the cumulative weights.
std::vector<double> random_weights(int m) {
  Rng rng(3);
  std::vector<double> w(static_cast<std::size_t>(m));
  double s = 0.0;
  for (auto& x : w) s += (x = rng.uniform());
  for (auto& x : w) x /= s;
  return w;
}

void BM_ResampleLowVariance(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const auto w = random_weights(m);
  std::vector<int> counts(static_cast<std::size_t>(m));
  Rng rng(4);
  for (auto _ : state) {
    systematic_counts(w.data(), m, m, rng.uniform(), counts.data());
    benchmark::DoNotOptimize(counts.data());
  }
}
BENCHMARK(BM_ResampleLowVariance)->Arg(2000)->Arg(5000)->Unit(benchmark::kMicrosecond);

void BM_ResampleLinearSearchRosStyle(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0));
  const auto w = random_weights(m);
  std::vector<double> c(static_cast<std::size_t>(m) + 1, 0.0);
  for (int i = 0; i < m; ++i)
    c[static_cast<std::size_t>(i) + 1] =
        c[static_cast<std::size_t>(i)] + w[static_cast<std::size_t>(i)];
  std::vector<int> counts(static_cast<std::size_t>(m));
  Rng rng(4);
  for (auto _ : state) {
    for (auto& x : counts) x = 0;
    for (int j = 0; j < m; ++j) {
      const double r = rng.uniform();
      int i = 0;
      for (; i < m; ++i) {
        if (c[static_cast<std::size_t>(i)] <= r && r < c[static_cast<std::size_t>(i) + 1]) break;
      }
      ++counts[static_cast<std::size_t>(std::min(i, m - 1))];
    }
    benchmark::DoNotOptimize(counts.data());
  }
}
BENCHMARK(BM_ResampleLinearSearchRosStyle)->Arg(2000)->Arg(5000)->Unit(benchmark::kMicrosecond);

// A filter update on the real CSAIL map (built from the corrected poses), 2,000 particles x
// 60 beams: a large map whose table does not fit in cache.
void BM_AmclUpdateCsail(benchmark::State& state) {
  const std::string path = std::string(INCLINE_SHARED_DIR) + "/data/carmen/csail-corrected.log";
  auto log = maps::read_carmen_log(path);
  if (!log) {
    state.SkipWithError(("no data: " + log.error()).c_str());
    return;
  }
  const auto map = testing::map_from_log_poses(*log, 0.05);
  AmclOptions o;
  o.min_particles = o.max_particles = 2000;
  Amcl amcl;
  if (!amcl.init(map, o).ok()) {
    state.SkipWithError("init failed");
    return;
  }
  const auto& s = log->scans[100];
  LaserScan scan;
  (void)to_laser_scan(s, 80.0f, scan);
  amcl.set_pose(s.pose, Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal());
  for (int i = 0; i < 10; ++i) amcl.update(s.odom, scan, true);
  for (auto _ : state) {
    const auto r = amcl.update(s.odom, scan, true);
    benchmark::DoNotOptimize(r);
  }
  state.counters["map_cells"] = static_cast<double>(map.geometry().size());
}
BENCHMARK(BM_AmclUpdateCsail)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace incline::core

BENCHMARK_MAIN();
