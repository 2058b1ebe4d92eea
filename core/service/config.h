#pragma once
// The robot's configuration (config/incline.yaml, documented field by field in docs/config.md)
// as plain structs, and the loader that validates every field.
//
// Every field is optional in the file: an absent field keeps the default below (which is the
// value in config/incline.yaml; a test keeps them equal). Unknown keys, wrong types, values out
// of range and inconsistent combinations are errors of the form
//   FILE:LINE: section.key: what is wrong
// all of them reported at once. Relative paths are taken relative to the config file's folder
// (for loopback.world, then the installed share/incline/config folder).
// The per-module sections are kept plain (names with units) for the wiring to map onto each
// module's options struct; navigator, safety and the control server are mapped here.
// Not real-time safe (start-up only).

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/common/expected.h"
#include "core/navigator/navigator.h"
#include "core/safety/safety_supervisor.h"
#include "core/service/control_server.h"
#include "core/service/service_status.h"

namespace incline::core::service {

struct ThreadConfig {
  int fifo_priority = 0;  ///< 1..99: SCHED_FIFO at this priority; 0: SCHED_OTHER
  int nice = 0;           ///< -20..19, for SCHED_OTHER threads
  int cpu = -1;           ///< pin to this CPU; -1: not pinned
  friend bool operator==(const ThreadConfig&, const ThreadConfig&) = default;
};

struct ThreadsConfig {
  bool lock_memory = true;  ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  int prefault_stack_kib = 256;
  ThreadConfig control{80, 0, 1};
  ThreadConfig map_plan{0, 5, 0};
  ThreadConfig service{0, 0, 0};
  friend bool operator==(const ThreadsConfig&, const ThreadsConfig&) = default;
};

struct ControlConfig {
  std::int64_t period_us = 10000;
  friend bool operator==(const ControlConfig&, const ControlConfig&) = default;
};

struct CanConfig {
  std::string interface = "can0";
  int bitrate = 500000;  ///< what the interface must be brought up with (checked, not set)
  friend bool operator==(const CanConfig&, const CanConfig&) = default;
};

struct SegwayConfig {
  double status_timeout_ms = 100.0;  ///< no status frame this long: the base is silent (fault)
  double reopen_backoff_ms = 500.0;  ///< first wait before re-opening the bus after a fault
  double reopen_backoff_max_ms = 5000.0;
  friend bool operator==(const SegwayConfig&, const SegwayConfig&) = default;
};

enum class HokuyoConnection : std::uint8_t { kSerial, kTcp };

struct HokuyoConfig {
  HokuyoConnection connection = HokuyoConnection::kSerial;
  std::string device = "/dev/ttyACM0";  ///< serial (USB CDC) device
  int baud = 115200;
  std::string host = "192.168.0.10";  ///< Ethernet models
  int port = 10940;
  double stale_after_ms = 100.0;
  friend bool operator==(const HokuyoConfig&, const HokuyoConfig&) = default;
};

enum class CameraBackend : std::uint8_t { kOpenNi2, kFile, kNone };

struct CameraConfig {
  CameraBackend backend = CameraBackend::kOpenNi2;
  std::string uri;     ///< OpenNI2 device URI; empty: the first device
  std::string folder;  ///< file backend: folder of 16-bit PNGs with camera.yaml
  int width = 640;
  int height = 480;
  double rate_hz = 30.0;
  double fx_px = 570.3;
  double fy_px = 570.3;
  double cx_px = 319.5;
  double cy_px = 239.5;
  int decimation = 4;
  double min_depth_m = 0.5;
  double max_depth_m = 4.0;
  friend bool operator==(const CameraConfig&, const CameraConfig&) = default;
};

struct DevicesConfig {
  CanConfig can;
  SegwayConfig segway;
  HokuyoConfig hokuyo;
  CameraConfig camera;
  friend bool operator==(const DevicesConfig&, const DevicesConfig&) = default;
};

struct LaserMount {
  double x_m = 0.15;  ///< ahead of the axle
  double y_m = 0.0;
  double z_m = 0.30;
  double yaw_deg = 0.0;
  double fov_deg = 270.0;
  int beams = 1081;
  double rate_hz = 40.0;
  double max_range_m = 30.0;
  friend bool operator==(const LaserMount&, const LaserMount&) = default;
};

struct CameraMount {
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.55;
  double pitch_down_deg = 15.0;
  double hfov_deg = 58.0;
  friend bool operator==(const CameraMount&, const CameraMount&) = default;
};

struct RobotConfig {
  double footprint_radius_m = 0.32;
  double height_m = 1.0;              ///< obstacles below this height block the robot
  double max_climb_slope_deg = 10.0;  ///< θ of the traversable map
  LaserMount laser;
  CameraMount camera;
  friend bool operator==(const RobotConfig&, const RobotConfig&) = default;
};

struct LimitsConfig {
  double max_speed_mps = 1.0;
  double max_reverse_speed_mps = 0.3;
  double max_yaw_rate_radps = 1.0;
  double max_accel_mps2 = 0.5;
  double max_decel_mps2 = 1.0;
  double max_yaw_accel_radps2 = 1.5;
  friend bool operator==(const LimitsConfig&, const LimitsConfig&) = default;
};

struct SafetyConfig {
  double odometry_max_age_ms = 50.0;
  double laser_max_age_ms = 100.0;
  double localization_max_age_ms = 250.0;
  int deadline_miss_streak = 3;
  double recovery_holdoff_ms = 500.0;
  bool startup_holdoff = true;  ///< the first release waits the hold-off too (see SafetyOptions)
  int event_log_capacity = 64;
  int stop_latency_budget_cycles = 2;
  bool preserve_curvature = true;
  friend bool operator==(const SafetyConfig&, const SafetyConfig&) = default;
};

struct MapsConfig {
  std::string directory = "/var/lib/incline/maps";
  std::string traversable = "traversable.yaml";  ///< inside directory
  std::string octree = "octree.bt";              ///< inside directory
  friend bool operator==(const MapsConfig&, const MapsConfig&) = default;
};

struct ServiceConfig {
  std::string socket_path = "/run/incline/control.sock";
  unsigned socket_mode = 0660;
  int max_clients = 8;
  int max_line_bytes = 256;
  double status_period_ms = 100.0;  ///< how often the control loop publishes its status
  int command_queue_capacity = 16;
  friend bool operator==(const ServiceConfig&, const ServiceConfig&) = default;
};

struct NavigatorConfig {
  int goal_queue_capacity = 16;
  double default_tolerance_xy_m = 0.15;
  double default_tolerance_yaw_rad = 0.3;
  double default_goal_time_limit_s = 120.0;
  double localized_xy_std_m = 0.15;
  double localized_yaw_std_rad = 0.15;
  double lost_xy_std_m = 0.5;
  double lost_yaw_std_rad = 0.5;
  double lost_after_s = 0.5;
  double localization_stale_s = 0.5;
  double localize_timeout_s = 30.0;
  bool rotate_while_localizing = true;
  double recovery_yaw_rate_radps = 0.5;
  double recovery_timeout_s = 15.0;
  int max_recoveries_per_goal = 3;
  double plan_result_timeout_s = 1.0;
  int max_plan_attempts = 3;
  double retry_interval_s = 0.5;
  double blocked_replan_after_s = 0.0;
  double min_replan_interval_s = 0.5;
  double blocked_timeout_s = 20.0;
  int max_replans_per_goal = 100;
  double fault_timeout_s = 10.0;
  int plan_queue_capacity = 4;
  double correction_window_s = 2.0;
  double relocalized_xy_m = 0.35;
  double relocalized_yaw_rad = 0.25;
  int improve_max_attempts = 5;  ///< anytime improvement after a replan (0: off)
  double improve_interval_s = 1.0;
  double improve_min_gain_m = 0.5;          ///< an improved path is taken only this much shorter
  double improve_min_gain_fraction = 0.05;  ///< ... and this fraction of what is left shorter
  double improve_defer_radius_m = 0.8;      ///< no switch with a new obstacle this close
  bool reroute_for_movers = true;           ///< a path round a person holding the robot back
  double reroute_interval_s = 1.0;          ///< ... asked for at most this often
  double reroute_horizon_s = 4.0;           ///< the person's way is laid this far ahead in time
  double reroute_time_margin_s = 0.6;  ///< ... where they are still there this close to the robot
  double reroute_max_detour_m = 1.5;   ///< taken only if at most this much longer than the rest
  friend bool operator==(const NavigatorConfig&, const NavigatorConfig&) = default;
};

struct LocalizationConfig {
  int min_particles = 500;
  int max_particles = 2000;
  double kld_epsilon = 0.01;
  double kld_probability = 0.99;
  int resample_interval = 2;
  double recovery_alpha_slow = 0.001;
  double recovery_alpha_fast = 0.1;
  double update_min_d_m = 0.2;
  double update_min_a_rad = 0.5236;
  int max_beams = 60;
  double alpha1 = 0.2;
  double alpha2 = 0.2;
  double alpha3 = 0.2;
  double alpha4 = 0.2;
  double z_hit = 0.95;
  double z_rand = 0.05;
  double sigma_hit_m = 0.2;
  double max_occ_dist_m = 2.0;
  double initial_std_xy_m = 0.25;
  double initial_std_yaw_rad = 0.2;
  // The continuity gate (core/localization/amcl.h: AmclOptions, same names).
  double jump_gate_xy_m = 0.5;
  double jump_gate_yaw_rad = 0.5;
  int jump_confirm_updates = 3;
  double jump_min_match_gain = 0.1;
  double jump_keep_fraction = 0.5;
  std::uint64_t seed = 1;
  friend bool operator==(const LocalizationConfig&, const LocalizationConfig&) = default;
};

struct CostmapConfig {
  double width_m = 3.0;   ///< across the robot (y)
  double length_m = 4.0;  ///< along the robot (x)
  double resolution_m = 0.05;
  double inflation_radius_m = 0.55;
  double obstacle_max_range_m = 2.5;
  double raytrace_max_range_m = 3.0;
  bool slope_aware = true;
  double ground_tolerance_m = 0.05;
  friend bool operator==(const CostmapConfig&, const CostmapConfig&) = default;
};

struct LocalPlannerConfig {
  int max_bubbles = 128;
  double min_bubble_overlap = 0.7;
  double tiny_bubble_distance_m = 0.01;
  double tiny_bubble_expansion_m = 0.01;
  double internal_force_gain = 1.0;
  double external_force_gain = 2.0;
  int optimization_iterations = 3;
  double k_prop = 4.0;
  double k_damp = 3.5;
  double slope_speed_mps = 0.5;
  double near_obstacle_speed_mps = 0.3;
  double near_obstacle_distance_m = 0.5;
  double rotate_in_place_angle_rad = 0.6;
  double roll_off_angle_rad = 0.5;
  double roll_off_clearance_m = 0.15;
  double slope_edge_clearance_m = 0.10;
  double slope_edge_min_pitch_rad = 0.035;
  double slope_free_way_lag_s = 0.1;
  double yaw_goal_tolerance_rad = 0.18;
  double goal_approach_miss_fraction = 0.5;
  double early_goal_turn_lag_s = 0.1;
  double heading_slow_deadband_rad = 0.0;
  double mover_sweep_s = 1.0;
  bool mover_sweep_arrival = true;  ///< ... from the robot's earliest arrival at each point on
  friend bool operator==(const LocalPlannerConfig&, const LocalPlannerConfig&) = default;
};

/// Keeping clear of people (core/local_planner/keep_clear.h: KeepClearOptions, same names).
struct KeepClearConfig {
  bool enabled = true;
  double watch_gap_m = 0.8;
  double approach_speed_mps = 0.3;
  double yield_time_s = 1.2;
  double back_off_gap_m = 0.2;
  double back_off_time_s = 0.8;
  double back_off_speed_mps = 0.25;
  double hold_s = 0.6;
  double emergency_margin_m = 0.1;
  // A tracked person's path: the strip its line sweeps, which the robot leaves and stays out of.
  bool leave_mover_paths = true;
  double mover_path_horizon_s = 6.0;
  double mover_path_margin_m = 0.15;
  double leave_speed_mps = 0.6;
  double leave_reverse_speed_mps = 0.28;
  double leave_turn_rate_radps = 0.8;
  double leave_standoff_m = 0.05;
  double leave_switch_s = 0.5;
  double leave_check_max_m = 2.0;
  double mover_memory_s = 2.0;
  double mover_reacquire_m = 0.5;
  friend bool operator==(const KeepClearConfig&, const KeepClearConfig&) = default;
};

enum class PlannerAlgorithm : std::uint8_t { kVssRrt, kRrt, kRrtConnect };

struct PlannerConfig {
  PlannerAlgorithm algorithm = PlannerAlgorithm::kVssRrt;
  double step_m = 1.0;
  int max_nodes_per_tree = 20000;
  double nn_bucket_size_m = 0.5;
  double obstacle_backoff_m = 0.1;
  double min_extension_m = 0.05;
  int extend_candidates = 2;
  double narrow_sample_fraction = 0.5;
  bool replan_reuse_path = true;
  double time_budget_ms = 50.0;
  std::int64_t max_iterations = 1000000;
  bool smoothing = true;
  int shortcut_passes = 2;
  int pull_passes = 3;
  double smoothing_tolerance_m = 0.02;
  std::uint64_t seed = 1;
  friend bool operator==(const PlannerConfig&, const PlannerConfig&) = default;
};

enum class TraverseMethod : std::uint8_t { kLayers, kHeightmap };

struct MappingConfig {
  double octree_resolution_m = 0.05;
  double occupancy_threshold = 0.7;
  double prob_hit = 0.7;
  double prob_miss = 0.4;
  double clamp_min = 0.1192;
  double clamp_max = 0.971;
  double max_range_m = 4.0;
  TraverseMethod method = TraverseMethod::kLayers;
  int layers = 4;
  double layer_spacing_m = 0.05;
  double node_min_travel_m = 0.2;
  double node_min_rotation_deg = 10.0;
  bool loop_closure = true;
  double loop_search_radius_m = 8.0;  // a 30 m laser sees across a room: 8 m apart still overlap
  double loop_min_travel_m = 4.0;     // close loops before the drift grows
  int frame_queue_capacity = 8;
  friend bool operator==(const MappingConfig&, const MappingConfig&) = default;
};

struct LoopbackConfig {
  std::string world = "worlds/cafe.yaml";  ///< resolved to a usable path by the loader
  std::uint64_t seed = 1;
  std::array<double, 3> start{1.0, 1.0, 0.0};  ///< x, y, yaw of the simulated robot
  friend bool operator==(const LoopbackConfig&, const LoopbackConfig&) = default;
};

struct Config {
  RunMode mode = RunMode::kLoopback;
  ControlConfig control;
  ThreadsConfig threads;
  DevicesConfig devices;
  RobotConfig robot;
  LimitsConfig limits;
  SafetyConfig safety;
  MapsConfig maps;
  ServiceConfig service;
  NavigatorConfig navigator;
  LocalizationConfig localization;
  CostmapConfig costmap;
  LocalPlannerConfig local_planner;
  KeepClearConfig keep_clear;
  PlannerConfig planner;
  MappingConfig mapping;
  LoopbackConfig loopback;
  std::string source;  ///< the file it came from
  friend bool operator==(const Config&, const Config&) = default;
};

struct ConfigLoad {
  Config config;
  /// Keys the loader knows that the file did not set (they kept their defaults), dotted.
  std::vector<std::string> defaulted;
};

/// Reads and validates a config file.
Expected<ConfigLoad> load_config(const std::string& path);
/// Same from text; `source_name` names it in errors; relative paths resolve against `base_dir`.
Expected<ConfigLoad> parse_config(const std::string& yaml_text, const std::string& source_name,
                                  const std::string& base_dir);

/// Where the installed config data lives, the fallback for loopback.world: <prefix>/share/
/// incline/config, found from the running executable (<prefix>/bin/incline), whatever prefix it
/// was installed with; the build's install prefix when that cannot be read.
std::string installed_config_dir();

// Mappings onto the option structs of the modules of this folder's siblings.
navigator::NavigatorOptions navigator_options(const Config& c);
navigator::Goal default_goal(const Config& c);
safety::SafetyOptions safety_options(const Config& c);
ControlServerOptions control_server_options(const Config& c);

const char* to_string(HokuyoConnection c) noexcept;
const char* to_string(CameraBackend b) noexcept;
const char* to_string(PlannerAlgorithm a) noexcept;
const char* to_string(TraverseMethod m) noexcept;

}  // namespace incline::core::service
