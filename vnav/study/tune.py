"""Gain tuning over random rooms (``vnav tune``): a sampled search for one set of gains, scored on training
rooms and measured on rooms the search never saw.

The settings are a Latin hypercube over the ranges asked for (scipy's ``qmc``), the models' defaults among
them, each kept only if it respects the paper's constraint τ > λ of eq (26) for every controller it sets
both of.  Each setting runs every strategy asked for in every training room through the sweep machinery
(all local cores or a Dask cluster, rows streamed and resumable); the same gains serve every strategy, as in
the paper's section 4.  The best setting has the highest success rate over those runs and, among equal
rates, the smallest median of the second objective over its successful runs.  It and the defaults then run
in the test rooms, and their success rates there, with 95 % intervals, are the result.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .rooms import Knobs, generate, write_rooms
from .roomstudy import wilson
from ..system import DEFAULT_GAINS

#: the search space when none is given: (low, high) of each gain, around the models' defaults
DEFAULT_SPACE = {
    "lambda_vs": (0.03, 0.3), "lambda_oa": (0.2, 1.5), "lambda_ca": (0.2, 1.5),
    "tau_vs": (0.5, 4.0), "tau_oa": (0.5, 4.0), "tau_ca": (0.5, 10.0),
    "beta_oa": (0.0, 0.1), "beta_ca": (0.0, 0.03), "k_coll": (0.1, 1.0), "v_r": (0.15, 0.35),
}
#: second objectives: name -> (row column, what it is); smaller is better
OBJECTIVES = {"acceleration": ("peak_linear_acceleration", "median peak dv/dt of the successful runs (m/s²)"),
              "time": ("t_final_s", "median time to goal of the successful runs (s)")}


def parse_space(items) -> dict:
    """``["NAME=LOW:HIGH", ...]`` to ``{name: (low, high)}``; a ValueError naming the item that is wrong."""
    space = {}
    for item in items:
        name, sep, span = item.partition("=")
        low, colon, high = span.partition(":")
        try:
            bounds = (float(low), float(high)) if sep and colon else None
        except ValueError:
            bounds = None
        if not name or bounds is None or not all(map(math.isfinite, bounds)) or bounds[0] > bounds[1]:
            raise ValueError(f"--space {item!r}: write NAME=LOW:HIGH with finite LOW <= HIGH, e.g. lambda_ca=0.2:1.5")
        space[name] = bounds
    return space


def _respects_rates(setting: dict, base: dict) -> bool:
    """τ > λ (eq 26) for each controller: the setting's values, the defaults for what it does not set."""
    merged = {**base, **setting}
    return all(merged[f"tau_{c}"] > merged[f"lambda_{c}"] for c in ("vs", "oa", "ca")
               if f"tau_{c}" in merged and f"lambda_{c}" in merged)


def settings(space: dict, samples: int, seed: int = 0) -> list[dict]:
    """The defaults, then up to ``samples - 1`` points of a Latin hypercube over ``space`` that respect τ > λ
    (drawn in rounds until there are enough, or 50 rounds found too few: a ValueError)."""
    from scipy.stats import qmc
    if samples < 1:
        raise ValueError(f"--samples: at least 1 setting (the defaults), got {samples}")
    names = list(space)
    defaults = {name: float(DEFAULT_GAINS.get(name, np.mean(space[name]))) for name in names}
    chosen = [defaults]
    if samples == 1 or not names:
        return chosen
    low, high = np.array([space[n][0] for n in names]), np.array([space[n][1] for n in names])
    sampler = qmc.LatinHypercube(d=len(names), seed=seed)
    for _ in range(50):
        for point in qmc.scale(sampler.random(samples), low, high) if np.any(high > low) else [low] * samples:
            setting = {n: float(v) for n, v in zip(names, point)}
            if _respects_rates(setting, DEFAULT_GAINS):
                chosen.append(setting)
            if len(chosen) == samples:
                return chosen
    raise ValueError(f"the space leaves almost no setting with tau > lambda for every controller ({len(chosen)} "
                     f"of {samples} after 50 rounds): widen the tau ranges or narrow the lambda ranges")


def score(rows: list[dict], objective: str) -> tuple[float, float]:
    """(success rate, the second objective's median over the successful runs; inf without any)."""
    column = OBJECTIVES[objective][0]
    wins = [r for r in rows if r.get("success") in (True, "True", 1)]
    values = [float(r[column]) for r in wins if r.get(column) not in (None, "")]
    return (len(wins) / len(rows) if rows else 0.0), (float(np.median(values)) if values else math.inf)


def best(scores: list[tuple[float, float]]) -> int:
    """The index of the best score: the highest rate, then the smallest second objective, then the first."""
    return min(range(len(scores)), key=lambda i: (-scores[i][0], scores[i][1], i))


def _rooms(count: int, test: int, seed: int, knobs: Knobs, out: Path) -> tuple[list[str], list[str]]:
    paths = [str(p) for p in write_rooms(generate(count + test, seed, knobs), out / "rooms")]
    return paths[:count], paths[count:]


