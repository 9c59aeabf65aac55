"""Sweeps: one run for each point of a grid of values, in local worker processes or on a Dask cluster.

The machinery here serves every sweep of the project: ``hybrid sweep MODEL --set NAME=VALUES`` (any model:
:func:`sweep_model`, one row per run with its status, final mode and state) and ``vnav sweep`` (the
navigation runs, :mod:`vnav.study.sweep`).  Runs are independent, so a sweep gives the same table wherever it
runs; a run that raises is a row with its message; Ctrl-C stops the sweep with :class:`SweepInterrupted`,
which carries the rows that had finished; with a table file each row is appended as its run finishes
(:class:`hybrid.rowlog.RowLog`), and ``resume`` makes only the runs the file does not hold.
"""

from __future__ import annotations

import itertools
import math
import os
import signal
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

#: runs one sweep may make: a run takes a fraction of a second to seconds, so more is a mistyped range
#: (0:1:1e-9 held a billion values, and building them took all the memory)
MAX_RUNS = 100_000
#: the column of a run's wall time, s, in every sweep's rows (measured where it ran; it differs from one
#: machine, and one run, to the next, so comparisons of tables leave it out)
TIMING = "wall_s"


def untimed(rows: list[dict]) -> list[dict]:
    """The rows without their wall time: what two runs of one sweep, anywhere, give alike."""
    return [{k: v for k, v in row.items() if k != TIMING} for row in rows]


def default_jobs() -> int:
    """Worker processes when none are asked for: the processors this process may run on (its CPU
    affinity, which containers and batch schedulers set), else the machine's count."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:   # no affinity on macOS and Windows
        return os.cpu_count() or 1


def grid(values) -> list[dict]:
    """Every combination of ``{name: [v1, v2, ...]}``; a list of settings ``[{name: value, ...}, ...]`` (the
    points of a sampled search, :mod:`vnav.study.tune`) as it is."""
    if isinstance(values, list):
        return [dict(point) for point in values]
    names = list(values)
    return [dict(zip(names, combo)) for combo in itertools.product(*(values[n] for n in names))]


def columns(values) -> dict:
    """``{name: [its values]}`` of a grid, or of a list of settings (each name's values in the settings'
    order, every setting naming the same parameters)."""
    if not isinstance(values, list):
        return values
    names = list(dict.fromkeys(name for point in values for name in point))
    for i, point in enumerate(values):
        if set(point) != set(names):
            raise ValueError(f"setting {i} names {sorted(point)}, the first {sorted(names)}: every setting of a "
                             f"sweep sets the same parameters")
    return {name: [point[name] for point in values] for name in names}


def count(values) -> int:
    """Runs per grid: its size, or the number of settings."""
    return len(values) if isinstance(values, list) else math.prod(len(options) for options in values.values())


def span(name: str, part: str) -> list[float]:
    """``START:STOP[:STEP]`` (STEP 1 by default): START, START + STEP, ... below STOP, each START + k STEP
    (no accumulated rounding); a ValueError naming ``name`` when it is not such a range or holds nothing."""
    try:
        bounds = [float(v) for v in part.split(":")]
    except ValueError:
        raise ValueError(f"--set {name}: a range is START:STOP[:STEP] in numbers, got {part!r}") from None
    if len(bounds) not in (2, 3):
        raise ValueError(f"--set {name}: a range is START:STOP[:STEP], got {part!r}")
    start, stop, step = (*bounds, 1.0) if len(bounds) == 2 else bounds
    if not (math.isfinite(start) and math.isfinite(stop) and math.isfinite(step) and step > 0):
        raise ValueError(f"--set {name}: a range needs finite bounds and a STEP > 0, got {part!r}")
    n = math.ceil((stop - start) / step - 1e-9)
    if n < 1:
        raise ValueError(f"--set {name}: the range {part!r} holds no value (STOP is excluded)")
    if n > MAX_RUNS:   # counted before the values are made
        raise ValueError(f"--set {name}: the range {part!r} holds {n:,} values, more runs than a sweep makes "
                         f"({MAX_RUNS:,}); give a larger STEP")
    return [start + k * step for k in range(n)]


def parse_values(text: str) -> tuple[str, list[float]]:
    """``NAME=V1,V2,...`` where each item is a number or a range ``START:STOP[:STEP]`` (``seed=0:40``)."""
    if "=" not in text:
        raise ValueError(f"--set expects NAME=V1,V2,..., got {text!r}")
    name, raw = text.split("=", 1)
    name = name.strip()
    values = []
    for part in (v.strip() for v in raw.split(",")):
        if not part:
            continue
        if ":" in part:
            values.extend(span(name, part))
            continue
        try:
            values.append(float(part))
        except ValueError:
            raise ValueError(f"--set {name}: values must be numbers or ranges START:STOP[:STEP], got "
                             f"{raw!r}") from None
    if not values:   # the sweep would make no run and write an empty table
        raise ValueError(f"--set {name}= gives no value; write NAME=V1,V2,... or NAME=START:STOP")
    return name, values


class SweepInterrupted(Exception):
    """Ctrl-C during a sweep.  ``rows`` holds the runs that had finished, in the order of the grid (the
    others are left out); ``total`` is the number of runs asked for."""

    def __init__(self, rows: list[dict], total: int):
        super().__init__(f"interrupted: {len(rows)} of {total} runs had finished")
        self.rows, self.total = rows, total


def _terminated(signum, frame) -> None:
    """A worker's SIGTERM (its parent stopping it, :class:`vnav.study.pool.StudyPool` on Ctrl-C): the file it is
    writing is removed, then the process ends at once, running nothing more."""
    from .outputs import remove_temporaries
    remove_temporaries()
    os._exit(128 + signal.SIGTERM)


def worker_setup(parent: int) -> None:
    """Worker initializer: Ctrl-C is the main process's to handle (it stops the workers itself, and SIGTERM
    removes the file a worker is writing before it ends: :func:`_terminated`), and a worker whose parent is
    gone (killed with SIGKILL, which it cannot handle) ends itself within a second instead of running on as
    an orphan."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, _terminated)

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)
    threading.Thread(target=watch, daemon=True, name="parent-watch").start()


