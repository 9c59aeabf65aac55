name: ring
description: one obstacle, the robot inside xi+ beside it; for collision avoidance alone
robot:
  start: {x: 0.0, y: -1.05, theta_deg: 10.0, pan_deg: 5.0}
landmark: {x: 6.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: O, x: 0.0, y: 0.0, radius: 0.4, height: 0.2}
t_end: 40
