# incline — the robot's default configuration (Segway RMP100, Hokuyo UTM-30LX, Xtion RGB-D).
# Every field is documented in docs/config.md. Every field is optional: an absent one keeps the
# default, which is the value written here. Units are in the names; angles in *_deg are
# degrees, in *_rad radians. Relative paths are relative to this file's folder.
# Installed as /etc/incline/incline.yaml; `incline run --config FILE` reads it.

mode: loopback                 # loopback: the simulator (no hardware); hardware: the robot

control:
  period_us: 10000             # 100 Hz control loop

threads:                       # ../shared/DESIGN.md "Threads and data flow"
  lock_memory: true
  prefault_stack_kib: 256
  control:  {fifo_priority: 80, nice: 0, cpu: 1}   # SCHED_FIFO, alone on CPU 1
  map_plan: {fifo_priority: 0, nice: 5, cpu: 0}    # octree, layers, SLAM, VSS-RRT
  service:  {fifo_priority: 0, nice: 0, cpu: 0}    # control socket, logs, sd_notify

devices:
  can:
    interface: can0
    bitrate: 500000
  segway:
    status_timeout_ms: 100
    reopen_backoff_ms: 500
    reopen_backoff_max_ms: 5000
  hokuyo:
    connection: serial         # serial (USB) | tcp (Ethernet models)
    device: /dev/ttyACM0
    baud: 115200
    host: 192.168.0.10
    port: 10940
    stale_after_ms: 100
  camera:
    backend: openni2           # openni2 | file | none
    uri: ""                    # "" = the first OpenNI2 device
    folder: ""                 # file backend only
    width: 640
    height: 480
    rate_hz: 30
    fx_px: 570.3
    fy_px: 570.3
    cx_px: 319.5
    cy_px: 239.5
    decimation: 4              # 640x480 -> 160x120 points
    min_depth_m: 0.5
    max_depth_m: 4.0

robot:
  footprint_radius_m: 0.32
  height_m: 1.0
  max_climb_slope_deg: 10.0
  laser:
    x_m: 0.15
    y_m: 0.0
    z_m: 0.30
    yaw_deg: 0.0
    fov_deg: 270.0
    beams: 1081
    rate_hz: 40
    max_range_m: 30.0
  camera:
    x_m: 0.0
    y_m: 0.0
    z_m: 0.55
    pitch_down_deg: 15.0
    hfov_deg: 58.0

limits:
  max_speed_mps: 1.0
  max_reverse_speed_mps: 0.3
  max_yaw_rate_radps: 1.0
  max_accel_mps2: 0.5
  max_decel_mps2: 1.0
  max_yaw_accel_radps2: 1.5

safety:
  odometry_max_age_ms: 50
  laser_max_age_ms: 100
  localization_max_age_ms: 250
  deadline_miss_streak: 3
  recovery_holdoff_ms: 500
  startup_holdoff: true          # the start waits the hold-off too; false: not for inputs still arriving (task5 unsafe: docs/benchmarks.md)
  event_log_capacity: 64
  stop_latency_budget_cycles: 2
  preserve_curvature: true

maps:
  directory: /var/lib/incline/maps
  traversable: traversable.yaml
  octree: octree.bt

service:
  socket_path: /run/incline/control.sock
  socket_mode: "0660"
  max_clients: 8
  max_line_bytes: 256
  status_period_ms: 100
  command_queue_capacity: 16

