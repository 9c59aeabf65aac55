"""Parameter sweeps: many (scenario, strategy, parameters) runs to a table of metrics.

Runs go to local processes, or to a Dask cluster when an address is given
(``pip install -e ".[dask]"``).  Each run is independent and seeded by its
scenario, so a sweep gives the same table wherever it runs.
"""

from __future__ import annotations

import csv
import time
import warnings
from pathlib import Path

from hybrid.outputs import atomic_path, write_text
from hybrid.sweep import (MAX_RUNS, TIMING, SweepInterrupted, columns, count, grid, run_tasks,  # noqa: F401
                          untimed)   # vnav's modules and the tests read these from here too

from hybrid.rowlog import RUN, RowLog, parquet_problem, read_rows, same_values, write_parquet

from ..compiled import worker_setup

COLUMNS = ("success", "status", "t_final_s", "min_clearance_m", "final_feature_error_px", "max_control_jump",
           "max_acceleration_jump",
           "rms_delta_ca_m", "rms_delta_ca_only_m", "peak_delta_ca_m", "delta_half_return_s", "back_on_xi0_s",
           "time_on_xi0_s", "manoeuvres", "switch_count",
           "min_linear_velocity", "max_speed", "peak_pan_rate", "max_abs_pan_deg", "heading_range_deg",
           "path_length_m", "peak_linear_acceleration", "peak_angular_acceleration", "time_in_oa_s",
           "time_in_ca_s", "time_in_blend_s", "stop_danger", "stop_controller")
def run_one(scenario, strategy: str, params: dict, hold=None, t_end=None, samples: bool = False):
    """One run of the sweep (``scenario``: a file or a Scenario): the parameters and the metrics of
    :func:`vnav.study.metrics.run_metrics` (and, with ``samples``, the run's :class:`~vnav.study.plots.RunSamples` for
    figures: ``(row, samples)``)."""
    warnings.simplefilter("ignore")
    from .metrics import run_metrics
    from ..runner import run
    start = time.perf_counter()
    scene, trace = run(scenario, strategy, params=params, hold=hold, t_end=t_end)
    metrics = run_metrics(scene, trace, strategy)
    metrics.update({f"time_in_{name}_s": value for name, value in metrics["time_in_controller_s"].items()})
    row = {"scenario": scene.name, "strategy": strategy, "hold_s": hold or 0.0, **params}
    row.update({k: metrics[k] for k in COLUMNS})
    row[TIMING] = time.perf_counter() - start
    if metrics["sensing"] == "sonar":   # the ring instead of exact distances: say so, with its noise
        row.update(sensing="sonar", sonar_noise_m=metrics["sonar_noise_m"], sonar_margin_m=metrics["sonar_margin_m"])
    if metrics["status"] == "error":   # the engine stopped the run: a flow, guard or reset failed
        row["message"] = metrics["message"]
    if samples:
        from .plots import RunSamples
        return row, RunSamples.of(trace)
    return row


def check(scenarios, strategies, values) -> dict:
    """Load every scenario and every strategy's model before anything runs: the first bad file,
    strategy or parameter name is a ValueError (a scenario's names its file, line and field), as is a sweep
    of more than MAX_RUNS runs.  Returns each scenario's name by its path.  ``values``: a grid
    ``{name: [values]}`` or a list of settings (:func:`grid`)."""
    from ..runner import check_params, check_values, load, scenario_params, strategy_model
    from ..scenario import Scenario, is_scenario_setting, load_scenario, with_settings
    points = values if isinstance(values, list) else None
    values = columns(values)
    for what, given in (("scenario", scenarios), ("strategy", strategies),
                        *((f"value of {name!r}", options) for name, options in values.items()),
                        *((("setting", points),) if points is not None else ())):
        if len(given) == 0:   # the product would be empty: no run, an empty table and no word
            raise ValueError(f"the sweep has no {what}: give at least one")
    runs = len(scenarios) * len(strategies) * count(points if points is not None else values)
    if runs > MAX_RUNS:
        per = (f"{len(points)} settings" if points is not None
               else " x ".join(f"{len(v)} {n}" for n, v in values.items()))
        raise ValueError(f"the sweep would make {runs:,} runs ({len(scenarios)} scenarios x {len(strategies)} "
                         f"strategies x {per}), more than {MAX_RUNS:,}; sweep fewer values")
    names = {}
    geometry = [name for name in values if is_scenario_setting(name)]
    combinations = (grid({name: values[name] for name in geometry}) if points is None
                    else [{name: point[name] for name in geometry} for point in points])
    for path in scenarios:
        scene = path if isinstance(path, Scenario) else load_scenario(path)
        scenario_params(scene)   # its gains are the models' (a ValueError naming the file otherwise)
        names[_key(path)] = scene.name
        for combination in combinations:   # the scenario's own checks, for each geometry the sweep makes
            try:
                with_settings(scene, combination)
            except ValueError as exc:
                raise ValueError(f"{scene.source}: {exc}") from None
    for name, options in values.items():   # each value, before any run
        for value in options:
            check_values({name: value})
    models = {strategy: load(strategy_model(strategy)) for strategy in strategies}
    _warn_unread(values, models)
    for strategy, model in models.items():
        try:
            check_params(values, model, strategy_model(strategy))
        except ValueError as exc:
            # names other strategies of the sweep know (convex combination's leave_ramp_s): say so
            unknown = set(values) - set(model.params)
            others = [other for other, m in models.items() if other != strategy and unknown <= set(m.params)]
            hint = (f"; a parameter of {' and '.join(others)}: sweep it with --strategy {' '.join(others)}"
                    if others else "")
            raise ValueError(f"{exc}{hint}") from None
    return names


