"""The report of a rooms study (:mod:`vnav.study.roomstudy`): Markdown tables and figures, every number read from the
study's summary, none typed."""

from __future__ import annotations

import math
from pathlib import Path

from .roomstudy import FAILURES, PLACED, STATUS_FACTS, STRATEGIES, SUMMARISED, VIEW_CLASSES


def _rate(s: dict) -> str:
    low, high = s["interval"]
    if not s["runs"]:
        return "- | -"
    return f"{100 * s['rate']:.1f} % | {100 * low:.1f}–{100 * high:.1f} %"


def _count(outcomes: dict, prefix: str) -> int:
    return sum(n for name, n in outcomes.items() if name.startswith(prefix))


def _number(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    return f"{value:.3g}"


def _each(study: dict):
    """``(control, strategy, that strategy's summary)`` in the report's order."""
    for control, summary in study["controls"].items():
        for strategy in STRATEGIES:
            yield control, strategy, summary["strategies"][strategy]


def success_table(study: dict) -> list[str]:
    lines = ["| control | strategy | rooms | arrived | rate | 95 % interval | collisions | Remark-1 stops | "
             "timeouts | other |", "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for control, strategy, s in _each(study):
        o = s["outcomes"]
        named = _count(o, "collision") + _count(o, "Remark-1") + _count(o, "timeout")
        lines.append(f"| {control} | {strategy} | {s['runs']} | {s['arrived']} | {_rate(s)} | "
                     f"{_count(o, 'collision')} | {_count(o, 'Remark-1')} | {_count(o, 'timeout')} | "
                     f"{s['runs'] - s['arrived'] - named} |")
    return lines


def paired_table(study: dict) -> list[str]:
    lines = ["| control | rooms | both arrive | only convex | only dynamical | neither | McNemar p |",
             "|---|---:|---:|---:|---:|---:|---:|"]
    for control, summary in study["controls"].items():
        p = summary["paired"]
        lines.append(f"| {control} | {p['rooms']} | {p['both']} | {p['only_convex']} | {p['only_dynamical']} | "
                     f"{p['neither']} | {p['mcnemar_p']:.3g} |")
    return lines


def outcome_table(study: dict) -> list[str]:
    lines = ["| control | strategy | outcome | runs |", "|---|---|---|---:|"]
    for control, strategy, s in _each(study):
        lines += [f"| {control} | {strategy} | {outcome} | {n} |" for outcome, n in s["outcomes"].items()]
    return lines


def stop_table(study: dict) -> list[str]:
    """The Remark-1 stops by what the features came within ``lost_px`` of and the controller in force."""
    lines = ["| control | strategy | the features met | controller in force | stops |", "|---|---|---|---|---:|"]
    for control, strategy, s in _each(study):
        for key, n in s.get("stops", {}).items():
            danger, controller = key.split(", in ")
            lines.append(f"| {control} | {strategy} | {danger} | {controller} | {n} |")
    return lines


def status_table(study: dict) -> list[str]:
    lines = ["| control | strategy | status | runs | ended at (s) | top speed (m/s) | nearest obstacle (m) | "
             "time in ca (s) | time in oa (s) |", "|---|---|---|---:|---:|---:|---:|---:|---:|"]
    for control, strategy, s in _each(study):
        for status, g in s["by_status"].items():
            facts = " | ".join(_number(g[key]) for key in STATUS_FACTS)
            lines.append(f"| {control} | {strategy} | {status} | {g['runs']} | {facts} |")
    return lines


def difficulty_table(study: dict) -> list[str]:
    lines = ["| control | strategy | runs that used occlusion avoidance | used collision avoidance | turned the base "
             "round (heading range > 180°) |", "|---|---|---:|---:|---:|"]
    for control, strategy, s in _each(study):
        lines.append(f"| {control} | {strategy} | {100 * s['needed_oa']:.0f} % | {100 * s['needed_ca']:.0f} % | "
                     f"{100 * s['turned_round']:.0f} % |")
    return lines


def metrics_table(study: dict) -> list[str]:
    controls = list(study["controls"])
    head = " | ".join(f"{c} {s}" for c in controls for s in STRATEGIES)
    lines = [f"| metric (median, 10th–90th percentile) | {head} |", "|---|" + "---|" * (2 * len(controls))]
    for key, label in SUMMARISED.items():
        cells = []
        for control in controls:
            for strategy in STRATEGIES:
                m = study["controls"][control]["strategies"][strategy]["metrics"][key]
                cells.append("-" if m is None else f"{_number(m['median'])} ({_number(m['p10'])}–{_number(m['p90'])})")
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return lines


def _group_row(g: dict) -> str:
    """A group of :func:`vnav.study.roomstudy._success_by` as the cells rooms, arrived, rate, interval, others."""
    low, high = g["interval"]
    others = ", ".join(f"{status} {n}" for status, n in g["statuses"].items() if status != "arrived")
    return (f"{g['runs']} | {g['arrived']} | {100 * g['arrived'] / g['runs']:.1f} % | "
            f"{100 * low:.1f}–{100 * high:.1f} % | {others or '-'} |")


def start_table(study: dict) -> list[str]:
    """Success by where the start lies among the image's envelopes (``by_start``), and how the others ended."""
    lines = ["| control | strategy | the start | rooms | arrived | rate | 95 % interval | the others |",
             "|---|---|---|---:|---:|---:|---:|---|"]
    for control, summary in study["controls"].items():
        for strategy in STRATEGIES:
            for band, g in summary["strategies"][strategy].get("by_start", {}).items():
                lines.append(f"| {control} | {strategy} | {band} | " + _group_row(g))
    return lines


def knob_table(study: dict) -> list[str]:
    """Success against each knob drawn once per room (``by_knob``: :data:`vnav.study.roomstudy.PLACED`)."""
    lines = ["| control | strategy | knob | band | rooms | arrived | rate | 95 % interval | the others |",
             "|---|---|---|---|---:|---:|---:|---:|---|"]
    for control, summary in study["controls"].items():
        for strategy in STRATEGIES:
            for name, what, _ in PLACED:
                for band, g in summary["strategies"][strategy].get("by_knob", {}).get(name, {}).items():
                    lines.append(f"| {control} | {strategy} | {what} | {band} | " + _group_row(g))
    return lines


def figure_clutter(study: dict, path) -> Path:
    """Success rate (with its 95 % interval) against the number of tall obstacles, per strategy and control."""
    import matplotlib.pyplot as plt
    from .plots import _finish
    fig, ax = plt.subplots(figsize=(6.5, 4))
    for control, summary in study["controls"].items():
        for k, strategy in enumerate(STRATEGIES):
            groups = summary["strategies"][strategy]["by_tall_obstacles"]
            xs = [int(t) + (k - 0.5) * 0.1 + (0.03 if control != "continuous" else 0) for t in groups]
            rates = [g["arrived"] / g["runs"] if g["runs"] else math.nan for g in groups.values()]
            low = [r - g["interval"][0] for r, g in zip(rates, groups.values())]
            high = [g["interval"][1] - r for r, g in zip(rates, groups.values())]
            ax.errorbar(xs, rates, yerr=[low, high], marker="o" if strategy == "convex" else "s", capsize=3,
                        ls="-" if control == "continuous" else "--", label=f"{strategy}, {control}")
    counts = sorted({int(t) for summary in study["controls"].values() for s in summary["strategies"].values()
                     for t in s["by_tall_obstacles"]})
    ax.set_xticks(counts)
    ax.set_xlabel("tall obstacles in the room (they can hide the landmark)")
    ax.set_ylabel("share of rooms reached")
    ax.set_ylim(0, 1.05)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    return _finish(fig, path)


#: the failures a report draws (at most one room each), in this order: which outcome, of which strategy
SHOWN_FAILURES = (("collision", "dynamical"), ("collision", "convex"), ("occlusion_unavoidable", "convex"),
                  ("occlusion_unavoidable", "dynamical"), ("timeout", "convex"), ("timeout", "dynamical"))


def representative_failures(rows: list[dict], limit: int = 3) -> list[tuple[str, str, str]]:
    """Up to ``limit`` rooms to draw, ``(room, strategy, status)``: the first room (in the rooms' order) of
    each kind of failure of :data:`SHOWN_FAILURES`, each room once."""
    chosen, rooms = [], set()
    for status, strategy in SHOWN_FAILURES:
        for row in sorted(rows, key=lambda r: r["scenario"]):
            if row["strategy"] == strategy and row["status"] == status and row["scenario"] not in rooms:
                chosen.append((row["scenario"], strategy, status))
                rooms.add(row["scenario"])
                break
        if len(chosen) == limit:
            break
    return chosen


def failure_figures(rows: list[dict], rooms_folder, folder, hold=None) -> dict:
    """Both strategies in each of :func:`representative_failures`' rooms, a comparison figure each (the runs
    made again here, as the study made them); ``{caption: path relative to folder}``."""
    from .plots import figure_compare
    from ..runner import run
    from ..scenario import load_scenario
    figures = {}
    for room, strategy, status in representative_failures(rows):
        scene = load_scenario(Path(rooms_folder) / f"{room}.yaml")
        traces = {name: run(scene, name, hold=hold)[1] for name in STRATEGIES}
        name = f"figures/{room}_compare.png"
        figure_compare(scene, traces, Path(folder) / name)
        figures[f"{room}: {strategy} ends in {status}; both strategies in the same room"] = name
    return figures


def view_figure(study: dict, rooms_folder, folder) -> dict:
    """The first room of each verdict of the views (:mod:`vnav.study.visibility`) among the Remark-1 stops no
    strategy got past, drawn in one figure; ``{caption: path relative to folder}`` (empty without such rooms)."""
    from .plots import figure_views
    from .visibility import KEPT, LOST, UNDECIDED, goal_centre, kept_path, view_grids
    from ..scenario import load_scenario
    views = study.get("views") or {}
    cases = []
    for wanted in (KEPT, LOST, UNDECIDED):
        room = next((name for name in sorted(views) if views[name] == wanted), None)
        if room is not None:
            scene = load_scenario(Path(rooms_folder) / f"{room}.yaml")
            grids = view_grids(scene)
            cases.append((f"{room}: {wanted}", scene, grids, kept_path(grids, scene.start[:2], goal_centre(scene))))
    if not cases:
        return {}
    name = "figures/rooms_views.png"
    figure_views(cases, Path(folder) / name)
    return {"Where the landmark can be kept in view, in rooms where both strategies failed and one stopped on "
            "Remark 1": name}


def view_table(study: dict) -> list[str]:
    """How many rooms each verdict of the views has."""
    views = study.get("views") or {}
    counts = {verdict: sum(1 for v in views.values() if v == verdict) for verdict in VIEW_CLASSES}
    return ["| the room's verdict | rooms |", "|---|---:|",
            *(f"| {VIEW_CLASSES[verdict]} | {n} |" for verdict, n in counts.items())]


def hold_table(study: dict) -> list[str]:
    """The rooms each strategy gets through under continuous control, the 100 ms hold, both or neither; empty
    for a study that ran one control."""
    pairs = study.get("hold_pairs")
    if not pairs:
        return []
    lines = ["| strategy | rooms | both arrive | only continuous | only held | neither | how the held runs of "
             "\"only continuous\" ended |", "|---|---:|---:|---:|---:|---:|---|"]
    for strategy, p in pairs.items():
        ended = ", ".join(f"{FAILURES.get(status, status)} {n}" for status, n in p["lost"].items()) or "-"
        lines.append(f"| {strategy} | {p['rooms']} | {p['both']} | {p['only_continuous']} | {p['only_held']} | "
                     f"{p['neither']} | {ended} |")
    return lines


def gains_text(study: dict) -> str:
    """The gains of a study's runs in words: the models', but those ``vnav study --set`` gave."""
    params = study.get("params") or {}
    if not params:
        return "the models' gains"
    return "the models' gains but " + ", ".join(f"{name} = {value:g}" for name, value in params.items())


def report(study: dict, command: str, figures: dict) -> str:
    """The study as Markdown; ``figures`` maps a caption to a figure's path relative to the report."""
    knobs = ", ".join(f"`{k}={v}`" for k, v in study["knobs"].items())
    lines = ["# Random rooms", "",
             f"Made by `{command}`: {study['count']} rooms drawn with seed {study['seed']} "
             f"(`vnav rooms`; knobs {knobs}), each run with both strategies and {gains_text(study)}.", "",
             "## Success", "", *success_table(study), "",
             "The interval is Wilson's score interval. A run succeeds when it arrives (every feature within "
             "`goal_px` of its goal) with no collision and the landmark never hidden.", "",
             "## The same rooms, both strategies", "", *paired_table(study), "",
             "McNemar's exact test on the rooms only one strategy reaches: a small p says the strategies differ "
             "in which rooms they get through, not by chance.", "",
             "## Every failure", "", *outcome_table(study), "",
             "A Remark-1 stop (`occlusion_unavoidable`) in a room the other strategy reached is avoidable: "
             "the stop is the controller's, not the room's. Where neither strategy gets through, the room "
             "decides (`vnav.study.visibility`): on a grid of 5 cm cells and eight headings of the base, a "
             "motion that drives along its heading and turns on the spot, staying out of every ξ- with every "
             "feature in the image and farther than `lost_px` from every silhouette, either reaches the goal "
             "(a path keeps the landmark in view: the stop is the controller's), or the start and the goal "
             "are not joined even through the cells in view from some heading (no path does: the occlusion "
             "is the room's), or neither (not decided). The rooms so judged, over both controls:", "",
             *view_table(study), "",
             "What each Remark-1 stop met — a tall obstacle's silhouette or the image side — and the controller "
             "in force then (`blend`: convex combination with both weights between 0 and 1):", "",
             *stop_table(study), "",
             "The runs of each outcome, by their medians:", "", *status_table(study), "",
             *(["## What the hold changes", "",
                "Each strategy in the same rooms under continuous control and the 100 ms hold. Why a held run "
                "can stop on Remark 1 where continuous control arrives: docs/theory.md, \"Under the hold, "
                "image-side stops\"; `python scripts/held_stops.py OUT` prints the hold's last sample before "
                "each held Remark-1 stop of a study, and how the room ends under shorter holds.", "",
                *hold_table(study), ""] if study.get("hold_pairs") else []),
             "## Where the start is", "",
             "The rooms by the nearest tall obstacle's silhouette in the first image, against the image's "
             "envelopes (D-, D0, D+ of eq 18): within D- occlusion avoidance has its full weight from the first "
             "instant, as in the paper's test 3; `vnav study --clear 150` draws only rooms outside every Ξ+.",
             "", *start_table(study), "",
             "## Against the knobs", "",
             "The rooms by the knobs drawn once for each (`vnav rooms`: `--distance`, `--bearing`, `--pan`), each "
             "range cut in three equal bands; the number of tall obstacles is the figure's.", "",
             *knob_table(study), "",
             "## How hard the rooms are", "", *difficulty_table(study), "",
             "## Metrics", "", *metrics_table(study), "",
             "Time to goal and path length over the runs that arrived, the others over every run.", ""]
    for caption, path in figures.items():
        lines += [f"![{caption}]({path})", "", f"*{caption}*", ""]
    return "\n".join(lines)