def run_tasks(function, tasks, finished, jobs: int | None = None, dask: str | None = None,
              initializer=None) -> None:
    """``function(*args)`` for each ``(index, args)`` of ``tasks``, in ``jobs`` local worker processes (default
    :func:`default_jobs`) or on the Dask scheduler at ``dask``; ``finished(index, result)`` is called in
    this process as each ends (``result()`` gives its value or raises what it raised).  Ctrl-C stops the
    workers, after the runs that had finished are handed to ``finished``, and is raised again.
    ``initializer(parent_pid)`` sets each local worker up (default :func:`worker_setup`; one of its own
    should call that too)."""
    if not tasks:
        return
    if dask:
        _on_dask(dask, function, tasks, finished)
    else:
        _on_processes(jobs, function, tasks, finished, initializer or worker_setup)


def _keep_finished(index: dict, finished) -> None:
    """After Ctrl-C: store the runs that had finished but were not collected yet."""
    for future, i in index.items():
        if future.done() and not future.cancelled():
            try:
                finished(i, future.result)
            except KeyboardInterrupt:   # the run Ctrl-C stopped
                pass


def _on_processes(jobs: int | None, function, tasks, finished, initializer) -> None:
    with ProcessPoolExecutor(max_workers=jobs or default_jobs(), initializer=initializer,
                             initargs=(os.getpid(),)) as pool:
        index = {pool.submit(function, *args): i for i, args in tasks}
        try:
            for future in as_completed(index):
                finished(index[future], future.result)
        except KeyboardInterrupt:
            # the worker processes, to stop them: before Python 3.14 (terminate_workers) the executor has
            # no public way to, and shutdown() forgets them
            workers = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            _keep_finished(index, finished)   # before the workers stop: their runs would read as failed
            for process in workers:
                process.terminate()
            raise


