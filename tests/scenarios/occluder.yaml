name: occluder
description: a tall pole beside the landmark in the image; for occlusion avoidance alone
robot:
  start: {x: 0.0, y: 0.0, theta_deg: 0.0, pan_deg: 0.0}
landmark: {x: 6.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles:
  - {name: pole, x: 3.0, y: 0.45, radius: 0.15, height: 1.5}
t_end: 40
