"""The runs of the comparative study of section 4: the tests, the approach family, the gain and stiff studies.

What the runs are is :mod:`vnav.study.design`'s; the claims are :mod:`vnav.study.claims`'s, the text of
``results.md`` :mod:`vnav.study.report`'s, and :mod:`vnav.study.reproduce` puts the whole study together
(``vnav reproduce``); this module imports none of them.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from pathlib import Path

from hybrid.outputs import json_text, write_text

from ..runner import MODELS
from .design import (APPROACH_CLEARANCES, APPROACH_FIELDS, APPROACH_T_END, GAIN_STUDY, HEAD_ON, HEAD_ON_FIELDS,
                     HEAD_ON_SHOWN, HEAD_ON_T_END, SCENARIOS, STIFF_GAINS, STRATEGIES, TOLERANCES, VARIANTS,
                     approach_scenario, head_on_scenario, setting)
from .pool import StudyPool, _pool_map

def _one(scenario_name, strategy, variant, out):
    warnings.simplefilter("ignore")
    from .metrics import run_metrics
    from .plots import RunSamples, figure_run
    from ..runner import run
    from ..scenario import load_scenario
    how = VARIANTS[variant]
    start = time.perf_counter()
    scenario = load_scenario(MODELS / "scenarios" / f"{scenario_name}.yaml")
    if how["sonar_noise"] is not None:
        scenario = dataclasses.replace(scenario, sensing="sonar", sonar_noise=how["sonar_noise"])
    scenario, trace = run(scenario, strategy, hold=how["hold"])
    metrics = run_metrics(scenario, trace, strategy)
    metrics["wall_s"] = time.perf_counter() - start
    tag = f"{scenario_name}_{strategy}_{variant}"
    write_text(Path(out, f"{tag}.json"), json_text(metrics))
    trace.to_json(Path(out, f"{tag}_events.json"))
    samples = None
    if variant == "continuous":
        samples = RunSamples.of(trace)
        figure_run(scenario, samples, strategy, Path(out, f"{tag}.png"))
    return tag, metrics, samples


def _gain_calls() -> list[tuple]:
    """The arguments of :func:`vnav.study.sweep.run_one` for each run of :func:`gain_study`, in the sweep's order."""
    from .sweep import sweep_tasks
    scenes = [MODELS / "scenarios" / f"{name}.yaml" for name in ("test1", "approach")]
    return [(*task, None, APPROACH_T_END) for task in sweep_tasks(scenes, STRATEGIES, GAIN_STUDY)]


def gain_study(jobs: int | None = None, progress: bool = False, pool: StudyPool | None = None) -> list[dict]:
    """ξ0 tracking against the gains of collision avoidance: the rows :func:`vnav.study.sweep.sweep` gives (a run
    that raised is a row with status ``error``), its runs in ``pool`` when given."""
    from .sweep import check, failed_row, run_one
    calls = _gain_calls()
    names = check(list(dict.fromkeys(call[0] for call in calls)), STRATEGIES, GAIN_STUDY)
    return [failed_row(names[call[0]], call[1], call[2], call[3], row) if isinstance(row, Exception) else row
            for call, row in zip(calls, _pool_map(run_one, calls, jobs=jobs, desc="gain study",
                                                  progress=progress, pool=pool, errors=True))]


def _tolerance_one(scenario, strategy, setting_name, hold, t_end):
    warnings.simplefilter("ignore")
    from .metrics import run_metrics
    from ..runner import run
    scene, trace = run(scenario, strategy, hold=hold, t_end=t_end, **TOLERANCES[setting_name])
    return run_metrics(scene, trace, strategy)


def tolerance_check(scenarios, strategies=STRATEGIES, hold=None, t_end=None, jobs: int | None = None,
                    progress: bool = False) -> list[dict]:
    """Each (scenario file, strategy) at every solver setting of :data:`TOLERANCES`: one row per run with
    its ``metrics`` and their ``agreement`` (:func:`vnav.study.metrics.agreement`) with the run at the last,
    tightest setting."""
    from .metrics import agreement
    jobs_ = [(str(f), st, name, hold, t_end) for f in scenarios for st in strategies for name in TOLERANCES]
    metrics = list(_pool_map(_tolerance_one, jobs_, jobs=jobs, desc="tolerances", progress=progress))
    runs = {job[:3]: m for job, m in zip(jobs_, metrics)}
    reference = list(TOLERANCES)[-1]
    return [{"scenario": m["scenario"], "strategy": job[1], "setting": job[2], "solver": TOLERANCES[job[2]],
             "agreement": agreement(runs[(job[0], job[1], reference)], m), "metrics": m}
            for job, m in zip(jobs_, metrics)]


