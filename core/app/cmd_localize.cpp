// `incline localize LOG --map MAP.yaml --out TRAJ.txt [--odom-noise A1,A2,A3,A4] [--seed S]`
// (../shared/spec/cli.md): offline AMCL on a CARMEN log against a map_server map. Odometry
// comes from the log's odometry poses, with seeded motion-model noise when --odom-noise is
// given; the estimate at every scan is written as `timestamp x y theta`, and the error
// against the log's own poses (the reference of a corrected log) is reported.

#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "core/app/command.h"
#include "core/localization/log_localizer.h"
#include "maps/carmen/carmen_log.h"
#include "maps/grid/map_io.h"

namespace incline::core::app {
namespace {

// "a,b,c" → exactly n finite numbers, or an InputError naming the option.
std::vector<double> parse_list(const std::string& text, std::size_t n, const char* option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      std::size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() || !std::isfinite(v)) throw std::invalid_argument(item);
      out.push_back(v);
    } catch (const std::exception&) {
      throw InputError(std::string(option) + ": '" + item + "' is not a number");
    }
  }
  if (out.size() != n) {
    throw InputError(std::string(option) + ": expected " + std::to_string(n) +
                     " comma-separated numbers, got '" + text + "'");
  }
  return out;
}

struct Args {
  std::string log;
  std::string map;
  std::string out;
  std::string odom_noise;
  std::string filter_alphas;
  std::string init;
  std::string particles;
  std::uint64_t seed = 1;
  bool global = false;
  bool json = false;
};

