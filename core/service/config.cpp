#include "core/service/config.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <utility>

#include <yaml-cpp/yaml.h>

#ifndef INCLINE_INSTALLED_CONFIG_DIR
#define INCLINE_INSTALLED_CONFIG_DIR "/usr/share/incline/config"
#endif

namespace incline::core::service {
namespace {

namespace fs = std::filesystem;

constexpr double kInf = std::numeric_limits<double>::infinity();

/// A closed or half-open interval for a number: lo < v (open) or lo <= v (closed).
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;
  [[nodiscard]] bool contains(double v) const {
    return (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  }
  [[nodiscard]] std::string text() const {
    std::ostringstream s;
    s << (lo_open ? "(" : "[") << lo << ", " << hi << (hi_open ? ")" : "]");
    return s.str();
  }
};
Range positive(double hi = kInf) {
  return {0.0, hi, true, false};
}
Range nonneg(double hi = kInf) {
  return {0.0, hi, false, false};
}
Range closed(double lo, double hi) {
  return {lo, hi, false, false};
}
Range probability() {
  return {0.0, 1.0, false, false};
}
Range open_probability() {
  return {0.0, 1.0, true, true};
}

struct Ctx {
  std::string source;
  std::vector<std::string> errors;
  std::vector<std::string> defaulted;
  std::map<std::string, int> lines;  // dotted key → line, for cross-field errors

  void error(int line, const std::string& key, const std::string& what) {
    errors.push_back(source + ":" + std::to_string(line) + ": " + key + ": " + what);
  }
  void error_at(const std::string& key, const std::string& what) {
    const auto it = lines.find(key);
    if (it == lines.end()) {
      errors.push_back(source + ": " + key + " (default): " + what);  // not in the file
    } else {
      error(it->second, key, what);
    }
  }
};

int line_of(const YAML::Node& n) {
  return n.Mark().line >= 0 ? n.Mark().line + 1 : 0;
}

// One mapping of the file: knows its keys, hands out typed values, and reports every key
// nobody asked for as unknown.
class Section {
 public:
  Section(Ctx& ctx, const YAML::Node& node, std::string path, int line)
      : ctx_(ctx), path_(std::move(path)), line_(line) {
    if (!node.IsDefined() || node.IsNull()) return;  // absent: everything keeps its default
    if (!node.IsMap()) {
      ctx_.error(line_of(node), path_.empty() ? "(top level)" : path_, "expected a mapping");
      return;
    }
    for (auto it = node.begin(); it != node.end(); ++it) {
      const YAML::Node k = it->first;  // a copy: it->first lives in a temporary
      const std::string name = k.IsScalar() ? k.Scalar() : std::string("?");
      const int l = line_of(k);
      bool dup = false;
      for (const auto& e : entries_) dup = dup || e.name == name;
      if (dup) {
        ctx_.error(l, dotted(name), "duplicate key");
        continue;
      }
      entries_.push_back({name, l, it->second, false});
      ctx_.lines[dotted(name)] = l;
    }
  }

  void finish() {
    for (const auto& e : entries_) {
      if (!e.used) ctx_.error(e.line, dotted(e.name), "unknown key");
    }
  }

  Section sub(const char* key) {
    Entry* e = take(key);
    if (e == nullptr)
      return Section(ctx_, YAML::Node(YAML::NodeType::Undefined), dotted(key), line_);
    return Section(ctx_, e->value, dotted(key), e->line);
  }

  void number(const char* key, double& v, Range r) {
    Entry* e = take(key);
    if (e == nullptr) return;
    double x = 0.0;
    if (!scalar_number(*e, key, x)) return;
    if (!r.contains(x)) {
      ctx_.error(e->line, dotted(key), "out of range " + r.text() + ": " + e->value.Scalar());
      return;
    }
    v = x;
  }

  template <class Int>
  void integer(const char* key, Int& v, long long lo, long long hi) {
    Entry* e = take(key);
    if (e == nullptr) return;
    long long x = 0;
    if (!e->value.IsScalar() || !parse_int(e->value.Scalar(), x)) {
      ctx_.error(e->line, dotted(key), "expected an integer, got '" + scalar_text(*e) + "'");
      return;
    }
    if (x < lo || x > hi) {
      ctx_.error(e->line, dotted(key),
                 "out of range [" + std::to_string(lo) + ", " + std::to_string(hi) +
                     "]: " + e->value.Scalar());
      return;
    }
    v = static_cast<Int>(x);
  }

  void flag(const char* key, bool& v) {
    Entry* e = take(key);
    if (e == nullptr) return;
    const std::string s = e->value.IsScalar() ? e->value.Scalar() : std::string();
    if (s == "true") {
      v = true;
    } else if (s == "false") {
      v = false;
    } else {
      ctx_.error(e->line, dotted(key), "expected true or false, got '" + scalar_text(*e) + "'");
    }
  }

  void text(const char* key, std::string& v, bool allow_empty) {
    Entry* e = take(key);
    if (e == nullptr) return;
    if (!e->value.IsScalar()) {
      ctx_.error(e->line, dotted(key), "expected a string");
      return;
    }
    if (!allow_empty && e->value.Scalar().empty()) {
      ctx_.error(e->line, dotted(key), "must not be empty");
      return;
    }
    v = e->value.Scalar();
  }

