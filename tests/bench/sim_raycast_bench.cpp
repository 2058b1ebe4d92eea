// Speed of the simulated sensors in the café: rays per second for the laser (1081 beams) and
// the depth camera (160x120 rays), from poses along the mapping tour.
#include <cmath>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "drivers/sim/depth_model.h"
#include "drivers/sim/laser_model.h"
#include "drivers/sim/raycaster.h"
#include "drivers/sim/world.h"

namespace incline::drivers::sim {
namespace {

const World& cafe() {
  static const World w = *load_world(std::string(INCLINE_SOURCE_DIR) + "/config/worlds/cafe.yaml");
  return w;
}

// Poses spread over the café (the tour's corners and the ramp), facing various ways.
std::vector<Eigen::Isometry3d> poses() {
  std::vector<Eigen::Isometry3d> out;
  const double k = 0.36 / 4.32;
  for (const Pose3D& p :
       {Pose3D{1, 1, 0, 0, 0, 0.3}, Pose3D{7, 1, 0, 0, 0, 0.6}, Pose3D{10.6, 3.0, 0, 0, 0, 1.57},
        Pose3D{10.6, 4.2, 0, 0, 0, 2.8}, Pose3D{7, 5, 0, 0, 0, 2.6}, Pose3D{3, 9.2, 0, 0, 0, 0.0},
        Pose3D{6, 9.2, 0.36 * (6 - 4.18) / 4.32, 0, -std::atan(k), 0},
        Pose3D{11.5, 8, 0.36, 0, 0, -1.5}}) {
    out.push_back(p.isometry());
  }
  return out;
}

// Arg 0: the default search (piece by piece for the café's 21 pieces); arg 1: the grid walk,
// which larger worlds use, forced here for comparison.
void BM_LaserScan(benchmark::State& state) {
  RayCaster::Options opt;
  if (state.range(0) == 1) opt.brute_force_max_pieces = 0;
  const RayCaster rc(cafe(), opt);
  const LaserModel laser(LaserOptions{});
  ActorSet actors(cafe());
  actors.update(10.0);
  Rng rng(1);
  core::LaserScan scan;
  const auto ps = poses();
  std::size_t i = 0;
  for (auto _ : state) {
    laser.render(rc, ps[i++ % ps.size()], actors.discs(), rng, scan);
    benchmark::DoNotOptimize(scan.ranges_m[540]);
  }
  state.counters["rays/s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * scan.count, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_LaserScan)->Arg(0)->Arg(1);

void BM_DepthFrame(benchmark::State& state) {
  const RayCaster rc(cafe());
  DepthCameraOptions opt;
  opt.decimation = static_cast<int>(state.range(0));
  const DepthModel cam(opt);
  ActorSet actors(cafe());
  actors.update(10.0);
  auto img = cam.make_image();
  const auto ps = poses();
  std::uint64_t f = 0;
  for (auto _ : state) {
    cam.render(rc, ps[f % ps.size()], actors.discs(), f, img);
    ++f;
    benchmark::DoNotOptimize(img.depth_mm[0]);
  }
  state.counters["rays/s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * static_cast<double>(img.depth_mm.size()),
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DepthFrame)->Arg(4)->Arg(1)->Unit(benchmark::kMillisecond);

// Comparison: the same 160x120 frames, every pixel cast on its own through the grid (no tile
// culling, no noise), as depth_at() does.
void BM_DepthFramePerPixelCast(benchmark::State& state) {
  const RayCaster rc(cafe());
  const DepthModel cam(DepthCameraOptions{});
  ActorSet actors(cafe());
  actors.update(10.0);
  const auto ps = poses();
  std::uint64_t f = 0;
  double sum = 0.0;
  const int w = cam.intrinsics().width_px;
  const int h = cam.intrinsics().height_px;
  for (auto _ : state) {
    const auto& p = ps[f++ % ps.size()];
    for (int row = 0; row < h; ++row) {
      for (int col = 0; col < w; ++col) sum += cam.depth_at(rc, p, col, row, actors.discs());
    }
    benchmark::DoNotOptimize(sum);
  }
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(state.iterations()) * w * h,
                                                benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DepthFramePerPixelCast)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace incline::drivers::sim

BENCHMARK_MAIN();
