// Benchmarks of maps/slam2d (issue 6), run by `make bench`:
//  - the whole Intel log offline (speed goal: ≤ 30 s for 2,684 s of data on one core) with the
//    per-scan CPU time percentiles for online use and the relation-metric accuracy beside the
//    published figures; the same for CSAIL against relations derived from its reference;
//  - one sequential scan match, branch and bound against the exhaustive lattice search it
//    must equal;
//  - one loop-closure match (wide window);
//  - one SPA run on the Intel pose graph started from dead reckoning.
// CPU times are of this thread (clock_gettime(CLOCK_THREAD_CPUTIME_ID)), so they hold up on
// a loaded machine better than wall times.

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <map>

#include <benchmark/benchmark.h>

#include "maps/carmen/carmen_log.h"
#include "maps/slam2d/offline_slam.h"
#include "maps/slam2d/relation_metric.h"
#include "maps/slam2d/scan_matcher.h"
#include "maps/slam2d/slam2d.h"

namespace {

using namespace incline::maps;
using namespace incline::maps::slam2d;
using incline::core::Pose2D;

std::string carmen_dir() {
  const char* env = std::getenv("INCLINE_SHARED_DIR");
  return std::string(env != nullptr ? env : INCLINE_SHARED_DIR) + "/data/carmen/";
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

const CarmenLog* load_log(const std::string& name) {
  static std::map<std::string, CarmenLog> cache;
  auto it = cache.find(name);
  if (it == cache.end()) {
    auto log = read_carmen_log(carmen_dir() + name);
    if (!log) return nullptr;
    it = cache.emplace(name, std::move(*log)).first;
  }
  return &it->second;
}

void report_run(benchmark::State& state, const OfflineResult& r, const RelationScore& s,
                double data_s) {
  state.counters["scans"] = static_cast<double>(r.trajectory.size());
  state.counters["cpu_s"] = r.total_cpu_s;
  state.counters["x_realtime"] = data_s / r.total_cpu_s;
  state.counters["scan_cpu_ms_p50"] = 1e3 * percentile(r.scan_cpu_s, 0.5);
  state.counters["scan_cpu_ms_p99"] = 1e3 * percentile(r.scan_cpu_s, 0.99);
  state.counters["scan_cpu_ms_max"] = 1e3 * percentile(r.scan_cpu_s, 1.0);
  state.counters["scan_wall_ms_p99"] = 1e3 * percentile(r.scan_time_s, 0.99);
  state.counters["trans_err_m"] = s.translation_mean_m;
  state.counters["trans_std_m"] = s.translation_std_m;
  state.counters["rot_err_deg"] = s.rotation_mean_deg;
  state.counters["relations"] = s.matched;
  state.counters["loops"] = r.statistics.loops_accepted;
}

void BM_Slam2D_IntelOffline(benchmark::State& state) {
  const CarmenLog* log = load_log("intel-odom.log");
  auto rel = read_relations(carmen_dir() + "intel.relations");
  if (log == nullptr || !rel) {
    state.SkipWithError("no shared data (../shared/data/carmen)");
    return;
  }
  OfflineResult r;
  for (auto _ : state) {
    r = run_slam(*log, Slam2DOptions{});
    benchmark::DoNotOptimize(r.trajectory.data());
  }
  const double data_s = log->scans.back().timestamp_s - log->scans.front().timestamp_s;
  report_run(state, r, evaluate_relations(r.trajectory, *rel), data_s);
}
BENCHMARK(BM_Slam2D_IntelOffline)->Unit(benchmark::kMillisecond)->Iterations(1);

void BM_Slam2D_CsailOffline(benchmark::State& state) {
  const CarmenLog* log = load_log("csail-odom.log");
  const CarmenLog* ref = load_log("csail-corrected.log");
  if (log == nullptr || ref == nullptr) {
    state.SkipWithError("no shared data (../shared/data/carmen)");
    return;
  }
  std::vector<TrajectoryPoint> reference;
  for (const auto& s : ref->scans) reference.push_back({s.timestamp_s, s.pose});
  OfflineResult r;
  for (auto _ : state) {
    r = run_slam(*log, Slam2DOptions{});
    benchmark::DoNotOptimize(r.trajectory.data());
  }
  const double data_s = log->scans.back().timestamp_s - log->scans.front().timestamp_s;
  report_run(state, r, evaluate_relations(r.trajectory, derive_relations(reference)), data_s);
}
BENCHMARK(BM_Slam2D_CsailOffline)->Unit(benchmark::kMillisecond)->Iterations(1);

// A local map of ten Intel scans at their published poses and the next scan, predicted by
// the raw odometry from the last of them.
struct MatchCase {
  CorrelationGrid grid;
  ScanPoints scan;
  Pose2D prior;
  bool ok = false;
};

MatchCase make_case(const SearchWindow& window, int first, int count) {
  MatchCase c;
  const CarmenLog* ref = load_log("intel-corrected.log");
  const CarmenLog* odo = load_log("intel-odom.log");
  if (ref == nullptr || odo == nullptr) return c;
  const Slam2DOptions o;
  std::vector<MapPoint> pts;
  for (int i = first; i < first + count; ++i) {
    auto s = to_laser_scan(ref->scans[static_cast<std::size_t>(i)]);
    ScanPoints p;
    extract_scan_points(*s, o.points, p);
    append_map_points(ref->scans[static_cast<std::size_t>(i)].pose, p, pts);
  }
  const int q = first + count;
  auto s = to_laser_scan(odo->scans[static_cast<std::size_t>(q)]);
  extract_scan_points(*s, o.points, c.scan);
  const auto& prev = odo->scans[static_cast<std::size_t>(q - 1)];
  c.prior = incline::core::compose(
      ref->scans[static_cast<std::size_t>(q - 1)].pose,
      incline::core::between(prev.odom, odo->scans[static_cast<std::size_t>(q)].odom));
  Eigen::Vector2d lo;
  Eigen::Vector2d hi;
  ScanMatcher::query_region(c.scan, c.prior, window, lo, hi);
  c.grid = CorrelationGrid(o.grid);
  c.grid.build(pts, lo, hi, ScanMatcher::levels_needed(o.grid.resolution_m, window));
  c.ok = true;
  return c;
}

void run_match(benchmark::State& state, ScanMatcherOptions o, int first) {
  MatchCase c = make_case({o.linear_window_m, o.angular_window_rad}, first, 10);
  if (!c.ok) {
    state.SkipWithError("no shared data (../shared/data/carmen)");
    return;
  }
  ScanMatcher m(o);
  MatchResult r;
  for (auto _ : state) {
    r = m.match(c.scan, c.prior, c.grid);
    benchmark::DoNotOptimize(r.pose);
  }
  state.counters["lattice_evaluations"] = static_cast<double>(r.lattice_evaluations);
  state.counters["score"] = r.score;
}

void BM_LocalMatch_BranchAndBound(benchmark::State& state) {
  run_match(state, Slam2DOptions{}.local_matcher, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_LocalMatch_BranchAndBound)->Arg(200)->Arg(500)->Unit(benchmark::kMicrosecond);

void BM_LocalMatch_Exhaustive(benchmark::State& state) {
  ScanMatcherOptions o = Slam2DOptions{}.local_matcher;
  o.exhaustive_search = true;
  run_match(state, o, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_LocalMatch_Exhaustive)->Arg(200)->Arg(500)->Unit(benchmark::kMicrosecond);

void BM_LoopMatch_WideWindow(benchmark::State& state) {
  run_match(state, Slam2DOptions{}.loop_matcher, static_cast<int>(state.range(0)));
}
BENCHMARK(BM_LoopMatch_WideWindow)->Arg(200)->Arg(500)->Unit(benchmark::kMicrosecond);

void BM_LocalMapBuild(benchmark::State& state) {
  const CarmenLog* ref = load_log("intel-corrected.log");
  if (ref == nullptr) {
    state.SkipWithError("no shared data (../shared/data/carmen)");
    return;
  }
  const Slam2DOptions o;
  std::vector<MapPoint> pts;
  for (int i = 200; i < 210; ++i) {
    auto s = to_laser_scan(ref->scans[static_cast<std::size_t>(i)]);
    ScanPoints p;
    extract_scan_points(*s, o.points, p);
    append_map_points(ref->scans[static_cast<std::size_t>(i)].pose, p, pts);
  }
  CorrelationGrid g(o.grid);
  const SearchWindow w{o.local_matcher.linear_window_m, o.local_matcher.angular_window_rad};
  for (auto _ : state) {
    g.build(pts, ScanMatcher::levels_needed(o.grid.resolution_m, w));
    benchmark::DoNotOptimize(g.level_data(0));
  }
  state.counters["cells"] = static_cast<double>(g.width()) * g.height();
}
BENCHMARK(BM_LocalMapBuild)->Unit(benchmark::kMicrosecond);

void BM_Spa_IntelGraphFromDeadReckoning(benchmark::State& state) {
  const CarmenLog* log = load_log("intel-odom.log");
  if (log == nullptr) {
    state.SkipWithError("no shared data (../shared/data/carmen)");
    return;
  }
  Slam2D slam{Slam2DOptions{}};
  for (const auto& cs : log->scans) slam.add_scan(*to_laser_scan(cs), cs.odom);
  // Start from the poses chained along the sequential edges only (the map before any loop
  // closure; the scan match where there is one, else the odometry): the work of closing
  // every loop at once.
  PoseGraph start = slam.graph();
  std::vector<Pose2D> chained(static_cast<std::size_t>(start.node_count()));
  chained[0] = start.pose(0);
  for (const auto& e : start.edges()) {
    if (e.kind != EdgeKind::kLoopClosure && e.to == e.from + 1) {
      chained[static_cast<std::size_t>(e.to)] =
          incline::core::compose(chained[static_cast<std::size_t>(e.from)], e.measurement);
    }
  }
  SpaOptions o;
  o.max_iterations = 100;
  SpaResult r;
  for (auto _ : state) {
    state.PauseTiming();
    PoseGraph g = start;
    g.set_poses(chained);
    state.ResumeTiming();
    r = g.optimize(o);
    benchmark::DoNotOptimize(r.final_cost);
  }
  state.counters["nodes"] = start.node_count();
  state.counters["edges"] = start.edge_count();
  state.counters["iterations"] = r.iterations;
}
BENCHMARK(BM_Spa_IntelGraphFromDeadReckoning)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
