name: leaving
description: >
  The tracked occluder (O1) leaves the image by its side while another tall
  obstacle (O2) enters it: the avoided danger must change by an event, never
  inside a flow (found by scripts/manoeuvre_search.py, seed 7).
robot:
  start: {x: 0.0, y: 0.0, theta_deg: -14.4, pan_deg: -12.4}
landmark: {x: 7.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O1, x: 3.33, y: 0.74, radius: 0.56, height: 1.5}
  - {name: O2, x: 4.33, y: -1.09, radius: 0.20, height: 1.5}
envelopes:
  image_px: {D_minus: 50, D_0: 100, D_plus: 150}
  distance_m: {d_minus: 0.3, d_0: 0.5, d_plus: 0.7}
t_end: 12
