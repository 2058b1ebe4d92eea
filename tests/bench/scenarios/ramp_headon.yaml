# A bench scenario (controller_nav_seeds_bench's people_ramp_headon), not one of the product's
# tasks, and a KNOWN FAILURE (docs/benchmarks.md "Someone coming down the ramp"): task 2's route
# (config/tasks/task2_platform.yaml) with person_3 coming down the ramp towards the robot at
# 0.5 m/s (cafe_ramp_descender.yaml beside this file: it appears at the ramp's top at t = 5 s,
# when the robot nears the ramp's foot, and walks on west along y = 9.2). The 1.2 m ramp leaves
# no room to pass: the robot must wait off the ramp and out of the person's way (south of
# y = 8.4) until the person has come down and gone by. Main drives onto the ramp's foot, stops
# there when the band is blocked, and is walked into.
world: cafe_ramp_descender.yaml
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
  actors: [person_3]
  faults: []