def tune(count: int, test: int, out, *, space: dict | None = None, samples: int = 16, seed: int = 0,
         knobs: Knobs = Knobs(), strategies=("convex", "dynamical"), hold=None, objective: str = "acceleration",
         jobs: int | None = None, dask: str | None = None, resume: bool = False, progress: bool = True,
         function=None) -> dict:
    """Search ``samples`` settings of ``space`` on rooms 0..count-1 of ``seed``, then run the best and the
    defaults on rooms count..count+test-1; rows to ``out/train.csv`` and ``out/test.csv``. Returns the result
    (:func:`report` renders it). ``function`` runs one task, as :func:`vnav.study.sweep.sweep`'s."""
    import warnings
    from .sweep import SweepWarning, sweep
    if objective not in OBJECTIVES:
        raise ValueError(f"objective {objective!r}: choose from {sorted(OBJECTIVES)}")
    if count < 1 or test < 1:
        raise ValueError(f"--rooms and --test-rooms: at least 1 room each, got {count} and {test}")
    out = Path(out)
    space = dict(DEFAULT_SPACE if space is None else space)
    points = settings(space, samples, seed)
    train, held = _rooms(count, test, seed, knobs, out)
    with warnings.catch_warnings():   # the same gains serve both strategies: convex combination reads no τ
        warnings.simplefilter("ignore", SweepWarning)
        rows = sweep(train, list(strategies), points, hold=hold, jobs=jobs, dask=dask, progress=progress,
                     desc="tune, training rooms", out=out / "train.csv", resume=resume, function=function)
    per = len(train) * len(strategies)
    # the sweep's rows: scenario-major, then strategy, then setting
    by_setting = [[rows[(s * len(strategies) + k) * len(points) + i] for s in range(len(train))
                   for k in range(len(strategies))] for i in range(len(points))]
    assert all(len(group) == per for group in by_setting)
    scores = [score(group, objective) for group in by_setting]
    chosen = best(scores)
    finalists = [points[chosen], points[0]] if chosen else [points[0]]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SweepWarning)
        tested = sweep(held, list(strategies), finalists, hold=hold, jobs=jobs, dask=dask, progress=progress,
                       desc="tune, test rooms", out=out / "test.csv", resume=resume, function=function)
    measured = []
    for i, point in enumerate(finalists):
        group = [tested[(s * len(strategies) + k) * len(finalists) + i] for s in range(len(held))
                 for k in range(len(strategies))]
        rate, second = score(group, objective)
        wins = round(rate * len(group))
        by_strategy = {}
        for k, strategy in enumerate(strategies):
            runs = [tested[(s * len(strategies) + k) * len(finalists) + i] for s in range(len(held))]
            r = score(runs, objective)[0]
            by_strategy[strategy] = {"runs": len(runs), "arrived": round(r * len(runs)), "rate": r,
                                     "interval": wilson(round(r * len(runs)), len(runs))}
        measured.append({"setting": point, "runs": len(group), "arrived": wins, "rate": rate,
                         "interval": wilson(wins, len(group)), "objective": second, "strategies": by_strategy})
    return {"rooms": count, "test_rooms": test, "seed": seed, "samples": len(points), "space": space,
            "strategies": list(strategies), "hold_s": hold or 0.0, "objective": objective,
            "settings": [{"setting": p, "rate": s[0], "objective": s[1]} for p, s in zip(points, scores)],
            "chosen": chosen, "chosen_is_default": chosen == 0, "test": measured}


def _gains(setting: dict) -> str:
    return ", ".join(f"{name} = {value:.3g}" for name, value in setting.items())


def _percent(rate: float, interval) -> str:
    low, high = interval
    return f"{100 * rate:.1f} % ({100 * low:.1f}–{100 * high:.1f} %)"


def report(result: dict, command: str) -> str:
    """The tuning result as Markdown: what was searched, the best settings on the training rooms, and the
    chosen gains against the defaults on the test rooms."""
    objective = OBJECTIVES[result["objective"]][1]
    control = f"{1000 * result['hold_s']:g} ms hold" if result["hold_s"] else "continuous control"
    lines = ["# Gain tuning", "", f"Made by `{command}`: {result['samples']} settings (the models' defaults and a "
             f"Latin hypercube over the ranges below, each with τ > λ), each run with "
             f"{' and '.join(result['strategies'])} in {result['rooms']} training rooms (rooms 0–"
             f"{result['rooms'] - 1} of seed {result['seed']}) under {control}; the best by success rate, then "
             f"by the {objective}, run with the defaults in {result['test_rooms']} other rooms.", "",
             "| gain | searched from | to |", "|---|---:|---:|"]
    lines += [f"| {name} | {low:g} | {high:g} |" for name, (low, high) in result["space"].items()]
    ranked = sorted(range(len(result["settings"])), key=lambda i: (-result["settings"][i]["rate"],
                                                                    result["settings"][i]["objective"], i))
    lines += ["", "## On the training rooms", "", "The five best settings, and the defaults:", "",
              "| setting | success | " + objective + " | gains |", "|---:|---:|---:|---|"]
    for i in list(dict.fromkeys(ranked[:5] + [0])):
        s = result["settings"][i]
        name = "defaults" if i == 0 else f"{i}" + (" (chosen)" if i == result["chosen"] else "")
        lines.append(f"| {name} | {100 * s['rate']:.1f} % | {s['objective']:.3g} | {_gains(s['setting'])} |")
    lines += ["", "## On the test rooms", "", "| gains | runs | arrived | success (95 % interval) | "
              + " | ".join(result["strategies"]) + " |", "|---|---:|---:|---:|" + "---:|" * len(result["strategies"])]
    for k, measured in enumerate(result["test"]):
        name = "defaults" if k == len(result["test"]) - 1 else "chosen"
        per = " | ".join(_percent(s["rate"], s["interval"]) for s in measured["strategies"].values())
        lines.append(f"| {name} | {measured['runs']} | {measured['arrived']} | "
                     f"{_percent(measured['rate'], measured['interval'])} | {per} |")
    if result["chosen_is_default"]:
        lines += ["", "No setting searched did better than the defaults on the training rooms."]
    else:
        lines += ["", f"Chosen: {_gains(result['test'][0]['setting'])}."]
    return "\n".join(lines) + "\n"
