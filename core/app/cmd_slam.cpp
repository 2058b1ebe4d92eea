// `incline slam LOG --out TRAJ.txt [--map MAP.yaml] [--known-poses] [--json]`: offline 2D SLAM
// on a CARMEN log (../shared/spec/cli.md). TRAJ.txt holds `timestamp x y theta` for every
// scan, the optimised laser poses; --map writes a map_server PGM+YAML beside it; with
// --known-poses the log's own poses are used and no SLAM runs.

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "core/app/cli_util.h"
#include "core/app/command.h"
#include "maps/carmen/carmen_log.h"
#include "maps/grid/map_io.h"
#include "maps/slam2d/grid_builder.h"
#include "maps/slam2d/offline_slam.h"

namespace incline::core::app {

namespace {

struct SlamArgs {
  std::string log;
  std::string out;
  std::string map;
  bool known_poses = false;
  bool json = false;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5);
  return v[std::min(k, v.size() - 1)];
}

int run_slam_command(const SlamArgs& a) {
  using namespace incline::maps;
  if (!a.map.empty() && (a.map.size() < 6 || a.map.substr(a.map.size() - 5) != ".yaml")) {
    throw InputError("--map " + a.map + ": must end in .yaml");
  }
  auto log = read_carmen_log(a.log);
  if (!log) throw InputError(log.error());
  for (const auto& w : log->warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (log->skipped_lines > 0) {
    std::fprintf(stderr, "incline slam: %d malformed line%s skipped\n", log->skipped_lines,
                 log->skipped_lines == 1 ? "" : "s");
  }

  slam2d::OfflineResult result;
  if (a.known_poses) {
    result = slam2d::known_poses(*log);
  } else {
    Progress progress("slam", static_cast<double>(log->scans.size()));
    result = slam2d::run_slam(*log, slam2d::Slam2DOptions{},
                              [&](int done, int) { progress.update(done); });
    progress.finish();
  }
  for (const auto& w : result.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  if (result.trajectory.empty()) {
    throw InputError(a.log + ": no usable laser scans");
  }
  if (auto w = write_trajectory(a.out, result.trajectory); !w) {
    std::fprintf(stderr, "incline slam: %s\n", w.error().c_str());
    return kExitFailed;
  }
  if (!a.map.empty()) {
    std::vector<core::Pose2D> poses;
    poses.reserve(result.trajectory.size());
    for (const auto& t : result.trajectory) poses.push_back(t.pose);
    auto grid = slam2d::build_occupancy_grid(poses, result.scans);
    if (!grid) {
      std::fprintf(stderr, "incline slam: %s\n", grid.error().c_str());
      return kExitFailed;
    }
    if (auto s = save_map(*grid, a.map); !s) {
      std::fprintf(stderr, "incline slam: %s\n", s.error().c_str());
      return kExitFailed;
    }
  }

  const auto& st = result.statistics;
  const double p99_ms = 1e3 * percentile(result.scan_time_s, 0.99);
  const double p99_cpu_ms = 1e3 * percentile(result.scan_cpu_s, 0.99);
  std::fprintf(stderr, "incline slam: %zu scans -> %s%s%s\n", result.trajectory.size(),
               a.out.c_str(), a.map.empty() ? "" : ", map ", a.map.c_str());
  if (!a.known_poses) {
    std::fprintf(stderr,
                 "  %d nodes, %d loop closures accepted (%d attempts, %d rejected: %d match, "
                 "%d covariance, %d inconsistent, %d residual), %d match failures\n"
                 "  %.2f s (%.2f s CPU), %.2f ms per scan at p99 (%.2f ms CPU)\n",
                 st.nodes, st.loops_accepted, st.loop_attempts,
                 st.loops_rejected_match + st.loops_rejected_covariance +
                     st.loops_rejected_inconsistent + st.loops_rejected_residual,
                 st.loops_rejected_match, st.loops_rejected_covariance,
                 st.loops_rejected_inconsistent, st.loops_rejected_residual, st.match_failures,
                 result.total_time_s, result.total_cpu_s, p99_ms, p99_cpu_ms);
  }
  if (a.json) {
    nlohmann::json j;
    j["log"] = a.log;
    j["trajectory"] = a.out;
    j["map"] = a.map.empty() ? nlohmann::json(nullptr) : nlohmann::json(a.map);
    j["mode"] = a.known_poses ? "known_poses" : "slam";
    j["scans"] = result.trajectory.size();
    j["skipped_lines"] = log->skipped_lines;
    j["skipped_scans"] = result.warnings.size();
    if (!a.known_poses) {
      j["nodes"] = st.nodes;
      j["match_failures"] = st.match_failures;
      j["loop_closures"] = {{"attempts", st.loop_attempts},
                            {"accepted", st.loops_accepted},
                            {"accepted_in_groups", st.loops_accepted_in_groups},
                            {"rejected_match", st.loops_rejected_match},
                            {"rejected_covariance", st.loops_rejected_covariance},
                            {"rejected_inconsistent", st.loops_rejected_inconsistent},
                            {"rejected_residual", st.loops_rejected_residual}};
      j["optimizations"] = st.optimizations;
      j["stage_s"] = {{"local_map", st.local_map_s},     {"local_match", st.local_match_s},
                      {"loop_map", st.loop_map_s},       {"loop_match", st.loop_match_s},
                      {"consistency", st.consistency_s}, {"optimize", st.optimize_s}};
      j["time_s"] = result.total_time_s;
      j["cpu_s"] = result.total_cpu_s;
      j["scan_cpu_ms_p50"] = 1e3 * percentile(result.scan_cpu_s, 0.5);
      j["scan_cpu_ms_p99"] = p99_cpu_ms;
      j["scan_cpu_ms_max"] = 1e3 * percentile(result.scan_cpu_s, 1.0);
      j["scan_ms_p50"] = 1e3 * percentile(result.scan_time_s, 0.5);
      j["scan_ms_p99"] = p99_ms;
      j["scan_ms_max"] = 1e3 * percentile(result.scan_time_s, 1.0);
    }
    std::printf("%s\n", j.dump().c_str());
  }
  return kExitOk;
}

}  // namespace

Command register_slam(CLI::App& parent) {
  auto args = std::make_shared<SlamArgs>();
  CLI::App* sub = parent.add_subcommand(
      "slam", "Offline 2D SLAM on a CARMEN log: optimised laser pose per scan, optional map");
  sub->add_option("LOG", args->log, "CARMEN log (FLASER lines; ODOM and ROBOTLASER1 tolerated)")
      ->required();
  sub->add_option("--out", args->out, "trajectory file to write: 'timestamp x y theta' per scan")
      ->required();
  sub->add_option("--map", args->map, "also write a map_server map (MAP.yaml + MAP.pgm)");
  sub->add_flag("--known-poses", args->known_poses,
                "no SLAM: use the log's laser poses (trajectory and map from them)");
  sub->add_flag("--json", args->json, "print a JSON summary on stdout");
  return {sub, [args] { return run_slam_command(*args); }};
}

}  // namespace incline::core::app
