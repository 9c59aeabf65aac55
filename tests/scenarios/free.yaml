name: free
description: no obstacle, the landmark centred in the image; for the eq (25)/(26) equivalence
robot:
  start: {x: 0.0, y: 0.3, theta_deg: -3.0, pan_deg: 0.0}
landmark: {x: 6.0, y: 0.0, height: 0.4, size: 0.5, facing_deg: 180}
goal: {distance: 2.0}
obstacles: []
t_end: 40