  template <class E>
  void choice(const char* key, E& v, std::initializer_list<std::pair<const char*, E>> options) {
    Entry* e = take(key);
    if (e == nullptr) return;
    const std::string s = e->value.IsScalar() ? e->value.Scalar() : std::string();
    std::string names;
    for (const auto& [name, value] : options) {
      if (s == name) {
        v = value;
        return;
      }
      names += names.empty() ? name : std::string(" | ") + name;
    }
    ctx_.error(e->line, dotted(key),
               "expected one of " + names + ", got '" + scalar_text(*e) + "'");
  }

  template <std::size_t N>
  void numbers(const char* key, std::array<double, N>& v) {
    Entry* e = take(key);
    if (e == nullptr) return;
    if (!e->value.IsSequence() || e->value.size() != N) {
      ctx_.error(e->line, dotted(key), "expected a list of " + std::to_string(N) + " numbers");
      return;
    }
    std::array<double, N> out{};
    for (std::size_t i = 0; i < N; ++i) {
      Entry item{key, e->line, e->value[i], true};
      if (!scalar_number(item, key, out[i])) return;
    }
    v = out;
  }

  /// An octal file mode written as a string, e.g. "0660".
  void mode(const char* key, unsigned& v) {
    Entry* e = take(key);
    if (e == nullptr) return;
    const std::string s = e->value.IsScalar() ? e->value.Scalar() : std::string();
    unsigned x = 0;
    bool ok = s.size() >= 3 && s.size() <= 4;
    for (const char c : s) {
      ok = ok && c >= '0' && c <= '7';
      x = x * 8 + static_cast<unsigned>(c - '0');
    }
    if (!ok || x > 0777) {
      ctx_.error(e->line, dotted(key), "expected an octal mode such as \"0660\", got '" + s + "'");
      return;
    }
    v = x;
  }

  [[nodiscard]] std::string dotted(const std::string& key) const {
    return path_.empty() ? key : path_ + "." + key;
  }

 private:
  struct Entry {
    std::string name;
    int line = 0;
    YAML::Node value;
    bool used = false;
  };

  Entry* take(const char* key) {
    for (auto& e : entries_) {
      if (e.name == key) {
        e.used = true;
        return &e;
      }
    }
    ctx_.defaulted.push_back(dotted(key));
    return nullptr;
  }

  static std::string scalar_text(const Entry& e) {
    if (e.value.IsScalar()) return e.value.Scalar();
    if (e.value.IsSequence()) return "a list";
    if (e.value.IsMap()) return "a mapping";
    return "nothing";
  }

  static bool parse_int(const std::string& s, long long& out) {
    if (s.empty()) return false;
    std::size_t i = s[0] == '-' || s[0] == '+' ? 1 : 0;
    if (i == s.size()) return false;
    long long x = 0;
    for (; i < s.size(); ++i) {
      if (s[i] < '0' || s[i] > '9') return false;
      if (x > (std::numeric_limits<long long>::max() - 9) / 10) return false;
      x = x * 10 + (s[i] - '0');
    }
    out = s[0] == '-' ? -x : x;
    return true;
  }

