# A bad world for the CLI test: the ramp rises 1.2 m over 1 m (50°, the limit is 45°).
name: bad
extent: [10, 10, 3]
primitives:
  - ramp: {start: [1, 1], end: [2, 1], width: 1, z0: 0, z1: 1.2}