class SweepWarning(UserWarning):
    """A sweep that will not do what it seems to: a parameter that changes none of a strategy's runs."""


def _warn_unread(values: dict, models: dict) -> None:
    """Warn, before any run, of each swept parameter of a strategy's model that nothing of that strategy reads
    (neither an expression of its model nor a function of vnav.model): its values give identical runs (convex
    combination declares the τ of eq 26, which only dynamical sequencing reads)."""
    from ..model import READS
    for strategy, model in models.items():
        unread = sorted(name for name, options in values.items() if name in model.params and len(options) > 1
                        and name not in READS and name not in model.expression_names())
        for name in unread:
            warnings.warn(f"--set {name}: {model.name} declares it but nothing of the {strategy} strategy reads "
                          f"it: its {len(values[name])} values give the same {strategy} runs", SweepWarning,
                          stacklevel=3)


def _key(scenario) -> str:
    """A scenario of the sweep by its file, or by its name when it is given as a Scenario."""
    from ..scenario import Scenario
    return f"<{scenario.name}>" if isinstance(scenario, Scenario) else str(scenario)


def failed_row(name: str, strategy: str, params: dict, hold, error: BaseException) -> dict:
    """The row of a run that raised: status ``error``, the exception in ``message``, no metrics."""
    row = {"scenario": name, "strategy": strategy, "hold_s": hold or 0.0, **params}
    row.update(dict.fromkeys(COLUMNS))
    row.update(success=False, status="error", message=f"{type(error).__name__}: {error}")
    return row


def sweep_tasks(scenarios, strategies, values) -> list[tuple]:
    """``(scenario, strategy, params)`` of each run of a sweep, in the order of its rows (a scenario file as
    its path's text)."""
    from ..scenario import Scenario
    return [(s if isinstance(s, Scenario) else str(s), st, p) for s in scenarios for st in strategies
            for p in grid(values)]