  bool scalar_number(const Entry& e, const char* key, double& out) {
    if (!e.value.IsScalar()) {
      ctx_.error(e.line, dotted(key), "expected a number, got " + scalar_text(e));
      return false;
    }
    const std::string& s = e.value.Scalar();
    // Digits, sign, point, exponent only: no YAML .inf/.nan, no booleans, no hex.
    bool ok = !s.empty();
    for (const char c : s) {
      ok = ok &&
           ((c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E');
    }
    std::size_t used = 0;
    double x = 0.0;
    if (ok) {
      try {
        x = std::stod(s, &used);
      } catch (const std::exception&) {
        ok = false;
      }
    }
    if (!ok || used != s.size() || !std::isfinite(x)) {
      ctx_.error(e.line, dotted(key), "expected a number, got '" + s + "'");
      return false;
    }
    out = x;
    return true;
  }

  Ctx& ctx_;
  std::string path_;
  int line_ = 0;
  std::vector<Entry> entries_;
};

void thread(Section s, ThreadConfig& t) {
  s.integer("fifo_priority", t.fifo_priority, 0, 99);
  s.integer("nice", t.nice, -20, 19);
  s.integer("cpu", t.cpu, -1, 1023);
  s.finish();
}

void read_all(Ctx& ctx, const YAML::Node& root, Config& c) {
  Section top(ctx, root, "", 1);
  top.choice("mode", c.mode, {{"loopback", RunMode::kLoopback}, {"hardware", RunMode::kHardware}});
  {
    Section s = top.sub("control");
    s.integer("period_us", c.control.period_us, 1000, 1000000);
    s.finish();
  }
  {
    Section s = top.sub("threads");
    s.flag("lock_memory", c.threads.lock_memory);
    s.integer("prefault_stack_kib", c.threads.prefault_stack_kib, 0, 65536);
    thread(s.sub("control"), c.threads.control);
    thread(s.sub("map_plan"), c.threads.map_plan);
    thread(s.sub("service"), c.threads.service);
    s.finish();
  }
  {
    Section d = top.sub("devices");
    {
      Section s = d.sub("can");
      s.text("interface", c.devices.can.interface, false);
      s.integer("bitrate", c.devices.can.bitrate, 10000, 1000000);
      s.finish();
    }
    {
      Section s = d.sub("segway");
      s.number("status_timeout_ms", c.devices.segway.status_timeout_ms, closed(20.0, 400.0));
      s.number("reopen_backoff_ms", c.devices.segway.reopen_backoff_ms, closed(10.0, 60000.0));
      s.number("reopen_backoff_max_ms", c.devices.segway.reopen_backoff_max_ms,
               closed(10.0, 600000.0));
      s.finish();
    }
    {
      Section s = d.sub("hokuyo");
      s.choice("connection", c.devices.hokuyo.connection,
               {{"serial", HokuyoConnection::kSerial}, {"tcp", HokuyoConnection::kTcp}});
      s.text("device", c.devices.hokuyo.device, false);
      s.integer("baud", c.devices.hokuyo.baud, 9600, 921600);
      s.text("host", c.devices.hokuyo.host, false);
      s.integer("port", c.devices.hokuyo.port, 1, 65535);
      s.number("stale_after_ms", c.devices.hokuyo.stale_after_ms, closed(25.0, 1000.0));
      s.finish();
    }
    {
      Section s = d.sub("camera");
      auto& k = c.devices.camera;
      s.choice("backend", k.backend,
               {{"openni2", CameraBackend::kOpenNi2},
                {"file", CameraBackend::kFile},
                {"none", CameraBackend::kNone}});
      s.text("uri", k.uri, true);
      s.text("folder", k.folder, true);
      s.integer("width", k.width, 16, 4096);
      s.integer("height", k.height, 16, 4096);
      s.number("rate_hz", k.rate_hz, closed(1.0, 120.0));
      s.number("fx_px", k.fx_px, positive(1e5));
      s.number("fy_px", k.fy_px, positive(1e5));
      s.number("cx_px", k.cx_px, nonneg(4096.0));
      s.number("cy_px", k.cy_px, nonneg(4096.0));
      s.integer("decimation", k.decimation, 1, 16);
      s.number("min_depth_m", k.min_depth_m, positive(20.0));
      s.number("max_depth_m", k.max_depth_m, positive(20.0));
      s.finish();
    }
    d.finish();
  }
  {
    Section s = top.sub("robot");
    auto& r = c.robot;
    s.number("footprint_radius_m", r.footprint_radius_m, positive(2.0));
    s.number("height_m", r.height_m, positive(3.0));
    s.number("max_climb_slope_deg", r.max_climb_slope_deg, {0.0, 45.0, true, true});
    {
      Section l = s.sub("laser");
      l.number("x_m", r.laser.x_m, closed(-2.0, 2.0));
      l.number("y_m", r.laser.y_m, closed(-2.0, 2.0));
      l.number("z_m", r.laser.z_m, closed(0.0, 3.0));
      l.number("yaw_deg", r.laser.yaw_deg, closed(-180.0, 180.0));
      l.number("fov_deg", r.laser.fov_deg, {0.0, 360.0, true, false});
      l.integer("beams", r.laser.beams, 2, 1440);
      l.number("rate_hz", r.laser.rate_hz, closed(1.0, 100.0));
      l.number("max_range_m", r.laser.max_range_m, positive(100.0));
      l.finish();
    }
    {
      Section k = s.sub("camera");
      k.number("x_m", r.camera.x_m, closed(-2.0, 2.0));
      k.number("y_m", r.camera.y_m, closed(-2.0, 2.0));
      k.number("z_m", r.camera.z_m, closed(0.0, 3.0));
      k.number("pitch_down_deg", r.camera.pitch_down_deg, closed(-90.0, 90.0));
      k.number("hfov_deg", r.camera.hfov_deg, {0.0, 180.0, true, true});
      k.finish();
    }
    s.finish();
  }
  {
    Section s = top.sub("limits");
    auto& l = c.limits;
    s.number("max_speed_mps", l.max_speed_mps, positive(2.0));
    s.number("max_reverse_speed_mps", l.max_reverse_speed_mps, nonneg(2.0));
    s.number("max_yaw_rate_radps", l.max_yaw_rate_radps, positive(4.0));
    s.number("max_accel_mps2", l.max_accel_mps2, positive(5.0));
    s.number("max_decel_mps2", l.max_decel_mps2, positive(10.0));
    s.number("max_yaw_accel_radps2", l.max_yaw_accel_radps2, positive(20.0));
    s.finish();
  }
  {
    Section s = top.sub("safety");
    auto& f = c.safety;
    s.number("odometry_max_age_ms", f.odometry_max_age_ms, positive(1000.0));
    s.number("laser_max_age_ms", f.laser_max_age_ms, positive(1000.0));
    s.number("localization_max_age_ms", f.localization_max_age_ms, positive(5000.0));
    s.integer("deadline_miss_streak", f.deadline_miss_streak, 1, 1000);
    s.number("recovery_holdoff_ms", f.recovery_holdoff_ms, nonneg(60000.0));
    s.flag("startup_holdoff", f.startup_holdoff);
    s.integer("event_log_capacity", f.event_log_capacity, 1, 100000);
    s.integer("stop_latency_budget_cycles", f.stop_latency_budget_cycles, 1, 100);
    s.flag("preserve_curvature", f.preserve_curvature);
    s.finish();
  }
  {
    Section s = top.sub("maps");
    s.text("directory", c.maps.directory, false);
    s.text("traversable", c.maps.traversable, false);
    s.text("octree", c.maps.octree, false);
    s.finish();
  }
  {
    Section s = top.sub("service");
    auto& v = c.service;
    s.text("socket_path", v.socket_path, false);
    s.mode("socket_mode", v.socket_mode);
    s.integer("max_clients", v.max_clients, 1, 1024);
    s.integer("max_line_bytes", v.max_line_bytes, 32, 65536);
    s.number("status_period_ms", v.status_period_ms, closed(1.0, 10000.0));
    s.integer("command_queue_capacity", v.command_queue_capacity, 1, 4096);
    s.finish();
  }
  {
    Section s = top.sub("navigator");
    auto& n = c.navigator;
    s.integer("goal_queue_capacity", n.goal_queue_capacity, 1, 4096);
    s.number("default_tolerance_xy_m", n.default_tolerance_xy_m, positive(10.0));
    s.number("default_tolerance_yaw_rad", n.default_tolerance_yaw_rad, positive(std::numbers::pi));
    s.number("default_goal_time_limit_s", n.default_goal_time_limit_s, positive(86400.0));
    s.number("localized_xy_std_m", n.localized_xy_std_m, positive(10.0));
    s.number("localized_yaw_std_rad", n.localized_yaw_std_rad, positive(std::numbers::pi));
    s.number("lost_xy_std_m", n.lost_xy_std_m, positive(10.0));
    s.number("lost_yaw_std_rad", n.lost_yaw_std_rad, positive(std::numbers::pi));
    s.number("lost_after_s", n.lost_after_s, nonneg(60.0));
    s.number("localization_stale_s", n.localization_stale_s, positive(60.0));
    s.number("localize_timeout_s", n.localize_timeout_s, positive(3600.0));
    s.flag("rotate_while_localizing", n.rotate_while_localizing);
    s.number("recovery_yaw_rate_radps", n.recovery_yaw_rate_radps, positive(4.0));
    s.number("recovery_timeout_s", n.recovery_timeout_s, positive(600.0));
    s.integer("max_recoveries_per_goal", n.max_recoveries_per_goal, 0, 1000);
    s.number("plan_result_timeout_s", n.plan_result_timeout_s, positive(60.0));
    s.integer("max_plan_attempts", n.max_plan_attempts, 1, 1000);
    s.number("retry_interval_s", n.retry_interval_s, nonneg(60.0));
    s.number("blocked_replan_after_s", n.blocked_replan_after_s, nonneg(60.0));
    s.number("min_replan_interval_s", n.min_replan_interval_s, nonneg(60.0));
    s.number("blocked_timeout_s", n.blocked_timeout_s, positive(3600.0));
    s.integer("max_replans_per_goal", n.max_replans_per_goal, 0, 100000);
    s.number("fault_timeout_s", n.fault_timeout_s, positive(3600.0));
    s.integer("plan_queue_capacity", n.plan_queue_capacity, 1, 1024);
    s.number("correction_window_s", n.correction_window_s, positive(60.0));
    s.number("relocalized_xy_m", n.relocalized_xy_m, positive(100.0));
    s.number("relocalized_yaw_rad", n.relocalized_yaw_rad, positive(std::numbers::pi));
    s.integer("improve_max_attempts", n.improve_max_attempts, 0, 1000);
    s.number("improve_interval_s", n.improve_interval_s, positive(600.0));
    s.number("improve_min_gain_m", n.improve_min_gain_m, nonneg(100.0));
    s.number("improve_min_gain_fraction", n.improve_min_gain_fraction, {0.0, 1.0, false, true});
    s.number("improve_defer_radius_m", n.improve_defer_radius_m, nonneg(10.0));
    s.flag("reroute_for_movers", n.reroute_for_movers);
    s.number("reroute_interval_s", n.reroute_interval_s, positive(600.0));
    s.number("reroute_horizon_s", n.reroute_horizon_s, positive(30.0));
    s.number("reroute_time_margin_s", n.reroute_time_margin_s, nonneg(10.0));
    s.number("reroute_max_detour_m", n.reroute_max_detour_m, nonneg(100.0));
    s.finish();
  }
  {
    Section s = top.sub("localization");
    auto& a = c.localization;
    s.integer("min_particles", a.min_particles, 10, 1000000);
    s.integer("max_particles", a.max_particles, 10, 1000000);
    s.number("kld_epsilon", a.kld_epsilon, open_probability());
    s.number("kld_probability", a.kld_probability, open_probability());
    s.integer("resample_interval", a.resample_interval, 1, 100);
    s.number("recovery_alpha_slow", a.recovery_alpha_slow, probability());
    s.number("recovery_alpha_fast", a.recovery_alpha_fast, probability());
    s.number("update_min_d_m", a.update_min_d_m, nonneg(10.0));
    s.number("update_min_a_rad", a.update_min_a_rad, nonneg(std::numbers::pi));
    s.integer("max_beams", a.max_beams, 2, 1440);
    s.number("alpha1", a.alpha1, nonneg(10.0));
    s.number("alpha2", a.alpha2, nonneg(10.0));
    s.number("alpha3", a.alpha3, nonneg(10.0));
    s.number("alpha4", a.alpha4, nonneg(10.0));
    s.number("z_hit", a.z_hit, probability());
    s.number("z_rand", a.z_rand, probability());
    s.number("sigma_hit_m", a.sigma_hit_m, positive(10.0));
    s.number("max_occ_dist_m", a.max_occ_dist_m, positive(100.0));
    s.number("initial_std_xy_m", a.initial_std_xy_m, positive(100.0));
    s.number("initial_std_yaw_rad", a.initial_std_yaw_rad, positive(std::numbers::pi));
    s.number("jump_gate_xy_m", a.jump_gate_xy_m, nonneg(10.0));
    s.number("jump_gate_yaw_rad", a.jump_gate_yaw_rad, positive(std::numbers::pi));
    s.integer("jump_confirm_updates", a.jump_confirm_updates, 1, 100);
    s.number("jump_min_match_gain", a.jump_min_match_gain, probability());
    s.number("jump_keep_fraction", a.jump_keep_fraction, probability());
    s.integer("seed", a.seed, 0, std::numeric_limits<long long>::max());
    s.finish();
  }
  {
    Section s = top.sub("costmap");
    auto& m = c.costmap;
    s.number("width_m", m.width_m, positive(50.0));
    s.number("length_m", m.length_m, positive(50.0));
    s.number("resolution_m", m.resolution_m, closed(0.01, 1.0));
    s.number("inflation_radius_m", m.inflation_radius_m, nonneg(10.0));
    s.number("obstacle_max_range_m", m.obstacle_max_range_m, positive(100.0));
    s.number("raytrace_max_range_m", m.raytrace_max_range_m, positive(100.0));
    s.flag("slope_aware", m.slope_aware);
    s.number("ground_tolerance_m", m.ground_tolerance_m, nonneg(1.0));
    s.finish();
  }
  {
    Section s = top.sub("local_planner");
    auto& e = c.local_planner;
    s.integer("max_bubbles", e.max_bubbles, 2, 100000);
    s.number("min_bubble_overlap", e.min_bubble_overlap, open_probability());
    s.number("tiny_bubble_distance_m", e.tiny_bubble_distance_m, positive(1.0));
    s.number("tiny_bubble_expansion_m", e.tiny_bubble_expansion_m, positive(1.0));
    s.number("internal_force_gain", e.internal_force_gain, nonneg(100.0));
    s.number("external_force_gain", e.external_force_gain, nonneg(100.0));
    s.integer("optimization_iterations", e.optimization_iterations, 1, 100);
    s.number("k_prop", e.k_prop, positive(100.0));
    s.number("k_damp", e.k_damp, nonneg(100.0));
    s.number("slope_speed_mps", e.slope_speed_mps, positive(2.0));
    s.number("near_obstacle_speed_mps", e.near_obstacle_speed_mps, positive(2.0));
    s.number("near_obstacle_distance_m", e.near_obstacle_distance_m, nonneg(10.0));
    s.number("rotate_in_place_angle_rad", e.rotate_in_place_angle_rad, positive(std::numbers::pi));
    s.number("roll_off_angle_rad", e.roll_off_angle_rad, nonneg(std::numbers::pi));
    s.number("roll_off_clearance_m", e.roll_off_clearance_m, nonneg(10.0));
    s.number("slope_edge_clearance_m", e.slope_edge_clearance_m, nonneg(1.0));
    s.number("slope_edge_min_pitch_rad", e.slope_edge_min_pitch_rad, nonneg(std::numbers::pi / 2));
    s.number("slope_free_way_lag_s", e.slope_free_way_lag_s, closed(-1.0, 1.0));
    s.number("yaw_goal_tolerance_rad", e.yaw_goal_tolerance_rad, positive(std::numbers::pi));
    s.number("goal_approach_miss_fraction", e.goal_approach_miss_fraction, probability());
    s.number("early_goal_turn_lag_s", e.early_goal_turn_lag_s, closed(-1.0, 1.0));
    s.number("heading_slow_deadband_rad", e.heading_slow_deadband_rad, nonneg(std::numbers::pi));
    s.number("mover_sweep_s", e.mover_sweep_s, nonneg(5.0));
    s.flag("mover_sweep_arrival", e.mover_sweep_arrival);
    s.finish();
  }
  {
    Section s = top.sub("keep_clear");
    auto& k = c.keep_clear;
    s.flag("enabled", k.enabled);
    s.number("watch_gap_m", k.watch_gap_m, positive(10.0));
    s.number("approach_speed_mps", k.approach_speed_mps, positive(10.0));
    s.number("yield_time_s", k.yield_time_s, positive(60.0));
    // At least 0.05 m: above the filter's 0.03 m escape gap (creeping out of an obstacle).
    s.number("back_off_gap_m", k.back_off_gap_m, closed(0.05, 10.0));
    s.number("back_off_time_s", k.back_off_time_s, positive(60.0));
    s.number("back_off_speed_mps", k.back_off_speed_mps, positive(2.0));
    s.number("hold_s", k.hold_s, nonneg(60.0));
    s.number("emergency_margin_m", k.emergency_margin_m, nonneg(1.0));
    s.flag("leave_mover_paths", k.leave_mover_paths);
    s.number("mover_path_horizon_s", k.mover_path_horizon_s, positive(30.0));
    s.number("mover_path_margin_m", k.mover_path_margin_m, nonneg(2.0));
    s.number("leave_speed_mps", k.leave_speed_mps, positive(10.0));
    s.number("leave_reverse_speed_mps", k.leave_reverse_speed_mps, positive(2.0));
    s.number("leave_turn_rate_radps", k.leave_turn_rate_radps, nonneg(10.0));
    s.number("leave_standoff_m", k.leave_standoff_m, nonneg(2.0));
    s.number("leave_switch_s", k.leave_switch_s, nonneg(10.0));
    s.number("leave_check_max_m", k.leave_check_max_m, positive(10.0));
    s.number("mover_memory_s", k.mover_memory_s, nonneg(30.0));
    s.number("mover_reacquire_m", k.mover_reacquire_m, nonneg(5.0));
    s.finish();
  }
  {
    Section s = top.sub("planner");
    auto& p = c.planner;
    s.choice("algorithm", p.algorithm,
             {{"vss-rrt", PlannerAlgorithm::kVssRrt},
              {"rrt", PlannerAlgorithm::kRrt},
              {"rrt-connect", PlannerAlgorithm::kRrtConnect}});
    s.number("step_m", p.step_m, positive(100.0));
    s.integer("max_nodes_per_tree", p.max_nodes_per_tree, 2, 10000000);
    s.number("nn_bucket_size_m", p.nn_bucket_size_m, positive(100.0));
    s.number("obstacle_backoff_m", p.obstacle_backoff_m, nonneg(1.0));
    s.number("min_extension_m", p.min_extension_m, nonneg(10.0));
    s.integer("extend_candidates", p.extend_candidates, 1, 64);
    s.number("narrow_sample_fraction", p.narrow_sample_fraction, closed(0.0, 1.0));
    s.flag("replan_reuse_path", p.replan_reuse_path);
    s.number("time_budget_ms", p.time_budget_ms, positive(60000.0));
    s.integer("max_iterations", p.max_iterations, 1, 1000000000LL);
    s.flag("smoothing", p.smoothing);
    s.integer("shortcut_passes", p.shortcut_passes, 0, 100);
    s.integer("pull_passes", p.pull_passes, 0, 100);
    s.number("smoothing_tolerance_m", p.smoothing_tolerance_m, positive(1.0));
    s.integer("seed", p.seed, 0, std::numeric_limits<long long>::max());
    s.finish();
  }
  {
    Section s = top.sub("mapping");
    auto& m = c.mapping;
    s.number("octree_resolution_m", m.octree_resolution_m, closed(0.01, 0.5));
    s.number("occupancy_threshold", m.occupancy_threshold, open_probability());
    s.number("prob_hit", m.prob_hit, {0.5, 1.0, true, true});
    s.number("prob_miss", m.prob_miss, {0.0, 0.5, true, true});
    s.number("clamp_min", m.clamp_min, open_probability());
    s.number("clamp_max", m.clamp_max, open_probability());
    s.number("max_range_m", m.max_range_m, positive(20.0));
    s.choice("method", m.method,
             {{"layers", TraverseMethod::kLayers}, {"heightmap", TraverseMethod::kHeightmap}});
    s.integer("layers", m.layers, 2, 64);
    s.number("layer_spacing_m", m.layer_spacing_m, positive(1.0));
    s.number("node_min_travel_m", m.node_min_travel_m, positive(10.0));
    s.number("node_min_rotation_deg", m.node_min_rotation_deg, positive(180.0));
    s.flag("loop_closure", m.loop_closure);
    s.number("loop_search_radius_m", m.loop_search_radius_m, positive(100.0));
    s.number("loop_min_travel_m", m.loop_min_travel_m, nonneg(1000.0));
    s.integer("frame_queue_capacity", m.frame_queue_capacity, 1, 1024);
    s.finish();
  }
  {
    Section s = top.sub("loopback");
    s.text("world", c.loopback.world, false);
    s.integer("seed", c.loopback.seed, 0, std::numeric_limits<long long>::max());
    s.numbers("start", c.loopback.start);
    s.finish();
  }
  top.finish();
}

// Rules between fields. Each names the later key of the pair.
void cross_checks(Ctx& ctx, const Config& c) {
  const double period_ms = static_cast<double>(c.control.period_us) / 1000.0;
  const double scan_period_ms = 1000.0 / c.robot.laser.rate_hz;
  if (c.safety.odometry_max_age_ms < period_ms) {
    ctx.error_at("safety.odometry_max_age_ms",
                 "shorter than one control period (" + std::to_string(period_ms) + " ms)");
  }
  if (c.safety.laser_max_age_ms < scan_period_ms) {
    ctx.error_at("safety.laser_max_age_ms",
                 "shorter than one laser scan period (" + std::to_string(scan_period_ms) + " ms)");
  }
  if (c.localization.min_particles > c.localization.max_particles) {
    ctx.error_at("localization.max_particles", "smaller than min_particles");
  }
  if (c.localization.z_hit + c.localization.z_rand <= 0.0) {
    ctx.error_at("localization.z_rand", "z_hit + z_rand must be > 0");
  }
  if (!(c.navigator.lost_xy_std_m > c.navigator.localized_xy_std_m)) {
    ctx.error_at("navigator.lost_xy_std_m", "must be above localized_xy_std_m (hysteresis)");
  }
  if (!(c.navigator.lost_yaw_std_rad > c.navigator.localized_yaw_std_rad)) {
    ctx.error_at("navigator.lost_yaw_std_rad", "must be above localized_yaw_std_rad (hysteresis)");
  }
  if (c.devices.segway.reopen_backoff_max_ms < c.devices.segway.reopen_backoff_ms) {
    ctx.error_at("devices.segway.reopen_backoff_max_ms", "smaller than reopen_backoff_ms");
  }
  if (c.devices.camera.min_depth_m >= c.devices.camera.max_depth_m) {
    ctx.error_at("devices.camera.max_depth_m", "must be above min_depth_m");
  }
  if (c.mapping.clamp_min >= c.mapping.clamp_max) {
    ctx.error_at("mapping.clamp_max", "must be above clamp_min");
  }
  if (c.mapping.layer_spacing_m + 1e-12 < c.mapping.octree_resolution_m) {
    ctx.error_at("mapping.layer_spacing_m", "must be at least octree_resolution_m");
  }
  const double window = std::min(c.costmap.width_m, c.costmap.length_m);
  if (window < 2.0 * c.robot.footprint_radius_m) {
    ctx.error_at("costmap.width_m", "the window must hold the footprint (2 x footprint_radius_m)");
  }
  if (c.costmap.inflation_radius_m < c.robot.footprint_radius_m) {
    ctx.error_at("costmap.inflation_radius_m", "must be at least robot.footprint_radius_m");
  }
  // KeepClear::init's own cross-check, here with the key.
  if (c.keep_clear.back_off_gap_m >= c.keep_clear.watch_gap_m) {
    ctx.error_at("keep_clear.back_off_gap_m", "must be below watch_gap_m");
  }
  if (c.keep_clear.back_off_speed_mps > c.limits.max_reverse_speed_mps) {
    ctx.error_at("keep_clear.back_off_speed_mps", "must be within limits.max_reverse_speed_mps");
  }
  if (c.keep_clear.leave_speed_mps > c.limits.max_speed_mps) {
    ctx.error_at("keep_clear.leave_speed_mps", "must be within limits.max_speed_mps");
  }
  if (c.keep_clear.leave_reverse_speed_mps > c.limits.max_reverse_speed_mps) {
    ctx.error_at("keep_clear.leave_reverse_speed_mps",
                 "must be within limits.max_reverse_speed_mps");
  }
  // The control thread runs alone on its core, above every other thread.
  const auto& t = c.threads;
  if (t.control.cpu >= 0 && (t.control.cpu == t.map_plan.cpu || t.control.cpu == t.service.cpu)) {
    ctx.error_at("threads.control.cpu", "the control thread must not share its CPU");
  }
  if (t.control.fifo_priority == 0) {
    ctx.error_at("threads.control.fifo_priority", "the control thread must be SCHED_FIFO (1..99)");
  }
  if (t.map_plan.fifo_priority >= t.control.fifo_priority ||
      t.service.fifo_priority >= t.control.fifo_priority) {
    ctx.error_at("threads.control.fifo_priority",
                 "must be above the map/plan and service threads' priorities");
  }
  const double v_step = c.limits.max_accel_mps2 * period_ms / 1000.0;
  if (v_step > c.limits.max_speed_mps) {
    ctx.error_at("limits.max_accel_mps2", "reaches full speed in less than one control period");
  }
}

std::string resolve(const std::string& base_dir, const std::string& p, bool fallback_installed) {
  if (p.empty() || fs::path(p).is_absolute()) return p;
  const fs::path local = fs::path(base_dir) / p;
  if (fs::exists(local) || !fallback_installed) return local.lexically_normal().string();
  const fs::path installed = fs::path(installed_config_dir()) / p;
  if (fs::exists(installed)) return installed.string();
  return local.lexically_normal().string();
}

}  // namespace

std::string installed_config_dir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec && exe.has_parent_path() && exe.parent_path().filename() == "bin") {
    return (exe.parent_path().parent_path() / "share" / "incline" / "config").string();
  }
  return INCLINE_INSTALLED_CONFIG_DIR;
}

Expected<ConfigLoad> parse_config(const std::string& yaml_text, const std::string& source_name,
                                  const std::string& base_dir) {
  Ctx ctx;
  ctx.source = source_name;
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    return Error{source_name + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg};
  }
  ConfigLoad out;
  Config& c = out.config;
  try {
    read_all(ctx, root, c);
  } catch (const YAML::Exception& e) {
    return Error{source_name + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg};
  }
  if (ctx.errors.empty()) cross_checks(ctx, c);
  c.source = source_name;
  c.maps.directory = resolve(base_dir, c.maps.directory, false);
  c.loopback.world = resolve(base_dir, c.loopback.world, true);
  if (ctx.errors.empty() && c.mode == RunMode::kLoopback && !fs::exists(c.loopback.world)) {
    ctx.error_at("loopback.world", "no such file: " + c.loopback.world);
  }
  if (!ctx.errors.empty()) {
    std::string msg;
    for (const auto& e : ctx.errors) msg += (msg.empty() ? "" : "\n") + e;
    return Error{msg};
  }
  out.defaulted = std::move(ctx.defaulted);
  return out;
}

