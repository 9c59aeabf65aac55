"""The comparative study of section 4: its runs (the tests, the approach family, the gain and stiff studies).

The claims are :mod:`vnav.claims`'s, the text of ``results.md`` :mod:`vnav.report`'s, and
:mod:`vnav.reproduce` puts the whole study together (``vnav reproduce``); this module imports none of them.
"""

from __future__ import annotations

import dataclasses
import os
import pickle
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from contextlib import nullcontext
from pathlib import Path

from hybrid.outputs import atomic_path, json_text, write_text

from .metrics import XI0_ALPHA_RAD, XI0_TOLERANCE_M
from .runner import MODELS
from hybrid.sweep import default_jobs, worker_setup

#: how the ξ0 tolerances read in the tables and the text (from the metric's own constants)
ON_XI0 = f"{100 * XI0_TOLERANCE_M:g} cm"
ALONG_XI0 = f"{XI0_ALPHA_RAD:g} rad"

SCENARIOS = ("test1", "test2", "test3")
STRATEGIES = ("convex", "dynamical")
#: how each test is run: exact sensing with continuous control, with the paper's 100 ms hold,
#: and with the 16-sonar ring of section 2.5.1 (noise 1 cm, drawn at each 40 ms firing)
VARIANTS = {"continuous": {"sampled": None, "sonar_noise": None},
            "sampled": {"sampled": 0.1, "sonar_noise": None},
            "sonar": {"sampled": None, "sonar_noise": 0.01}}


def _one(scenario_name, strategy, variant, out):
    warnings.simplefilter("ignore")
    from .metrics import run_metrics
    from .plots import RunSamples, figure_run
    from .runner import run
    from .scenario import load_scenario
    how = VARIANTS[variant]
    start = time.perf_counter()
    scenario = load_scenario(MODELS / "scenarios" / f"{scenario_name}.yaml")
    if how["sonar_noise"] is not None:
        scenario = dataclasses.replace(scenario, sensing="sonar", sonar_noise=how["sonar_noise"])
    scenario, trace = run(scenario, strategy, sampled=how["sampled"])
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


#: the approach family: vnav/models/scenarios/approach.yaml with its obstacle moved sideways so that the
#: straight way to the landmark passes at these distances (m) from its surface; runs end at APPROACH_T_END,
#: after the avoidance
APPROACH_CLEARANCES = tuple(round(0.05 * i, 2) for i in range(10))
APPROACH_T_END = 40.0
#: what the approach table keeps of each run's metrics
APPROACH_FIELDS = ("min_clearance_m", "peak_delta_ca_m", "rms_delta_ca_m", "back_on_xi0_s", "time_on_xi0_s")


#: the gain study: path-following gains of q̇_ca (eq 10, 15, 32) tried on test 1 and on approach.yaml as
#: written, both strategies, runs ending at APPROACH_T_END
GAIN_STUDY = {"lambda_ca": [0.6, 1.2, 2.0], "k_coll": [0.4, 0.2]}


def _gain_calls() -> list[tuple]:
    """The arguments of :func:`vnav.sweep.run_one` for each run of :func:`gain_study`, in the sweep's order."""
    from .sweep import sweep_tasks
    scenes = [MODELS / "scenarios" / f"{name}.yaml" for name in ("test1", "approach")]
    return [(*task, None, APPROACH_T_END) for task in sweep_tasks(scenes, STRATEGIES, GAIN_STUDY)]


def gain_study(jobs: int | None = None, progress: bool = False, pool: StudyPool | None = None) -> list[dict]:
    """ξ0 tracking against the gains of collision avoidance: the rows :func:`vnav.sweep.sweep` gives (a run
    that raised is a row with status ``error``), its runs in ``pool`` when given."""
    from .sweep import check, failed_row, run_one
    calls = _gain_calls()
    names = check(list(dict.fromkeys(call[0] for call in calls)), STRATEGIES, GAIN_STUDY)
    return [failed_row(names[call[0]], call[1], call[2], call[3], row) if isinstance(row, Exception) else row
            for call, row in zip(calls, _pool_map(run_one, calls, jobs=jobs, desc="gain study",
                                                  progress=progress, pool=pool, errors=True))]


