// Speed of loopback mode: simulated seconds per wall-clock second of the café in lockstep
// with the laser (40 Hz, 1081 beams) and the depth camera (30 Hz, 160x120 rays) on, while the
// real Segway and Hokuyo drivers drain the devices and the teleop stand-in drives the mapping
// tour. Each iteration is one simulated second (100 control cycles).
#include <string>

#include <benchmark/benchmark.h>

#include "drivers/hokuyo/hokuyo_driver.h"
#include "drivers/segway/segway_driver.h"
#include "drivers/sim/loopback.h"
#include "drivers/sim/teleop.h"

namespace incline::drivers::sim {
namespace {

constexpr std::int64_t kMs = 1'000'000;

void run(benchmark::State& state, bool laser_on, bool depth_on, bool full_resolution) {
  const World world = *load_world(std::string(INCLINE_SOURCE_DIR) + "/config/worlds/cafe.yaml");
  LoopbackOptions o;
  o.laser_enabled = laser_on;
  o.depth_enabled = depth_on;
  o.camera.full_resolution = full_resolution;
  auto created = LoopbackSim::create(world, o);
  auto sim = std::move(created.value());
  segway::SegwayDriver base(sim->robot().can(), segway::SegwayOptions{});
  hokuyo::HokuyoDriver laser(*sim->robot().laser_stream(), hokuyo::HokuyoOptions{});
  rgbd::DepthFrame frame;
  frame.allocate(sim->robot().depth().info());
  TeleopRouteFollower teleop({{1, 1},
                              {7, 1},
                              {10.6, 3.0},
                              {10.6, 4.2},
                              {7, 5},
                              {3, 9.2},
                              {8.5, 9.2},
                              {11.5, 8},
                              {11.5, 6.6}},
                             TeleopOptions{});
  core::LaserScan scan;
  std::int64_t t = 0;
  for (auto _ : state) {
    for (int cycle = 0; cycle < 100; ++cycle) {
      t += 10 * kMs;
      sim->step_to(t);
      base.poll(t);
      laser.poll(t);
      laser.take_scan(scan);
      sim->robot().depth().grab(frame, t);
      const auto cmd = teleop.update(sim->evaluation().true_pose().planar(), 0.01);
      base.send_command(t, cmd.v_mps, cmd.w_radps);
    }
  }
  state.counters["sim_s_per_wall_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["scans"] = static_cast<double>(sim->evaluation().devices().laser_scans_rendered);
}

void BM_CafeLockstep_LaserDepthDrivers(benchmark::State& s) {
  run(s, true, true, true);
}
void BM_CafeLockstep_LaserDepthDecimatedFrames(benchmark::State& s) {
  run(s, true, true, false);
}
void BM_CafeLockstep_LaserOnly(benchmark::State& s) {
  run(s, true, false, true);
}
void BM_CafeLockstep_NoSensors(benchmark::State& s) {
  run(s, false, false, true);
}

BENCHMARK(BM_CafeLockstep_LaserDepthDrivers)->Unit(benchmark::kMillisecond)->MinTime(5.0);
BENCHMARK(BM_CafeLockstep_LaserDepthDecimatedFrames)->Unit(benchmark::kMillisecond)->MinTime(3.0);
BENCHMARK(BM_CafeLockstep_LaserOnly)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_CafeLockstep_NoSensors)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace incline::drivers::sim

BENCHMARK_MAIN();