Expected<ConfigLoad> load_config(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open the config file"};
  std::stringstream ss;
  ss << in.rdbuf();
  const fs::path p(path);
  const std::string dir = p.has_parent_path() ? p.parent_path().string() : std::string(".");
  return parse_config(ss.str(), path, dir);
}

navigator::NavigatorOptions navigator_options(const Config& c) {
  const auto& n = c.navigator;
  navigator::NavigatorOptions o;
  o.goal_queue_capacity = static_cast<std::size_t>(n.goal_queue_capacity);
  o.default_goal_time_limit_s = n.default_goal_time_limit_s;
  o.localized_xy_std_m = n.localized_xy_std_m;
  o.localized_yaw_std_rad = n.localized_yaw_std_rad;
  o.lost_xy_std_m = n.lost_xy_std_m;
  o.lost_yaw_std_rad = n.lost_yaw_std_rad;
  o.lost_after_s = n.lost_after_s;
  o.localization_stale_s = n.localization_stale_s;
  o.localize_timeout_s = n.localize_timeout_s;
  o.rotate_while_localizing = n.rotate_while_localizing;
  o.recovery_yaw_rate_radps = n.recovery_yaw_rate_radps;
  o.recovery_timeout_s = n.recovery_timeout_s;
  o.max_recoveries_per_goal = n.max_recoveries_per_goal;
  o.plan_result_timeout_s = n.plan_result_timeout_s;
  o.max_plan_attempts = n.max_plan_attempts;
  o.retry_interval_s = n.retry_interval_s;
  o.blocked_replan_after_s = n.blocked_replan_after_s;
  o.min_replan_interval_s = n.min_replan_interval_s;
  o.blocked_timeout_s = n.blocked_timeout_s;
  o.max_replans_per_goal = n.max_replans_per_goal;
  o.fault_timeout_s = n.fault_timeout_s;
  o.correction_window_s = n.correction_window_s;
  o.relocalized_xy_m = n.relocalized_xy_m;
  o.relocalized_yaw_rad = n.relocalized_yaw_rad;
  o.improve_max_attempts = n.improve_max_attempts;
  o.improve_interval_s = n.improve_interval_s;
  o.reroute_for_movers = n.reroute_for_movers;
  o.reroute_interval_s = n.reroute_interval_s;
  return o;
}

