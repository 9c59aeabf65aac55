name: slow_leave
description: >
  After LEAVE at O2 convex combination lingers near it for about 25 s at a
  few mm/s, then the base enters xi_0 again while still leaving. q_ca gets
  weight again there; with its abscissa reference l - v_r t left running
  through the slow blend it asked for 2.5 m/s and drove the base into O2 at
  52.4 s (found by scripts/manoeuvre_search.py --family test1_like --seed 3).
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 0.0, pan_deg: -26.0}
landmark: {x: 7.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O1, x: 1.74, y: -1.18, radius: 0.3, height: 0.1}
  - {name: O2, x: 3.65, y: 0.22, radius: 0.25, height: 0.1}
envelopes:
  image_px: {D_minus: 50, D_0: 100, D_plus: 150}
  distance_m: {d_minus: 0.3, d_0: 0.5, d_plus: 0.7}
t_end: 200
