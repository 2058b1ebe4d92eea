# Task 4 (Task-4, the paper's Fig. 9): start near the ramp (south of its upper half) facing
# the staircase (heading -0.64 rad points at the stairs' foot at (10.6, 5.1)); the goal is on
# the platform just above the stairs. Through the stairs it would be ~6 m; the robot must not
# take them (stair_entries = 0) and goes back west around the ramp's foot and up the ramp
# instead: ~11.5 m (8-connected grid: 12.0 m), with many turns (the paper: slow, 0.38 m/s).
world: ../worlds/cafe.yaml
seed: 1
mapping:
  route: [[1, 1], [2.6, 1.2], [1.4, 1.4], [7, 1], [10.6, 3.0], [10.6, 4.2], [8.0, 5.2], [7.8, 7.5], [3.6, 8.0], [2.6, 5.6], [3, 9.2], [8.5, 9.2], [11.5, 8], [11.5, 6.6]]
  speed: 0.4
navigation:
  start: [7.5, 7.4, -0.64]
  initial_pose_error: [0.1, 0.1, 0.05]
  global_localization: false
  goals:
    - {pose: [10.6, 7.2, 0.0], tolerance_xy: 0.15, tolerance_yaw: 0.3}
  time_limit_s: 150
  actors: []
  faults: []
