"""One set of gains for the whole of section 4 (``vnav gainset``): a sampled search, and where each claim holds.

The paper runs its three tests with one set of gains, the same for both strategies.  A setting here is such a
set: the models' defaults, the stiff set of the study (:data:`vnav.study.design.STIFF_GAINS`) and a Latin
hypercube over :data:`SPACE` that keeps τ > λ for every controller (eq 26, :func:`vnav.study.tune.settings`);
then, when asked, settings drawn around the best of those (:func:`around`).  Each setting runs the paper's
tests with both strategies, continuous and at the 100 ms hold, and is judged on every claim those runs decide (:data:`JUDGED`, computed by :func:`vnav.study.claims.claims`, the same code
as the study's).  The claims read from families of runs (the approach, gain and head-on families) are not
judged per setting.  The envelopes and the scenarios stay those of section 4.

Runs go to the study's worker pool (:class:`vnav.study.pool.StudyPool`); each finished run is kept, so an
interrupted search resumes without making it again.
"""

from __future__ import annotations

import itertools
import warnings
from pathlib import Path

from .accounts import KEYS as ACCOUNT_KEYS
from .design import SCENARIOS, STIFF_GAINS, STRATEGIES, VARIANTS
from .pool import StudyPool

#: the ranges searched: the gains of the three controllers (eq 13, 26, 32), the weights of the tracking terms
#: (β of eq 5, 11), the path following of q̇_ca (k and v_r of eq 10); wider than ``vnav tune``'s in λ_vs (shorter
#: missions) and β_oa: how far the base goes towards the target while q̇_oa acts alone grows as β_oa, about
#: 0.03 m per unit in test 1 (docs/theory.md, "One gain set"), and the paper's account asks for a clear distance
SPACE = {
    "lambda_vs": (0.03, 0.5), "lambda_oa": (0.2, 1.5), "lambda_ca": (0.2, 2.0),
    "tau_vs": (0.5, 4.0), "tau_oa": (0.5, 4.0), "tau_ca": (0.5, 10.0),
    "beta_oa": (0.0, 6.0), "beta_ca": (0.0, 0.1), "k_coll": (0.1, 1.0), "v_r": (0.12, 0.35),
}
#: the claims a setting is judged on: every one the paper's three tests decide alone
JUDGED = ("convex_succeeds", "dynamical_succeeds", "convex_continuous", "dynamical_continuous", "xi0_closer",
          "xi0_stiff", "test2_manoeuvre", *ACCOUNT_KEYS, "acceleration_jumps")
#: the second stage draws around this many of the first stage's best settings, each gain spread by a log-normal
#: factor of this width
ANCHORS = 3
SPREAD = 0.35
#: the controls each test runs under (the study's variants of those names)
CONTROLS = ("continuous", "hold")


def holds(verdict: str) -> bool:
    """Whether a claim's verdict says it holds (a qualified ``holds; but ...`` counts)."""
    return verdict.startswith("holds")


def _run(scenario: str, strategy: str, control: str, params: dict) -> dict:
    """One run's metrics (a worker's job)."""
    warnings.simplefilter("ignore")
    from ..runner import MODELS, run
    from .metrics import run_metrics
    scene, trace = run(MODELS / "scenarios" / f"{scenario}.yaml", strategy, hold=VARIANTS[control]["hold"],
                       params=params)
    return run_metrics(scene, trace, strategy)


def points(samples: int, seed: int, space: dict | None = None) -> list[dict]:
    """The settings searched: the defaults, the stiff set, then the Latin hypercube (``samples`` in all)."""
    from .tune import settings
    space = dict(SPACE if space is None else space)
    drawn = settings(space, max(samples - 1, 1), seed)
    stiff = {**drawn[0], **STIFF_GAINS}
    return ([drawn[0], stiff] + drawn[1:])[:samples]


def calls(setting: dict, scenarios=SCENARIOS, controls=CONTROLS) -> list[tuple]:
    """The runs of one setting: every test, strategy and control."""
    return [(s, st, c, setting) for s in scenarios for st in STRATEGIES for c in controls]


def judge(results: dict, scenarios=SCENARIOS) -> tuple[dict, dict]:
    """``({claim key: verdict}, {claim key: headline})`` of :data:`JUDGED` from one setting's runs
    (``results``: metrics by the study's tag ``test_strategy_control``)."""
    from .claims import claims
    rows = [c for c in claims(results, list(scenarios), stiff=list(results.values())) if c.key in JUDGED]
    return {c.key: c.verdict for c in rows}, {c.key: c.headline for c in rows}


def check_arguments(samples: int, refine: int, space: dict | None, scenarios=SCENARIOS) -> dict:
    """The space to search (:data:`SPACE` when None), or a ValueError naming the argument that cannot be."""
    if samples < 1:
        raise ValueError(f"--samples: at least 1 setting (the defaults), got {samples}")
    if refine < 0:
        raise ValueError(f"--refine: a number of settings >= 0, got {refine}")
    unknown = [name for name in scenarios if name not in SCENARIOS]
    if unknown:
        raise ValueError(f"scenarios: the paper's tests are {', '.join(SCENARIOS)}, got {', '.join(unknown)}")
    space = dict(SPACE if space is None else space)
    _check_space(space)
    return space


