name: sampled_p_control
description: >
  A first-order plant x' = -a x + b u under a proportional controller
  u = kp (r - x) sampled every T = 0.1 s with a zero-order hold.  Between
  ticks u is constant, so the samples obey the exact recurrence
  x[k+1] = x[k] exp(-a T) + (b u[k] / a) (1 - exp(-a T)).
states: [x]
params: {a: 0.5, b: 2.0, kp: 1.5, r: 1.0}
discrete: {u: 0.0}
modes:
  control:
    flow: {x: "-a*x + b*u"}
transitions:
  - name: sample
    from: control
    to: control
    every: 0.1
    offset: 0.0          # the first sample is taken at t = 0
    reset: {u: "kp * (r - x)"}
initial:
  mode: control
  state: {x: 0.0}