def _on_dask(address: str, function, tasks, finished) -> None:
    try:
        from dask.distributed import Client, as_completed as dask_completed
    except ImportError:
        raise ValueError("--dask needs Dask: pip install -e \".[dask]\"") from None
    client = Client(address)
    try:
        index = {client.submit(function, *args, pure=False): i for i, args in tasks}
        try:
            for future in dask_completed(list(index)):
                finished(index[future], future.result)
        except KeyboardInterrupt:
            client.cancel([f for f in index if not f.done()])
            _keep_finished(index, finished)
            raise
    finally:
        client.close()


# -- a sweep of any model: hybrid sweep MODEL --set NAME=VALUES -----------------------------------------------

#: the columns of a model sweep's row after the model and the swept values; then ``final_<state>`` for each
#: state, ``final_<signal>`` for each signal asked for, and the run's wall time
MODEL_COLUMNS = ("status", "t_final_s", "final_mode", "events", "mode_changes")
#: the models a worker process has loaded, by (source, trusted modules): each run of a sweep would load it again
_LOADED: dict = {}


def _model(source: str, allow_modules: tuple):
    key = (source, allow_modules)
    if key not in _LOADED:
        from .loader import load_model
        _LOADED[key] = load_model(source, allow_modules=allow_modules)
    return _LOADED[key]


def _final_values(name: str, value) -> dict:
    """``final_<name>``, or ``final_<name>_<i>`` for each element of a vector."""
    import numpy as np
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        return {f"final_{name}": float(array)}
    return {f"final_{name}_{i}": float(v) for i, v in enumerate(array.reshape(-1))}


def run_model(source: str, allow_modules: tuple, t_end: float, point: dict, signals=(), solver=None) -> dict:
    """One run of a model sweep: the model at ``source`` with the parameters and initial values of ``point``,
    simulated to ``t_end`` (``solver``: simulate's method, rtol, atol, max_step); its row."""
    from .engine import simulate
    model = _model(source, allow_modules)
    start = time.perf_counter()
    params = {k: v for k, v in point.items() if k in model.params}
    initial = {k: v for k, v in point.items() if k not in model.params}
    trace = simulate(model, t_end, params=params, initial=initial, **(solver or {}))
    row = {"model": model.name, **point, "status": trace.status, "t_final_s": trace.final_t,
           "final_mode": trace.final_mode, "events": len(trace.events),
           "mode_changes": sum(e.source != e.target for e in trace.events)}
    for name, value in trace.final_state.items():
        row.update(_final_values(name, value))
    if signals and trace.segments:
        ns = trace.namespace(trace.final_mode, trace.final_t, trace.x[-1], trace.final_discrete)
        for name in signals:
            row.update(_final_values(name, ns[name]))
    if trace.status not in ("completed", "terminal"):
        row["message"] = trace.message
    row[TIMING] = time.perf_counter() - start
    return row


def check_model_sweep(model, values: dict, signals=()) -> None:
    """Every swept name and value, and every signal asked for, checked before any run: a ValueError naming
    the first that no run could take."""
    from .engine.driver import _initial_values, _param_value
    from .errors import SimulationError
    if not values:
        raise ValueError("the sweep sets nothing: give --set NAME=V1,V2,... (a parameter or an initial value)")
    runs = count(values)
    if runs > MAX_RUNS:
        raise ValueError(f"the sweep would make {runs:,} runs ({' x '.join(f'{len(v)} {n}' for n, v in values.items())}"
                         f"), more than {MAX_RUNS:,}; sweep fewer values")
    for name, options in values.items():
        if not options:   # the product would be empty: no run, an empty table and no word
            raise ValueError(f"--set {name} gives no value; write {name}=V1,V2,...")
        if name in model.vectors:
            raise ValueError(f"--set {name}: a vector state; sweep its components ({', '.join(model.vectors[name])})")
        if name in model.constants:
            raise ValueError(f"--set {name}: a constant of the model, which no run changes; declare it under "
                             f"'params' to sweep it")
        if name not in model.params and name not in model.states and name not in model.discrete:
            raise ValueError(f"--set {name}: not a parameter, state or discrete variable of {model.name!r}; "
                             f"parameters are {sorted(set(model.params) - model.constants)}")
        for value in options:
            try:
                if name in model.params:
                    _param_value(model.params[name], value, name)
                else:
                    _initial_values(model, {name: value})
            except SimulationError as exc:
                raise ValueError(f"--set {name}={value!r}: {exc}") from None
    problem = model.unknown_signals(list(signals))
    if problem:
        raise ValueError(f"--signals: {problem}")


