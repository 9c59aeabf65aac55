name: close_pair
description: >
  Two low obstacles 0.53 m apart, less than the paper's 2 d+: going round
  O1 brings the robot nearer to O2, and collision avoidance must move to O2
  by an event (coll_retarget), never inside a flow.
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 0.0, pan_deg: 0.0}
landmark: {x: 7.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O1, x: 2.0, y: 0.15, radius: 0.3, height: 0.1}
  - {name: O2, x: 2.6, y: -1.25, radius: 0.25, height: 0.1}
envelopes:
  image_px: {D_minus: 50, D_0: 100, D_plus: 150}
  distance_m: {d_minus: 0.3, d_0: 0.5, d_plus: 0.7}
t_end: 20
