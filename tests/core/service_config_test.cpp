#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "core/service/config.h"

namespace incline::core::service {
namespace {

namespace fs = std::filesystem;

const std::string kConfigDir = std::string(INCLINE_SOURCE_DIR) + "/config";

Expected<ConfigLoad> parse(const std::string& text) {
  return parse_config(text, "t.yaml", kConfigDir);
}

std::string error_of(const std::string& text) {
  const auto r = parse(text);
  EXPECT_FALSE(r.ok()) << "accepted:\n" << text;
  return r.ok() ? std::string() : r.error();
}

TEST(Config, DefaultFileEqualsTheBuiltInDefaultsAndSetsEveryField) {
  const std::string path = kConfigDir + "/incline.yaml";
  const auto r = load_config(path);
  ASSERT_TRUE(r.ok()) << r.error();
  std::string unset;
  for (const auto& k : r->defaulted) unset += k + " ";
  EXPECT_TRUE(r->defaulted.empty()) << "config/incline.yaml does not set: " << unset;
  Config expected;
  expected.source = path;
  expected.loopback.world = (fs::path(kConfigDir) / "worlds/cafe.yaml").lexically_normal().string();
  EXPECT_TRUE(r->config == expected) << "a value in config/incline.yaml differs from config.h";
  EXPECT_TRUE(fs::exists(r->config.loopback.world));
}

TEST(Config, EmptyFileIsAllDefaults) {
  const auto r = parse("");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->config.control.period_us, 10000);
  EXPECT_EQ(r->config.mode, RunMode::kLoopback);
  EXPECT_FALSE(r->defaulted.empty());
}

TEST(Config, UnknownKeysNameFileLineAndKey) {
  EXPECT_EQ(error_of("mode: loopback\nspeed: 3\n"), "t.yaml:2: speed: unknown key");
  EXPECT_EQ(error_of("devices:\n  hokuyo:\n    device: /dev/x\n    devise: /dev/y\n"),
            "t.yaml:4: devices.hokuyo.devise: unknown key");
  EXPECT_EQ(error_of("threads:\n  control: {fifo_priority: 80, prio: 3}\n"),
            "t.yaml:2: threads.control.prio: unknown key");
}

TEST(Config, WrongTypes) {
  EXPECT_EQ(error_of("control:\n  period_us: fast\n"),
            "t.yaml:2: control.period_us: expected an integer, got 'fast'");
  EXPECT_EQ(error_of("control:\n  period_us: 10000.5\n"),
            "t.yaml:2: control.period_us: expected an integer, got '10000.5'");
  EXPECT_EQ(error_of("limits:\n  max_speed_mps: [1]\n"),
            "t.yaml:2: limits.max_speed_mps: expected a number, got a list");
  EXPECT_EQ(error_of("limits:\n  max_speed_mps: .inf\n"),
            "t.yaml:2: limits.max_speed_mps: expected a number, got '.inf'");
  EXPECT_EQ(error_of("safety:\n  preserve_curvature: yes\n"),
            "t.yaml:2: safety.preserve_curvature: expected true or false, got 'yes'");
  EXPECT_EQ(error_of("mode: robot\n"),
            "t.yaml:1: mode: expected one of loopback | hardware, got 'robot'");
  EXPECT_EQ(error_of("robot: 3\n"), "t.yaml:1: robot: expected a mapping");
  EXPECT_EQ(error_of("loopback:\n  start: [1, 2]\n"),
            "t.yaml:2: loopback.start: expected a list of 3 numbers");
  EXPECT_EQ(error_of("devices:\n  can:\n    interface: \"\"\n"),
            "t.yaml:3: devices.can.interface: must not be empty");
}

TEST(Config, RangesOnBothSides) {
  EXPECT_TRUE(parse("control:\n  period_us: 1000\n").ok());
  EXPECT_EQ(error_of("control:\n  period_us: 999\n"),
            "t.yaml:2: control.period_us: out of range [1000, 1000000]: 999");
  EXPECT_TRUE(parse("limits:\n  max_speed_mps: 2.0\n").ok());
  EXPECT_NE(error_of("limits:\n  max_speed_mps: 2.01\n").find("out of range (0, 2]"),
            std::string::npos);
  EXPECT_NE(error_of("limits:\n  max_speed_mps: 0\n").find("out of range"), std::string::npos);
  EXPECT_TRUE(parse("threads:\n  map_plan: {nice: 19}\n").ok());
  EXPECT_FALSE(parse("threads:\n  map_plan: {nice: 20}\n").ok());
  EXPECT_TRUE(parse("robot:\n  max_climb_slope_deg: 44.9\n").ok());
  EXPECT_FALSE(parse("robot:\n  max_climb_slope_deg: 45\n").ok());
  EXPECT_TRUE(parse("localization:\n  z_hit: 1.0\n").ok());
  EXPECT_FALSE(parse("localization:\n  z_hit: 1.01\n").ok());
  EXPECT_TRUE(parse("navigator:\n  improve_min_gain_fraction: 0.0\n").ok());
  EXPECT_TRUE(parse("navigator:\n  improve_min_gain_fraction: 0.99\n").ok());
  EXPECT_FALSE(parse("navigator:\n  improve_min_gain_fraction: 1.0\n").ok());
  EXPECT_FALSE(parse("navigator:\n  improve_min_gain_m: -0.01\n").ok());
  EXPECT_TRUE(parse("navigator:\n  improve_defer_radius_m: 10\n").ok());
  EXPECT_FALSE(parse("navigator:\n  improve_defer_radius_m: 10.01\n").ok());
  EXPECT_TRUE(parse("keep_clear:\n  back_off_gap_m: 0.05\n").ok());
  EXPECT_FALSE(parse("keep_clear:\n  back_off_gap_m: 0.049\n").ok());
  EXPECT_TRUE(parse("keep_clear:\n  back_off_time_s: 0.01\n").ok());
  EXPECT_FALSE(parse("keep_clear:\n  back_off_time_s: 0\n").ok());
  EXPECT_FALSE(parse("keep_clear:\n  enabled: 1.5\n").ok());
}

TEST(Config, CrossFieldRules) {
  // The laser's staleness age must cover one scan period (25 ms at 40 Hz).
  EXPECT_TRUE(parse("safety:\n  laser_max_age_ms: 25\n").ok());
  EXPECT_EQ(error_of("safety:\n  laser_max_age_ms: 24.9\n"),
            "t.yaml:2: safety.laser_max_age_ms: shorter than one laser scan period "
            "(25.000000 ms)");
  EXPECT_TRUE(parse("safety:\n  odometry_max_age_ms: 10\n").ok());
  EXPECT_FALSE(parse("safety:\n  odometry_max_age_ms: 9.9\n").ok());
  EXPECT_EQ(error_of("localization:\n  min_particles: 3000\n"),
            "t.yaml: localization.max_particles (default): smaller than min_particles");
  EXPECT_NE(error_of("threads:\n  map_plan: {cpu: 1}\n").find("must not share its CPU"),
            std::string::npos);
  EXPECT_TRUE(parse("threads:\n  control: {cpu: -1}\n  map_plan: {cpu: -1}\n").ok());
  EXPECT_NE(error_of("threads:\n  map_plan: {fifo_priority: 80}\n").find("must be above"),
            std::string::npos);
  EXPECT_NE(error_of("threads:\n  control: {fifo_priority: 0}\n").find("SCHED_FIFO"),
            std::string::npos);
  EXPECT_FALSE(parse("navigator:\n  lost_xy_std_m: 0.15\n").ok());
  EXPECT_TRUE(parse("navigator:\n  lost_xy_std_m: 0.1501\n").ok());
  EXPECT_FALSE(parse("mapping:\n  layer_spacing_m: 0.04\n").ok());
  EXPECT_FALSE(parse("costmap:\n  inflation_radius_m: 0.3\n").ok());
  // The back-off gap below the watched gap; the back-off speed within the reverse limit.
  EXPECT_TRUE(parse("keep_clear:\n  back_off_gap_m: 0.79\n").ok());
  EXPECT_EQ(error_of("keep_clear:\n  back_off_gap_m: 0.8\n"),
            "t.yaml:2: keep_clear.back_off_gap_m: must be below watch_gap_m");
  EXPECT_TRUE(parse("keep_clear:\n  back_off_speed_mps: 0.3\n").ok());
  EXPECT_FALSE(parse("keep_clear:\n  back_off_speed_mps: 0.31\n").ok());
  // The ways out of a person's path, within the base's limits.
  EXPECT_TRUE(parse("keep_clear:\n  leave_reverse_speed_mps: 0.3\n").ok());
  EXPECT_EQ(error_of("keep_clear:\n  leave_reverse_speed_mps: 0.31\n"),
            "t.yaml:2: keep_clear.leave_reverse_speed_mps: must be within "
            "limits.max_reverse_speed_mps");
  EXPECT_TRUE(parse("keep_clear:\n  leave_speed_mps: 1.0\n").ok());
  EXPECT_FALSE(parse("keep_clear:\n  leave_speed_mps: 1.01\n").ok());
  EXPECT_FALSE(parse("keep_clear:\n  mover_path_horizon_s: 0\n").ok());
  EXPECT_TRUE(parse("keep_clear:\n  mover_memory_s: 0\n").ok());
  EXPECT_FALSE(parse("keep_clear:\n  mover_memory_s: -0.1\n").ok());
  EXPECT_FALSE(parse("keep_clear:\n  leave_mover_paths: 2\n").ok());
  EXPECT_TRUE(
      parse("keep_clear:\n  back_off_speed_mps: 0.35\nlimits:\n  max_reverse_speed_mps: 0.35\n")
          .ok());
}

TEST(Config, EveryErrorIsReportedAtOnce) {
  const std::string e = error_of("control:\n  period_us: 5\nlimits:\n  max_speed_mps: x\nfoo: 1\n");
  std::vector<std::string> lines;
  std::stringstream ss(e);
  for (std::string l; std::getline(ss, l);) lines.push_back(l);
  ASSERT_EQ(lines.size(), 3u) << e;
  EXPECT_EQ(lines[0].rfind("t.yaml:2: control.period_us", 0), 0u);
  EXPECT_EQ(lines[1].rfind("t.yaml:4: limits.max_speed_mps", 0), 0u);
  EXPECT_EQ(lines[2], "t.yaml:5: foo: unknown key");
}

TEST(Config, DuplicateKeysAndSyntaxErrors) {
  EXPECT_EQ(error_of("mode: loopback\nmode: hardware\n"), "t.yaml:2: mode: duplicate key");
  const std::string e = error_of("control:\n  period_us: [1, 2\n");
  EXPECT_EQ(e.rfind("t.yaml:", 0), 0u);
}

TEST(Config, SocketModeIsOctal) {
  auto r = parse("service:\n  socket_mode: \"0600\"\n");
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->config.service.socket_mode, 0600u);
  EXPECT_FALSE(parse("service:\n  socket_mode: \"0680\"\n").ok());
  EXPECT_FALSE(parse("service:\n  socket_mode: \"rw\"\n").ok());
}

