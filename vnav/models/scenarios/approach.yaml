name: approach
description: >
  One low obstacle (a danger for the base only) beside the straight way to
  the landmark; the robot starts facing the landmark, camera straight ahead,
  out of every danger zone. The study moves the obstacle sideways so that
  the straight way passes at 0 to 0.45 m from its surface (head-on to just
  inside xi_0): how each strategy follows xi_0 against the approach (section
  4, first test). As written, the straight way passes at 0.1 m.
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 0.0, pan_deg: 0.0}
landmark: {x: 7.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O, x: 3.0, y: 0.65, radius: 0.3, height: 0.1}
envelopes:
  image_px: {D_minus: 50, D_0: 100, D_plus: 150}
  distance_m: {d_minus: 0.3, d_0: 0.5, d_plus: 0.7}
t_end: 200
