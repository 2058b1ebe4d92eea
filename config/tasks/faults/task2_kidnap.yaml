# Fault run: task 2 (ground to platform by the ramp) with kidnap injected at t = 5 s,
# while the robot drives towards the ramp: the true pose is displaced at once (no duration): AMCL notices, the navigator recovers by rotation and replans.
# Each stop must come within 2 control cycles of its cause; the report's faults list
# records the stop latency and whether the run recovered.
world: ../../worlds/cafe.yaml
seed: 1
mapping:
  route: [[1, 1], [2.6, 1.2], [1.4, 1.4], [7, 1], [10.6, 3.0], [10.6, 4.2], [8.0, 5.2], [7.8, 7.5], [3.6, 8.0], [2.6, 5.6], [3, 9.2], [8.5, 9.2], [11.5, 8], [11.5, 6.6]]
  speed: 0.4
navigation:
  start: [3.0, 7.8, 0.0]
  initial_pose_error: [0.1, 0.1, 0.05]
  global_localization: false
  goals:
    - {pose: [9.8, 8.6, 0.0], tolerance_xy: 0.15, tolerance_yaw: 0.3}
  time_limit_s: 120
  actors: []
  faults:
    - {at_s: 5.0, kind: kidnap}
