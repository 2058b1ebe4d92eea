// `incline plan MAP.yaml --start X,Y --goal X,Y [--planner vss-rrt|rrt|rrt-connect] [--step M]
// [--runs N] [--seed S] [--json]`: global planning on a map_server map (../shared/spec/cli.md).
// Each run plans with its own seed (S, S+1, ...); time_ms is the planning time alone (search +
// smoothing); map loading, the distance field and the component labelling are setup_ms.
// Exit 0 when every run found a path, 2 for bad arguments, a bad map file or an invalid start
// or goal, 1 when a run failed (unreachable, timeout).

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/app/cli_util.h"
#include "core/app/command.h"
#include "core/planning/footprint_map.h"
#include "core/planning/global_planner.h"
#include "maps/grid/map_io.h"

namespace incline::core::app {

namespace {

namespace pl = incline::core::planning;
using Clock = std::chrono::steady_clock;

struct PlanArgs {
  std::string map;
  std::string start;
  std::string goal;
  std::string planner = "vss-rrt";
  std::optional<double> step_m;
  int runs = 1;
  std::uint64_t seed = 1;
  double radius_m = 0.32;
  double time_limit_ms = 1000.0;
  std::int64_t max_iterations = 1'000'000;
  int refine = pl::PlannerOptions{}.refine_rounds;
  bool json = false;
};

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// "X,Y" in metres; throws InputError naming the option.
core::Point2D parse_point(const std::string& text, const char* option) {
  const auto comma = text.find(',');
  const auto bad = [&] {
    return InputError(std::string(option) + " '" + text +
                      "': expected X,Y in metres (e.g. 1.0,2.5)");
  };
  if (comma == std::string::npos) throw bad();
  const auto number = [&](std::string_view s) {
    while (!s.empty() && s.front() == ' ') s.remove_prefix(1);
    while (!s.empty() && s.back() == ' ') s.remove_suffix(1);
    double v = 0.0;
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (s.empty() || ec != std::errc() || ptr != s.data() + s.size() || !std::isfinite(v))
      throw bad();
    return v;
  };
  const std::string_view all(text);
  return {number(all.substr(0, comma)), number(all.substr(comma + 1))};
}

// Nearest-rank quantile; nullopt when empty.
std::optional<double> quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::nullopt;
  std::sort(v.begin(), v.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(v.size())));
  return v[std::min(v.size() - 1, rank == 0 ? 0 : rank - 1)];
}