#: a stiffer collision avoidance, the same for both strategies and every test (docs/theory.md, "Against the
#: gains"): faster path following (λ_ca, k of eq 10, 15, 32), and a larger β_ca (eq 11) so that the pan keeps
#: the landmark in view while the base turns faster under the 100 ms hold (with 0.006 test 1 stops, Remark 1)
STIFF_GAINS = {"lambda_ca": 2.0, "k_coll": 0.2, "beta_ca": 0.06}


def setting(params: dict) -> str:
    """``name=value, ...`` of the model parameters a study replaces (its progress bar, results.md)."""
    return ", ".join(f"{name}={value:g}" for name, value in params.items())


class StudyPool:
    """Worker processes shared by the phases of a study (:func:`vnav.reproduce.reproduce`).

    With a pool per phase the workers waited at the end of each phase for its slowest run, and stood idle
    while the parent drew the figures between phases.  Here :meth:`submit` queues runs of any phase ahead
    (``reproduce`` queues every run of the study at once), and a phase takes its results in order from
    :meth:`results`, which queues what is not queued yet: a phase gets the same results either way.
    """

    def __init__(self, jobs: int | None = None, store: Path | None = None, resume: bool = False,
                 progress: bool = False, phases=()):
        #: where each finished run's result is kept (``store/<key digest>.pickle``), so that an interrupted
        #: study resumes from them (``resume``); None keeps nothing
        self.store, self.resume = store, resume
        if store is not None:
            if not resume and store.exists():   # an earlier study's runs must not stand for this one's
                import shutil
                shutil.rmtree(store)
            store.mkdir(parents=True, exist_ok=True)
        self.executor = ProcessPoolExecutor(max_workers=jobs or default_jobs(), initializer=worker_setup,
                                            initargs=(os.getpid(),))
        self.futures: dict = {}
        #: runs handed to the workers so far (a run asked for twice is made once), and runs read back instead
        self.submitted = self.reused = 0
        #: one bar over every run queued, whatever its phase (``phases``: their names in order, for "phase 2
        #: of 6" in the bar); None without ``progress``
        self.phases = list(phases)
        self.bar = None
        if progress:
            from tqdm import tqdm
            self.bar = tqdm(total=0, desc="study", unit="run")

    def phase(self, name: str) -> None:
        """Say in the bar which phase the study is taking results for."""
        if self.bar is not None:
            where = f"phase {self.phases.index(name) + 1} of {len(self.phases)}, " if name in self.phases else ""
            self.bar.set_description(f"study ({where}{name})")

    def __enter__(self) -> "StudyPool":
        return self

    def __exit__(self, kind, *exc) -> None:
        if self.bar is not None:
            self.bar.close()
        if kind is None:
            self.executor.shutdown(wait=True, cancel_futures=True)
            return
        # Ctrl-C or an error: stop the runs under way now (waiting for them took 74 s, and they went on writing
        # files after the interrupt); before Python 3.14 the executor has no public way to
        workers = list((getattr(self.executor, "_processes", None) or {}).values())
        self.executor.shutdown(wait=False, cancel_futures=True)
        for process in workers:
            process.terminate()
        for process in workers:
            process.join(timeout=2)

    @staticmethod
    def _key(function, args) -> tuple:
        return function.__module__, function.__qualname__, pickle.dumps(args)

    def _kept(self, key) -> Path | None:
        if self.store is None:
            return None
        import hashlib
        return self.store / f"{hashlib.sha256(repr(key).encode()).hexdigest()[:40]}.pickle"

    def submit(self, function, calls) -> None:
        """Queue ``function(*args)`` for each ``args`` of ``calls`` (with ``resume``, a run kept in the store
        is read back instead)."""
        from concurrent.futures import Future
        for args in calls:
            key = self._key(function, args)
            if key in self.futures:
                continue
            kept = self._kept(key)
            if self.bar is not None:
                self.bar.total += 1
                self.bar.refresh()
            if self.resume and kept is not None and kept.exists():
                future = Future()
                with open(kept, "rb") as handle:   # written by this class, in the user's own --out folder
                    future.set_result(pickle.load(handle))
                self.futures[key] = future
                self.reused += 1
                if self.bar is not None:
                    self.bar.update(1)
                continue
            self.futures[key] = future = self.executor.submit(function, *args)
            self.submitted += 1
            if self.bar is not None:
                future.add_done_callback(lambda done: self.bar.update(1))
            if kept is not None:
                future.add_done_callback(lambda done, path=kept: _keep_result(done, path))

    def results(self, function, calls, errors: bool = False):
        """``function(*args)`` for each ``args`` of ``calls``, in order; with ``errors`` an exception a run
        raised is yielded in its place instead of raised."""
        calls = list(calls)
        self.submit(function, calls)
        keys = [self._key(function, args) for args in calls]
        for key in keys:
            future = self.futures[key]
            if errors and future.exception() is not None:
                yield future.exception()
            else:
                yield future.result()
        for key in keys:
            self.futures.pop(key, None)


