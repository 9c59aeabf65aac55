name: arm_two_tasks_order2
description: >
  arm_two_tasks with the second-order switching dynamics of eq (25), e'' + k1 e' + k2 e = 0: with
  k1 = lam + tau and k2 = lam tau it moves as the first-order form does (tests/test_tasks.py).
extends: arm_two_tasks.yaml
states: [q1, q2, {w: 2}]   # w (w_0, w_1) carries e_dot*, set by the engine at each switch
modes:
  to_a: {task: {lambda: null, tau: null, k1: "lam + tau", k2: "lam * tau", states: w}}
  to_b: {task: {lambda: null, tau: null, k1: "lam + tau", k2: "lam * tau", states: w}}
initial: {state: {w: [0.0, 0.0]}}
