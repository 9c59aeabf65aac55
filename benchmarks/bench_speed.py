"""How fast the engine and a vnav mission are, as ratios measured in one run.

Run:  python benchmarks/bench_speed.py [--repeat 3] [--reproduce] [--skip-missions]

Prints, in one run of this machine (absolute times move with the load of a shared machine; the ratios
measured side by side do not move much):

1. a pure-scipy calibrator: a hand-written ``solve_ivp`` restart loop over 200 switches of a two-mode
   thermostat, and ``hybrid.simulate`` on the same model, method and tolerances (RK45 1e-6, DOP853 1e-10)
   at the engine's default event settings (guards also checked at 10 points inside each step): wall
   time, events per second and the engine's ratio to the loop (the best of ``--repeat`` runs of each, the
   two taken in turn so that a change of load falls on both);
2. the paper's three tests with both strategies, continuous and with the 100 ms hold: wall time, flow
   evaluations, solver steps, events, and the time of the run's metrics;
3. ``vnav run test1 --strategy dynamical --json`` as a process: its wall time, the share of its imports
   (``python -c 'import vnav.cli'``), of the mission and of the metrics;
4. the test-1 mission integrated by a fixed-step RK4 loop with switching checked at the end of each step
   (the MATLAB-style baseline), at 1 ms and at 100 ms: wall time and the largest error of its switching
   instants against ours;
5. with ``--reproduce``, the wall time of ``vnav reproduce`` (several minutes).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from hybrid import load_model, simulate  # noqa: E402
from markers import commit_of, write_between  # noqa: E402

#: the two-mode thermostat both sides run: on x' = -a x + heat until x = high, off x' = -a x until x = low
A, HEAT, HIGH, LOW, X0, SWITCHES = 1.0, 30.0, 22.0, 18.0, 20.0, 200
THERMOSTAT = f"""
name: thermostat2
states: [x]
params: {{a: {A}, heat: {HEAT}, high: {HIGH}, low: {LOW}}}
discrete: {{count: 0}}
modes:
  on: {{flow: {{x: "-a*x + heat"}}}}
  off: {{flow: {{x: "-a*x"}}}}
  done: {{flow: {{x: "0"}}, terminal: true}}
transitions:
  - {{name: switch_off, from: on, to: off, guard: "x - high", direction: rising, reset: {{count: "count + 1"}},
     when: "count < {SWITCHES}"}}
  - {{name: switch_on, from: off, to: on, guard: "x - low", direction: falling, reset: {{count: "count + 1"}},
     when: "count < {SWITCHES}"}}
  - {{name: stop, from: on, to: done, when: "count >= {SWITCHES}"}}
initial: {{mode: on, state: {{x: {X0}}}}}
"""
T_END = 1e3
#: the calibrator's methods and their tolerances (rtol, atol)
TOLERANCES = {"RK45": (1e-6, 1e-9), "DOP853": (1e-10, 1e-12)}


def hand_loop(method: str, rtol: float, atol: float) -> list[float]:
    """The thermostat by hand: one solve_ivp call per stay, its guard a terminal event, restarted from
    the event's state (what a user writes without a framework)."""
    flows = {"on": lambda t, y: [-A * y[0] + HEAT], "off": lambda t, y: [-A * y[0]]}

    def off_guard(t, y):
        return y[0] - HIGH

    def on_guard(t, y):
        return y[0] - LOW

    off_guard.terminal, off_guard.direction = True, 1
    on_guard.terminal, on_guard.direction = True, -1
    guards = {"on": off_guard, "off": on_guard}
    t, x, mode, times = 0.0, [X0], "on", []
    while len(times) < SWITCHES:
        sol = solve_ivp(flows[mode], (t, T_END), x, method=method, rtol=rtol, atol=atol, events=guards[mode],
                        dense_output=True)
        t, x = float(sol.t_events[0][0]), list(sol.y_events[0][0])
        times.append(t)
        mode = "off" if mode == "on" else "on"
    return times


