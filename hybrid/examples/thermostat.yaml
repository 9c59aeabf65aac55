name: thermostat
description: >
  The thermostat of the guide: x' = -a x + heat when on, x' = -a x when off,
  switching off at x = high and on at x = low.  Each stay has a closed form
  duration (see tests/test_examples.py).
states: [x]
params: {a: 1.0, high: 22.0, low: 18.0, heat: 30.0}
discrete: {count: 0}
signals: {too_hot: "x - high"}
modes:
  on:
    flow: {x: "-a*x + heat"}
  off:
    flow: {x: "-a*x"}
  done:
    flow: {x: "0"}
    terminal: true
transitions:
  - name: switch_off
    from: on
    to: off
    guard: too_hot
    direction: rising
    reset: {count: "count + 1"}
    priority: 0
  - name: switch_on
    from: off
    to: on
    guard: "x - low"
    direction: falling
    when: "count < 100"
  - name: stop
    from: off
    to: done
    guard: "x - low"
    direction: falling
    when: "count >= 100"
  - name: tick
    from: on
    to: on
    every: 0.5
initial:
  mode: on
  state: {x: 20.0}