int run(const Args& a) {
  auto log = maps::read_carmen_log(a.log);
  if (!log) throw InputError(log.error());
  for (const auto& w : log->warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  auto map = maps::load_map(a.map);
  if (!map) throw InputError(map.error());

  LogLocalizationOptions o;
  o.noise_seed = a.seed;
  o.amcl.seed = a.seed;
  // The filter's own motion noise: the injected noise if given (it knows the model), never
  // below 0.01 so that perfect odometry still lets the cloud breathe.
  double alphas[4] = {0.01, 0.01, 0.01, 0.01};
  if (!a.odom_noise.empty()) {
    const auto v = parse_list(a.odom_noise, 4, "--odom-noise");
    for (double x : v) {
      if (x < 0.0) throw InputError("--odom-noise: alphas must be >= 0");
    }
    o.odom_noise = MotionModelOptions{v[0], v[1], v[2], v[3]};
    for (int i = 0; i < 4; ++i) alphas[i] = std::max(alphas[i], v[static_cast<std::size_t>(i)]);
  }
  if (!a.filter_alphas.empty()) {
    const auto v = parse_list(a.filter_alphas, 4, "--filter-alphas");
    for (int i = 0; i < 4; ++i) {
      if (v[static_cast<std::size_t>(i)] < 0.0) throw InputError("--filter-alphas: must be >= 0");
      alphas[i] = v[static_cast<std::size_t>(i)];
    }
  }
  o.amcl.motion = {alphas[0], alphas[1], alphas[2], alphas[3]};
  if (!a.particles.empty()) {
    const auto v = parse_list(a.particles, 2, "--particles");
    if (v[0] < 1 || v[1] < v[0] || v[1] > 1e6 || std::floor(v[0]) != v[0] ||
        std::floor(v[1]) != v[1]) {
      throw InputError("--particles: need integers 1 <= MIN <= MAX <= 1000000");
    }
    o.amcl.min_particles = static_cast<int>(v[0]);
    o.amcl.max_particles = static_cast<int>(v[1]);
  }
  if (!a.init.empty()) {
    const auto v = parse_list(a.init, 3, "--init");
    o.initial_pose = Pose2D{v[0], v[1], v[2]};
  }
  o.global = a.global;

  std::fprintf(stderr, "localize: %zu scans from %s on %s (%dx%d cells, %.3f m)\n",
               log->scans.size(), a.log.c_str(), a.map.c_str(), map->width(), map->height(),
               map->resolution());
  auto r = localize_log(*log, *map, o);
  if (!r) throw InputError(a.log + ": " + r.error());
  if (auto w = maps::write_trajectory(a.out, r->trajectory); !w) throw InputError(w.error());

  constexpr double kDeg = 180.0 / std::numbers::pi;
  std::fprintf(stderr,
               "localize: %d filter updates, mean %.0f us (max %.0f us); %d scans lost\n"
               "  error vs the log's poses: RMS %.3f m, %.2f deg; max %.3f m\n"
               "  localized from scan %d; error stays < %.2f m from scan %d "
               "(RMS after: %.3f m, %.2f deg)\n"
               "  odometry alone: RMS %.3f m\n"
               "  wrote %s\n",
               r->filter_updates, r->mean_update_us, r->max_update_us, r->lost_scans,
               r->rms_error_m, r->rms_error_yaw_rad * kDeg, r->max_error_m,
               r->first_localized_index, o.converged_error_m, r->converged_index,
               r->rms_error_after_convergence_m, r->rms_error_yaw_after_convergence_rad * kDeg,
               r->odometry_rms_error_m, a.out.c_str());
  if (a.json) {
    nlohmann::json j;
    j["log"] = a.log;
    j["map"] = a.map;
    j["out"] = a.out;
    j["scans"] = r->scans;
    j["filter_updates"] = r->filter_updates;
    j["lost_scans"] = r->lost_scans;
    j["seed"] = a.seed;
    j["global"] = a.global;
    j["odom_noise"] = o.odom_noise
                          ? nlohmann::json::array({o.odom_noise->alpha1, o.odom_noise->alpha2,
                                                   o.odom_noise->alpha3, o.odom_noise->alpha4})
                          : nlohmann::json(nullptr);
    j["particles"] = {o.amcl.min_particles, o.amcl.max_particles};
    j["rms_error_m"] = r->rms_error_m;
    j["rms_error_deg"] = r->rms_error_yaw_rad * kDeg;
    j["max_error_m"] = r->max_error_m;
    j["first_localized_index"] = r->first_localized_index;
    j["converged_index"] = r->converged_index;
    j["rms_error_after_convergence_m"] = r->rms_error_after_convergence_m;
    j["rms_error_after_convergence_deg"] = r->rms_error_yaw_after_convergence_rad * kDeg;
    j["odometry_rms_error_m"] = r->odometry_rms_error_m;
    j["mean_update_us"] = r->mean_update_us;
    j["max_update_us"] = r->max_update_us;
    std::printf("%s\n", j.dump().c_str());
  }
  return kExitOk;
}

}  // namespace

Command register_localize(CLI::App& parent) {
  auto args = std::make_shared<Args>();
  auto* sub = parent.add_subcommand(
      "localize", "Offline AMCL on a CARMEN log against a map; writes the estimated trajectory");
  sub->add_option("LOG", args->log, "CARMEN log (FLASER lines with odometry poses)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--map", args->map, "map_server YAML of the map")->required();
  sub->add_option("--out", args->out, "trajectory file to write: timestamp x y theta")->required();
  sub->add_option("--odom-noise", args->odom_noise,
                  "A1,A2,A3,A4: add seeded odometry noise with these motion-model alphas");
  sub->add_option("--seed", args->seed, "seed of the noise and of the filter (default 1)");
  sub->add_option("--filter-alphas", args->filter_alphas,
                  "A1,A2,A3,A4: the filter's motion-model alphas (default: the noise, >= 0.01)");
  sub->add_option("--particles", args->particles, "MIN,MAX particle counts (default 500,2000)");
  sub->add_option("--init", args->init,
                  "X,Y,THETA: initial pose (default: the first scan's logged pose)");
  sub->add_flag("--global", args->global, "start from global localization over free space");
  sub->add_flag("--json", args->json, "print the summary as one JSON object on stdout");
  return {sub, [args] { return run(*args); }};
}

}  // namespace incline::core::app
