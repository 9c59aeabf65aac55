name: round_the_back
description: >
  The base reaches xi_- of O1 when O1 is already behind it on the right and
  the landmark a little to the left of its heading: the avoidance turns the
  base right, round O1, and the pan never swings to the avoidance side. The
  camera and the base are aligned again only a full turn later (pan = 2 pi);
  read as angles, theta = vartheta never held again and dynamical sequencing
  circled O1 until t_end (found by a random search over test-1 variants).
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 0.0, pan_deg: -26.0}
landmark: {x: 7.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O1, x: 1.678, y: -1.253, radius: 0.25, height: 0.1}
  - {name: O2, x: 3.537, y: 0.259, radius: 0.25, height: 0.1}
envelopes:
  image_px: {D_minus: 50, D_0: 100, D_plus: 150}
  distance_m: {d_minus: 0.3, d_0: 0.5, d_plus: 0.7}
t_end: 200
