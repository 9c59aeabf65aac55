name: vnav_dynamical_order2
description: >
  Dynamical sequencing with the second-order switching dynamics of eq (25),
  e_ddot + k1 e_dot + k2 e = 0 with k1 = lambda + tau and k2 = lambda tau:
  the states w1..w3 carry e_dot* and are set at each switch to the value
  that keeps q_dot continuous.  Equivalent to eq (26) (tests/test_sequencing.py).
  Everything else is vnav_dynamical.yaml's.
extends: vnav_dynamical.yaml
states: [x, y, theta, pan, l, w1, w2, w3]
modes:   # eq (25) for each task e: w' = -k1 w - k2 e, and q_dot from w (J_oa = J_ca = I)
  vs:
    outputs: {qdot: "solve(J_vs, [w1, w2, w3])"}
    flow: {w1: "-(lambda_vs + tau_vs) * w1 - lambda_vs * tau_vs * e_vs[0]", w2: "-(lambda_vs + tau_vs) * w2 - lambda_vs * tau_vs * e_vs[1]", w3: "-(lambda_vs + tau_vs) * w3 - lambda_vs * tau_vs * e_vs[2]"}
  oa:
    outputs: {qdot: "array([w1, w2, w3])"}
    flow: {w1: "-(lambda_oa + tau_oa) * w1 - lambda_oa * tau_oa * e_oa[0]", w2: "-(lambda_oa + tau_oa) * w2 - lambda_oa * tau_oa * e_oa[1]", w3: "-(lambda_oa + tau_oa) * w3 - lambda_oa * tau_oa * e_oa[2]"}
  ca:
    outputs: {qdot: "array([w1, w2, w3])"}
    flow: {w1: "-(lambda_ca + tau_ca) * w1 - lambda_ca * tau_ca * e_ca[0]", w2: "-(lambda_ca + tau_ca) * w2 - lambda_ca * tau_ca * e_ca[1]", w3: "-(lambda_ca + tau_ca) * w3 - lambda_ca * tau_ca * e_ca[2]"}
transitions:   # each switch sets e_dot* to J q_dot(t_s-) instead of kappa (eq 27)
  - {name: retarget_oa, reset: {kappa: null, w1: "qdot[0]", w2: "qdot[1]", w3: "qdot[2]"}}
  - {name: retarget_ca, reset: {kappa: null, w1: "qdot[0]", w2: "qdot[1]", w3: "qdot[2]"}}
  - {name: coll_retarget, reset: {kappa: null, w1: "qdot[0]", w2: "qdot[1]", w3: "qdot[2]"}}
  - {name: sonar_ca, reset: {kappa: null, w1: "qdot[0]", w2: "qdot[1]", w3: "qdot[2]"}}
  - {name: occ, reset: {kappa: null, w1: "qdot[0]", w2: "qdot[1]", w3: "qdot[2]"}}
  - {name: coll_vs, reset: {kappa: null, w1: "qdot[0]", w2: "qdot[1]", w3: "qdot[2]"}}
  - {name: coll_oa, reset: {kappa: null, w1: "qdot[0]", w2: "qdot[1]", w3: "qdot[2]"}}
  - {name: begin, reset: {kappa: null, w1: "(J_vs @ qdot)[0]", w2: "(J_vs @ qdot)[1]", w3: "(J_vs @ qdot)[2]"}}
  - {name: occ_end_bord, reset: {kappa: null, w1: "(J_vs @ qdot)[0]", w2: "(J_vs @ qdot)[1]", w3: "(J_vs @ qdot)[2]"}}
  - {name: occ_end_D0, reset: {kappa: null, w1: "(J_vs @ qdot)[0]", w2: "(J_vs @ qdot)[1]", w3: "(J_vs @ qdot)[2]"}}
  - {name: coll_end, reset: {kappa: null, w1: "(J_vs @ qdot)[0]", w2: "(J_vs @ qdot)[1]", w3: "(J_vs @ qdot)[2]"}}
  - {name: coll_end_turn, reset: {kappa: null, w1: "(J_vs @ qdot)[0]", w2: "(J_vs @ qdot)[1]", w3: "(J_vs @ qdot)[2]"}}
initial:
  state: {w1: 0.0, w2: 0.0, w3: 0.0}   # e_dot* = 0: at rest
