// Global planner benchmark (issue 7), side by side in one run on the same maps, queries and
// collision checker: VSS-RRT, fixed-step bidirectional RRT, fixed-step RRT-Connect, and OMPL's
// RRTConnect (when OMPL is found at configure time) driving our FootprintMap through its own
// StateValidityChecker / MotionValidator. Maps: the café's true traversable map (20 queries,
// several from the ground to the platform through the ramp) and the MovingAI maps of
// ../shared/data/movingai read at 0.05 m per cell, plus any map_server YAML given with --map.
// Reference lengths come from Theta* (any-angle A*) and 8-connected A* on the same map.
// Also: the paper's Fig. 7 comparison (iterations at steps of 30, 40 and 90 cells against the
// variable step) and the replanning latency from "obstacle seen" to "new path".
//
//   planning_bench [--map MAP.yaml --radius M]... [--runs N] [--budget-ms MS] [--quick]
//                  [--only SUBSTRING]   (only the maps whose name contains it; no Fig. 7 then)
//                  [--variants]   (VSS-RRT's narrow-passage options, one row each, then exit)
//                  [--replanning] (the replanning section alone, then exit)
//
// Prints Markdown tables on stdout (progress on stderr).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/planning/crossing_bound.h"
#include "core/planning/footprint_map.h"
#include "core/planning/global_planner.h"
#include "core/planning/grid_search.h"
#include "core/planning/length_bound.h"
#include "core/planning/movingai_map.h"
#include "core/planning/random.h"
#include "maps/grid/map_io.h"

#include "tests/core/planning_support.h"

#ifdef INCLINE_HAVE_OMPL
#include <ompl/base/MotionValidator.h>
#include <ompl/base/StateSampler.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>
#endif