def best_of_each(repeat: int, *functions):
    """(results, smallest wall time of each function) over ``repeat`` rounds, each round calling every function
    once in turn: a change of the machine's load during the measurement then falls on all of them, not on the
    one that happened to be timed then (the ratio of two of them is what is read)."""
    best, results = [math.inf] * len(functions), [None] * len(functions)
    for _ in range(repeat):
        for i, function in enumerate(functions):
            start = time.perf_counter()
            results[i] = function()
            best[i] = min(best[i], time.perf_counter() - start)
    return results, best


def best_of(repeat: int, function):
    """(result, smallest wall time of ``repeat`` calls)."""
    (result,), (best,) = best_of_each(repeat, function)
    return result, best


class Table:
    """A titled table, printed as text as its rows come and kept for Markdown (``--update``)."""

    tables: list = []

    def __init__(self, title: str, columns):
        self.title, self.columns, self.rows = title, list(columns), []
        self.widths = [max(len(c), 9) for c in self.columns]
        Table.tables.append(self)
        print(f"\n{title}")
        print("   " + " ".join(c.rjust(w) for c, w in zip(self.columns, self.widths)))

    def add(self, *cells) -> None:
        cells = [str(c) for c in cells]
        self.rows.append(cells)
        print("   " + " ".join(c.rjust(w) for c, w in zip(cells, self.widths)), flush=True)

    def markdown(self) -> str:
        lines = [f"**{self.title}**", "", "| " + " | ".join(self.columns) + " |",
                 "|" + "|".join("---:" if i else "---" for i in range(len(self.columns))) + "|"]
        lines += ["| " + " | ".join(row) + " |" for row in self.rows]
        return "\n".join(lines) + "\n"


def calibrator(repeat: int) -> None:
    model = load_model("thermostat2.yaml", text=THERMOSTAT)
    table = Table(f"1. Two-mode thermostat, {SWITCHES} switches: hybrid.simulate against a hand-written solve_ivp "
                  f"loop (best of {repeat}, the two in turn)", ["method", "hand loop [s]", "engine [s]", "ratio", "events/s",
                                               "max abs(t_s - hand) [s]"])
    for method, (rtol, atol) in TOLERANCES.items():
        (hand, trace), (t_hand, t_engine) = best_of_each(
            repeat, lambda: hand_loop(method, rtol, atol), lambda: simulate(model, T_END, method=method, rtol=rtol,
                                                                             atol=atol))
        ours = [e.t for e in trace.events if e.name.startswith("switch")]
        error = float(np.max(np.abs(np.array(ours[:SWITCHES]) - np.array(hand)))) if len(ours) >= SWITCHES else math.nan
        table.add(f"{method} {rtol:g}", f"{t_hand:.3f}", f"{t_engine:.3f}", f"{t_engine / t_hand:.2f}",
                  f"{SWITCHES / t_engine:.0f}", f"{error:.2e}")


class Counting:
    """Counts the flow evaluations and solver steps of one run (wraps the engine's entry points)."""

    def __init__(self):
        import scipy.integrate._ivp.base as base
        self.base, self.flows, self.steps = base, 0, 0
        self._step = base.OdeSolver.step
        self._fun = base.OdeSolver.__init__

    def __enter__(self):
        counter = self
        step, init = self._step, self._fun

        def counted_step(solver):
            counter.steps += 1
            return step(solver)

        def counted_init(solver, fun, *args, **kwargs):
            def counted(t, y):
                counter.flows += 1
                return fun(t, y)
            return init(solver, counted, *args, **kwargs)

        self.base.OdeSolver.step, self.base.OdeSolver.__init__ = counted_step, counted_init
        return self

    def __exit__(self, *exc):
        self.base.OdeSolver.step, self.base.OdeSolver.__init__ = self._step, self._fun


def missions(repeat: int) -> None:
    from vnav.study.metrics import run_metrics
    from vnav.runner import run
    table = Table(f"2. The paper's tests (best of {repeat}; flows and steps counted in another run)",
                  ["scenario", "strategy", "control", "wall [s]", "flows", "steps", "events", "metrics [s]",
                   "status"])
    for name in ("test1", "test2", "test3"):
        path = ROOT / "vnav" / "models" / "scenarios" / f"{name}.yaml"
        for strategy in ("convex", "dynamical"):
            for hold in (None, 0.1):
                (scenario, trace), wall = best_of(repeat, lambda: run(path, strategy, hold=hold))
                with Counting() as counts:
                    run(path, strategy, hold=hold)
                _, t_metrics = best_of(1, lambda: run_metrics(scenario, trace, strategy))
                control = "continuous" if hold is None else "100 ms"
                table.add(name, strategy, control, f"{wall:.3f}", counts.flows, counts.steps, len(trace.events),
                          f"{t_metrics:.3f}", trace.status)