def _check_space(space: dict) -> None:
    """A ValueError, before any run, for a name that is not a gain or a range a gain cannot take."""
    import difflib
    from ..system import DEFAULT_GAINS, gain_problem
    for name, (low, high) in space.items():
        if name not in DEFAULT_GAINS:
            near = difflib.get_close_matches(name, DEFAULT_GAINS, n=1)
            raise ValueError(f"--space {name}: not a gain of the models" + (f" (did you mean {near[0]}?)" if near
                                                                            else f"; the gains: {', '.join(DEFAULT_GAINS)}"))
        problem = gain_problem(name, low)   # the low end is the smallest value drawn
        if problem:
            raise ValueError(f"--space {name}={low:g}:{high:g}: {problem} at the low end")


def around(anchors: list[dict], count: int, seed: int, space: dict, spread: float = SPREAD) -> list[dict]:
    """``count`` settings near ``anchors`` (in turn): each gain of an anchor that ``space`` spans times
    e^(spread·N(0, 1)), kept within it, and redrawn until τ > λ for every controller (eq 26)."""
    import numpy as np
    from ..system import DEFAULT_GAINS
    from .tune import _respects_rates
    rng = np.random.default_rng(seed)
    drawn = []
    for k in range(count):
        anchor = anchors[k % len(anchors)]
        for _ in range(50):
            # a gain outside the space (the stiff set's, under a --space of other gains) keeps its value
            point = {n: float(np.clip(v * np.exp(spread * rng.standard_normal()), *space[n])) if n in space else v
                     for n, v in anchor.items()}
            if _respects_rates(point, DEFAULT_GAINS):
                drawn.append(point)
                break
    return drawn


def _judge_all(pool: StudyPool, chosen: list[dict], scenarios, controls, headlines: dict) -> list[dict]:
    """Each setting of ``chosen`` judged on its runs (queued at once: the workers never wait for the judging)."""
    for setting in chosen:
        pool.submit(_run, calls(setting, scenarios, controls))
    judged = []
    for setting in chosen:
        todo = calls(setting, scenarios, controls)
        got = list(pool.results(_run, todo, errors=True))
        failed = [(c, r) for c, r in zip(todo, got) if isinstance(r, Exception)]
        if failed:
            (s, st, c, _), exc = failed[0]
            judged.append({"setting": setting, "error": f"{s}/{st}/{c}: {type(exc).__name__}: {exc}"})
            continue
        results = {f"{s}_{st}_{c}": m for (s, st, c, _), m in zip(todo, got)}
        verdicts, named = judge(results, scenarios)
        headlines.update(named)
        judged.append({"setting": setting, "verdicts": verdicts,
                       "statuses": {tag: m["status"] for tag, m in results.items()}})
    return judged


def _rank(entry: dict) -> tuple:
    """Better first: more claims held, then both strategies arriving everywhere."""
    verdicts = entry.get("verdicts", {})
    held = sum(holds(v) for v in verdicts.values())
    arrive = sum(holds(verdicts.get(f"{st}_succeeds", "")) for st in STRATEGIES)
    return -held, -arrive


def search(samples: int, out: Path, *, refine: int = 0, seed: int = 0, space: dict | None = None,
           scenarios=SCENARIOS, controls=CONTROLS, jobs: int | None = None, resume: bool = False,
           progress: bool = True) -> dict:
    """Judge ``samples`` settings (:func:`points`), then ``refine`` more :func:`around` the :data:`ANCHORS` best
    of those; their runs kept in ``out/runs``.  Returns the search: its space, seed and every setting with its
    stage (``space`` or ``around``) and verdicts (a setting one of whose runs raised has an ``error`` instead)."""
    space = check_arguments(samples, refine, space, scenarios)
    chosen = points(samples, seed, space)
    headlines: dict = {}
    with StudyPool(jobs, store=Path(out) / "runs", resume=resume, progress=progress) as pool:
        if pool.bar is not None:
            pool.bar.set_description("gain sets")
        judged = [{"stage": "space", **e} for e in _judge_all(pool, chosen, scenarios, controls, headlines)]
        anchors = [e["setting"] for e in sorted(judged, key=_rank)[:ANCHORS]]
        near = around(anchors, refine, seed, space) if refine else []
        judged += [{"stage": "around", **e} for e in _judge_all(pool, near, scenarios, controls, headlines)]
        reused, made = pool.reused, pool.submitted
    return {"samples": len(chosen), "refine": len(near), "anchors": anchors if refine else [], "seed": seed,
            "space": space, "scenarios": list(scenarios), "controls": list(controls), "runs": reused + made,
            "runs_reused": reused, "headlines": headlines, "settings": judged}


def summary(result: dict) -> dict:
    """What the search says: per claim the settings where it holds, per pair of claims the settings where both
    hold, the most claims any setting gives together and those settings (indices into the judged settings,
    ``places`` giving each one's index in the search)."""
    places = [i for i, s in enumerate(result["settings"]) if "verdicts" in s]
    judged = [result["settings"][i] for i in places]
    keys = [k for k in JUDGED if any(k in s["verdicts"] for s in judged)]
    held = [{k for k, v in s["verdicts"].items() if holds(v)} for s in judged]
    per = {k: sum(k in h for h in held) for k in keys}
    pairs = {(a, b): sum(a in h and b in h for h in held) for a, b in itertools.product(keys, keys)}
    most = max((len(h) for h in held), default=0)
    return {"judged": len(judged), "errors": len(result["settings"]) - len(judged), "claims": keys, "per": per,
            "pairs": pairs, "most": most, "best": [i for i, h in enumerate(held) if len(h) == most],
            "all_hold": [i for i, h in enumerate(held) if set(keys) <= h], "never": [k for k in keys if not per[k]],
            "held": held, "judged_settings": judged, "places": places}
