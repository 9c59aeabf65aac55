name: test2
description: >
  The paper's second test: near the first obstacle, which stands almost on
  the straight line to the landmark and is tall enough to hide it, the
  collision and occlusion risks arise together.
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 0.0, pan_deg: 0.0}
landmark: {x: 7.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O1, x: 2.5, y: 0.72, radius: 0.35, height: 1.5}
  - {name: O2, x: 3.9, y: -1.1, radius: 0.25, height: 0.3}
envelopes:
  image_px: {D_minus: 50, D_0: 100, D_plus: 150}
  distance_m: {d_minus: 0.3, d_0: 0.5, d_plus: 0.7}
t_end: 200