def process(repeat: int) -> None:
    scenario = ROOT / "vnav" / "models" / "scenarios" / "test1.yaml"
    # as an installed package runs: with the byte-code cache, whatever this shell says (without it, every
    # process compiles the project's modules from source again, a quarter of a second more here)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp, "m.json")
        command = [sys.executable, "-m", "vnav.cli", "run", str(scenario), "--strategy", "dynamical", "--json",
                   str(out)]
        _, (wall, imports, bare) = best_of_each(
            repeat, lambda: subprocess.run(command, cwd=ROOT, check=True, capture_output=True, env=env),
            lambda: subprocess.run([sys.executable, "-c", "import vnav.cli"], cwd=ROOT, check=True, env=env),
            lambda: subprocess.run([sys.executable, "-c", "pass"], cwd=ROOT, check=True, env=env))
    from vnav.study.metrics import run_metrics
    from vnav.runner import run
    ran = []   # the mission's (scenario, trace), which its metrics read in the same round
    _, (mission, metrics) = best_of_each(repeat, lambda: ran.append(run(scenario, "dynamical")),
                                         lambda: run_metrics(*ran[-1], "dynamical"))
    table = Table(f"3. `vnav run test1 --strategy dynamical --json` as a process (best of {repeat}, its parts in "
                  f"turn)",
                  ["process [s]", "interpreter [s]", "imports [s]", "mission [s]", "metrics [s]",
                   "metrics share of the run", "the rest [s]"])
    table.add(f"{wall:.3f}", f"{bare:.3f}", f"{imports - bare:.3f}", f"{mission:.3f}", f"{metrics:.3f}",
              f"{100 * metrics / (mission + metrics):.0f} %", f"{wall - imports - mission - metrics:.3f}")


def rk4_mission(dt: float):
    """test1 by dynamical sequencing with a fixed-step RK4 loop: a guard fires at the end of the first step
    past its zero (no root finding), ticks on the step grid; the model's own functions throughout."""
    from hybrid.engine import _Run
    try:
        from hybrid import EventOptions, Options
    except ImportError:   # 06050be
        EventOptions = Options = None
    from vnav.runner import initial_values, load, scenario_params, strategy_model
    from vnav.scenario import load_scenario
    scenario = load_scenario(ROOT / "vnav" / "models" / "scenarios" / "test1.yaml")
    model = load(strategy_model("dynamical"))
    params = dict(model.params)
    params.update({k: v for k, v in scenario_params(scenario).items() if k in params})
    params["hold"] = 0.0
    start = initial_values(scenario)
    x0 = np.array([start[s] for s in model.states])
    try:
        run = _Run(model, scenario.t_end, params, Options(events=EventOptions(max_events=10**6, zeno_window=0.0)),
                   t0=0.0, mode=model.initial_mode, x0=x0, discrete=dict(model.discrete))
    except TypeError:   # the engine before its settings were dataclasses (06050be): the same run
        run = _Run(model, scenario.t_end, params, {}, t0=0.0, mode=model.initial_mode, x0=x0,
                   discrete=dict(model.discrete), dt_out=None, max_events=10**6, zeno_events=50, zeno_window=0.0,
                   max_chain=100, guard_tol=1e-9, simultaneous_tol=1e-9, progress=False)
    run.settle()
    t, x = 0.0, run.x.copy()
    while t < scenario.t_end and not model.modes[run.mode].terminal:
        guards = [tr for tr in model.outgoing(run.mode) if tr.guard is not None and run.enabled(tr, run.ns(t, x))]
        before = {tr.name: run.guard(tr, run.ns(t, x)) for tr in guards}
        k1 = run.flow(t, x)
        k2 = run.flow(t + dt / 2, x + dt / 2 * k1)
        k3 = run.flow(t + dt / 2, x + dt / 2 * k2)
        k4 = run.flow(t + dt, x + dt * k3)
        x, t = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4), t + dt
        for tr in sorted(guards, key=lambda tr: (-tr.priority, tr.order)):
            g0, g = before[tr.name], run.guard(tr, run.ns(t, x))
            if (tr.direction >= 0 and g0 < 0 <= g) or (tr.direction <= 0 and g0 > 0 >= g):
                run.t, run.x = t, x
                run.fire(tr, t, x.copy(), "guard")
                run.t = t
                run.settle()
                x = run.x.copy()
                break
    return [(e.t, e.source, e.target) for e in run.trace.events if e.source != e.target]


