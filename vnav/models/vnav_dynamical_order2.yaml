name: vnav_dynamical_order2
description: >
  Dynamical sequencing with the second-order switching dynamics of eq (25),
  e_ddot + k1 e_dot + k2 e = 0 with k1 = lambda + tau and k2 = lambda tau:
  the vector state w (w_0..w_2) carries e_dot*, which the engine sets at each switch to the
  value that keeps q_dot continuous.  Equivalent to eq (26) (tests/test_sequencing.py).
  Everything else is vnav_dynamical.yaml's.
extends: vnav_dynamical.yaml
states: [x, y, theta, pan, l, {w: 3}]
modes:   # each task's lambda and tau become k1 = lambda + tau, k2 = lambda tau
  vs: {task: {lambda: null, tau: null, k1: "lambda_vs + tau_vs", k2: "lambda_vs * tau_vs", states: w}}
  oa: {task: {lambda: null, tau: null, k1: "lambda_oa + tau_oa", k2: "lambda_oa * tau_oa", states: w}}
  ca: {task: {lambda: null, tau: null, k1: "lambda_ca + tau_ca", k2: "lambda_ca * tau_ca", states: w}}
initial:
  state: {w: [0.0, 0.0, 0.0]}   # e_dot* = 0: at rest
