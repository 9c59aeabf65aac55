name: vnav_dynamical
description: >
  Dynamical sequencing, section 3.2.3: one mode per controller, eq (31).
  Each controller is a task (e, J, lambda, tau); at each switch into it the
  engine sets t_s and kappa by eq (27) from the control at t_s- (J_oa = J_ca = I),
  and each mode follows eq (26)/(32), so q_dot is continuous by construction.
extends: parts/vnav_base.yaml   # the states and the parameters with their defaults
control: {output: qdot, size: 3}   # q_dot = (v, omega, varpi), which the tasks keep continuous
discrete:
  OCC: false          # occlusion risk, d_occ <= D-
  COLL: false         # collision risk, d_coll <= d-
  END_OCCLU: false    # Remark 4: no return to occlusion avoidance until d_occ > D+
  END_COLL: false     # Remark 4: no return to collision avoidance until d_coll > d+
  pan_armed: false    # the pan has been on the avoidance side since entering ca (coll_end may fire)
  coll_obstacle: -1   # the obstacle avoided last (END_COLL applies to it only)
  side: 0.0           # epsilon of the avoidance motion
  c_l: 0.0            # l - v_r t - c_l is the first component of e_coll (eq 10)
  u: [0.0, 0.0, 0.0]  # control held by the zero-order hold
  coll_track: -1      # obstacle collision avoidance follows: index, -1 none (the nearest)
  sonar_n: -1         # sonar d_coll and theta_det come from (-1: exact geometry)
  sonar_k: 0          # the firing of the sonar ring in effect (t / sonar_period; which noise row)
  occ_track: -3       # danger avoided: obstacle index, -1/-2 image side, -3 not chosen yet
signals:
  snap: "vnav.model:snapshot"           # every quantity of the paper at this state
  d_occ_px: "vnav.model:d_occ_px"
  d_bord_px: "vnav.model:d_bord_px"
  d_coll: "vnav.model:d_coll"
  feature_error_px: "vnav.model:feature_error_px"
  clearance: "vnav.model:clearance"    # to the nearest obstacle, from the body (the sonars): 0 is contact
  coll_switch: "vnav.model:coll_switch" # > 0: another obstacle is nearer than the tracked one by retarget_m
  sonar_best: "vnav.model:sonar_best"   # the sensor with the smallest reading
  sonar_switch: "vnav.model:sonar_switch" # > 0: another sensor reads less than the tracked one by sonar_margin_m
  sonar_fired: "vnav.model:sonar_fired"   # the sensor tracked after the firing at this tick
  sonar_tick: "vnav.model:sonar_tick"     # number of the firing at this tick
  occ_best: "vnav.model:occ_best"       # nearest danger to the features (Remark 1)
  occ_switch: "vnav.model:occ_switch"   # > 0: another danger is nearer by retarget_px
  occluded: "vnav.model:occluded"
  nearest_obstacle: "vnav.model:nearest_obstacle"
  e_vs: "vnav.model:e_vs"               # eq (3)
  e_oa: "vnav.model:e_oa"               # eq (5)
  e_ca: "vnav.model:e_ca"               # eq (11)
  J_vs: "vnav.model:J_vs"
  side_now: "vnav.model:side_now"
  c_l_now: "vnav.model:c_l_now"
modes:
  start:              # the robot at rest before the mission
    outputs: {qdot: "array([0.0, 0.0, 0.0])"}
    flow: {}
  vs:                 # eq (28), (32): qdot = solve(J_vs, -lambda_vs e_vs + kappa exp(-tau_vs (t - t_s)))
    task: {e: e_vs, J: J_vs, lambda: lambda_vs, tau: tau_vs}
    outputs: &held {qa: "u if T_sample > 0 else qdot"}   # the zero-order hold, when there is one
    flow: &base {x: "qa[0]*cos(theta)", y: "qa[0]*sin(theta)", theta: "qa[1]", pan: "qa[2]", l: "qa[0]"}
  oa:                 # eq (29), (32), J_oa = I
    task: {e: e_oa, lambda: lambda_oa, tau: tau_oa}
    outputs: *held
    flow: *base
  ca:                 # eq (30), (32), J_ca = I
    task: {e: e_ca, lambda: lambda_ca, tau: tau_ca}
    outputs: *held
    flow: *base
  arrived:
    flow: {}
    outputs: {qdot: "[0.0, 0.0, 0.0]"}
    terminal: true
  occlusion_stop:      # Remark 1: the occlusion cannot be avoided, the robot stops
    flow: {}
    outputs: {qdot: "[0.0, 0.0, 0.0]"}
    terminal: true
  collided:
    flow: {}
    outputs: {qdot: "[0.0, 0.0, 0.0]"}
    terminal: true