navigator::Goal default_goal(const Config& c) {
  navigator::Goal g;
  g.tolerance_xy_m = c.navigator.default_tolerance_xy_m;
  g.tolerance_yaw_rad = c.navigator.default_tolerance_yaw_rad;
  g.time_limit_s = 0.0;
  return g;
}

safety::SafetyOptions safety_options(const Config& c) {
  safety::SafetyOptions o;
  auto us = [](double ms) { return static_cast<std::int64_t>(std::llround(ms * 1000.0)); };
  o.period_us = c.control.period_us;
  o.max_speed_mps = c.limits.max_speed_mps;
  o.max_reverse_speed_mps = c.limits.max_reverse_speed_mps;
  o.max_yaw_rate_radps = c.limits.max_yaw_rate_radps;
  o.max_accel_mps2 = c.limits.max_accel_mps2;
  o.max_decel_mps2 = c.limits.max_decel_mps2;
  o.max_yaw_accel_radps2 = c.limits.max_yaw_accel_radps2;
  o.preserve_curvature = c.safety.preserve_curvature;
  o.odometry_max_age_us = us(c.safety.odometry_max_age_ms);
  o.laser_max_age_us = us(c.safety.laser_max_age_ms);
  o.localization_max_age_us = us(c.safety.localization_max_age_ms);
  o.deadline_miss_streak = c.safety.deadline_miss_streak;
  o.recovery_holdoff_us = us(c.safety.recovery_holdoff_ms);
  o.startup_holdoff = c.safety.startup_holdoff;
  o.event_log_capacity = static_cast<std::size_t>(c.safety.event_log_capacity);
  o.stop_latency_budget_cycles = c.safety.stop_latency_budget_cycles;
  return o;
}

