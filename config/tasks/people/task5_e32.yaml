# Task 5 (../task5_person.yaml: goal (9.8, 8.6) on the platform by the ramp, person_1 appearing
# at (2, 5) at t = 6 s and walking y = 5 between x = 2 and x = 7 at 0.8 m/s, back and forth)
# from another start, so that the person avoidance is not fitted to task 5's one geometry.
# Geometry: start south of table_1's east half facing north; the route passes table_1 on its
# east and crosses y = 5 at x ~ 4 at t ~ 7-8 s, while the person, seen from t = 6 s about 2 m
# to the west, walks towards the crossing (the geometry task5_person.yaml's comment describes).
# On main at stop 19 the robot touches the person in 3 of seeds 1-50 on the true maps (it
# stops inside the person's way and backs out too slowly): docs/benchmarks.md "Heading dead band".
world: ../../worlds/cafe.yaml
seed: 1
mapping:
  route: [[1, 1], [2.6, 1.2], [1.4, 1.4], [7, 1], [10.6, 3.0], [10.6, 4.2], [8.0, 5.2], [7.8, 7.5], [3.6, 8.0], [2.6, 5.6], [3, 9.2], [8.5, 9.2], [11.5, 8], [11.5, 6.6]]
  speed: 0.4
navigation:
  start: [3.2, 0.8, 1.5708]
  initial_pose_error: [0.1, 0.1, 0.05]
  global_localization: false
  goals:
    - {pose: [9.8, 8.6, 0.0], tolerance_xy: 0.15, tolerance_yaw: 0.3}
  time_limit_s: 150
  actors: [person_1]
  faults: []
