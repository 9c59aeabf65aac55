"""Event-time accuracy and wall time: the engine against fixed-step RK4.

Run:  python benchmarks/bench_events.py

For the bouncing ball (first 10 bounces) and the thermostat (first 20
switches) it prints the largest error of the event times against their
closed forms, and the wall time, for

* hybrid.simulate (DOP853, rtol 1e-10, root finding on dense output);
* a plain RK4 loop at 1 ms and at 100 ms that takes an event at the end of
  the first step past the crossing (what a hand-written loop usually does).

Both use the same model functions, so the comparison is about the event
handling and the integrator, measured in the same run.

A second table counts the first events lost on 100 guards that vary faster
than their flow (``tests/test_engine.py::fast_guard_case``: sin(w x + phi) - c
with x' = 1, w up to 30, |c| up to 0.95, no bound on the step), for
``guard_samples`` 0 (step ends only), 4 and 10 (the default), and without and
with ``max_step`` 0.4 s.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from hybrid import EventOptions, Options, load_model, simulate  # noqa: E402
from hybrid.engine import _Run  # noqa: E402
from test_engine import fast_guard_case, model as yaml_model  # noqa: E402
from test_examples import bounce_times, thermostat_switch_times  # noqa: E402


def rk4_events(model, t_end, dt, names, n_events):
    """Fixed-step RK4; an event fires at the end of the first step past zero."""
    run = _Run(model, t_end, dict(model.params), Options(events=EventOptions(max_events=10**6, zeno_window=0.0)),
               t0=0.0, mode=model.initial_mode,
               x0=np.array([model.initial_state.get(s, 0.0) for s in model.states]), discrete=dict(model.discrete))
    t, x = 0.0, run.x.copy()
    times = []
    guards = lambda: [tr for tr in model.outgoing(run.mode) if tr.guard is not None and tr.name in names
                      and run.enabled(tr, run.ns(t, x))]
    previous = {tr.name: run.guard(tr, run.ns(t, x)) for tr in guards()}
    while t < t_end and len(times) < n_events:
        k1 = run.flow(t, x)
        k2 = run.flow(t + dt / 2, x + dt / 2 * k1)
        k3 = run.flow(t + dt / 2, x + dt / 2 * k2)
        k4 = run.flow(t + dt, x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += dt
        for tr in guards():
            g = run.guard(tr, run.ns(t, x))
            g0 = previous.get(tr.name, g)
            if (tr.direction >= 0 and g0 < 0 <= g) or (tr.direction <= 0 and g0 > 0 >= g):
                x, run.d = run.apply_reset(tr, t, x)
                run.mode = tr.target
                times.append(t)
                break
        previous = {tr.name: run.guard(tr, run.ns(t, x)) for tr in guards()}
    return times


def measure(label, function):
    start = time.perf_counter()
    result = function()
    return label, result, time.perf_counter() - start


def main():
    ball = load_model(ROOT / "hybrid/examples/bouncing_ball.yaml")
    thermostat = load_model(ROOT / "hybrid/examples/thermostat.yaml")
    cases = [
        ("bouncing ball, 10 bounces", ball, 3.8, {"bounce"}, bounce_times(1.0, 9.81, 0.8, 10)),
        ("thermostat, 20 switches", thermostat, 8.5, {"switch_on", "switch_off"},
         thermostat_switch_times(20.0, 1.0, 30.0, 22.0, 18.0, 20)),
    ]
    print(f"{'case':28s} {'method':22s} {'max |t_event - exact| [s]':>26s} {'wall [ms]':>10s}")
    for name, model, t_end, names, exact in cases:
        n = len(exact)
        runs = [measure("hybrid.simulate", lambda: [e.t for e in simulate(model, t_end).events
                                                      if e.name in names][:n])]
        for dt in (1e-3, 1e-1):
            runs.append(measure(f"RK4 dt={dt * 1000:g} ms", lambda dt=dt: rk4_events(model, t_end, dt, names, n)))
        for label, times, wall in runs:
            if len(times) < n:
                err = f"missed {n - len(times)} events"
            else:
                err = f"{np.max(np.abs(np.array(times[:n]) - exact)):.3e}"
            print(f"{name:28s} {label:22s} {err:>26s} {wall * 1000:10.1f}")


def fast_guards(n: int = 100, seed: int = 2) -> None:
    rng = np.random.default_rng(seed)
    cases = [fast_guard_case(rng, c_max=0.95) for _ in range(n)]
    print(f"\n{'guards faster than the flow':28s} {'guard_samples':>13s} {'max_step':>9s} {'first event wrong':>18s} "
          f"{'wall [ms]':>10s}")
    for max_step in (None, 0.4):
        for samples in (0, 4, 10):
            start, wrong = time.perf_counter(), 0
            for text, expected in cases:
                trace = simulate(yaml_model(text), 10.0, guard_samples=samples, max_step=max_step)
                wrong += not trace.events or abs(trace.events[0].t - expected) > 1e-9
            wall = (time.perf_counter() - start) * 1000
            print(f"{f'{n} cases, DOP853':28s} {samples:13d} {'-' if max_step is None else max_step:>9} "
                  f"{f'{wrong} of {n}':>18s} {wall:10.1f}")


if __name__ == "__main__":
    main()
    fast_guards()
