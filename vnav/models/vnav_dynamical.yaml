name: vnav_dynamical
description: >
  Dynamical sequencing, section 3.2.3: one mode per controller, eq (31).
  Each controller is a task (e, J, lambda, tau); at each switch into it the
  engine sets t_s and kappa by eq (27) from the control at t_s- (J_oa = J_ca = I),
  and each mode follows eq (26)/(32), so q_dot is continuous by construction.
extends: parts/vnav_sequencing.yaml   # states, parameters, sensing signals, terminal modes
control: {output: qdot, size: 3}      # q_dot = (v, omega, varpi), which the tasks keep continuous
discrete:
  OCC: false          # occlusion risk, d_occ <= D-
  COLL: false         # collision risk, d_coll <= d-
  END_OCCLU: false    # Remark 4: no return to occlusion avoidance until d_occ > D+
  END_COLL: false     # Remark 4: no return to collision avoidance until d_coll > d+
  coll_obstacle: NONE   # the obstacle avoided last (END_COLL applies to it only)
signals:
  e_vs: "vnav.model:e_vs"               # eq (3)
  e_oa: "vnav.model:e_oa"               # eq (5)
  e_ca: "vnav.model:e_ca"               # eq (11)
  J_vs: "vnav.model:J_vs"
  # 0.5 or more once the nearest obstacle is another than the one avoided last (indices differ by 1 or more),
  # -0.5 while it is that one: the event is the nearest obstacle changing
  other_nearest: "abs(nearest_obstacle - coll_obstacle) - 0.5"
modes:
  start:              # the robot at rest before the mission
    outputs: {qdot: "array([0.0, 0.0, 0.0])"}
    flow: {}
  vs:                 # eq (28), (32): qdot = solve(J_vs, -lambda_vs e_vs + kappa exp(-tau_vs (t - t_s)))
    task: {e: e_vs, J: J_vs, lambda: lambda_vs, tau: tau_vs}
    outputs: &held {qa: "u if hold > 0 else qdot"}   # the zero-order hold, when there is one
    flow: &base {x: "qa[0]*cos(theta)", y: "qa[0]*sin(theta)", theta: "qa[1]", pan: "qa[2]", l: "qa[0]"}
  oa:                 # eq (29), (32), J_oa = I
    task: {e: e_oa, lambda: lambda_oa, tau: tau_oa}
    outputs: *held
    flow: *base
  ca:                 # eq (30), (32), J_ca = I
    task: {e: e_ca, lambda: lambda_ca, tau: tau_ca}
    outputs: *held
    flow: *base
transitions:   # "retask": the task changes within the mode (a new danger, obstacle or sensor): kappa again
  - {name: "retarget_{from}", tags: [switch], from: [vs, oa, ca], to: "{from}", retask: true,   # Remark 1,
     guard: occ_switch, direction: rising, reset: {occ_track: occ_best}}                      # with hysteresis
  - name: coll_retarget      # another obstacle became nearer by retarget_m: a new avoidance of it (epsilon, l)
    tags: [switch]
    from: ca
    to: ca
    guard: coll_switch
    direction: rising
    reset: {coll_track: nearest_obstacle, coll_obstacle: nearest_obstacle, side: side_now, c_l: c_l_now,
            pan_armed: "False"}
    retask: true
  - {name: "sonar_{from}", tags: [switch], from: [vs, oa, ca], to: "{from}", retask: true,   # another sonar reads
     guard: sonar_switch, direction: rising, when: "sonar_n != NONE", reset: {sonar_n: sonar_best}}   # less: theta_det
  - {name: "sonar_fire_{from}", from: [vs, oa, ca], to: "{from}", every: sonar_period,   # the ring fires again:
     reset: {sonar_k: sonar_tick, sonar_n: sonar_fired}}                                 # new noise, new sensor?
  - {name: begin, from: start, to: vs, when: "True", reset: {occ_chosen: "True", occ_track: occ_best,
                                                                      sonar_n: sonar_best}}   # from rest
  - {name: occ, tags: [switch], from: vs, to: oa, guard: "d_occ_px - D_minus", direction: falling,   # OCC: d_occ <= D-
     when: "not END_OCCLU", priority: 1, reset: {OCC: "True"}}
  - {name: occ_end_bord, tags: [switch], from: oa, to: vs, guard: "d_bord_px - eps_bord_px", direction: falling,
     reset: &end_occ {OCC: "False", END_OCCLU: "True"}}   # the occluder left the image: END_OCCLU
  - {name: occ_end_D0, tags: [switch], from: oa, to: vs, guard: "d_occ_px - D_0", direction: rising,
     reset: *end_occ}                                     # or the features left the critical zone
  - {name: end_occlu_clear, from: vs, to: vs, guard: "d_occ_px - D_plus", direction: rising, when: "END_OCCLU",
     reset: {END_OCCLU: "False"}}
  - name: "coll_{from}"      # COLL: d_coll <= d-, has priority over OCC
    tags: [switch]
    from: [vs, oa]
    to: ca
    guard: "d_coll - d_minus"
    direction: falling
    when: "not END_COLL"
    priority: 2
    reset: {COLL: "True", OCC: "False", coll_obstacle: nearest_obstacle, coll_track: nearest_obstacle,
            side: side_now, c_l: c_l_now, pan_armed: "False"}
  - {name: arm_coll_end, from: ca, to: ca, guard: "side * pan + pan_arm", direction: falling,   # the pan is on the
     when: "not pan_armed", reset: {pan_armed: "True"}}          # avoidance side: its return to 0 will end ca
  - {name: coll_end, tags: [switch], from: ca, to: vs, guard: "side * pan", direction: rising,   # camera and base
     when: "pan_armed", reset: &end_coll {COLL: "False", END_COLL: "True", coll_track: NONE}}     # aligned: END_COLL
  - {name: coll_end_turn, tags: [switch], from: ca, to: vs, guard: "side * pan - 2 * pi", direction: rising,
     reset: *end_coll}   # or a full turn later: the pan never reached the avoidance side, the base went round
  - {name: "end_coll_clear_{from}", from: [vs, oa], to: "{from}", guard: "d_coll - d_plus", direction: rising,
     when: "END_COLL", reset: {END_COLL: "False"}}
  - {name: "end_coll_other_{from}", from: [vs, oa], to: "{from}", direction: rising, when: "END_COLL",
     guard: other_nearest, reset: {END_COLL: "False"}}   # END_COLL was about the obstacle avoided last
  - {name: "sample_{from}", from: [vs, oa, ca], to: "{from}", every: hold, offset: 0.0, reset: {u: qdot}}
  - {name: "collide_{from}", tags: [switch], from: [vs, oa, ca], to: collided, guard: clearance,
     direction: falling, priority: 12}
  - {name: "lost_{from}", tags: [switch], from: [vs, oa, ca], to: occlusion_stop, guard: "d_occ_px - lost_px",
     direction: falling, priority: 11}
  - {name: arrive_vs, tags: [switch], from: vs, to: arrived, guard: "feature_error_px - goal_px",
     direction: falling, priority: 10}
initial:
  mode: start
  state: {x: 0.0, y: 0.0, theta: 0.0, pan: 0.0, l: 0.0}
