"""The report of a gain-set search (:mod:`vnav.study.gainset`): Markdown and a map, every number read from the
search's result, none typed."""

from __future__ import annotations

from pathlib import Path

from .design import VARIANTS
from .gainset import ANCHORS, SPREAD, summary
from .markdown import wrapped

#: the map beside the report
FIGURE = "gainset_map.png"
#: how many of the settings that hold the most claims the report lists
SHOWN = 5


def _gains(setting: dict) -> str:
    return ", ".join(f"{name} = {value:.3g}" for name, value in setting.items())


def _count(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _control(name: str) -> str:
    return {"continuous": "continuous control", "hold": f"the {1000 * VARIANTS['hold']['hold']:g} ms hold"}[name]


def _name(i: int) -> str:
    return {0: "defaults", 1: "stiff set"}.get(i, f"setting {i}")


def report(result: dict, command: str, map_path: str | None = f"figures/{FIGURE}") -> str:
    """The search as Markdown: what was searched, where each claim holds, the most claims one setting gives,
    and the pairs of claims no setting gives together; ``map_path``: the map's path from the report (None:
    no map)."""
    s = summary(result)
    heads, settings = result["headlines"], s["judged_settings"]
    number = s["places"]   # each judged setting's place in the search
    n, k = s["judged"], len(s["claims"])
    lines = ["# One gain set for section 4", "",
             f"Made by `{command}`: {_count(result['samples'], 'setting')} (the models' defaults, the study's "
             f"stiff set and a Latin hypercube over the ranges below, each with τ > λ for every controller)"
             + (f", then {_count(result['refine'], 'setting')} around the {ANCHORS} best of those (each gain times "
                f"e^(σ·N(0, 1)), σ = {SPREAD:g}, within the ranges, τ > λ kept)" if result.get("refine") else "")
             + f"; the same gains for both strategies and every test, each running "
             f"{', '.join(result['scenarios'])} with both strategies under {' and '.join(map(_control, result['controls']))}: {_count(result['runs'], 'run')}"
             + (f" ({result['runs_reused']} of them read back from the runs an earlier search kept, with --resume)"
                if result.get("runs_reused") else "")
             + (f", {s['errors']} settings with a run that raised" if s["errors"] else "") + ".  Each setting is "
             f"judged on the {k} claims of section 4 these runs decide, by the study's own code "
             "(`vnav.study.claims`); the envelopes and the rooms are section 4's.", "",
             "| gain | searched from | to |", "|---|---:|---:|"]
    lines += [f"| {name} | {low:g} | {high:g} |" for name, (low, high) in result["space"].items()]
    lines += ["", "## Where each claim holds", "",
              f"| claim | key | holds in (of {n}) | defaults | stiff set |", "|---|---|---:|---|---|"]
    for key in s["claims"]:
        at = [x.get("verdicts", {}).get(key, "–") for x in result["settings"][:2]] + ["–"] * (2 - len(result["settings"][:2]))
        lines.append(f"| {heads.get(key, key)} | `{key}` | {s['per'][key]} | {' | '.join(at)} |")
    if map_path:
        lines += ["", f"![which claims hold in which setting, and in how many settings each pair holds together]"
                      f"({map_path})"]
    lines += ["", "## Together", ""]
    if s["all_hold"]:
        first = s["all_hold"][0]
        lines.append(f"All {k} claims hold together in {_count(len(s['all_hold']), 'setting')}; the first is {_name(number[first])}: "
                     f"{_gains(settings[first]['setting'])}.")
    else:
        lines.append(f"No setting gives all {k} claims together: the most any gives is {s['most']}, in "
                     f"{_count(len(s['best']), 'setting')}" + (f" (the first {SHOWN} below)." if len(s["best"]) > SHOWN else "."))
    lines += ["", "| setting | stage | claims held | does not hold | gains |", "|---|---|---:|---|---|"]
    for j in s["best"][:SHOWN]:
        missing = [key for key in s["claims"] if key not in s["held"][j]]
        lines.append(f"| {_name(number[j])} | {settings[j].get('stage', 'space')} | {len(s['held'][j])} | {', '.join(f'`{m}`' for m in missing) or '–'} | "
                     f"{_gains(settings[j]['setting'])} |")
    apart = [(a, b) for i, a in enumerate(s["claims"]) for b in s["claims"][i + 1:]
             if s["per"][a] and s["per"][b] and not s["pairs"][(a, b)]]
    lines += ["", "Pairs of claims that each hold somewhere but never in the same setting: "
              + ("; ".join(f"`{a}` ({s['per'][a]}) and `{b}` ({s['per'][b]})" for a, b in apart) or "none") + ".",
              "", "Claims that hold in no setting: " + (", ".join(f"`{key}`" for key in s["never"]) or "none") + "."]
    return "\n".join(wrapped(lines)) + "\n"


def headline(result: dict) -> dict:
    """The search's answer in a few numbers (``gainset_summary.json`` beside the report; results.md reads
    it): how many settings, claims, the most held together, the settings where all hold, those held nowhere."""
    s = summary(result)
    return {"command": result.get("command"), "judged": s["judged"], "claims": len(s["claims"]), "most": s["most"],
            "all_hold": len(s["all_hold"]), "never": s["never"]}


def figure(result: dict, path: Path) -> None:
    """Left: a row per setting (most claims first), a column per claim, filled where it holds; right: in how many
    settings each pair of claims holds together (the diagonal: each claim alone)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hybrid.plotting import tight
    import numpy as np
    s = summary(result)
    keys = s["claims"]
    order = sorted(range(len(s["held"])), key=lambda j: (-len(s["held"][j]), j))
    grid = np.array([[key in s["held"][j] for key in keys] for j in order], dtype=float).reshape(-1, len(keys))
    pairs = np.array([[s["pairs"][(a, b)] for b in keys] for a in keys], dtype=float)
    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 6.5), gridspec_kw={"width_ratios": [1, 1.25]})
    left.imshow(grid, aspect="auto", cmap="Greens", vmin=0, vmax=1.4, interpolation="nearest")
    left.set_xticks(range(len(keys)), keys, rotation=60, ha="right", fontsize=8)
    left.set_ylabel(f"setting ({s['judged']}, most claims held at the top)")
    left.set_yticks([])
    left.set_title("where each claim holds (filled)", fontsize=10)
    shown = right.imshow(pairs, cmap="viridis", vmin=0, vmax=max(s["judged"], 1))
    right.set_xticks(range(len(keys)), keys, rotation=60, ha="right", fontsize=8)
    right.set_yticks(range(len(keys)), keys, fontsize=8)
    for (a, b), value in np.ndenumerate(pairs):
        right.text(b, a, f"{value:g}", ha="center", va="center", fontsize=6,
                   color="white" if value < 0.6 * max(s["judged"], 1) else "black")
    right.set_title("settings where both claims hold", fontsize=10)
    fig.colorbar(shown, ax=right, shrink=0.7)
    fig.suptitle("One gain set for section 4: the claims over the settings searched")
    tight(fig)
    fig.savefig(path, dpi=110)
    plt.close(fig)
