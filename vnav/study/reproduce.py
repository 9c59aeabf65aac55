"""``vnav reproduce``: the whole study — its runs (:mod:`vnav.study.runs`), their figures, ``results.md``
(:mod:`vnav.study.report`) and the README's table of claims (:mod:`vnav.study.claims`).

The study's design and runs, its claims and its report each live in their own module, and none imports
the one that calls it: this module is where they meet.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

from hybrid.outputs import json_text, write_text

from .design import HEAD_ON_SHOWN, SCENARIOS, STIFF_GAINS, STRATEGIES, approach_scenario, head_on_scenario, setting
from .runs import MODELS, approach_family, gain_study, head_on_family, queue_study, run_all, stiff_study, study_calls
from .pool import RUNS_STORE, StudyPool


def reproduce(out: Path, docs: Path | None = None, jobs: int | None = None, scenarios=None, progress=True,
              resume: bool = False) -> dict:
    """Run the study; write JSON and figures to ``out`` (and ``results.md`` to ``docs``).  Each finished run
    is kept in ``out/runs``; ``resume`` reads the runs kept there by an interrupted study instead of making
    them again."""
    start = time.perf_counter()
    scenarios = list(scenarios or SCENARIOS)
    unknown = [name for name in scenarios if name not in SCENARIOS]
    if unknown:   # before any run: a worker would find out only once the study is under way
        raise ValueError(f"scenarios: the study's tests are {', '.join(SCENARIOS)}, got {', '.join(unknown)}")
    out.mkdir(parents=True, exist_ok=True)
    figures = (docs / "figures") if docs else out
    figures.mkdir(parents=True, exist_ok=True)
    phases = [name for name, _, _ in study_calls(out, scenarios)]
    with StudyPool(jobs, store=out / RUNS_STORE, resume=resume, progress=progress, phases=phases) as pool:
        queue_study(pool, out, scenarios)
        graphs = _graphs(figures)   # while the workers make the first runs: the parent has nothing else to do yet
        results = _main_runs(out, figures, docs is not None, scenarios, progress, pool)
        families = _families(out, figures, scenarios, progress, pool)
    _report(out, docs, results, graphs, scenarios, families, time.perf_counter() - start,
            (pool.reused, pool.submitted + pool.reused))
    for tag in sorted(results):
        m = results[tag]
        print(f"{tag:32s} {m['status']:22s} success={m['success']!s:5s} t={m['t_final_s']:6.1f}s "
              f"clearance={m['min_clearance_m']:.3f} max_jump={m['max_control_jump']:.2e}")
    print(f"study written to {out}, the report in {(docs or out) / 'results.md'}")
    return results


def _main_runs(out: Path, figures: Path, to_docs: bool, scenarios, progress: bool, pool) -> dict:
    """The paper's tests: their metrics (``summary.json``) and their comparison figures."""
    samples: dict = {}
    results = run_all(out, scenarios=scenarios, progress=progress, samples=samples, pool=pool)
    _compare_figures(figures, scenarios, samples)
    if to_docs:   # each run's own figure beside the report
        for name in scenarios:
            for st in STRATEGIES:
                src = out / f"{name}_{st}_continuous.png"
                if src.exists():
                    shutil.copy(src, figures / src.name)
    write_text(out / "summary.json", json_text(results))
    return results


