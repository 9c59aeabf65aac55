name: vnav_vs
description: >
  The vs controller alone (eq 13) as a one-mode automaton, for checking it
  in isolation.  Run with: vnav run SCENARIO --strategy vs
extends: ../parts/vnav_base.yaml   # the states and the parameters with their defaults
discrete: {c_l: 0.0, side: 0.0, u: [0.0, 0.0, 0.0], occ_chosen: false, occ_track: -1, sonar_n: -1, sonar_k: 0}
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
  qdot_vs: "vnav.model:qdot_vs"
modes:
  vs:
    outputs: {qdot: "qdot_vs", qa: "u if hold > 0 else qdot"}
    flow: {x: "qa[0]*cos(theta)", y: "qa[0]*sin(theta)", theta: "qa[1]", pan: "qa[2]", l: "qa[0]"}
transitions:
  - name: retarget         # Remark 1 with hysteresis: follow the nearest danger
    tags: [switch]
    from: vs
    to: vs
    guard: occ_switch
    direction: rising
    reset: {occ_track: occ_best}
  - name: track_start
    from: vs
    to: vs
    when: "not occ_chosen"
    reset: {occ_chosen: "True", occ_track: occ_best, sonar_n: sonar_best}
  - name: sonar_retrack    # another sonar reads less by sonar_margin_m
    tags: [switch]
    from: vs
    to: vs
    guard: sonar_switch
    direction: rising
    when: "sonar_n >= 0"
    reset: {sonar_n: sonar_best}
  - name: sonar_fire       # the ring fires again: new noise, and perhaps another sensor
    from: vs
    to: vs
    every: sonar_period
    reset: {sonar_k: sonar_tick, sonar_n: sonar_fired}
  - name: sample
    from: vs
    to: vs
    every: hold
    offset: 0.0
    reset: {u: qdot}
initial:
  mode: vs
  state: {x: 0.0, y: 0.0, theta: 0.0, pan: 0.0, l: 0.0}