namespace {

using namespace incline;
using namespace incline::core::planning;
using core::Point2D;
using testing::Query;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// CPU time of this thread: unlike wall time, it does not count the time the scheduler gave
// to other processes (the development machine is shared), so it is the steadier figure.
double thread_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

struct BenchMap {
  std::string name;
  maps::OccupancyGrid grid;
  double radius_m = 0.0;
  std::vector<Query> queries;
  std::unique_ptr<FootprintMap> map;
  std::vector<double> theta_m;  // reference lengths per query (0 when not found)
  std::vector<double> astar_m;
};

bool prepare(BenchMap& m) {
  m.map = std::make_unique<FootprintMap>(FootprintMapOptions{.footprint_radius_m = m.radius_m});
  const auto t0 = Clock::now();
  const auto s = m.map->set_map(m.grid);
  if (s != MapStatus::kOk) {
    std::fprintf(stderr, "%s: %s\n", m.name.c_str(), to_string(s));
    return false;
  }
  std::fprintf(stderr,
               "%s: %dx%d cells, footprint %.2f m, setup %.2f ms, %d components, %zu free cells, "
               "%zu in narrow passages\n",
               m.name.c_str(), m.grid.width(), m.grid.height(), m.radius_m, ms_since(t0),
               m.map->component_count(), m.map->free_cell_count(), m.map->narrow_cells().size());
  if (m.queries.empty()) m.queries = testing::random_far_queries(*m.map, 20, 2017);
  std::vector<Query> valid;
  for (const auto& q : m.queries) {
    if (m.map->classify(q.start) != PointValidity::kFree ||
        m.map->classify(q.goal) != PointValidity::kFree) {
      std::fprintf(stderr, "%s: skipping invalid query '%s'\n", m.name.c_str(), q.label.c_str());
      continue;
    }
    valid.push_back(q);
  }
  m.queries = valid;
  for (const auto& q : m.queries) {
    m.theta_m.push_back(grid_search(*m.map, q.start, q.goal, GridSearchKind::kThetaStar).length_m);
    m.astar_m.push_back(grid_search(*m.map, q.start, q.goal, GridSearchKind::kAstar8).length_m);
  }
  return true;
}

// ---- statistics ---------------------------------------------------------------------------------

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  // Nearest-rank: the smallest value with at least q of the samples at or below it.
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

struct Run {
  bool ok = false;
  bool reference = false;  // the query has a reference length
  double total_ms = 0.0;   // search + smoothing, wall clock
  double cpu_ms = 0.0;     // the same, thread CPU time
  double solve_ms = 0.0;
  double iterations = 0.0;
  double checks = 0.0;
  double extensions = 0.0;
  double blocked = 0.0;  // extensions dropped: blocked right at x_near
  double raw_m = 0.0;
  double smooth_m = 0.0;
  double ratio = 0.0;        // smoothed / Theta*
  double ratio_a8 = 0.0;     // smoothed / A*-8
  bool refined = false;      // at least one refinement round ran, or the grid path was tried
  int grid_path = 0;         // PlanStats::grid_path (0 not tried, 1 tried, 2 kept)
  double bound_ratio = 0.0;  // the planner's lower bound / Theta* (0 for a direct path)
};

struct Row {
  std::string map;
  std::string planner;
  std::vector<Run> runs;
  double prepare_cpu_ms = 0.0;  // GlobalPlanner::prepare (the length bound), once per map
};

// Fixed-point with `digits` decimals, "n/a" for NaN.
std::string fmt(int digits, double v) {
  if (std::isnan(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

void print_header() {
  std::printf(
      "| map | planner | success | median ms | p99 ms | CPU median ms | CPU p99 ms | median search "
      "ms | median iterations | median checks | raw m | smoothed m | smoothed / Theta* (median, "
      "p90, max) | smoothed / A*-8 median | success in <= 50 ms CPU "
      "|\n|---|---|---|---|---|---|---|"
      "---|---|---|---|---|---|---|---|\n");
}

void print_row(const Row& r) {
  std::vector<double> total;
  std::vector<double> cpu;
  std::vector<double> search;
  std::vector<double> it;
  std::vector<double> checks;
  std::vector<double> raw;
  std::vector<double> sm;
  std::vector<double> ratio;
  std::vector<double> ratio8;
  int ok = 0;
  int ok_cpu50 = 0;  // load-independent: with --budget-ms above 50, what a quiet core would do
  for (const auto& x : r.runs) {
    total.push_back(x.total_ms);
    cpu.push_back(x.cpu_ms);
    search.push_back(x.solve_ms);
    if (!x.ok) continue;
    ++ok;
    if (x.cpu_ms <= 50.0) ++ok_cpu50;
    it.push_back(x.iterations);
    checks.push_back(x.checks);
    raw.push_back(x.raw_m);
    sm.push_back(x.smooth_m);
    if (x.reference) {
      ratio.push_back(x.ratio);
      ratio8.push_back(x.ratio_a8);
    }
  }
  const double n = static_cast<double>(r.runs.size());
  std::printf(
      "| %s | %s | %d/%d (%.1f %%) | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s, %s, %s | %s "
      "| %d/%d |\n",
      r.map.c_str(), r.planner.c_str(), ok, static_cast<int>(n), 100.0 * ok / n,
      fmt(3, quantile(total, 0.5)).c_str(), fmt(3, quantile(total, 0.99)).c_str(),
      fmt(3, quantile(cpu, 0.5)).c_str(), fmt(3, quantile(cpu, 0.99)).c_str(),
      fmt(3, quantile(search, 0.5)).c_str(), fmt(0, quantile(it, 0.5)).c_str(),
      fmt(0, quantile(checks, 0.5)).c_str(), fmt(2, quantile(raw, 0.5)).c_str(),
      fmt(2, quantile(sm, 0.5)).c_str(), fmt(3, quantile(ratio, 0.5)).c_str(),
      fmt(3, quantile(ratio, 0.9)).c_str(), fmt(3, quantile(ratio, 1.0)).c_str(),
      fmt(3, quantile(ratio8, 0.5)).c_str(), ok_cpu50, static_cast<int>(n));
  std::fflush(stdout);
  // Refinement: how many runs it touched, and how tight the lower bound was (bound / Theta*
  // must stay at or below 1 up to the grid's stretch; 1 is exact).
  int refined = 0;
  int grid_tried = 0;
  int grid_kept = 0;
  std::vector<double> bound;
  for (const auto& x : r.runs) {
    refined += x.refined ? 1 : 0;
    grid_tried += x.grid_path > 0 ? 1 : 0;
    grid_kept += x.grid_path == 2 ? 1 : 0;
    if (x.ok && x.reference && x.bound_ratio > 0.0) bound.push_back(x.bound_ratio);
  }
  std::fprintf(stderr,
               "  %s: prepare %.2f ms CPU; refined %d/%d runs (grid path tried %d, kept %d); "
               "lower bound / Theta* min %s, median %s, max %s\n",
               r.planner.c_str(), r.prepare_cpu_ms, refined, static_cast<int>(n), grid_tried,
               grid_kept, fmt(3, quantile(bound, 0.0)).c_str(),
               fmt(3, quantile(bound, 0.5)).c_str(), fmt(3, quantile(bound, 1.0)).c_str());
}

// ---- our planners
// ---------------------------------------------------------------------------------

Row run_ours(const BenchMap& m, const std::string& label, const PlannerOptions& options, int runs,
             double budget_ms) {
  Row row{m.name, label, {}};
  GlobalPlanner planner(options, m.grid.geometry());
  const Termination term{1'000'000'000,
                         std::chrono::microseconds(static_cast<long>(budget_ms * 1000)), nullptr};
  {
    // Once per map, as the robot does after each new static map (not part of the query times).
    const double c0 = thread_cpu_ms();
    if (!planner.prepare(*m.map)) std::fprintf(stderr, "  %s: prepare() failed\n", label.c_str());
    row.prepare_cpu_ms = thread_cpu_ms() - c0;
  }
  // Warm-up (page in the buffers), not counted.
  (void)planner.solve(*m.map, m.queries[0].start, m.queries[0].goal, 999, term);
  for (std::size_t qi = 0; qi < m.queries.size(); ++qi) {
    const auto& q = m.queries[qi];
    for (int seed = 1; seed <= runs; ++seed) {
      const double c0 = thread_cpu_ms();
      const auto t0 = Clock::now();
      const auto status =
          planner.solve(*m.map, q.start, q.goal, static_cast<std::uint64_t>(seed), term);
      const double ms = ms_since(t0);
      const double cpu = thread_cpu_ms() - c0;
      const auto& st = planner.stats();
      Run r;
      r.ok = status == PlanStatus::kOk;
      r.total_ms = ms;
      r.cpu_ms = cpu;
      r.solve_ms = st.solve_ms;
      r.iterations = static_cast<double>(st.iterations);
      r.checks = static_cast<double>(st.segment_checks);
      r.extensions = static_cast<double>(st.extensions);
      r.blocked = static_cast<double>(st.extensions_blocked);
      r.raw_m = st.raw_length_m;
      r.smooth_m = st.smoothed_length_m;
      r.reference = m.theta_m[qi] > 0.0;
      r.refined = st.refine_rounds > 0 || st.grid_path > 0;
      r.grid_path = st.grid_path;
      if (r.reference) {
        r.bound_ratio = st.lower_bound_m / m.theta_m[qi];
        r.ratio = st.smoothed_length_m / m.theta_m[qi];
        r.ratio_a8 = st.smoothed_length_m / m.astar_m[qi];
      }
      row.runs.push_back(r);
      if (std::getenv("PLANNING_BENCH_QUERIES") != nullptr) {  // per-run diagnosis
        std::fprintf(stderr,
                     "  q%zu s%d: bound/theta %.3f smoothed/theta %.3f rounds %d cpu %.3f bound "
                     "expansions %d grid path %d\n",
                     qi, seed, r.bound_ratio, r.ratio, st.refine_rounds, r.cpu_ms,
                     st.bound_expansions, st.grid_path);
      }
    }
  }
  return row;
}

// ---- OMPL peer
// ------------------------------------------------------------------------------------

#ifdef INCLINE_HAVE_OMPL
namespace ob = ompl::base;
namespace og = ompl::geometric;

GridPoint to_gp(const ob::State* s) {
  const auto* r = s->as<ob::RealVectorStateSpace::StateType>();
  return {r->values[0], r->values[1]};
}

class FootprintValidity : public ob::StateValidityChecker {
 public:
  FootprintValidity(const ob::SpaceInformationPtr& si, const FootprintMap& map)
      : ob::StateValidityChecker(si), map_(map) {}
  bool isValid(const ob::State* s) const override { return map_.point_free(to_gp(s)); }

 private:
  const FootprintMap& map_;
};

// The same exact supercover check the planners above use.
class FootprintMotion : public ob::MotionValidator {
 public:
  FootprintMotion(const ob::SpaceInformationPtr& si, const FootprintMap& map)
      : ob::MotionValidator(si), map_(map) {}
  bool checkMotion(const ob::State* a, const ob::State* b) const override {
    const bool ok = map_.segment_free(to_gp(a), to_gp(b));
    if (ok)
      ++valid_;
    else
      ++invalid_;
    return ok;
  }
  bool checkMotion(const ob::State* a, const ob::State* b,
                   std::pair<ob::State*, double>& last_valid) const override {
    const GridPoint pa = to_gp(a);
    const GridPoint pb = to_gp(b);
    const double t = map_.first_blocked(pa, pb);
    if (t > 1.0) {
      ++valid_;
      return true;
    }
    ++invalid_;
    const double tv = std::max(0.0, t - 1e-3);
    last_valid.second = tv;
    if (last_valid.first != nullptr) si_->getStateSpace()->interpolate(a, b, tv, last_valid.first);
    return false;
  }

 private:
  const FootprintMap& map_;
};

// Optionally the planners' sampler: uniform over the free cells of the query's component.
class ComponentSampler : public ob::StateSampler {
 public:
  ComponentSampler(const ob::StateSpace* space, const FootprintMap& map, std::int32_t comp)
      : ob::StateSampler(space), map_(map), cells_(map.component_cells(comp)) {}
  void sampleUniform(ob::State* s) override {
    const auto c =
        cells_[static_cast<std::size_t>(rng_.uniformInt(0, static_cast<int>(cells_.size()) - 1))];
    const int w = map_.geometry().width;
    auto* r = s->as<ob::RealVectorStateSpace::StateType>();
    r->values[0] = (c % w) + rng_.uniform01();
    r->values[1] = (c / w) + rng_.uniform01();
  }
  void sampleUniformNear(ob::State* s, const ob::State*, double) override { sampleUniform(s); }
  void sampleGaussian(ob::State* s, const ob::State*, double) override { sampleUniform(s); }

 private:
  const FootprintMap& map_;
  std::span<const std::int32_t> cells_;
};

Row run_ompl(const BenchMap& m, bool component_sampler, int runs, double budget_ms) {
  Row row{m.name, component_sampler ? "OMPL RRTConnect (our sampler)" : "OMPL RRTConnect", {}};
  auto space = std::make_shared<ob::RealVectorStateSpace>(2);
  ob::RealVectorBounds bounds(2);
  bounds.setLow(0, 0.0);
  bounds.setHigh(0, m.grid.width());
  bounds.setLow(1, 0.0);
  bounds.setHigh(1, m.grid.height());
  space->setBounds(bounds);
  og::SimpleSetup ss(space);
  auto si = ss.getSpaceInformation();
  ss.setStateValidityChecker(std::make_shared<FootprintValidity>(si, *m.map));
  si->setMotionValidator(std::make_shared<FootprintMotion>(si, *m.map));
  ss.setPlanner(std::make_shared<og::RRTConnect>(si));
  ss.setup();
  const auto range = ss.getPlanner()->as<og::RRTConnect>()->getRange();
  std::fprintf(stderr, "  OMPL RRTConnect range %.1f cells (its default)\n", range);
  for (std::size_t qi = 0; qi < m.queries.size(); ++qi) {
    const auto& q = m.queries[qi];
    const GridPoint s = m.map->to_grid(q.start);
    const GridPoint g = m.map->to_grid(q.goal);
    if (component_sampler) {
      const auto comp = m.map->component(s);
      const FootprintMap* fm = m.map.get();
      space->setStateSamplerAllocator([fm, comp](const ob::StateSpace* sp) {
        return std::make_shared<ComponentSampler>(sp, *fm, comp);
      });
    }
    ob::ScopedState<> start(space);
    ob::ScopedState<> goal(space);
    start[0] = s.u;
    start[1] = s.v;
    goal[0] = g.u;
    goal[1] = g.v;
    for (int seed = 1; seed <= runs; ++seed) {
      ss.clear();
      ss.setStartAndGoalStates(start, goal);
      ss.getPlanner()->clear();
      ss.setup();
      const double c0 = thread_cpu_ms();
      const auto t0 = Clock::now();
      const auto status = ss.solve(budget_ms / 1000.0);
      const double solve_ms = ms_since(t0);
      Run r;
      r.ok = status == ob::PlannerStatus::EXACT_SOLUTION;
      r.solve_ms = solve_ms;
      r.total_ms = solve_ms;
      r.cpu_ms = thread_cpu_ms() - c0;
      if (r.ok) {
        r.raw_m = ss.getSolutionPath().length() * m.grid.resolution();
        const double c1 = thread_cpu_ms();
        const auto t1 = Clock::now();
        ss.simplifySolution();
        r.total_ms += ms_since(t1);
        r.cpu_ms += thread_cpu_ms() - c1;
        r.smooth_m = ss.getSolutionPath().length() * m.grid.resolution();
        r.iterations = std::nan("");
        r.checks = std::nan("");
        r.reference = m.theta_m[qi] > 0.0;
        if (r.reference) {
          r.ratio = r.smooth_m / m.theta_m[qi];
          r.ratio_a8 = r.smooth_m / m.astar_m[qi];
        }
      }
      row.runs.push_back(r);
    }
  }
  if (component_sampler) space->clearStateSamplerAllocator();
  return row;
}
#endif

// ---- Fig. 7 and replanning
// -------------------------------------------------------------------------

void fig7(const BenchMap& m, int runs, double budget_ms) {
  std::printf("\n### Fig. 7 on %s: iterations by step size (%d queries x %d seeds)\n\n",
              m.name.c_str(), static_cast<int>(m.queries.size()), runs);
  std::printf(
      "| planner | step | join candidates | success | median iterations | p90 iterations "
      "| median ms | CPU p99 ms |\n|---|---|---|---|---|---|---|---|\n");
  const double res = m.grid.resolution();
  struct Cfg {
    PlannerKind kind;
    int step_cells;
    int join;  // join candidates (the other tree's k nearest nodes)
  };
  const int k = PlannerOptions{}.join_candidates;
  const Cfg cfgs[] = {{PlannerKind::kRrt, 30, 1},        {PlannerKind::kRrt, 40, 1},
                      {PlannerKind::kRrt, 90, 1},        {PlannerKind::kVssRrt, 0, 1},
                      {PlannerKind::kRrt, 30, k},        {PlannerKind::kRrt, 40, k},
                      {PlannerKind::kRrt, 90, k},        {PlannerKind::kVssRrt, 0, k},
                      {PlannerKind::kRrtConnect, 30, 1}, {PlannerKind::kRrtConnect, 40, 1},
                      {PlannerKind::kRrtConnect, 90, 1}};
  for (const auto& c : cfgs) {
    PlannerOptions o;
    o.kind = c.kind;
    o.step_m = std::max(1, c.step_cells) * res;
    o.join_candidates = c.join;
    o.refine_rounds = 0;  // the search alone, as in the paper's figure
    const Row row = run_ours(m, to_string(c.kind), o, runs, budget_ms);
    std::vector<double> it;
    std::vector<double> ms;
    std::vector<double> cpu;
    int ok = 0;
    for (const auto& r : row.runs) {
      ms.push_back(r.total_ms);
      cpu.push_back(r.cpu_ms);
      if (!r.ok) continue;
      ++ok;
      it.push_back(r.iterations);
    }
    const std::string step = c.step_cells == 0 ? std::string("variable")
                                               : std::to_string(c.step_cells) + " cells (" +
                                                     fmt(2, c.step_cells * res) + " m)";
    std::printf("| %s | %s | %s | %d/%d | %s | %s | %s | %s |\n", to_string(c.kind), step.c_str(),
                c.kind == PlannerKind::kRrtConnect ? "(connect)" : std::to_string(c.join).c_str(),
                ok, static_cast<int>(row.runs.size()), fmt(0, quantile(it, 0.5)).c_str(),
                fmt(0, quantile(it, 0.9)).c_str(), fmt(3, quantile(ms, 0.5)).c_str(),
                fmt(3, quantile(cpu, 0.99)).c_str());
    std::fflush(stdout);
  }
}

// VSS-RRT's handling of blocked extensions, one row per variant: load-independent counts
// (iterations, the share of extensions dropped because x_near's line to x_rand is blocked at
// once) next to the CPU times.
void variants(const BenchMap& m, int runs, double budget_ms) {
  std::printf("\n### VSS-RRT variants on %s (%d queries x %d seeds)\n\n", m.name.c_str(),
              static_cast<int>(m.queries.size()), runs);
  std::printf(
      "| extend candidates | narrow samples | NN bucket m | backoff m | refine rounds | success | "
      "<= 50 ms CPU | CPU median ms "
      "| CPU p99 ms | "
      "median iterations | p90 iterations | max iterations | extensions dropped (blocked at "
      "x_near), median share | smoothed / Theta* median, p90 |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  struct Cfg {
    int extend;
    double narrow;
    double bucket_m;
    double backoff_m = 0.1;
    int refine = 0;
  };
  // The literal rule (one candidate, uniform samples, x_new a hair before the obstacle), each
  // change alone, the defaults, and neighbours of the defaults.
  const Cfg cfgs[] = {{1, 0.0, 0.5, 0.005}, {1, 0.0, 0.5, 0.1},    {2, 0.0, 0.5, 0.005},
                      {1, 0.5, 0.5, 0.005}, {2, 0.5, 0.5, 0.005},  {2, 0.5, 0.5, 0.1},
                      {1, 0.5, 0.5, 0.1},   {2, 0.0, 0.5, 0.1},    {4, 0.5, 0.5, 0.1},
                      {2, 0.3, 0.5, 0.1},   {2, 0.5, 0.5, 0.05},   {2, 0.5, 0.5, 0.2},
                      {2, 0.5, 0.25, 0.1},  {2, 0.5, 0.5, 0.1, 1}, {2, 0.5, 0.5, 0.1, 3}};
  const char* pick = std::getenv("PLANNING_BENCH_VARIANT");  // one row only (profiling)
  int row_index = -1;
  for (const auto& c : cfgs) {
    ++row_index;
    if (pick != nullptr && std::atoi(pick) != row_index) continue;
    PlannerOptions o;
    o.extend_candidates = c.extend;
    o.narrow_sample_fraction = c.narrow;
    o.nn_bucket_size_m = c.bucket_m;
    o.obstacle_backoff_m = c.backoff_m;
    o.refine_rounds = c.refine;
    const Row row = run_ours(m, "vss-rrt", o, runs, budget_ms);
    if (std::getenv("PLANNING_BENCH_TAIL") != nullptr) {  // the slowest runs, for diagnosis
      std::vector<std::size_t> order(row.runs.size());
      for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
      std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
        return row.runs[a].iterations > row.runs[b].iterations;
      });
      for (std::size_t i = 0; i < std::min<std::size_t>(6, order.size()); ++i) {
        const auto& r = row.runs[order[i]];
        std::fprintf(stderr, "  tail: query %zu seed %zu: %.0f iterations, %.2f ms CPU\n",
                     order[i] / static_cast<std::size_t>(runs),
                     order[i] % static_cast<std::size_t>(runs) + 1, r.iterations, r.cpu_ms);
      }
    }
    std::vector<double> it;
    std::vector<double> cpu;
    std::vector<double> share;
    std::vector<double> ratio;
    int ok = 0;
    int ok50 = 0;
    for (const auto& r : row.runs) {
      cpu.push_back(r.cpu_ms);
      if (!r.ok) continue;
      ++ok;
      if (r.cpu_ms <= 50.0) ++ok50;
      it.push_back(r.iterations);
      share.push_back(r.extensions > 0.0 ? r.blocked / r.extensions : 0.0);
      if (r.reference) ratio.push_back(r.ratio);
    }
    std::printf(
        "| %d | %.2f | %.2f | %.3f | %d | %d/%d | %d | %s | %s | %s | %s | %s | %s | %s, %s |\n",
        c.extend, c.narrow, c.bucket_m, c.backoff_m, c.refine, ok,
        static_cast<int>(row.runs.size()), ok50, fmt(3, quantile(cpu, 0.5)).c_str(),
        fmt(3, quantile(cpu, 0.99)).c_str(), fmt(0, quantile(it, 0.5)).c_str(),
        fmt(0, quantile(it, 0.9)).c_str(), fmt(0, quantile(it, 1.0)).c_str(),
        fmt(3, quantile(share, 0.5)).c_str(), fmt(3, quantile(ratio, 0.5)).c_str(),
        fmt(3, quantile(ratio, 0.9)).c_str());
    std::fflush(stdout);
  }
}

// seed_after: PlannerOptions::replan_seed_after_iterations (0: the old path's chains seed the
// trees at once; the default: after that many iterations from scratch).
// The cost of the bound test alone (GlobalPlanner's refinement test), per query: the landmark
// bound, and the bounded A* (LengthBound::tighten) asked to vouch for a path of 1.0 times
// Theta* at the default 1.10 target, repeated (CPU time per call, expansions).
void bound_costs(const BenchMap& m) {
  std::printf("\n### Bound test on %s (per call, CPU)\n\n", m.name.c_str());
  std::printf(
      "| query | Theta* m | landmark bound / Theta* | crossing bound / Theta* | tightened / Theta* "
      "| expansions | landmark bound us | crossing bound us | tighten us |\n"
      "|---|---|---|---|---|---|---|---|---|\n");
  LengthBound bound(PlannerOptions{}.length_bound, m.grid.geometry());
  if (!bound.build(*m.map)) return;
  const double ratio = PlannerOptions{}.refine_target_ratio;
  const double res = m.grid.resolution();
  double total_us = 0.0;
  double total_old_us = 0.0;
  for (std::size_t qi = 0; qi < m.queries.size(); ++qi) {
    const GridPoint a = m.map->to_grid(m.queries[qi].start);
    const GridPoint b = m.map->to_grid(m.queries[qi].goal);
    const double theta = m.theta_m[qi] / res;
    if (theta <= 0.0 || m.map->segment_free(a, b)) continue;
    constexpr int kReps = 2000;
    double sink = 0.0;
    double c0 = thread_cpu_ms();
    for (int k = 0; k < kReps; ++k) sink += bound.lower_bound(a, b);
    const double lb_us = (thread_cpu_ms() - c0) * 1000.0 / kReps;
    const double lb = bound.lower_bound(a, b);
    c0 = thread_cpu_ms();
    for (int k = 0; k < kReps; ++k) sink += crossing_bound(*m.map, a, b, theta / ratio);
    const double cb_us = (thread_cpu_ms() - c0) * 1000.0 / kReps;
    const double cb = crossing_bound(*m.map, a, b, theta / ratio);
    c0 = thread_cpu_ms();
    double t = 0.0;
    for (int k = 0; k < kReps; ++k) t = bound.tighten(a, b, theta / ratio);
    const double t_us = (thread_cpu_ms() - c0) * 1000.0 / kReps;
    // The planner's cascade: landmarks, then the crossing bound, then the A* (for a path
    // of Theta*'s length); and the previous one, landmarks then the A*.
    const bool need = lb * ratio < theta;
    total_us += lb_us + (need ? cb_us + (std::max(lb, cb) * ratio < theta ? t_us : 0.0) : 0.0);
    total_old_us += lb_us + (need ? t_us : 0.0);
    std::printf("| q%zu %s | %.2f | %.3f | %.3f | %.3f | %d | %.3f | %.3f | %.2f |%s\n", qi,
                m.queries[qi].label.c_str(), theta * res, lb / theta, cb / theta, t / theta,
                lb * ratio < theta ? bound.expansions() : 0, lb_us, cb_us,
                lb * ratio < theta ? t_us : 0.0, sink < 0.0 ? " " : "");
  }
  std::printf(
      "\nsum over the queries: %.2f us (landmarks, crossing bound, A*); %.2f us (landmarks, "
      "A*)\n",
      total_us, total_old_us);
}

void replanning(BenchMap& m, int runs, double budget_ms, bool reuse,
                int seed_after = PlannerOptions{}.replan_seed_after_iterations) {
  // For each query: plan, then a 0.5 m box appears on the path halfway along it (as the local
  // costmap would see it: one obstacle point per 0.05 m cell) and the robot, now 1 m further
  // along, asks for a new path. Latency = replan(): overlay + relabel + search + smoothing.
  std::printf("\n### Replanning latency on %s (obstacle seen -> new path), %s", m.name.c_str(),
              reuse ? "reusing the old path" : "from scratch");
  if (reuse) std::printf(" after %d iterations from scratch", seed_after);
  std::printf("\n\n");
  PlannerOptions options;
  options.replan_reuse_path = reuse;
  options.replan_seed_after_iterations = seed_after;
  GlobalPlanner planner(options, m.grid.geometry());
  const Termination term{1'000'000'000,
                         std::chrono::microseconds(static_cast<long>(budget_ms * 1000)), nullptr};
  std::vector<double> total;
  std::vector<double> cpu;
  std::vector<double> overlay_wall;
  std::vector<double> iterations;
  int ok = 0;
  int tried = 0;
  int blocked_or_invalid = 0;
  for (const auto& q : m.queries) {
    m.map->clear_overlay();
    if (planner.solve(*m.map, q.start, q.goal, 1, term) != PlanStatus::kOk) continue;
    const std::vector<Point2D> path(planner.path().begin(), planner.path().end());
    double len = 0.0;
    for (std::size_t i = 1; i < path.size(); ++i) {
      len += std::hypot(path[i].x_m - path[i - 1].x_m, path[i].y_m - path[i - 1].y_m);
    }
    const auto at = [&](double s) {
      for (std::size_t i = 1; i < path.size(); ++i) {
        const double l = std::hypot(path[i].x_m - path[i - 1].x_m, path[i].y_m - path[i - 1].y_m);
        if (s <= l && l > 0.0) {
          const double t = s / l;
          return Point2D{path[i - 1].x_m + t * (path[i].x_m - path[i - 1].x_m),
                         path[i - 1].y_m + t * (path[i].y_m - path[i - 1].y_m)};
        }
        s -= l;
      }
      return path.back();
    };
    if (len < 3.0) continue;
    const Point2D mid = at(0.5 * len);
    const Point2D robot = at(1.0);
    std::vector<Point2D> box;
    for (double dx = -0.25; dx <= 0.25 + 1e-9; dx += 0.05) {
      for (double dy = -0.25; dy <= 0.25 + 1e-9; dy += 0.05)
        box.push_back({mid.x_m + dx, mid.y_m + dy});
    }
    for (int seed = 1; seed <= runs; ++seed) {
      // Each replan starts from the original path (the one the box blocks), not the last
      // replan's, which already goes around it.
      m.map->clear_overlay();
      (void)planner.solve(*m.map, q.start, q.goal, 1, term);
      ++tried;
      const double c0 = thread_cpu_ms();
      const auto t0 = Clock::now();
      const auto s =
          planner.replan(*m.map, robot, q.goal, box, static_cast<std::uint64_t>(seed), term);
      const double ms = ms_since(t0);
      cpu.push_back(thread_cpu_ms() - c0);
      overlay_wall.push_back(planner.stats().overlay_ms);
      iterations.push_back(static_cast<double>(planner.stats().iterations));
      if (s == PlanStatus::kOk) {
        ++ok;
        total.push_back(ms);
      } else if (s == PlanStatus::kUnreachable || s == PlanStatus::kInvalidGoal ||
                 s == PlanStatus::kInvalidStart) {
        ++blocked_or_invalid;  // the box closed the only way (e.g. on the ramp): answered at once
        total.push_back(ms);
      }
    }
  }
  m.map->clear_overlay();
  std::printf(
      "| replans | new path | unreachable / invalid (answered at once) | no path in budget | "
      "median ms | p99 ms | "
      "max ms | CPU median ms | CPU p99 ms | CPU max ms | overlay + relabel ms (wall) median, max "
      "| iterations median, p99, max |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  std::printf(
      "| %d | %d | %d | %d | %s | %s | %s | %s | %s | %s | %s, %s | %s, %s, %s |\n", tried, ok,
      blocked_or_invalid, tried - ok - blocked_or_invalid, fmt(3, quantile(total, 0.5)).c_str(),
      fmt(3, quantile(total, 0.99)).c_str(), fmt(3, quantile(total, 1.0)).c_str(),
      fmt(3, quantile(cpu, 0.5)).c_str(), fmt(3, quantile(cpu, 0.99)).c_str(),
      fmt(3, quantile(cpu, 1.0)).c_str(), fmt(3, quantile(overlay_wall, 0.5)).c_str(),
      fmt(3, quantile(overlay_wall, 1.0)).c_str(), fmt(0, quantile(iterations, 0.5)).c_str(),
      fmt(0, quantile(iterations, 0.99)).c_str(), fmt(0, quantile(iterations, 1.0)).c_str());
}

}  // namespace

int main(int argc, char** argv) {
  int runs = 10;
  double budget_ms = 50.0;
  bool quick = false;
  bool want_variants = false;
  bool want_bound = false;  // --bound: the bound test's cost per query
  bool vss_only = false;
  double refine_target = PlannerOptions{}.refine_target_ratio;
  bool want_replanning = false;
  std::string only;
  std::vector<BenchMap> maps_in;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto need = [&](const char* what) {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "planning_bench: %s needs a value\n", what);
        std::exit(2);
      }
      return std::string(argv[++i]);
    };
    if (a == "--map") {
      const std::string path = need("--map");
      auto g = maps::load_map(path);
      if (!g) {
        std::fprintf(stderr, "planning_bench: %s\n", g.error().c_str());
        return 2;
      }
      maps_in.push_back(BenchMap{path, std::move(*g), 0.32, {}, nullptr, {}, {}});
    } else if (a == "--radius") {
      if (maps_in.empty()) {
        std::fprintf(stderr, "planning_bench: --radius follows a --map\n");
        return 2;
      }
      maps_in.back().radius_m = std::atof(need("--radius").c_str());
    } else if (a == "--runs") {
      runs = std::max(1, std::atoi(need("--runs").c_str()));
    } else if (a == "--budget-ms") {
      budget_ms = std::atof(need("--budget-ms").c_str());
    } else if (a == "--quick") {
      quick = true;
    } else if (a == "--replanning") {
      want_replanning = true;
    } else if (a == "--bound") {
      want_bound = true;
    } else if (a == "--variants") {
      want_variants = true;
    } else if (a == "--vss-only") {
      vss_only = true;
    } else if (a == "--refine-target") {
      refine_target = std::atof(need("--refine-target").c_str());
    } else if (a == "--only") {
      only = need("--only");
    } else {
      std::fprintf(
          stderr,
          "usage: planning_bench [--map MAP.yaml [--radius M]]... [--runs N] "
          "[--budget-ms MS] [--quick] [--only SUBSTRING] [--variants] [--replanning] [--bound] "
          "[--vss-only] [--refine-target RATIO]\n");
      return 2;
    }
  }
  if (quick) runs = std::min(runs, 3);

  std::vector<BenchMap> all;
  {
    std::string err;
    BenchMap cafe{"cafe (truth, 0.05 m)",
                  testing::cafe_traversable(&err),
                  0.32,
                  testing::cafe_queries(),
                  nullptr,
                  {},
                  {}};
    if (cafe.grid.width() == 0) {
      std::fprintf(stderr, "planning_bench: café world: %s\n", err.c_str());
      return 1;
    }
    all.push_back(std::move(cafe));
  }
  for (const auto& name : testing::movingai_names()) {
    const auto path = testing::movingai_path(name);
    if (!std::ifstream(path)) {
      std::fprintf(stderr, "planning_bench: %s absent, skipped\n", path.c_str());
      continue;
    }
    auto g = load_movingai_map(path, 0.05);
    if (!g) {
      std::fprintf(stderr, "planning_bench: %s\n", g.error().c_str());
      return 1;
    }
    // 0.05 m cells: corridors are 1-4 cells wide, so the MovingAI maps are point-robot maps.
    all.push_back(BenchMap{name, std::move(*g), 0.0, {}, nullptr, {}, {}});
  }
  for (auto& m : maps_in) all.push_back(std::move(m));
  if (!only.empty()) {
    std::erase_if(all, [&](const BenchMap& m) { return m.name.find(only) == std::string::npos; });
    if (all.empty()) {
      std::fprintf(stderr, "planning_bench: no map name contains '%s'\n", only.c_str());
      return 2;
    }
  }
  for (auto& m : all) {
    if (!prepare(m)) return 1;
  }
