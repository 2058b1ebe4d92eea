// The cost of laying the movers' ways for a reroute (core/planning/mover_way.h), on the
// map/plan thread: 1 and 16 walkers (the tracker's most) crossing 3 m ahead of a rolling robot.
//   build/bench/mover_way_bench --benchmark_repetitions=3 --benchmark_report_aggregates_only=true

#include <vector>

#include <benchmark/benchmark.h>

#include "core/planning/mover_way.h"

namespace incline::core::planning {
namespace {

void BM_MoverWayPoints(benchmark::State& state) {
  const MoverWayOptions o{};
  std::vector<MovingObstacle> movers;
  for (int i = 0; i < state.range(0); ++i) {
    movers.push_back({{-2.0 + 0.3 * i, 3.0 + 0.1 * i}, {0.8, 0.0}, 0.25});
  }
  std::vector<Point2D> out(movers.size() * max_mover_way_points(o));
  std::size_t n = 0;
  for (auto _ : state) {
    n = mover_way_points(o, {0.0, 0.0}, 0.8, movers, out);
    benchmark::DoNotOptimize(n);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["marks"] = static_cast<double>(n);
}
BENCHMARK(BM_MoverWayPoints)->ArgName("movers")->Arg(1)->Arg(16)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace incline::core::planning

BENCHMARK_MAIN();
