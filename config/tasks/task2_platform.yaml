# Task 2 (Task-2, the paper's Fig. 8): from the ground to the platform (0.36 m) by the ramp.
# The start is west of the column's row, so the route swings north to the ramp's foot
# (x = 4.18 m), climbs east along it (4.76°) and turns onto the platform top.
# Shortest route: ~7.3 m (8-connected grid: 7.5 m); the paper: 7.0 m.
world: ../worlds/cafe.yaml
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
  faults: []
