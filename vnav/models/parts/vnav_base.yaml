# What every vnav automaton shares: the robot's states and the parameters with their defaults, the one place
# they are written (each model says `extends: parts/vnav_base.yaml`; vnav.system.DEFAULT_GAINS reads its gains
# from here).  Not a model by itself: it has no modes.
states: [x, y, theta, pan, l]
constants:
  NONE: -1          # the index of no obstacle and of no sonar sensor (vnav.sensors.NONE)
params:
  # robot geometry (m): Dx from ViSP's Pioneer pan head; see docs/theory.md
  Dx: 0.103
  Cx: 0.05
  Cy: 0.0
  camera_height: 0.4
  body_radius: 0.25
  # camera: focal length and image width in pixels (60 deg field of view)
  focal_px: 554.3
  width_px: 640.0
  # world, filled from a scenario file by vnav (vnav/models/scenarios/*.yaml)
  landmark: []      # 4 corners (x, y, height), flattened
  s_star: []        # desired features (X1, Y1, ... X4, Y4), normalized
  z_star: []        # their depths at the goal
  obstacles: []     # (x, y, radius, height) per obstacle, flattened
  # envelopes: image (px) and floor (m), section 4
  D_minus: 50.0
  D_0: 100.0
  D_plus: 150.0
  d_minus: 0.3
  d_0: 0.5
  d_plus: 0.7
  # gains, the same for every test and both strategies
  lambda_vs: 0.05   # gamma_vs of eq (13) / lambda_vs of eq (32)
  lambda_oa: 0.6
  lambda_ca: 0.6
  tau_vs: 1.5       # transient rates of eq (26), tau > lambda
  tau_oa: 2.0
  tau_ca: 3.0
  beta_oa: 0.02
  damping_oa: 0.0 # rho > 0: damped inverse of J_occ in eq (5), bounded near rank loss (not in the paper)
  beta_ca: 0.006
  k_coll: 0.4       # k of eq (10)
  v_r: 0.25         # reference speed on xi_0 (m/s)
  # sensing
  sonar: 0.0        # 1: 16-sensor sonar ring, 0: exact geometry
  sonar_noise: 0.0  # std of the sonar noise (m)
  seed: 0.0
  # run
  hold: 0.0         # zero-order hold period (s); 0 = continuous control
  goal_px: 0.5      # arrival: every landmark point within this of its goal (px)
  lost_px: 0.5      # Remark 1: stop when d_occ falls below this (px)
  eps_bord_px: 1.0  # an occluder has left the image when d_bord falls below this (px)
  retarget_px: 2.0  # track another danger once it is nearer than the tracked one by this (px)
  pan_arm: 1.0e-3   # rad: the pan must reach this far on the avoidance side before its return to 0 ends it
  retarget_m: 0.02  # m: an avoidance moves to another obstacle once it is nearer than the tracked one by this
  sonar_margin_m: 0.01 # m: the tracked sonar changes once another reads less by this (sensing: sonar)
  sonar_period: 0.0 # s: the ring fires this often, each time with new noise (0: noise drawn once)