nlohmann::json or_null(const std::optional<double>& v) {
  return v ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

std::string describe_invalid(const char* what, const core::Point2D& p, pl::PointValidity v,
                             const pl::FootprintMap& map) {
  char buf[256];
  if (v == pl::PointValidity::kTooClose) {
    std::snprintf(buf, sizeof buf,
                  "%s (%.3f, %.3f) is too close to an obstacle: %.2f m from the nearest blocked "
                  "cell, the footprint radius is %.2f m",
                  what, p.x_m, p.y_m, map.clearance_m(p), map.options().footprint_radius_m);
  } else {
    std::snprintf(buf, sizeof buf, "%s (%.3f, %.3f) is %s", what, p.x_m, p.y_m, pl::to_string(v));
  }
  return buf;
}

int run_plan_command(const PlanArgs& a) {
  pl::PlannerKind kind = pl::PlannerKind::kVssRrt;
  if (!pl::parse_planner_kind(a.planner, kind)) {
    throw InputError("--planner '" + a.planner + "': expected vss-rrt, rrt or rrt-connect");
  }
  if (a.step_m && kind == pl::PlannerKind::kVssRrt) {
    throw InputError("--step applies to rrt and rrt-connect (vss-rrt chooses its own step)");
  }
  if (a.step_m && !(*a.step_m > 0.0 && std::isfinite(*a.step_m))) {
    throw InputError("--step must be a positive length in metres");
  }
  if (a.runs < 1) throw InputError("--runs must be at least 1");
  if (!(a.radius_m >= 0.0 && std::isfinite(a.radius_m))) {
    throw InputError("--radius must be a non-negative length in metres");
  }
  if (!(a.time_limit_ms > 0.0 && std::isfinite(a.time_limit_ms))) {
    throw InputError("--time-limit-ms must be positive");
  }
  if (a.max_iterations < 1) throw InputError("--max-iterations must be at least 1");
  if (a.refine < 0) throw InputError("--refine must be 0 or more");
  const core::Point2D start = parse_point(a.start, "--start");
  const core::Point2D goal = parse_point(a.goal, "--goal");

  const auto t_setup = Clock::now();
  auto grid = maps::load_map(a.map);
  if (!grid) throw InputError(grid.error());
  pl::FootprintMap map(pl::FootprintMapOptions{.footprint_radius_m = a.radius_m});
  if (const auto s = map.set_map(*grid); s != pl::MapStatus::kOk) {
    throw InputError(a.map + ": " + pl::to_string(s));
  }
  pl::PlannerOptions options;
  options.kind = kind;
  if (a.step_m) options.step_m = *a.step_m;
  options.refine_rounds = a.refine;
  pl::GlobalPlanner planner(options, grid->geometry());
  (void)planner.prepare(map);  // the length bound refinement is tested against (once per map)
  const double setup_ms = ms_since(t_setup);

  const pl::Termination term{
      a.max_iterations, std::chrono::nanoseconds(static_cast<std::int64_t>(a.time_limit_ms * 1e6)),
      nullptr};
  nlohmann::json runs = nlohmann::json::array();
  std::vector<double> times;
  std::vector<double> iterations;
  std::vector<double> lengths;
  std::vector<double> smoothed;
  pl::PlanStatus first = pl::PlanStatus::kOk;
  int ok = 0;
  std::vector<core::Point2D> first_path;
  Progress progress("plan", static_cast<double>(a.runs));  // quiet unless stdout is a TTY
  for (int r = 0; r < a.runs; ++r) {
    progress.update(r);
    const std::uint64_t seed = a.seed + static_cast<std::uint64_t>(r);
    const auto t0 = Clock::now();
    const auto status = planner.solve(map, start, goal, seed, term);
    const double ms = ms_since(t0);
    const auto& st = planner.stats();
    if (r == 0) first = status;
    nlohmann::json run = {{"seed", seed},
                          {"status", pl::to_string(status)},
                          {"time_ms", ms},
                          {"iterations", st.iterations},
                          {"extensions", st.extensions},
                          {"extensions_blocked", st.extensions_blocked}};
    times.push_back(ms);
    if (status == pl::PlanStatus::kOk) {
      ++ok;
      run["length_m"] = st.raw_length_m;
      run["smoothed_length_m"] = st.smoothed_length_m;
      iterations.push_back(static_cast<double>(st.iterations));
      lengths.push_back(st.raw_length_m);
      smoothed.push_back(st.smoothed_length_m);
      if (first_path.empty()) first_path.assign(planner.path().begin(), planner.path().end());
    } else {
      run["length_m"] = nullptr;
      run["smoothed_length_m"] = nullptr;
    }
    runs.push_back(run);
    if (status == pl::PlanStatus::kInvalidStart || status == pl::PlanStatus::kInvalidGoal) break;
  }
  progress.finish();

  const int n = static_cast<int>(runs.size());
  const auto& g = grid->geometry();
  std::fprintf(
      stderr, "incline plan: %s on %s (%dx%d cells of %.3f m), footprint %.2f m, setup %.1f ms\n",
      a.planner.c_str(), a.map.c_str(), g.width, g.height, g.resolution_m, a.radius_m, setup_ms);
  int exit_code = kExitOk;
  if (first == pl::PlanStatus::kInvalidStart || first == pl::PlanStatus::kInvalidGoal) {
    const bool s = first == pl::PlanStatus::kInvalidStart;
    std::fprintf(
        stderr, "incline plan: %s: %s\n", a.map.c_str(),
        describe_invalid(s ? "start" : "goal", s ? start : goal,
                         s ? planner.stats().start_validity : planner.stats().goal_validity, map)
            .c_str());
    exit_code = kExitBadInput;
  } else {
    const auto med = quantile(times, 0.5);
    const auto p99 = quantile(times, 0.99);
    std::fprintf(stderr, "  %d/%d runs found a path; planning time median %.3f ms, p99 %.3f ms\n",
                 ok, n, med.value_or(0.0), p99.value_or(0.0));
    if (ok > 0) {
      std::fprintf(stderr, "  median length %.2f m, %.2f m smoothed; first path (%zu waypoints):",
                   quantile(lengths, 0.5).value_or(0.0), quantile(smoothed, 0.5).value_or(0.0),
                   first_path.size());
      for (const auto& p : first_path) std::fprintf(stderr, " (%.2f, %.2f)", p.x_m, p.y_m);
      std::fprintf(stderr, "\n");
    }
    if (ok < n) {
      std::fprintf(stderr, "  first run: %s%s\n", pl::to_string(first),
                   first == pl::PlanStatus::kUnreachable
                       ? " (start and goal lie in different free regions for this footprint)"
                       : "");
      exit_code = kExitFailed;
    }
  }

  if (a.json) {
    nlohmann::json j;
    j["planner"] = a.planner;
    j["map"] = a.map;
    j["start"] = {start.x_m, start.y_m};
    j["goal"] = {goal.x_m, goal.y_m};
    j["status"] = pl::to_string(first);
    j["setup_ms"] = setup_ms;
    j["runs"] = runs;
    j["summary"] = {{"runs", n},
                    {"success_rate", n > 0 ? static_cast<double>(ok) / n : 0.0},
                    {"median_ms", or_null(quantile(times, 0.5))},
                    {"p99_ms", or_null(quantile(times, 0.99))},
                    {"median_iterations", or_null(quantile(iterations, 0.5))},
                    {"median_length_m", or_null(quantile(lengths, 0.5))},
                    {"median_smoothed_length_m", or_null(quantile(smoothed, 0.5))}};
    std::printf("%s\n", j.dump().c_str());
  }
  return exit_code;
}

}  // namespace

