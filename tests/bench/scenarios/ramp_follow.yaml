# A bench scenario (controller_nav_seeds_bench's people_ramp_follow), not one of the product's
# tasks: task 2's route (config/tasks/task2_platform.yaml, from west of the column to the
# platform by the ramp) with person_2 walking up the ramp ahead of the robot at 0.3 m/s
# (cafe_ramp_walker.yaml beside this file: it appears at the ramp's foot, (4.3, 9.2), at
# t = 1 s, about 1.9 m from the robot). The 1.2 m ramp leaves no room to pass: the robot must
# follow it up without touching it, then reach the goal while the person walks the platform's
# north side and back. The case the slope's free-way speed rule must handle (band_controller.h):
# the way ahead ends at the person's back, not at the ramp's top.
world: cafe_ramp_walker.yaml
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
  actors: [person_2]
  faults: []
