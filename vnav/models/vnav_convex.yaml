name: vnav_convex
description: >
  Convex combination of the three controllers, eq (17), with mu_occ of
  eq (18) and mu_coll of eq (19).  One mode carries the control law; the
  flags OCCLU, LEAVE_OCC (the leaving condition of eq 18), AVOID and LEAVE
  are discrete variables flipped by guards at their exact crossing
  instants, and D1, d1 are captured by the resets when the leaving
  conditions hold (docs/theory.md).
extends: parts/vnav_sequencing.yaml   # states, parameters, sensing signals, terminal modes
params:
  leave_ramp_s: 2.0 # after LEAVE, mu_coll also falls linearly to 0 within this time (.inf: eq (19) alone)
discrete:
  OCCLU: false       # mu_occ has reached 1 (eq 18)
  LEAVE_OCC: false   # the leaving condition d_bord = 0 or d_occ = D0 has held
  D1: 0.0            # d_occ (px) when it held
  AVOID: false       # mu_coll has reached 1 (eq 19)
  LEAVE: false       # theta = pan reached while avoiding (camera and base aligned)
  d1: 0.0            # d_coll (m) when LEAVE was set
  t_leave: 0.0       # when LEAVE was set
signals:
  qdot_vs: "vnav.model:qdot_vs"            # eq (13)
  qdot_oa: "vnav.model:qdot_oa"            # eq (14)
  qdot_ca: "vnav.model:qdot_ca"            # eq (15)
  # eq (18), with the third line corrected (docs/theory.md): after the leaving
  # condition mu_occ falls from 1 at d_occ = D1 to 0 at D+
  mu_occ: "(1.0 if not LEAVE_OCC else clip((D_plus - d_occ_px) / (D_plus - D1), 0.0, 1.0)) if OCCLU else clip((D_0 - d_occ_px) / (D_0 - D_minus), 0.0, 1.0)"
  # eq (19).  After LEAVE the decrease is also bounded by a ramp in time ("rapidly decreased",
  # section 3.1.2): on xi_0 the distance law alone keeps mu_coll at 1 and the robot circles
  # (docs/theory.md).  Eq (19)'s "1 below d1" while leaving becomes a ramp from 0 at d_back =
  # min(d1, d_0) to 1 at xi- (mu_coll_back), so mu_coll is continuous at every flag change
  # (avoid_again, leave_end) and q_ca regains weight only nearer than where LEAVE was set.
  mu_coll_free: "clip((d_0 - d_coll) / (d_0 - d_minus), 0.0, 1.0)"
  mu_coll_leave: "min(clip((d_plus - d_coll) / (d_plus - d1), 0.0, 1.0), clip(1.0 - (t - t_leave) / leave_ramp_s, 0.0, 1.0))"
  d_back: "clip(d1, d_minus + 0.01, d_0)"
  mu_coll_back: "clip((d_back - d_coll) / (d_back - d_minus), 0.0, 1.0)"
  mu_coll: "(1.0 if not LEAVE else max(mu_coll_leave, mu_coll_back)) if AVOID else mu_coll_free"
modes:
  navigate:
    outputs:
      # eq (17); controllers multiplied by 0 are not evaluated
      qdot_free: "qdot_vs if mu_occ <= 0 else (qdot_oa if mu_occ >= 1 else (1 - mu_occ) * qdot_vs + mu_occ * qdot_oa)"
      qdot: "qdot_free if mu_coll <= 0 else (qdot_ca if mu_coll >= 1 else (1 - mu_coll) * qdot_free + mu_coll * qdot_ca)"
      qa: "u if hold > 0 else qdot"
    flow: {x: "qa[0]*cos(theta)", y: "qa[0]*sin(theta)", theta: "qa[1]", pan: "qa[2]", l: "qa[0]"}
