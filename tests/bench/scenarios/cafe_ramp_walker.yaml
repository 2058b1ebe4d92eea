# The reference café (config/worlds/cafe.yaml: the same primitives, so its maps serve both)
# with someone on the ramp instead of person_1: person_2 appears at the ramp's foot at t = 1 s,
# walks up it at 0.3 m/s (slower than the robot may climb), on along the platform's north wall,
# and back. For ramp_follow.yaml: the robot must follow on a ramp too narrow to pass.
name: cafe_ramp_walker
extent: [13.0, 10.0, 3.0]
primitives:
  - box: {id: wall_s, min: [0, 0, 0], max: [13, 0.1, 3]}
  - box: {id: wall_n, min: [0, 9.9, 0], max: [13, 10, 3]}
  - box: {id: wall_w, min: [0, 0, 0], max: [0.1, 10, 3]}
  - box: {id: wall_e, min: [12.9, 0, 0], max: [13, 10, 3]}
  - box: {id: platform, min: [8.5, 6.0, 0], max: [12.9, 9.9, 0.36]}
  - ramp: {id: ramp, start: [4.18, 9.2], end: [8.5, 9.2], width: 1.2, z0: 0.0, z1: 0.36}
  - stairs: {id: stairs, start: [10.6, 5.1], end: [10.6, 6.0], width: 1.2, steps: 3, z0: 0.0, z1: 0.36}
  - cylinder: {id: column, centre: [2.0, 7.5], radius: 0.2, z: [0, 3]}
  - table: {id: table_1, centre: [3.0, 3.0], size: [0.8, 0.8], height: 0.75, top: 0.04, leg_radius: 0.03}
  - table: {id: table_2, centre: [6.0, 4.0], size: [0.8, 0.8], height: 0.75, top: 0.04, leg_radius: 0.03}
  - box: {id: glass, min: [0.1, 6.0, 0], max: [1.5, 6.05, 3], see_through: [laser]}
actors:
  - {id: person_2, radius: 0.25, height: 1.7, path: [[4.3, 9.2], [8.7, 9.2], [11.6, 9.3]], speed: 0.3, start_s: 1.0}
robot_start: [1.0, 1.0, 0.0]
