# The mapping tour of the café (../shared/spec/tasks-and-reports.md): `incline map` drives it
# with the teleop stand-in at 0.4 m/s: a turn on the spot, out and back to look at the start
# (the camera sees the floor from 0.7 m ahead only), past the stairs' foot, north beside the
# platform's west face and west along the ramp's south side (task4 starts there), south to look
# at the floor between the tables and the glass pane (task3's short way) and back north, up the ramp
# and across the platform, building the 2D SLAM map, the octree and the traversable map.
# Mapping only: this task has no navigation section (every navigation task carries the same
# route).
world: ../worlds/cafe.yaml
seed: 1
mapping:
  route: [[1, 1], [2.6, 1.2], [1.4, 1.4], [7, 1], [10.6, 3.0], [10.6, 4.2], [8.0, 5.2], [7.8, 7.5], [3.6, 8.0], [2.6, 5.6], [3, 9.2], [8.5, 9.2], [11.5, 8], [11.5, 6.6]]
  speed: 0.4
