name: priorities
description: >
  Three guards cross zero at the same instant t = 1 (x' = 1 from x = 0).
  'escalate' has the highest priority and wins; 'alarm' and 'log' are
  recorded as skipped.  Between 'alarm' and 'log' (same priority) the one
  declared first would win.
states: [x]
params: {threshold: 1.0}
modes:
  watching:
    flow: {x: "1"}
  alarmed:
    flow: {x: "0"}
    terminal: true
  logged:
    flow: {x: "0"}
    terminal: true
  escalated:
    flow: {x: "0"}
    terminal: true
transitions:
  - name: alarm
    from: watching
    to: alarmed
    guard: "x - threshold"
    direction: rising
    priority: 1
  - name: log
    from: watching
    to: logged
    guard: "2*x - 2*threshold"
    direction: rising
    priority: 1
  - name: escalate
    from: watching
    to: escalated
    guard: "threshold - x"
    direction: falling
    priority: 2
initial:
  mode: watching
  state: {x: 0.0}
