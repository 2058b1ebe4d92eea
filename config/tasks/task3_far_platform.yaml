# Task 3 (Task-3): from a far start on the ground (the south-west corner) to the platform's
# east side. The route crosses the café north between the tables, climbs the ramp and crosses
# the platform; the stairs lead straight up from the south but are never on it.
# Shortest route: ~16.5 m (8-connected grid: 17.1 m).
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
    - {pose: [11.5, 8.0, 1.5708], tolerance_xy: 0.15, tolerance_yaw: 0.3}
  time_limit_s: 150
  actors: []
  faults: []
