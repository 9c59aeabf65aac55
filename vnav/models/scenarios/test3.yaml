name: test3
description: >
  The paper's additional test: a highly cluttered room with six obstacles,
  three (1.5 m) tall enough to hide the landmark and three (0.1 m, below
  the landmark's lowest corner at 0.15 m) that only block the base.
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 0.0, pan_deg: 0.0}
landmark: {x: 8.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O1, x: 1.8, y: 0.45, radius: 0.25, height: 1.5}
  - {name: O2, x: 2.0, y: -1.8, radius: 0.3, height: 0.1}
  - {name: O3, x: 3.6, y: -0.35, radius: 0.25, height: 0.1}
  - {name: O4, x: 4.4, y: 1.6, radius: 0.3, height: 1.5}
  - {name: O5, x: 6.3, y: 1.2, radius: 0.2, height: 1.5}
  - {name: O6, x: 5.4, y: -1.4, radius: 0.25, height: 0.1}
envelopes:
  image_px: {D_minus: 50, D_0: 100, D_plus: 150}
  distance_m: {d_minus: 0.3, d_0: 0.5, d_plus: 0.7}
t_end: 200
