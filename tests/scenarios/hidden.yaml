name: hidden
description: a tall obstacle already hides part of the landmark at the start (Remark 1)
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 0.0, pan_deg: 0.0}
landmark: {x: 6.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: wall, x: 3.0, y: 0.05, radius: 0.3, height: 2.0}
t_end: 20
allow_hidden_start: true   # what the test is about: the stop it makes