transitions:
  - name: track_start         # choose the danger to avoid (Remark 1)
    from: navigate
    to: navigate
    when: "not occ_chosen"
    priority: 5
    reset: {occ_chosen: "True", occ_track: occ_best, sonar_n: sonar_best}
  - name: sonar_retrack       # another sonar reads less by sonar_margin_m: theta_det changes here
    tags: [switch]
    from: navigate
    to: navigate
    guard: sonar_switch
    direction: rising
    when: "sonar_n != NONE"
    reset: {sonar_n: sonar_best}
  - name: sonar_fire          # the ring fires again: new noise, and perhaps another sensor
    from: navigate
    to: navigate
    every: sonar_period
    reset: {sonar_k: sonar_tick, sonar_n: sonar_fired}
  - name: retarget            # another danger became nearer by retarget_px
    tags: [switch]
    from: navigate
    to: navigate
    guard: occ_switch
    direction: rising
    reset: {occ_track: occ_best}
  - name: occlu_on            # mu_occ reaches 1 when the features cross Xi-
    tags: [switch]
    from: navigate
    to: navigate
    guard: "d_occ_px - D_minus"
    direction: falling
    when: "not OCCLU"
    reset: {OCCLU: "True"}
  - name: occlu_leave_bord    # the occluder leaves the image (d_bord = 0)
    tags: [switch]
    from: navigate
    to: navigate
    guard: "d_bord_px - eps_bord_px"
    direction: falling
    when: "OCCLU and not LEAVE_OCC"
    reset: {LEAVE_OCC: "True", D1: "min(d_occ_px, D_0)"}
  - name: occlu_leave_D0      # or the features leave the critical zone (d_occ = D0)
    tags: [switch]
    from: navigate
    to: navigate
    guard: "d_occ_px - D_0"
    direction: rising
    when: "OCCLU and not LEAVE_OCC"
    reset: {LEAVE_OCC: "True", D1: "D_0"}
  - name: occlu_again         # danger again while leaving: mu_occ back to 1
    tags: [switch]
    from: navigate
    to: navigate
    guard: "d_occ_px - min(D1, D_minus)"
    direction: falling
    when: "LEAVE_OCC"
    reset: {LEAVE_OCC: "False"}
  - name: occlu_end           # mu_occ vanishes on Xi+
    tags: [switch]
    from: navigate
    to: navigate
    guard: "d_occ_px - D_plus"
    direction: rising
    when: "LEAVE_OCC"
    reset: {OCCLU: "False", LEAVE_OCC: "False"}
  - name: coll_zone           # xi_0 entered: mu_coll starts rising; fix epsilon and l
    tags: [switch]
    from: navigate
    to: navigate
    guard: "d_coll - d_0"
    direction: falling
    when: "not AVOID"
    reset: {side: side_now, c_l: c_l_now, pan_armed: "False", coll_track: nearest_obstacle}
  - name: coll_zone_exit      # back out of xi_0 before xi-: mu_coll is 0 again, nothing tracked
    from: navigate
    to: navigate
    guard: "d_coll - d_0"
    direction: rising
    when: "not AVOID and coll_track != NONE"
    reset: {coll_track: NONE}
  - name: coll_retarget       # another obstacle became nearer by retarget_m: a new avoidance, of it
    tags: [switch]
    from: navigate            # (epsilon and l chosen as at an entry into xi_0)
    to: navigate
    guard: coll_switch
    direction: rising
    when: "coll_track != NONE"
    reset: {coll_track: nearest_obstacle, side: side_now, c_l: c_l_now, pan_armed: "False"}
  - name: avoid_on            # mu_coll reaches 1 on xi-
    tags: [switch]
    from: navigate
    to: navigate
    guard: "d_coll - d_minus"
    direction: falling
    when: "not AVOID"
    reset: {AVOID: "True"}
  - name: arm_leave           # the pan is on the avoidance side: its return to 0 will mean LEAVE
    from: navigate
    to: navigate
    guard: "side * pan + pan_arm"
    direction: falling
    when: "side != 0 and not pan_armed"
    reset: {pan_armed: "True"}
  - name: leave               # camera and base aligned again: the obstacle is overcome
    tags: [switch]
    from: navigate
    to: navigate
    guard: "side * pan"       # pan returns to 0 from the side the avoidance turned it to
    direction: rising
    when: "AVOID and not LEAVE and pan_armed"   # not at once when the pan starts on the other side
    reset: &leave {LEAVE: "True", d1: "min(d_coll, d_plus - 0.01)", t_leave: t}
  - name: leave_turn          # or aligned again a full turn later (θ = ϑ as directions: pan = 2π on the other side)
    from: navigate            # the pan never reached the avoidance side: the base went round the obstacle
    to: navigate
    guard: "side * pan - 2 * pi"
    direction: rising
    when: "AVOID and not LEAVE"
    reset: *leave   # the same reset as leave
  - name: coll_zone_leaving   # back below d_back while leaving: q_ca gets weight again (mu_coll_back > 0), so
    tags: [switch]
    from: navigate            # its abscissa reference restarts here as at coll_zone (else l - v_r t has run
    to: navigate              # on while q_ca had no weight and it asks for a sprint).  When LEAVE is set
    guard: "d_coll - d_back"  # inside xi_0 the guard is 0 there (d_back = d1 = d_coll) and re-armed: it fires
    direction: falling        # only once the base has been farther out and comes back
    when: "AVOID and LEAVE"
    reset: {c_l: c_l_now}
  - name: avoid_again
    tags: [switch]
    from: navigate
    to: navigate
    guard: "d_coll - min(d1, d_minus)"
    direction: falling
    when: "LEAVE"
    reset: {LEAVE: "False"}
  - name: leave_end           # mu_coll vanishes on xi+
    tags: [switch]
    from: navigate
    to: navigate
    guard: "d_coll - d_plus"
    direction: rising
    when: "LEAVE"
    reset: {AVOID: "False", LEAVE: "False", coll_track: NONE}
  - name: sample              # zero-order hold of the control (section 4: 100 ms)
    from: navigate
    to: navigate
    every: hold
    offset: 0.0
    reset: {u: qdot}
  - name: collide_navigate
    tags: [switch]
    from: navigate
    to: collided
    guard: clearance
    direction: falling
    priority: 12
  - name: lost_navigate
    tags: [switch]
    from: navigate
    to: occlusion_stop
    guard: "d_occ_px - lost_px"
    direction: falling
    priority: 11
  - name: arrive_navigate
    tags: [switch]
    from: navigate
    to: arrived
    guard: "feature_error_px - goal_px"
    direction: falling
    priority: 10
initial:
  mode: navigate
  state: {x: 0.0, y: 0.0, theta: 0.0, pan: 0.0, l: 0.0}