#ifdef INCLINE_HAVE_OMPL
  ompl::msg::setLogLevel(ompl::msg::LOG_NONE);
  ompl::RNG::setSeed(1);
#endif

  std::printf(
      "## Global planner benchmark\n\n%d seeds per query, budget %.0f ms per query; time = "
      "search + smoothing (OMPL: solve + simplifySolution). Ratios against Theta* "
      "(any-angle) and 8-connected A* on the same map and footprint.\n\n",
      runs, budget_ms);
  print_header();
  if (want_replanning) {  // the replanning section alone, on the café
    replanning(all.front(), runs, budget_ms, false);
    replanning(all.front(), runs, budget_ms, true, 0);
    replanning(all.front(), runs, budget_ms, true);
    return 0;
  }
  if (want_bound) {
    for (const auto& m : all) bound_costs(m);
    return 0;
  }
  if (want_variants) {
    for (const auto& m : all) variants(m, runs, budget_ms);
    return 0;
  }
  for (const auto& m : all) {
    std::fprintf(stderr, "== %s (%zu queries)\n", m.name.c_str(), m.queries.size());
    if (m.queries.empty()) continue;
    const double res = m.grid.resolution();
    {
      PlannerOptions defaults;
      defaults.refine_target_ratio = refine_target;
      print_row(run_ours(m, "vss-rrt", defaults, runs, budget_ms));
      PlannerOptions first;  // the planner before bound-tested refinement: the first path only
      first.refine_rounds = 0;
      print_row(run_ours(m, "vss-rrt, first path only", first, runs, budget_ms));
      PlannerOptions always;  // 3 rounds whatever the bound says (the old opt-in --refine 3)
      always.refine_target_ratio = 0.0;
      print_row(run_ours(m, "vss-rrt + 3 rounds, untested", always, runs, budget_ms));
    }
    if (vss_only) continue;
    // The baselines as in the paper: their first path, smoothed.
    print_row(
        run_ours(m, "rrt (40 cells)",
                 PlannerOptions{.kind = PlannerKind::kRrt, .step_m = 40 * res, .refine_rounds = 0},
                 runs, budget_ms));
    print_row(run_ours(
        m, "rrt-connect (40 cells)",
        PlannerOptions{.kind = PlannerKind::kRrtConnect, .step_m = 40 * res, .refine_rounds = 0},
        runs, budget_ms));
#ifdef INCLINE_HAVE_OMPL
    print_row(run_ompl(m, false, runs, budget_ms));
    print_row(run_ompl(m, true, runs, budget_ms));
#else
    std::fprintf(stderr, "  (OMPL not found at configure time: no OMPL rows)\n");
#endif
  }
  if (only.empty()) {  // both on the café map, the first one
    fig7(all.front(), runs, budget_ms);
    replanning(all.front(), runs, budget_ms, false);
    replanning(all.front(), runs, budget_ms, true, 0);
    replanning(all.front(), runs, budget_ms, true);
  }
  return 0;
}