#: the reference the switching instants are measured against: DOP853 far tighter than the runs' RK45 at 1e-7
REFERENCE = {"method": "DOP853", "rtol": 1e-11, "atol": 1e-13}


def fixed_step(repeat: int) -> None:
    from vnav.runner import run
    path = ROOT / "vnav" / "models" / "scenarios" / "test1.yaml"
    (_, trace), wall = best_of(repeat, lambda: run(path, "dynamical"))
    ours = [(e.t, e.source, e.target) for e in trace.events if e.source != e.target]
    _, reference_trace = run(path, "dynamical", **REFERENCE)
    reference = [(e.t, e.source, e.target) for e in reference_trace.events if e.source != e.target]

    def error(times) -> str:
        if [a[1:] for a in times] != [b[1:] for b in reference]:
            return f"other sequence ({len(times)} switches)"
        return f"{max(abs(a[0] - b[0]) for a, b in zip(times, reference)):.2e}"

    table = Table("4. test1 by dynamical sequencing: the engine against a fixed-step RK4 loop that checks the guards "
                  "at its step ends; switching instants against DOP853 at rtol 1e-11",
                  ["integrator", "wall [s]", "switches", "max abs(t_s - reference) [s]", "engine speed-up"])
    table.add("hybrid.simulate", f"{wall:.3f}", len(ours), error(ours), "-")
    for dt in (1e-3, 1e-1):
        times, t_rk4 = best_of(1, lambda: rk4_mission(dt))
        table.add(f"RK4 dt = {dt * 1000:g} ms", f"{t_rk4:.3f}", len(times), error(times), f"{t_rk4 / wall:.1f}x")


def reproduce() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "vnav.cli", "reproduce", "--out", tmp, "--quiet"], cwd=ROOT,
                       check=True, capture_output=True)
        wall = time.perf_counter() - start
        runs = len(json.loads(Path(tmp, "summary.json").read_text())) if Path(tmp, "summary.json").exists() else "?"
    table = Table("5. `vnav reproduce`", ["wall [s]", "runs in summary.json"])
    table.add(f"{wall:.1f}", runs)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeat", type=int, default=3, help="runs of each timing, the best kept (default 3)")
    parser.add_argument("--reproduce", action="store_true", help="also time vnav reproduce (minutes)")
    parser.add_argument("--skip-missions", action="store_true", help="the calibrator and the process only")
    parser.add_argument("--update", type=Path, default=None, metavar="FILE",
                        help="write the tables into FILE between '<!-- bench_speed:SECTION -->' and "
                             "'<!-- /bench_speed:SECTION -->'")
    parser.add_argument("--section", default="after", help="the section --update writes (default after)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    calibrator(args.repeat)
    if not args.skip_missions:
        missions(args.repeat)
    process(args.repeat)
    if not args.skip_missions:
        fixed_step(args.repeat)
    if args.reproduce:
        reproduce()
    if args.update is not None:
        update(args.update, args.section, argv)
    return 0


def update(path: Path, section: str, argv) -> None:
    """Put the tables of this run into ``path`` between the markers of ``section``, with the command and the
    commit measured."""
    command = "python benchmarks/bench_speed.py " + " ".join(a for a in (argv or sys.argv[1:])
                                                               if not str(a).startswith("--update") and a != str(path))
    body = (f"Measured on commit {commit_of(ROOT)} with `{command.strip()}`:\n\n"
            + "\n".join(table.markdown() for table in Table.tables))
    write_between(path, "bench_speed", section, body)

if __name__ == "__main__":
    sys.exit(main())