def sweep(scenarios, strategies, values, *, hold=None, t_end=None, jobs: int | None = None, dask: str | None = None,
          progress: bool = True, desc: str = "sweep", function=None, out=None, resume: bool = False,
          parquet=None) -> list[dict]:
    """Run the product of scenarios, strategies and parameter values.

    Everything is checked before the first run (:func:`check`).  A run that raises gives a row with
    status ``error`` and the exception in ``message``; the other runs go on.  Ctrl-C stops the sweep
    with :class:`SweepInterrupted`, which carries the rows of the runs that had finished.  With ``out``
    (a CSV file) each row is appended to it as its run finishes (:class:`hybrid.rowlog.RowLog`), and the file
    holds the whole table in grid order when the sweep ends or is interrupted; ``resume`` keeps the rows
    ``out`` already holds and makes only the other runs.

    Parameters
    ----------
    scenarios : list of scenario files, or of :class:`~vnav.scenario.Scenario` (e.g. one with its sensing
        replaced: ``vnav sweep --sonar``)
    values : dict of name -> list, or list of dicts
        Model parameters to vary (any parameter of the vnav models): their grid, or the settings to run
        (each a dict of the same names).
    jobs : int, optional
        Local worker processes (default :func:`default_jobs`).
    dask : str, optional
        Address of a Dask scheduler (``tcp://host:8786``); local processes otherwise.
    function : callable, optional
        What runs one task, ``function(scenario, strategy, params, hold, t_end)`` (default
        :func:`run_one`; the worker processes must be able to import it).
    out : path, optional
        The CSV file the rows stream to.
    resume : bool
        Continue the sweep whose rows ``out`` holds (a row that is not this sweep's is a ValueError).
    parquet : path, optional
        The table as Parquet too, written when the sweep ends or is interrupted (needs pyarrow, checked
        before the first run).
    """
    function = function or run_one
    if parquet is not None and parquet_problem():
        raise ValueError(f"parquet={parquet}: {parquet_problem()}")
    names = check(scenarios, strategies, values)
    tasks = sweep_tasks(scenarios, strategies, values)
    rows, log = _table(out, resume, tasks, names, hold, values)
    from tqdm import tqdm
    done = sum(row is not None for row in rows)
    bar = tqdm(total=len(tasks), initial=done, desc=desc, unit="run", disable=not progress)

    def finished(index: int, result) -> None:
        """Store a task's result once: ``result()`` gives its row or raises what the run raised."""
        if rows[index] is not None:
            return
        try:
            rows[index] = result()
        except Exception as error:   # a failed run is a row; KeyboardInterrupt stops the sweep
            scenario, strategy, params = tasks[index]
            rows[index] = failed_row(names[_key(scenario)], strategy, params, hold, error)
        if log is not None:
            log.add(index, rows[index])
        bar.update(1)

    todo = [(i, task) for i, task in enumerate(tasks) if rows[i] is None]
    try:
        run_tasks(function, [(i, (*task, hold, t_end)) for i, task in todo], finished, jobs, dask,
                  initializer=worker_setup)   # the workers' runs by the compiled kernel of a point
    except KeyboardInterrupt:
        raise SweepInterrupted([r for r in rows if r is not None], len(tasks)) from None
    finally:
        bar.close()
        if log is not None:   # the table in grid order, of the runs that finished
            log.finish({i: row for i, row in enumerate(rows) if row is not None})
        if parquet is not None:
            write_parquet([row for row in rows if row is not None], parquet, table_columns(values))
    return rows


def _table(out, resume: bool, tasks, names: dict, hold, values):
    """The rows a sweep starts from (None for each run to make) and the log they stream to (None without
    ``out``): with ``resume``, the rows ``out`` holds, each checked to be the run its index says."""
    rows: list = [None] * len(tasks)
    if out is None:
        if resume:
            raise ValueError("resume needs out: the file whose rows the sweep continues")
        return rows, None
    for row in read_rows(out) if resume and Path(out).exists() else []:
        index = _resumed_index(row, tasks, names, hold, out)
        rows[index] = rows[index] or {k: v for k, v in row.items() if k != RUN}
    return rows, RowLog(out, table_columns(values), kept=[{RUN: i, **row} for i, row in enumerate(rows) if row])


def table_columns(values) -> list[str]:
    """The columns of a sweep's table: the run's inputs, its metrics, its sensing and a failure's message."""
    return ["scenario", "strategy", "hold_s", *columns(values), *COLUMNS, "sensing", "sonar_noise_m", "sonar_margin_m",
            TIMING, "message"]


def _resumed_index(row: dict, tasks, names: dict, hold, out) -> int:
    """The index in ``tasks`` of a row read back from ``out``, checked to be that run's."""
    index = row[RUN]
    if 0 <= index < len(tasks):
        scenario, strategy, params = tasks[index]
        if (row.get("scenario"), row.get("strategy")) == (names[_key(scenario)], strategy) \
                and same_values(row, {"hold_s": hold or 0.0, **params}):
            return index
    shown = ", ".join(f"{k}={row.get(k)}" for k in ("scenario", "strategy", "hold_s"))
    raise ValueError(f"--resume: {out} holds a row of another sweep (run {index}: {shown}); give the sweep's "
                     f"own arguments, or drop --resume to start the table afresh")


def write_csv(rows: list[dict], path) -> None:
    """The rows as CSV; the columns are every key of any row, in order of appearance (a failed run's row
    has a ``message``), empty where a row has none."""
    if not rows:
        write_text(path, "")
        return
    with atomic_path(path) as temporary, open(temporary, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=list(dict.fromkeys(k for row in rows for k in row)))
        writer.writeheader()
        writer.writerows(rows)
