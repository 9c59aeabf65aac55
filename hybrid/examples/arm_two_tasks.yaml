name: arm_two_tasks
description: >
  A two-link planar arm that takes its tip to point A, then to point B, and back, by task-function
  control with smooth switching (hybrid.tasks): each mode's task is e = tip(q) - target with the arm's
  Jacobian and first-order switching dynamics (eq 26-27 of the vnav paper), so that the joint rates are
  continuous at every switch although the task jumps there.
control: {output: qdot, size: 2}   # the joint rates, (q1', q2')
states: [q1, q2]
params: {l1: 1.0, l2: 0.8, ax: 1.2, ay: 0.6, bx: 0.3, by: 1.4, lam: 1.0, tau: 4.0, near: 0.05, laps: 3}
discrete: {n: 0}   # targets reached so far
signals:
  tip: "array([l1*cos(q1) + l2*cos(q1 + q2), l1*sin(q1) + l2*sin(q1 + q2)])"
  J: "array([[-l1*sin(q1) - l2*sin(q1 + q2), -l2*sin(q1 + q2)], [l1*cos(q1) + l2*cos(q1 + q2), l2*cos(q1 + q2)]])"
  e_a: "tip - array([ax, ay])"
  e_b: "tip - array([bx, by])"
modes:
  start:   # at rest before the first task
    outputs: {qdot: "array([0.0, 0.0])"}
  to_a:
    task: {e: e_a, J: J, lambda: lam, tau: tau}
    flow: {q1: "qdot[0]", q2: "qdot[1]"}
  to_b:
    task: {e: e_b, J: J, lambda: lam, tau: tau}
    flow: {q1: "qdot[0]", q2: "qdot[1]"}
  done:
    outputs: {qdot: "array([0.0, 0.0])"}
    terminal: true
transitions:
  - {name: go, from: start, to: to_a, when: "True"}
  - {name: reached_a, from: to_a, to: to_b, guard: "norm(e_a) - near", direction: falling, when: "n < laps",
     reset: {n: "n + 1"}}
  - {name: reached_b, from: to_b, to: to_a, guard: "norm(e_b) - near", direction: falling, when: "n < laps",
     reset: {n: "n + 1"}}
  - {name: "finish_{from}", from: [to_a, to_b], to: done, when: "n >= laps"}
initial: {mode: start, state: {q1: 0.3, q2: 1.2}}