Command register_plan(CLI::App& parent) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* sub = parent.add_subcommand(
      "plan", "Global planning on a map_server map: per-run time, iterations, path length");
  sub->add_option("MAP", args->map, "map_server YAML (black occupied, white free, grey unknown)")
      ->required();
  sub->add_option("--start", args->start, "start X,Y in metres (map frame)")->required();
  sub->add_option("--goal", args->goal, "goal X,Y in metres (map frame)")->required();
  sub->add_option("--planner", args->planner,
                  "vss-rrt (variable step, the paper's), rrt (fixed step, two trees) or "
                  "rrt-connect (fixed step)")
      ->capture_default_str();
  sub->add_option("--step", args->step_m, "step σ in metres of rrt and rrt-connect (default 1.0)");
  sub->add_option("--runs", args->runs, "number of runs, seeds S, S+1, ...")->capture_default_str();
  sub->add_option("--seed", args->seed, "seed of the first run")->capture_default_str();
  sub->add_option("--radius", args->radius_m, "robot footprint radius in metres")
      ->capture_default_str();
  sub->add_option("--time-limit-ms", args->time_limit_ms, "planning time budget per run")
      ->capture_default_str();
  sub->add_option("--max-iterations", args->max_iterations, "iteration budget per run")
      ->capture_default_str();
  sub->add_option("--refine", args->refine,
                  "up to N more searches after the first path while it may be over 1.10x the "
                  "optimum (against a lower bound), keeping the shortest; 0: first path only")
      ->capture_default_str();
  sub->add_flag("--json", args->json, "print one JSON object on stdout");
  return {sub, [args] { return run_plan_command(*args); }};
}

}  // namespace incline::core::app
