# Task 1 (the paper's Table I, Task-1): a goal on the ground floor, ~8.6 m from the start.
# From the café's south-west corner east past table_1 to the open floor south of the stairs.
# Shortest collision-free route for the 0.32 m footprint: ~8.6 m (8-connected grid: 9.1 m).
world: ../worlds/cafe.yaml
seed: 1
mapping:
  route: [[1, 1], [2.6, 1.2], [1.4, 1.4], [7, 1], [10.6, 3.0], [10.6, 4.2], [8.0, 5.2], [7.8, 7.5], [3.6, 8.0], [2.6, 5.6], [3, 9.2], [8.5, 9.2], [11.5, 8], [11.5, 6.6]]
  speed: 0.4
navigation:
  start: [1.0, 1.0, 0.0]
  initial_pose_error: [0.1, 0.1, 0.05]
  global_localization: false
  goals:
    - {pose: [9.5, 2.5, 0.0], tolerance_xy: 0.15, tolerance_yaw: 0.3}
  time_limit_s: 120
  actors: []
  faults: []