transitions:
  - name: retarget_vs         # Remark 1 with hysteresis: follow the nearest danger
    tags: [switch]
    from: vs
    to: vs
    guard: occ_switch
    direction: rising
    reset: {occ_track: occ_best}
  - name: retarget_{from}      # the task changes: a new kappa keeps q_dot continuous
    tags: [switch]
    from: [oa, ca]
    to: "{from}"
    guard: occ_switch
    direction: rising
    reset: {occ_track: occ_best}
    retask: true
  - name: coll_retarget        # another obstacle became nearer by retarget_m: a new avoidance, of it
    tags: [switch]
    from: ca                   # (epsilon and l as at an entry), with the kappa that keeps q_dot continuous
    to: ca
    guard: coll_switch
    direction: rising
    reset: {coll_track: nearest_obstacle, coll_obstacle: nearest_obstacle, side: side_now, c_l: c_l_now, pan_armed: "False"}
    retask: true
  - name: sonar_{from}             # another sonar reads less by sonar_margin_m: theta_det changes here
    from: [vs, oa]
    tags: [switch]
    to: "{from}"
    guard: sonar_switch
    direction: rising
    when: "sonar_n >= 0"
    reset: {sonar_n: sonar_best}
  - name: sonar_ca             # alpha jumps by 2 pi / 16: a new kappa keeps q_dot continuous
    tags: [switch]
    from: ca
    to: ca
    guard: sonar_switch
    direction: rising
    when: "sonar_n >= 0"
    reset: {sonar_n: sonar_best}
    retask: true
  - name: sonar_fire_{from}        # the ring fires again: new noise, and perhaps another sensor
    from: [vs, oa, ca]
    to: "{from}"
    every: sonar_period
    reset: {sonar_k: sonar_tick, sonar_n: sonar_fired}
  - name: begin       # from rest: kappa makes q_dot(0) = 0
    from: start
    to: vs
    when: "True"
    reset: {occ_track: occ_best, sonar_n: sonar_best}
  - name: occ                  # OCC: d_occ <= D-
    tags: [switch]
    from: vs
    to: oa
    guard: "d_occ_px - D_minus"
    direction: falling
    when: "not END_OCCLU"
    priority: 1
    reset: {OCC: "True"}
  - name: occ_end_bord         # the occluder left the image: END_OCCLU
    tags: [switch]
    from: oa
    to: vs
    guard: "d_bord_px - eps_bord_px"
    direction: falling
    reset: &end_occ {OCC: "False", END_OCCLU: "True"}
  - name: occ_end_D0           # or the features left the critical zone
    tags: [switch]
    from: oa
    to: vs
    guard: "d_occ_px - D_0"
    direction: rising
    reset: *end_occ
  - name: end_occlu_clear
    from: vs
    to: vs
    guard: "d_occ_px - D_plus"
    direction: rising
    when: "END_OCCLU"
    reset: {END_OCCLU: "False"}
  - name: coll_{from}          # COLL: d_coll <= d-, has priority over OCC
    tags: [switch]
    from: [vs, oa]
    to: ca
    guard: "d_coll - d_minus"
    direction: falling
    when: "not END_COLL"
    priority: 2
    reset: {COLL: "True", OCC: "False", coll_obstacle: nearest_obstacle, coll_track: nearest_obstacle, side: side_now, c_l: c_l_now, pan_armed: "False"}
  - name: arm_coll_end         # the pan is on the avoidance side: its return to 0 will end ca
    from: ca
    to: ca
    guard: "side * pan + pan_arm"
    direction: falling
    when: "not pan_armed"
    reset: {pan_armed: "True"}
  - name: coll_end             # camera and base aligned again (pan back to 0): END_COLL
    tags: [switch]
    from: ca
    to: vs
    guard: "side * pan"        # from the side the avoidance turned it to
    direction: rising
    when: "pan_armed"          # not at entry when the pan starts on the other side
    reset: &end_coll {COLL: "False", END_COLL: "True", coll_track: -1}
  - name: coll_end_turn        # or aligned again a full turn later (θ = ϑ as directions: pan = 2π on the other side)
    tags: [switch]
    from: ca                   # the pan never reached the avoidance side: the base went round the obstacle
    to: vs
    guard: "side * pan - 2 * pi"
    direction: rising
    reset: *end_coll   # the same reset as coll_end
  - name: end_coll_clear_{from}
    from: [vs, oa]
    to: "{from}"
    guard: "d_coll - d_plus"
    direction: rising
    when: "END_COLL"
    reset: {END_COLL: "False"}
  - name: end_coll_other_{from}   # another obstacle is now the nearest: END_COLL was about the last one
    from: [vs, oa]
    to: "{from}"
    guard: "abs(nearest_obstacle - coll_obstacle) - 0.5"
    direction: rising
    when: "END_COLL"
    reset: {END_COLL: "False"}
  - name: sample_{from}
    from: [vs, oa, ca]
    to: "{from}"
    every: T_sample
    offset: 0.0
    reset: {u: qdot}
  - name: collide_{from}
    from: [vs, oa, ca]
    tags: [switch]
    to: collided
    guard: clearance
    direction: falling
    priority: 12
  - name: lost_{from}
    from: [vs, oa, ca]
    tags: [switch]
    to: occlusion_stop
    guard: "d_occ_px - lost_px"
    direction: falling
    priority: 11
  - name: arrive_vs
    tags: [switch]
    from: vs
    to: arrived
    guard: "feature_error_px - goal_px"
    direction: falling
    priority: 10
initial:
  mode: start
  state: {x: 0.0, y: 0.0, theta: 0.0, pan: 0.0, l: 0.0}
