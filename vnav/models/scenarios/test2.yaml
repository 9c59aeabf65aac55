name: test2
description: >
  The paper's second test: the straight way to the landmark grazes a tall
  first obstacle O1, so near it the collision risk (xi_0 entered, never
  xi_-) and the occlusion risk (O1's border within D- of the features) arise
  together.  O2 is a low obstacle off the path.  Found by the search of
  docs/theory.md ("Section 4 claims"): convex combination is held near a
  local minimum there and reverses v, dynamical sequencing does not.
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 1.0, pan_deg: 2.3}
landmark: {x: 7.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O1, x: 3.89, y: 0.98, radius: 0.31, height: 1.5}
  - {name: O2, x: 6.0, y: -2.5, radius: 0.2, height: 0.1}
envelopes:
  image_px: {D_minus: 50, D_0: 100, D_plus: 150}
  distance_m: {d_minus: 0.3, d_0: 0.5, d_plus: 0.7}
t_end: 250
