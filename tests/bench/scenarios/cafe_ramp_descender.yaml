# The reference café (config/worlds/cafe.yaml: the same primitives, so its maps serve both)
# with someone coming down the ramp instead of person_1: person_3 appears at the ramp's top,
# (8.3, 9.2), at t = 5 s, walks down it at 0.5 m/s, on west along y = 9.2 to the west wall's
# corner (1.0, 9.2), and back. For ramp_headon.yaml.
name: cafe_ramp_descender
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
  - {id: person_3, radius: 0.25, height: 1.7, path: [[8.3, 9.2], [4.3, 9.2], [1.0, 9.2]], speed: 0.5, start_s: 5.0}
robot_start: [1.0, 1.0, 0.0]
