name: vnav_ca
description: >
  The ca controller alone (eq 15) as a one-mode automaton, for checking it
  in isolation.  Run with: vnav run SCENARIO --strategy ca
states: [x, y, theta, pan, l]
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
  T_sample: 0.0     # zero-order hold period (s); 0 = continuous control
  goal_px: 0.5      # arrival: every landmark point within this of its goal (px)
  lost_px: 0.5      # Remark 1: stop when d_occ falls below this (px)
  eps_bord_px: 1.0  # an occluder has left the image when d_bord falls below this (px)
  retarget_px: 2.0  # track another danger once it is nearer than the tracked one by this (px)
  sonar_margin_m: 0.01 # m: the tracked sonar changes once another reads less by this (sensing: sonar)
  sonar_period: 0.0 # s: the ring fires this often, each time with new noise (0: noise drawn once)
discrete: {c_l: 0.0, side: 0.0, u: [0.0, 0.0, 0.0], occ_track: -3, sonar_n: -1, sonar_k: 0}
signals:
  snap: "vnav.model:snapshot"           # every quantity of the paper at this state
  d_occ_px: "vnav.model:d_occ_px"
  d_bord_px: "vnav.model:d_bord_px"
  d_coll: "vnav.model:d_coll"
  feature_error_px: "vnav.model:feature_error_px"
  clearance: "vnav.model:clearance"    # to the nearest obstacle, from the body: 0 is contact
  sonar_best: "vnav.model:sonar_best"   # the sensor with the smallest reading
  sonar_switch: "vnav.model:sonar_switch" # > 0: another sensor reads less by sonar_margin_m
  sonar_fired: "vnav.model:sonar_fired"   # the sensor tracked after the firing at this tick
  sonar_tick: "vnav.model:sonar_tick"     # number of the firing at this tick
  occ_best: "vnav.model:occ_best"       # nearest danger to the features (Remark 1)
  occ_switch: "vnav.model:occ_switch"   # > 0: another danger is nearer by retarget_px
  occluded: "vnav.model:occluded"
  qdot_ca: "vnav.model:qdot_ca"
modes:
  ca:
    outputs: {qdot: "qdot_ca", qa: "u if T_sample > 0 else qdot"}
    flow: {x: "qa[0]*cos(theta)", y: "qa[0]*sin(theta)", theta: "qa[1]", pan: "qa[2]", l: "qa[0]"}
transitions:
  - name: retarget         # Remark 1 with hysteresis: follow the nearest danger
    tags: [switch]
    from: ca
    to: ca
    guard: occ_switch
    direction: rising
    reset: {occ_track: occ_best}
  - name: track_start
    from: ca
    to: ca
    when: "occ_track < -2"
    reset: {occ_track: occ_best, sonar_n: sonar_best}
  - name: sonar_retrack    # another sonar reads less by sonar_margin_m
    tags: [switch]
    from: ca
    to: ca
    guard: sonar_switch
    direction: rising
    when: "sonar_n >= 0"
    reset: {sonar_n: sonar_best}
  - name: sonar_fire       # the ring fires again: new noise, and perhaps another sensor
    from: ca
    to: ca
    every: sonar_period
    reset: {sonar_k: sonar_tick, sonar_n: sonar_fired}
  - name: sample
    from: ca
    to: ca
    every: T_sample
    offset: 0.0
    reset: {u: qdot}
initial:
  mode: ca
  state: {x: 0.0, y: 0.0, theta: 0.0, pan: 0.0, l: 0.0}