ControlServerOptions control_server_options(const Config& c) {
  ControlServerOptions o;
  o.socket_path = c.service.socket_path;
  o.socket_mode = c.service.socket_mode;
  o.max_clients = static_cast<std::size_t>(c.service.max_clients);
  o.max_line_bytes = static_cast<std::size_t>(c.service.max_line_bytes);
  return o;
}

const char* to_string(HokuyoConnection c) noexcept {
  return c == HokuyoConnection::kSerial ? "serial" : "tcp";
}
const char* to_string(CameraBackend b) noexcept {
  switch (b) {
    case CameraBackend::kOpenNi2:
      return "openni2";
    case CameraBackend::kFile:
      return "file";
    case CameraBackend::kNone:
      return "none";
  }
  return "unknown";
}
const char* to_string(PlannerAlgorithm a) noexcept {
  switch (a) {
    case PlannerAlgorithm::kVssRrt:
      return "vss-rrt";
    case PlannerAlgorithm::kRrt:
      return "rrt";
    case PlannerAlgorithm::kRrtConnect:
      return "rrt-connect";
  }
  return "unknown";
}
const char* to_string(TraverseMethod m) noexcept {
  return m == TraverseMethod::kLayers ? "layers" : "heightmap";
}

}  // namespace incline::core::service