def _keep_result(future, path: Path) -> None:
    """Write a finished run's result to ``path`` (atomically: a study killed meanwhile leaves no half file)."""
    if future.cancelled() or future.exception() is not None:
        return
    with atomic_path(path) as temporary, open(temporary, "wb") as handle:
        pickle.dump(future.result(), handle)


def finished_runs(out: Path) -> int:
    """How many runs of a study in ``out`` are kept for ``--resume``."""
    return len(list((out / RUNS_STORE).glob("*.pickle"))) if (out / RUNS_STORE).is_dir() else 0


#: the folder of ``--out`` where the study keeps each finished run for ``--resume``
RUNS_STORE = "runs"


def _pool_map(function, calls, *, jobs: int | None, desc: str, progress: bool, pool: StudyPool | None = None,
              errors: bool = False):
    """``function(*args)`` for each ``args`` of ``calls`` in ``pool`` (in ``jobs`` worker processes of its own
    when None), results in order, with a progress bar."""
    from tqdm import tqdm
    if pool is not None and pool.bar is not None:   # the study's one bar says which phase this is
        pool.phase(desc)
    with (nullcontext(pool) if pool is not None else StudyPool(jobs)) as workers, \
            tqdm(total=len(calls), desc=desc, unit="run", disable=not progress or pool is not None) as bar:
        for result in workers.results(function, calls, errors=errors):
            bar.update(1)
            yield result


#: solver settings of the tolerance check, against the last: looser than the study's, the study's own
#: (vnav.runner.SOLVER: DOP853, rtol 1e-9, atol 1e-11), tighter (the converged instants: 1e-11 no longer moves
#: them, docs/performance.md)
TOLERANCES = {
    "looser": {"rtol": 1e-7, "atol": 1e-9},
    "study": {},
    "tighter": {"rtol": 1e-11, "atol": 1e-13},
}


def _tolerance_one(scenario, strategy, setting_name, sampled, t_end):
    warnings.simplefilter("ignore")
    from .metrics import run_metrics
    from .runner import run
    scene, trace = run(scenario, strategy, sampled=sampled, t_end=t_end, **TOLERANCES[setting_name])
    return run_metrics(scene, trace, strategy)


def tolerance_check(scenarios, strategies=STRATEGIES, sampled=None, t_end=None, jobs: int | None = None,
                    progress: bool = False) -> list[dict]:
    """Each (scenario file, strategy) at every solver setting of :data:`TOLERANCES`: one row per run with
    its ``metrics`` and their ``agreement`` (:func:`vnav.metrics.agreement`) with the run at the last,
    tightest setting."""
    from .metrics import agreement
    jobs_ = [(str(f), st, name, sampled, t_end) for f in scenarios for st in strategies for name in TOLERANCES]
    metrics = list(_pool_map(_tolerance_one, jobs_, jobs=jobs, desc="tolerances", progress=progress))
    runs = {job[:3]: m for job, m in zip(jobs_, metrics)}
    reference = list(TOLERANCES)[-1]
    return [{"scenario": m["scenario"], "strategy": job[1], "setting": job[2], "solver": TOLERANCES[job[2]],
             "agreement": agreement(runs[(job[0], job[1], reference)], m), "metrics": m}
            for job, m in zip(jobs_, metrics)]