navigator:
  goal_queue_capacity: 16
  default_tolerance_xy_m: 0.15
  default_tolerance_yaw_rad: 0.3
  default_goal_time_limit_s: 120
  localized_xy_std_m: 0.15
  localized_yaw_std_rad: 0.15
  lost_xy_std_m: 0.5
  lost_yaw_std_rad: 0.5
  lost_after_s: 0.5
  localization_stale_s: 0.5
  localize_timeout_s: 30
  rotate_while_localizing: true
  recovery_yaw_rate_radps: 0.5
  recovery_timeout_s: 15
  max_recoveries_per_goal: 3
  plan_result_timeout_s: 1.0
  max_plan_attempts: 3
  retry_interval_s: 0.5
  blocked_replan_after_s: 0.0
  min_replan_interval_s: 0.5
  blocked_timeout_s: 20
  max_replans_per_goal: 100
  fault_timeout_s: 10
  plan_queue_capacity: 4
  correction_window_s: 2.0     # AMCL corrections summed over this window (forgetting) ...
  relocalized_xy_m: 0.35       # ... above either limit localization was lost: recover, replan
  relocalized_yaw_rad: 0.25
  improve_max_attempts: 5      # after a replan, ask this many times for a clearly shorter path
  improve_interval_s: 1.0      # ... one every this many seconds (0 attempts: off)
  improve_min_gain_m: 0.5      # an improved path is taken only if this much shorter than the rest
  improve_min_gain_fraction: 0.05  # ... and this fraction of the rest shorter (the larger counts)
  improve_defer_radius_m: 0.8  # no switch while a new obstacle (a person) is this close
  reroute_for_movers: true     # a person holding the robot back: ask for a path round behind them
  reroute_interval_s: 1.0      # ... at most one request every this many seconds
  reroute_horizon_s: 4.0       # their way is laid this far ahead in time ...
  reroute_time_margin_s: 0.6   # ... where they are still there this long after the robot could be
  reroute_max_detour_m: 1.5    # taken only if at most this much longer than the rest of the path

localization:                  # AMCL, names as in ROS amcl
  min_particles: 500
  max_particles: 2000
  kld_epsilon: 0.01
  kld_probability: 0.99
  resample_interval: 2
  recovery_alpha_slow: 0.001
  recovery_alpha_fast: 0.1
  update_min_d_m: 0.2
  update_min_a_rad: 0.5236
  max_beams: 60
  alpha1: 0.2
  alpha2: 0.2
  alpha3: 0.2
  alpha4: 0.2
  z_hit: 0.95
  z_rand: 0.05
  sigma_hit_m: 0.2
  max_occ_dist_m: 2.0
  initial_std_xy_m: 0.25
  initial_std_yaw_rad: 0.2
  # Continuity gate: once localized, a heaviest cluster this far from where odometry carries
  # the estimate is a jump (a person hiding part of the scan), followed only after it stays
  # the heaviest, matching the scan better by jump_min_match_gain, for jump_confirm_updates
  # updates (or at once when the tracked pose no longer matches: a kidnap).
  jump_gate_xy_m: 0.5          # 0: gate off
  jump_gate_yaw_rad: 0.5
  jump_confirm_updates: 3
  jump_min_match_gain: 0.1     # share of the beams a far pose must match more than the tracked one
  jump_keep_fraction: 0.5      # share of a disputed resampling kept on the tracked pose
  seed: 1

costmap:                       # the paper's 3 m x 4 m rolling window
  width_m: 3.0
  length_m: 4.0
  resolution_m: 0.05
  inflation_radius_m: 0.55
  obstacle_max_range_m: 2.5
  raytrace_max_range_m: 3.0
  slope_aware: true
  ground_tolerance_m: 0.05

local_planner:                 # Elastic Band, names as in eband_local_planner
  max_bubbles: 128
  min_bubble_overlap: 0.7
  tiny_bubble_distance_m: 0.01
  tiny_bubble_expansion_m: 0.01
  internal_force_gain: 1.0
  external_force_gain: 2.0
  optimization_iterations: 3
  k_prop: 4.0
  k_damp: 3.5
  slope_speed_mps: 0.5
  near_obstacle_speed_mps: 0.3
  near_obstacle_distance_m: 0.5
  rotate_in_place_angle_rad: 0.6
  heading_slow_deadband_rad: 0.0  # no slowing for heading errors below this (0.1: faster, task5 unsafe)
  roll_off_angle_rad: 0.5        # a start turn ends here already when the own bubble is ...
  roll_off_clearance_m: 0.15     # ... at least this: the robot rolls off on the turn's last part
  slope_edge_clearance_m: 0.10   # on a slope the speed rule counts the free radius this much more
  slope_edge_min_pitch_rad: 0.035  # ... from this pitch (2 deg)
  slope_free_way_lag_s: 0.1      # on a slope: up to the speed that stops within the free way
                                 # ahead after this lag (the edges alongside do not slow it); <0 off
  yaw_goal_tolerance_rad: 0.18   # the final turn ends inside this (at most 0.6 x navigator's)
  goal_approach_miss_fraction: 0.5  # last stretch: no turning away from the goal heading while
                                    # straight on passes within this x xy tolerance (0: off)
  early_goal_turn_lag_s: 0.1     # the goal turn starts while braking once a stop, with this much
                                 # base lag, ends inside the xy tolerance (negative: off)
  mover_sweep_s: 1.0             # the band keeps out of where a tracked person walks in the next
                                 # this many seconds (0: off; docs/config.md) ...
  mover_sweep_arrival: true      # ... from where they are when the robot could first be there