def _stiff_calls(scenarios=None) -> list[tuple]:
    """The arguments of :func:`vnav.study.sweep.run_one` for each run of :func:`stiff_study`."""
    return [(str(MODELS / "scenarios" / f"{name}.yaml"), st, dict(STIFF_GAINS), VARIANTS[variant]["hold"], None,
             variant == "continuous")
            for variant in ("continuous", "hold") for name in (scenarios or SCENARIOS) for st in STRATEGIES]


def stiff_study(jobs: int | None = None, scenarios=None, progress: bool = False, samples: dict | None = None,
                pool: StudyPool | None = None) -> list[dict]:
    """The paper's tests, continuous and under the hold, with :data:`STIFF_GAINS`: rows as those of
    :func:`vnav.study.sweep.sweep`, continuous runs first; ``samples``, when given, receives the
    :class:`~vnav.study.plots.RunSamples` of each continuous run by ``(scenario, strategy)``; the runs go to
    ``pool`` when given."""
    from .sweep import run_one
    todo = _stiff_calls(scenarios)
    rows = []
    for job, result in zip(todo, _pool_map(run_one, todo, jobs=jobs, desc="stiff study", progress=progress,
                                           pool=pool)):
        row, run_samples = result if job[-1] else (result, None)
        rows.append(row)
        if samples is not None and run_samples is not None:
            samples[(row["scenario"], row["strategy"])] = run_samples
    return rows


def _head_on_one(radius, y, strategy, t_end, params, keep, height):
    warnings.simplefilter("ignore")
    from .metrics import run_metrics
    from .plots import RunSamples
    from ..runner import run
    scenario, trace = run(head_on_scenario(radius, y, height=height), strategy, t_end=t_end, params=params)
    metrics = run_metrics(scenario, trace, strategy)
    row = {"radius_m": radius, "y_m": y, "strategy": strategy, **{k: metrics[k] for k in HEAD_ON_FIELDS}}
    return row, RunSamples.of(trace) if keep else None


def _head_on_calls(radii=HEAD_ON["radius"], ys=HEAD_ON["y"], strategies=STRATEGIES, t_end: float = HEAD_ON_T_END,
                   params: dict | None = None, samples: bool = False, drawn=None, height: float | None = None):
    """The jobs of :func:`head_on_family` (its arguments; ``samples``: whether it keeps any)."""
    return [(r, y, st, t_end, params, samples and (drawn is None or (r, y) in drawn), height)
            for r in radii for y in ys for st in strategies]


def head_on_family(radii=HEAD_ON["radius"], ys=HEAD_ON["y"], strategies=STRATEGIES, t_end: float = HEAD_ON_T_END,
                   jobs: int | None = None, progress: bool = False, params: dict | None = None,
                   samples: dict | None = None, drawn=None, height: float | None = None,
                   pool: StudyPool | None = None) -> list[dict]:
    """Both strategies past a low obstacle across the way (:func:`head_on_scenario`): one row per run, in the
    order radius, y, strategy; ``params`` (e.g. :data:`STIFF_GAINS`) replaces model parameters in every run;
    ``samples``, when given, receives the :class:`~vnav.study.plots.RunSamples` of each run by ``(radius, y,
    strategy)``, of the geometries ``(radius, y)`` in ``drawn`` only when that is given; ``height`` makes the
    obstacle taller (:func:`head_on_scenario`); the runs go to ``pool`` when given."""
    todo = _head_on_calls(radii, ys, strategies, t_end, params, samples is not None, drawn, height)
    desc = "head-on family" + (f" ({setting(params)})" if params else "")
    rows = []
    for job, (row, run_samples) in zip(todo, _pool_map(_head_on_one, todo, jobs=jobs, desc=desc, progress=progress,
                                                       pool=pool)):
        rows.append(row)
        if run_samples is not None:
            samples[job[:3]] = run_samples
    return rows