def _stiff_calls(scenarios=None) -> list[tuple]:
    """The arguments of :func:`vnav.sweep.run_one` for each run of :func:`stiff_study`."""
    return [(str(MODELS / "scenarios" / f"{name}.yaml"), st, dict(STIFF_GAINS), VARIANTS[variant]["sampled"], None,
             variant == "continuous")
            for variant in ("continuous", "sampled") for name in (scenarios or SCENARIOS) for st in STRATEGIES]


def stiff_study(jobs: int | None = None, scenarios=None, progress: bool = False, samples: dict | None = None,
                pool: StudyPool | None = None) -> list[dict]:
    """The paper's tests, continuous and under the hold, with :data:`STIFF_GAINS`: rows as those of
    :func:`vnav.sweep.sweep`, continuous runs first; ``samples``, when given, receives the
    :class:`~vnav.plots.RunSamples` of each continuous run by ``(scenario, strategy)``; the runs go to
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


def _approach_with(changes):
    """approach.yaml with its one obstacle's fields replaced by ``changes(scenario, obstacle)`` (a dict)."""
    from .scenario import load_scenario
    base = load_scenario(MODELS / "scenarios" / "approach.yaml")
    (ob,) = base.obstacles
    return dataclasses.replace(base, obstacles=(dataclasses.replace(ob, **changes(base, ob)),))


def approach_scenario(clearance: float):
    """approach.yaml with the straight way at ``clearance`` m from the obstacle's surface."""
    return _approach_with(lambda base, ob: {"y": base.start[1] + ob.radius + base.geometry.body_radius + clearance})


#: where the head-on family puts its obstacle along the straight way (m)
HEAD_ON_X = 3.5


def head_on_scenario(radius: float, y: float, x: float = HEAD_ON_X, height: float | None = None):
    """approach.yaml with its low obstacle of ``radius`` centred at (``x``, ``y``): across the straight way
    (y = 0) when ``y`` < radius + body radius (``scripts/head_on.py``, docs/theory.md); ``height`` (m) makes
    it taller (from 0.4 m, the landmark's height, it can hide the landmark)."""
    tall = {} if height is None else {"height": height}
    return dataclasses.replace(_approach_with(lambda base, ob: {"x": x, "y": y, "radius": radius, **tall}),
                               name="head_on")


#: the head-on family: approach.yaml's low obstacle across the straight way, of these radii (m) and centred
#: at these distances (m) off it (docs/theory.md, "The floor after LEAVE"); runs end at HEAD_ON_T_END
HEAD_ON = {"radius": (0.4, 0.6, 0.8), "y": (0.1, 0.4, 0.7)}
HEAD_ON_T_END = 200.0
#: what the head-on table keeps of each run's metrics
HEAD_ON_FIELDS = ("status", "t_final_s", "min_clearance_m", "heading_range_deg", "path_length_m", "manoeuvres",
                  "min_linear_velocity", "peak_delta_ca_m", "back_on_xi0_s", "time_on_xi0_s", "time_in_controller_s")


#: the head-on geometry (radius, y) whose runs results.md draws: the widest obstacle, nearest the straight way
HEAD_ON_SHOWN = (0.8, 0.1)


def _head_on_one(radius, y, strategy, t_end, params, keep, height):
    warnings.simplefilter("ignore")
    from .metrics import run_metrics
    from .plots import RunSamples
    from .runner import run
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
    ``samples``, when given, receives the :class:`~vnav.plots.RunSamples` of each run by ``(radius, y,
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
    from .runner import run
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
    :class:`~vnav.plots.RunSamples` by ``(clearance, strategy)``; the runs go to ``pool`` when given."""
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
    :class:`~vnav.plots.RunSamples` of each continuous run (for the comparison figures); the runs go to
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
    """Every run of :func:`vnav.reproduce.reproduce`: ``(phase, function, calls)`` in the order its phases take them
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
    """Queue every run of :func:`vnav.reproduce.reproduce` in ``pool``, in the order its phases take them (each phase's
    progress bar then moves as its runs finish, and the parent draws a phase's figures while the workers go on
    with the next phases)."""
    for _, function, calls in study_calls(out, scenarios):
        pool.submit(function, calls)