def model_table_columns(model, values: dict, signals=()) -> list[str]:
    """The columns of a model sweep's table, in order (a vector signal's elements come after, as found)."""
    return ["model", *values, *MODEL_COLUMNS, *(f"final_{s}" for s in model.states),
            *(f"final_{s}" for s in signals), TIMING, "message"]


def sweep_model(source, values: dict, t_end: float, *, signals=(), solver=None, allow_modules=(),
                jobs: int | None = None, dask: str | None = None, out=None, resume: bool = False, parquet=None,
                progress: bool = True) -> list[dict]:
    """Simulate the model at ``source`` (a file or a built-in model's name) once for each point of the grid
    ``values`` (``{name: [values]}``: parameters, initial states, initial discrete values), every name and value
    checked first (:func:`check_model_sweep`); one row per run, in grid order.

    With ``out`` (a CSV file) each row is appended as its run finishes (:class:`hybrid.rowlog.RowLog`) and the
    file holds the table in grid order when the sweep ends or is interrupted; ``resume`` keeps the rows it
    holds and makes only the others; ``parquet`` writes the table as Parquet too (needs pyarrow).  A run that
    raises is a row with status ``error`` and its message; Ctrl-C raises :class:`SweepInterrupted` with the
    rows that had finished."""
    from .rowlog import RUN, RowLog, parquet_problem
    if parquet is not None and parquet_problem():
        raise ValueError(f"parquet={parquet}: {parquet_problem()}")
    allow = tuple(allow_modules)
    model = _model(str(source), allow)
    check_model_sweep(model, values, signals)
    points = grid(values)
    table = model_table_columns(model, values, signals)
    if resume and out is None:
        raise ValueError("resume needs out: the file whose rows the sweep continues")
    rows = _resumed(out, model.name, points) if resume else [None] * len(points)
    log = None if out is None else RowLog(out, table, kept=[{RUN: i, **row} for i, row in enumerate(rows) if row])
    from tqdm import tqdm
    bar = tqdm(total=len(points), initial=sum(r is not None for r in rows), desc=f"sweep {model.name}",
               unit="run", disable=not progress)

    def finished(index: int, result) -> None:
        try:
            rows[index] = result()
        except Exception as error:   # a failed run is a row; KeyboardInterrupt stops the sweep
            rows[index] = {"model": model.name, **points[index], "status": "error",
                           "message": f"{type(error).__name__}: {error}"}
        if log is not None:
            log.add(index, rows[index])
        bar.update(1)

    todo = [(i, (str(source), allow, t_end, points[i], tuple(signals), solver)) for i in range(len(points))
            if rows[i] is None]
    try:
        run_tasks(run_model, todo, finished, jobs, dask)
    except KeyboardInterrupt:
        raise SweepInterrupted([r for r in rows if r is not None], len(points)) from None
    finally:
        bar.close()
        if log is not None:
            log.finish({i: row for i, row in enumerate(rows) if row is not None})
        if parquet is not None:
            from .rowlog import write_parquet
            write_parquet([row for row in rows if row is not None], parquet, table)
    return rows


def _resumed(out, name: str, points) -> list:
    """The rows of a model sweep that ``out`` holds, at their index in the grid (None for each run to make),
    each checked to be the run of that point of this model."""
    from .rowlog import RUN, read_rows, same_values
    rows: list = [None] * len(points)
    for row in read_rows(out) if os.path.exists(out) else []:
        index = row.get(RUN)
        if not (isinstance(index, int) and 0 <= index < len(points) and row.get("model") == name
                and same_values(row, points[index])):
            raise ValueError(f"--resume: {out} holds a row of another sweep (run {index}); give the sweep's own "
                             f"arguments, or drop --resume to start the table afresh")
        rows[index] = {k: v for k, v in row.items() if k != RUN and v is not None}   # an empty cell: none
    return rows
