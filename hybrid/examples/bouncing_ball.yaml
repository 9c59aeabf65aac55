name: bouncing_ball
description: >
  A ball dropped from height h0 bounces with restitution e < 1.  The bounce
  times accumulate at t_inf = t1 * (1 + 2 e / (1 - e)), t1 = sqrt(2 h0 / g):
  a Zeno execution that the engine must stop by itself.
states: [h, v]
params: {g: 9.81, e: 0.8}
discrete: {bounces: 0}
modes:
  flying:
    flow: {h: "v", v: "-g"}
transitions:
  - name: bounce
    from: flying
    to: flying
    guard: h
    direction: falling
    reset: {v: "-e * v", h: "0", bounces: "bounces + 1"}
initial:
  mode: flying
  state: {h: 1.0, v: 0.0}
