name: test1
description: >
  The paper's first test: two low obstacles that only threaten the base.
  The robot starts out of every danger zone, but its camera is turned so far
  that the landmark sits near the image side: an occlusion risk (the image
  side, Remark 1) exists from the first instant.
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 0.0, pan_deg: -26.0}
landmark: {x: 7.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O1, x: 2.0, y: 0.55, radius: 0.3, height: 0.1}
  - {name: O2, x: 3.7, y: -0.55, radius: 0.25, height: 0.1}
envelopes:
  image_px: {D_minus: 50, D_0: 100, D_plus: 150}
  distance_m: {d_minus: 0.3, d_0: 0.5, d_plus: 0.7}
t_end: 200