def _approach_one(clearance, strategy, t_end):
    warnings.simplefilter("ignore")
    from .metrics import run_metrics
    from ..runner import run
    from .plots import RunSamples
    scenario, trace = run(approach_scenario(clearance), strategy, t_end=t_end)
    metrics = run_metrics(scenario, trace, strategy)
    (ob,) = scenario.obstacles
    row = {"clearance_m": clearance, "strategy": strategy, "obstacle_xy": [ob.x, ob.y],
           "avoided": metrics["rms_delta_ca_m"] is not None,
           # q̇_ca alone at some point: dynamical COLL (d_coll <= d-), convex AVOID (μ_coll = 1)
           "reached_xi_minus": metrics["time_in_controller_s"]["ca"] > 0,
           **{k: metrics[k] for k in APPROACH_FIELDS}}
    return row, RunSamples.of(trace)


def _approach_calls(clearances=APPROACH_CLEARANCES, t_end: float = APPROACH_T_END) -> list[tuple]:
    """The jobs of :func:`approach_family`."""
    return [(c, st, t_end) for c in clearances for st in STRATEGIES]


def approach_family(clearances=APPROACH_CLEARANCES, jobs: int | None = None, t_end: float = APPROACH_T_END,
                    samples: dict | None = None, progress: bool = False, pool: StudyPool | None = None) -> list[dict]:
    """Both strategies on the approach family (ξ0 tracking against the approach offset): one row per run,
    in the order of ``clearances``; ``samples``, when given, receives each run's
    :class:`~vnav.study.plots.RunSamples` by ``(clearance, strategy)``; the runs go to ``pool`` when given."""
    todo = _approach_calls(clearances, t_end)
    rows = []
    for (clearance, strategy, _), (row, run_samples) in zip(
            todo, _pool_map(_approach_one, todo, jobs=jobs, desc="approach family", progress=progress, pool=pool)):
        rows.append(row)
        if samples is not None:
            samples[(clearance, strategy)] = run_samples
    return rows


def _main_calls(out: Path, scenarios=None) -> list[tuple]:
    """The jobs of :func:`run_all`."""
    return [(s, st, v, str(out)) for s in (scenarios or SCENARIOS) for st in STRATEGIES for v in VARIANTS]


def run_all(out: Path, jobs: int | None = None, scenarios=None, progress=True, samples: dict | None = None,
            pool: StudyPool | None = None) -> dict:
    """The paper's tests, each strategy and variant; metrics by tag.  ``samples``, when given, receives the
    :class:`~vnav.study.plots.RunSamples` of each continuous run (for the comparison figures); the runs go to
    ``pool`` when given."""
    out.mkdir(parents=True, exist_ok=True)
    results = {}
    for tag, metrics, run_samples in _pool_map(_one, _main_calls(out, scenarios), jobs=jobs, desc="main runs",
                                               progress=progress, pool=pool):
        results[tag] = metrics
        if samples is not None and run_samples is not None:
            samples[tag] = run_samples
    return results


def study_calls(out: Path, scenarios=None) -> list[tuple]:
    """Every run of :func:`vnav.study.reproduce.reproduce`: ``(phase, function, calls)`` in the order its phases take them
    (``function(*args)`` for each ``args`` of ``calls``; the main runs write their files to ``out``)."""
    from .sweep import run_one
    return [("main runs", _one, _main_calls(out, scenarios)),
            ("approach family", _approach_one, _approach_calls()),
            ("gain study", run_one, _gain_calls()),
            ("stiff study", run_one, _stiff_calls(scenarios)),
            *((f"head-on family{f' ({setting(params)})' if params else ''}", _head_on_one,
               _head_on_calls(params=params, samples=True, drawn=[HEAD_ON_SHOWN]))
              for params in (None, dict(STIFF_GAINS)))]


def queue_study(pool: StudyPool, out: Path, scenarios) -> None:
    """Queue every run of :func:`vnav.study.reproduce.reproduce` in ``pool``, in the order its phases take them (each phase's
    progress bar then moves as its runs finish, and the parent draws a phase's figures while the workers go on
    with the next phases)."""
    for _, function, calls in study_calls(out, scenarios):
        pool.submit(function, calls)