def _families(out: Path, figures: Path, scenarios, progress: bool, pool) -> dict:
    """The approach family, the gain study, the stiff study and both head-on families: their rows (each also
    as ``OUT/<name>.json``) and figures."""
    from .plots import figure_approach
    found, samples = {}, {name: {} for name in ("approach", "stiff", "head_on", "head_on_stiff")}

    def keep(name: str, rows: list) -> list:   # each phase's rows written as it ends
        found[name] = rows
        write_text(out / f"{name}.json", json_text(rows))
        return rows

    approach = keep("approach", approach_family(samples=samples["approach"], progress=progress, pool=pool))
    shape = approach_scenario(0.0)
    figure_approach(approach, samples["approach"], shape.envelopes, shape.obstacles[0].radius,
                    shape.geometry.body_radius, figures / "approach.png")
    keep("gains", gain_study(progress=progress, pool=pool))
    keep("stiff", stiff_study(scenarios=scenarios, progress=progress, samples=samples["stiff"], pool=pool))
    _stiff_figures(figures, scenarios, samples["stiff"])
    keep("head_on", head_on_family(progress=progress, samples=samples["head_on"], drawn=[HEAD_ON_SHOWN], pool=pool))
    _head_on_figure(figures / "head_on_compare.png", samples["head_on"])   # while the last phase runs
    keep("head_on_stiff", head_on_family(progress=progress, params=dict(STIFF_GAINS),
                                         samples=samples["head_on_stiff"], drawn=[HEAD_ON_SHOWN], pool=pool))
    _head_on_figure(figures / "head_on_stiff_compare.png", samples["head_on_stiff"], STIFF_GAINS)
    return found


def _report(out: Path, docs, results: dict, graphs: dict, scenarios, families: dict, wall: float, reused) -> None:
    """``results.md`` beside its figures (in OUT, or in DOCS with them in DOCS/figures), ``claims.json``, and
    with DOCS the README's table of claims."""
    from .claims import claims
    from .report import update_readme, write_results
    rows = [families[name] for name in ("approach", "gains", "stiff", "head_on", "head_on_stiff")]
    write_results(results, docs or out, "figures" if docs else ".", graphs, scenarios, wall, *rows, reused=reused)
    checked = claims(results, scenarios, *rows)
    write_text(out / "claims.json", json_text([c.as_dict() for c in checked]))
    if docs and update_readme(Path(docs).resolve().parent / "README.md", checked):   # the README beside docs/
        print(f"the table of claims in {Path(docs).resolve().parent / 'README.md'}")


def _compare_figures(out: Path, scenarios, samples: dict):
    from .plots import figure_compare
    from ..scenario import load_scenario
    for name in scenarios:
        runs = {st: samples[f"{name}_{st}_continuous"] for st in STRATEGIES}
        figure_compare(load_scenario(MODELS / "scenarios" / f"{name}.yaml"), runs, out / f"{name}_compare.png")


def _head_on_figure(path: Path, samples: dict, params: dict | None = None):
    """Both strategies on the head-on geometry :data:`HEAD_ON_SHOWN` (``samples`` of :func:`head_on_family`)."""
    from .plots import figure_compare
    runs = {st: samples[(*HEAD_ON_SHOWN, st)] for st in STRATEGIES}
    note = f"r {HEAD_ON_SHOWN[0]:g} m, y {HEAD_ON_SHOWN[1]:g} m" + (f"; {setting(params)}" if params else "")
    figure_compare(head_on_scenario(*HEAD_ON_SHOWN), runs, path, note=note)


def _stiff_figures(out: Path, scenarios, samples: dict):
    """``stiff_<test>_compare.png``: both strategies with :data:`STIFF_GAINS` on each test (continuous runs)."""
    from .plots import figure_compare
    from ..scenario import load_scenario
    for name in scenarios:
        runs = {st: samples[(name, st)] for st in STRATEGIES if (name, st) in samples}
        if len(runs) == len(STRATEGIES):
            figure_compare(load_scenario(MODELS / "scenarios" / f"{name}.yaml"), runs,
                           out / f"stiff_{name}_compare.png", note=setting(STIFF_GAINS))


def _graphs(out: Path) -> dict:
    from hybrid.graph import render, to_mermaid
    from ..runner import load
    texts = {}
    for strategy in STRATEGIES:
        model = load(MODELS / f"vnav_{strategy}.yaml")
        texts[strategy] = to_mermaid(model)
        render(model, out / f"graph_{strategy}.svg", "svg")
    return texts
