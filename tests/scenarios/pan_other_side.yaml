name: pan_other_side
description: >
  The base meets O1 with the pan turned towards the side the avoidance will
  not use: the pan must first swing to the avoidance side before its return
  to 0 can end collision avoidance (found by scripts/manoeuvre_search.py,
  seed 7, where dynamical sequencing ended ca at the instant it entered it
  and hit O1).
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 2.7, pan_deg: 9.2}
landmark: {x: 7.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O1, x: 1.75, y: 0.96, radius: 0.48, height: 1.5}
  - {name: O2, x: 3.55, y: 0.89, radius: 0.25, height: 0.1}
envelopes:
  image_px: {D_minus: 50, D_0: 100, D_plus: 150}
  distance_m: {d_minus: 0.3, d_0: 0.5, d_plus: 0.7}
t_end: 12