keep_clear:                    # people walking into the robot or its way (core/local_planner/keep_clear.h)
  enabled: true
  watch_gap_m: 0.8               # obstacles farther than this, edge to edge, are not watched
  approach_speed_mps: 0.3        # an obstacle's own closing speed above this: approaching
  yield_time_s: 1.2              # time to contact below which the robot stops closing in
  back_off_gap_m: 0.2            # gap below which it backs away (>= 0.05, < watch_gap_m) ...
  back_off_time_s: 0.8           # ... or time to contact below this
  back_off_speed_mps: 0.25       # backing-off speed (<= limits.max_reverse_speed_mps)
  hold_s: 0.6                    # the yield lasts this long after the last approach seen
  emergency_margin_m: 0.1        # braking unramped inside the stopping distance plus this
  # A tracked person's path: the strip its line sweeps ahead in time. The robot never stands,
  # waits or turns in place in it; it drives out sideways and crosses only with clearance.
  leave_mover_paths: true
  mover_path_horizon_s: 6.0      # the strip reaches this far ahead in time
  mover_path_margin_m: 0.15      # its half-width beyond contact
  leave_speed_mps: 0.6           # forwards out of the strip at up to this (<= limits.max_speed_mps)
  leave_reverse_speed_mps: 0.28  # in reverse (<= limits.max_reverse_speed_mps)
  leave_turn_rate_radps: 0.8     # turning towards the strip's normal on the way out
  leave_standoff_m: 0.05         # stops this short of the strip's edge
  leave_switch_s: 0.5            # the other way out must spare this much more time to switch
  leave_check_max_m: 2.0         # the way out must be free this far (or to the edge plus a stop)
  mover_memory_s: 2.0            # a lost person (behind table legs) is still watched this long
  mover_reacquire_m: 0.5         # ... until a track comes up within this of where it should be

planner:                       # VSS-RRT (the paper's Algorithm 1)
  algorithm: vss-rrt           # vss-rrt | rrt | rrt-connect
  step_m: 1.0
  max_nodes_per_tree: 20000
  nn_bucket_size_m: 0.5
  obstacle_backoff_m: 0.1
  min_extension_m: 0.05
  extend_candidates: 2
  narrow_sample_fraction: 0.5
  replan_reuse_path: true
  time_budget_ms: 50
  max_iterations: 1000000
  smoothing: true
  shortcut_passes: 2
  pull_passes: 3
  smoothing_tolerance_m: 0.02
  seed: 1

mapping:
  octree_resolution_m: 0.05    # the paper
  occupancy_threshold: 0.7     # the paper
  prob_hit: 0.7
  prob_miss: 0.4
  clamp_min: 0.1192
  clamp_max: 0.971
  max_range_m: 4.0
  method: layers               # layers (the paper) | heightmap
  layers: 4
  layer_spacing_m: 0.05
  node_min_travel_m: 0.2
  node_min_rotation_deg: 10
  loop_closure: true
  loop_search_radius_m: 8.0    # the laser sees across a room: older nodes 8 m away still share its walls
  loop_min_travel_m: 4.0       # close loops early, before the drift grows (café tour: RMS 0.026 -> 0.007 m)
  frame_queue_capacity: 8

loopback:                      # mode: loopback only
  world: worlds/cafe.yaml
  seed: 1
  start: [1.0, 1.0, 0.0]