TEST(Config, PathsResolveAgainstTheFilesFolder) {
  auto r = parse_config("maps:\n  directory: maps\n", "t.yaml", kConfigDir);
  ASSERT_TRUE(r.ok()) << r.error();
  EXPECT_EQ(r->config.maps.directory, (fs::path(kConfigDir) / "maps").string());
  // The world must exist in loopback mode; hardware mode does not need one.
  r = parse_config("loopback:\n  world: nowhere.yaml\n", "t.yaml", kConfigDir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("t.yaml:2: loopback.world: no such file"), std::string::npos);
  EXPECT_TRUE(
      parse_config("mode: hardware\nloopback:\n  world: nowhere.yaml\n", "t.yaml", kConfigDir)
          .ok());
  EXPECT_FALSE(load_config("/nonexistent/incline.yaml").ok());
}

TEST(Config, MapsOntoTheModulesOptions) {
  const auto r = parse("safety:\n  laser_max_age_ms: 80\nnavigator:\n  goal_queue_capacity: 5\n");
  ASSERT_TRUE(r.ok()) << r.error();
  const auto s = safety_options(r->config);
  EXPECT_EQ(safety::check_options(s), nullptr);
  EXPECT_EQ(s.laser_max_age_us, 80000);
  EXPECT_EQ(s.odometry_max_age_us, 50000);
  EXPECT_EQ(s.period_us, 10000);
  const auto n = navigator_options(r->config);
  EXPECT_EQ(navigator::check_options(n), nullptr);
  EXPECT_EQ(n.goal_queue_capacity, 5u);
  EXPECT_DOUBLE_EQ(default_goal(r->config).tolerance_xy_m, 0.15);
  const auto c = control_server_options(r->config);
  EXPECT_EQ(c.socket_path, "/run/incline/control.sock");
  EXPECT_EQ(c.socket_mode, 0660u);
}

// Every key of config/incline.yaml is documented in docs/config.md (as `dotted.key`).
void collect(const YAML::Node& n, const std::string& prefix, std::vector<std::string>& out) {
  for (auto it = n.begin(); it != n.end(); ++it) {
    const std::string key = prefix.empty() ? it->first.Scalar() : prefix + "." + it->first.Scalar();
    if (it->second.IsMap()) {
      collect(it->second, key, out);
    } else {
      out.push_back(key);
    }
  }
}

TEST(Config, EveryFieldIsDocumented) {
  std::ifstream doc_in(std::string(INCLINE_SOURCE_DIR) + "/docs/config.md");
  ASSERT_TRUE(doc_in.good());
  std::stringstream ss;
  ss << doc_in.rdbuf();
  const std::string doc = ss.str();
  std::vector<std::string> keys;
  collect(YAML::LoadFile(kConfigDir + "/incline.yaml"), "", keys);
  EXPECT_GT(keys.size(), 150u);
  for (const auto& k : keys) {
    EXPECT_NE(doc.find("`" + k + "`"), std::string::npos) << k << " is not in docs/config.md";
  }
}

}  // namespace
}  // namespace incline::core::service
