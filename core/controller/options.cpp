#include "core/controller/options.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace incline::core::controller {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

std::int64_t ms_to_ns(double ms) {
  return static_cast<std::int64_t>(std::llround(ms * 1e6));
}

}  // namespace

const char* to_string(Mode m) noexcept {
  switch (m) {
    case Mode::kNavigate:
      return "navigate";
    case Mode::kMapping:
      return "mapping";
  }
  return "unknown";
}

Pose2D laser_in_base(const SensorMounts& m) noexcept {
  return {m.laser_x_m, m.laser_y_m, m.laser_yaw_rad};
}

ControllerOptions controller_options(const service::Config& c, Mode mode) {
  ControllerOptions o;
  o.mode = mode;

  o.executive.period_us = c.control.period_us;
  o.executive.warmup_cycles = 10;
  o.executive.summary_every_cycles = 100;

  o.channels.plan_queue_capacity = static_cast<std::size_t>(c.navigator.plan_queue_capacity);
  o.channels.command_queue_capacity = static_cast<std::size_t>(c.service.command_queue_capacity);
  o.channels.scan_queue_capacity = 16;
  o.service = c.service;

  const auto& r = c.robot;
  o.mounts.laser_x_m = r.laser.x_m;
  o.mounts.laser_y_m = r.laser.y_m;
  o.mounts.laser_z_m = r.laser.z_m;
  o.mounts.laser_yaw_rad = r.laser.yaw_deg * kDegToRad;
  o.mounts.camera_x_m = r.camera.x_m;
  o.mounts.camera_y_m = r.camera.y_m;
  o.mounts.camera_z_m = r.camera.z_m;
  o.mounts.camera_pitch_down_rad = r.camera.pitch_down_deg * kDegToRad;

  // Devices. The driver's command limits are the robot's; the safety supervisor clamps too.
  const auto& d = c.devices;
  o.segway.status_timeout_ns = ms_to_ns(d.segway.status_timeout_ms);
  o.segway.reopen_backoff_min_ns = ms_to_ns(d.segway.reopen_backoff_ms);
  o.segway.reopen_backoff_max_ns = ms_to_ns(d.segway.reopen_backoff_max_ms);
  o.segway.max_speed_mps = c.limits.max_speed_mps;
  o.segway.max_yaw_rate_radps = c.limits.max_yaw_rate_radps;
  // The supervisor ramps the command with the configured limits; the driver's own ramp only
  // guards against a late cycle, so it is at least as permissive.
  o.segway.max_accel_mps2 = std::max(o.segway.max_accel_mps2, c.limits.max_accel_mps2);
  o.segway.max_decel_mps2 = std::max(o.segway.max_decel_mps2, c.limits.max_decel_mps2);
  o.segway.max_yaw_accel_radps2 =
      std::max(o.segway.max_yaw_accel_radps2, c.limits.max_yaw_accel_radps2);
  o.segway.track_width_m = 0.54;
  o.hokuyo.stale_after_ns = ms_to_ns(d.hokuyo.stale_after_ms);
  o.hokuyo.max_range_m = r.laser.max_range_m;
  o.cloud.decimation = d.camera.decimation;
  o.cloud.min_depth_m = d.camera.min_depth_m;
  o.cloud.max_depth_m = d.camera.max_depth_m;

  // AMCL.
  const auto& l = c.localization;
  o.amcl.min_particles = l.min_particles;
  o.amcl.max_particles = l.max_particles;
  o.amcl.kld_epsilon = l.kld_epsilon;
  o.amcl.kld_probability = l.kld_probability;
  o.amcl.resample_interval = l.resample_interval;
  o.amcl.recovery_alpha_slow = l.recovery_alpha_slow;
  o.amcl.recovery_alpha_fast = l.recovery_alpha_fast;
  o.amcl.update_min_d_m = l.update_min_d_m;
  o.amcl.update_min_a_rad = l.update_min_a_rad;
  o.amcl.max_beams = l.max_beams;
  o.amcl.motion.alpha1 = l.alpha1;
  o.amcl.motion.alpha2 = l.alpha2;
  o.amcl.motion.alpha3 = l.alpha3;
  o.amcl.motion.alpha4 = l.alpha4;
  o.amcl.laser.z_hit = l.z_hit;
  o.amcl.laser.z_rand = l.z_rand;
  o.amcl.laser.sigma_hit_m = l.sigma_hit_m;
  o.amcl.laser.max_occ_dist_m = l.max_occ_dist_m;
  o.amcl.laser.range_max_m = r.laser.max_range_m;
  o.amcl.laser_in_base = laser_in_base(o.mounts);
  o.amcl.jump_gate_xy_m = l.jump_gate_xy_m;
  o.amcl.jump_gate_yaw_rad = l.jump_gate_yaw_rad;
  o.amcl.jump_confirm_updates = l.jump_confirm_updates;
  o.amcl.jump_keep_fraction = l.jump_keep_fraction;
  o.amcl.jump_min_match_gain = l.jump_min_match_gain;
  o.amcl.seed = l.seed;
  o.initial_std_xy_m = l.initial_std_xy_m;
  o.initial_std_yaw_rad = l.initial_std_yaw_rad;

  // Local costmap: axis-aligned in the map frame (as ROS's rolling window), so "along the
  // robot" becomes the map's y extent.
  const auto& cm = c.costmap;
  o.costmap.width_m = cm.width_m;
  o.costmap.height_m = cm.length_m;
  o.costmap.resolution_m = cm.resolution_m;
  o.costmap.footprint_radius_m = r.footprint_radius_m;
  o.costmap.inflation_radius_m = std::max(cm.inflation_radius_m, r.footprint_radius_m);
  o.costmap.mark_range_max_m = cm.obstacle_max_range_m;
  o.costmap.raytrace_range_max_m = cm.raytrace_max_range_m;
  o.costmap.laser.x_m = r.laser.x_m;
  o.costmap.laser.y_m = r.laser.y_m;
  o.costmap.laser.z_m = r.laser.z_m;
  o.costmap.laser.yaw_rad = r.laser.yaw_deg * kDegToRad;
  o.costmap.slope.enabled = cm.slope_aware;
  o.costmap.slope.ground_tolerance_m = cm.ground_tolerance_m;
  o.costmap.slope.max_obstacle_height_m = r.height_m;
  o.slope_aware = cm.slope_aware;

  // Elastic band and its controller (names as in eband_local_planner where they match).
  const auto& lp = c.local_planner;
  auto& band = o.local_planner.band;
  band.max_bubbles = lp.max_bubbles;
  band.robot_radius_m = r.footprint_radius_m;
  band.overlap = lp.min_bubble_overlap;
  band.iterations = lp.optimization_iterations;
  auto& ctl = o.local_planner.control;
  ctl.max_speed_mps = c.limits.max_speed_mps;
  ctl.max_turn_rate_radps = c.limits.max_yaw_rate_radps;
  ctl.max_accel_mps2 = c.limits.max_accel_mps2;
  ctl.max_decel_mps2 = c.limits.max_decel_mps2;
  ctl.max_turn_accel_radps2 = c.limits.max_yaw_accel_radps2;
  ctl.max_slope_rad = r.max_climb_slope_deg * kDegToRad;
  ctl.slope_speed_factor =
      std::clamp(lp.slope_speed_mps / std::max(1e-3, c.limits.max_speed_mps), 0.05, 1.0);
  ctl.min_speed_near_obstacles_mps = lp.near_obstacle_speed_mps;
  ctl.slow_clearance_m = std::max(lp.near_obstacle_distance_m, ctl.stop_clearance_m + 0.01);
  ctl.rotate_in_place_above_rad = lp.rotate_in_place_angle_rad;
  ctl.rotate_in_place_until_rad =
      std::min(ctl.rotate_in_place_until_rad, 0.5 * lp.rotate_in_place_angle_rad);
  // Rolling off ends a turn in place below the angle that starts one (else it would not end).
  ctl.roll_off_heading_rad = std::min(lp.roll_off_angle_rad, 0.95 * lp.rotate_in_place_angle_rad);
  ctl.roll_off_clearance_m = lp.roll_off_clearance_m;
  ctl.slope_edge_clearance_m = lp.slope_edge_clearance_m;
  ctl.slope_edge_min_pitch_rad = lp.slope_edge_min_pitch_rad;
  ctl.slope_free_way_lag_s = lp.slope_free_way_lag_s;
  // The controller stops inside this; the navigator checks the goal's own tolerance.
  ctl.xy_goal_tolerance_m =
      std::min(ctl.xy_goal_tolerance_m, 0.6 * c.navigator.default_tolerance_xy_m);
  ctl.goal_stop_short_m = 0.5 * ctl.xy_goal_tolerance_m;
  ctl.yaw_goal_tolerance_rad =
      std::min(lp.yaw_goal_tolerance_rad, 0.6 * c.navigator.default_tolerance_yaw_rad);
  ctl.goal_approach_miss_fraction = lp.goal_approach_miss_fraction;
  ctl.early_goal_turn_lag_s = lp.early_goal_turn_lag_s;
  // The dead band stays below the angle that starts a turn in place (the factor's other end).
  ctl.heading_slow_deadband_rad =
      std::min(lp.heading_slow_deadband_rad, 0.5 * ctl.rotate_in_place_above_rad);
  o.local_planner.band_mover_sweep_s = lp.mover_sweep_s;
  o.local_planner.band_mover_sweep_arrival = lp.mover_sweep_arrival;

  // Keeping clear of people; its footprint and limits come from the band and the controller
  // (LocalPlanner::init).
  const auto& kc = c.keep_clear;
  auto& k = o.local_planner.keep_clear;
  k.enabled = kc.enabled;
  k.watch_gap_m = kc.watch_gap_m;
  k.approach_speed_mps = kc.approach_speed_mps;
  k.yield_time_s = kc.yield_time_s;
  k.back_off_gap_m = kc.back_off_gap_m;
  k.back_off_time_s = kc.back_off_time_s;
  k.back_off_speed_mps = kc.back_off_speed_mps;
  k.hold_s = kc.hold_s;
  k.emergency_margin_m = kc.emergency_margin_m;
  k.leave_mover_paths = kc.leave_mover_paths;
  k.mover_path_horizon_s = kc.mover_path_horizon_s;
  k.mover_path_margin_m = kc.mover_path_margin_m;
  k.leave_speed_mps = kc.leave_speed_mps;
  k.leave_reverse_speed_mps = kc.leave_reverse_speed_mps;
  k.leave_turn_rate_radps = kc.leave_turn_rate_radps;
  k.leave_standoff_m = kc.leave_standoff_m;
  k.leave_switch_s = kc.leave_switch_s;
  k.leave_check_max_m = kc.leave_check_max_m;
  k.mover_memory_s = kc.mover_memory_s;
  k.mover_reacquire_m = kc.mover_reacquire_m;

  o.navigator = service::navigator_options(c);
  o.default_goal = service::default_goal(c);
  o.safety = service::safety_options(c);
  if (mode == Mode::kMapping) o.safety.localization_max_age_us = 0;

  // Global planner.
  const auto& p = c.planner;
  switch (p.algorithm) {
    case service::PlannerAlgorithm::kVssRrt:
      o.planner.kind = planning::PlannerKind::kVssRrt;
      break;
    case service::PlannerAlgorithm::kRrt:
      o.planner.kind = planning::PlannerKind::kRrt;
      break;
    case service::PlannerAlgorithm::kRrtConnect:
      o.planner.kind = planning::PlannerKind::kRrtConnect;
      break;
  }
  o.planner.step_m = p.step_m;
  o.planner.max_nodes_per_tree = p.max_nodes_per_tree;
  o.planner.nn_bucket_size_m = p.nn_bucket_size_m;
  o.planner.obstacle_backoff_m = p.obstacle_backoff_m;
  o.planner.min_extension_m = p.min_extension_m;
  o.planner.extend_candidates = p.extend_candidates;
  o.planner.narrow_sample_fraction = p.narrow_sample_fraction;
  o.planner.replan_reuse_path = p.replan_reuse_path;
  o.planner.smoothing.enabled = p.smoothing;
  o.planner.smoothing.shortcut_passes = p.shortcut_passes;
  o.planner.smoothing.corner_passes = p.pull_passes;
  o.planner.smoothing.tolerance_m = p.smoothing_tolerance_m;
  o.footprint.footprint_radius_m = r.footprint_radius_m + o.planning_margin_m;
  o.termination.max_iterations = p.max_iterations;
  o.termination.time_budget = std::chrono::nanoseconds(ms_to_ns(p.time_budget_ms));
  o.seed = p.seed;
  return o;
}

}  // namespace incline::core::controller
