# Task 5 (Task-5, the paper's Fig. 10): task 2's kind of route (ground to platform by the
# ramp) with person_1 crossing and blocking it. The person appears at (2, 5) at t = 6 s and
# walks east along y = 5 at 0.8 m/s (x = 2 + 0.8 (t - 6), back from x = 7 at t = 12.25 s).
# The robot starts south of table_1 and must cross y = 5 between the glass (x <= 1.5 at y = 6)
# and table_2 (the shortest route crosses at x ~ 3.8 after ~4.4 m). On the true maps the robot
# mostly passes table_1 on its east and meets the person there (it appears ~2.7 m away); on
# the mapped map it mostly passes on the west and is at x ~ 2, y ~ 4.2 at t = 6 s, where the
# person appears 0.25-0.5 m from it (78 of seeds 1-100 at stop 19): the band blocks, the robot
# stops, backs off and replans. That margin is the robot's timing, not its avoidance: 0.2 s
# sooner and it is inside the stopping distance (docs/benchmarks.md "Heading dead band").
# Shortest route without the person: ~14 m (8-connected grid: 14.7 m).
world: ../worlds/cafe.yaml
seed: 1
mapping:
  route: [[1, 1], [2.6, 1.2], [1.4, 1.4], [7, 1], [10.6, 3.0], [10.6, 4.2], [8.0, 5.2], [7.8, 7.5], [3.6, 8.0], [2.6, 5.6], [3, 9.2], [8.5, 9.2], [11.5, 8], [11.5, 6.6]]
  speed: 0.4
navigation:
  start: [2.5, 0.8, 1.5708]
  initial_pose_error: [0.1, 0.1, 0.05]
  global_localization: false
  goals:
    - {pose: [9.8, 8.6, 0.0], tolerance_xy: 0.15, tolerance_yaw: 0.3}
  time_limit_s: 150
  actors: [person_1]
  faults: []
