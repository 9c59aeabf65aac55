"""results.md's section on the studies beyond the paper's three rooms: random rooms, tuning, one gain set.

Each of those takes from minutes to half an hour, so ``vnav reproduce`` does not rerun them: their commands,
given ``--docs docs``, leave their result beside their report (``rooms.json``, ``tune.json``,
``gainset_summary.json``), and this section reads the headline numbers from there.  Without those files (a
study written to ``--out`` alone) the section only names the commands.
"""

from __future__ import annotations

import json
from pathlib import Path

#: the result each study leaves in the docs folder beside its report
FILES = {"rooms": "rooms.json", "tune": "tune.json", "gainset": "gainset_summary.json",
         "outside": "rooms_outside/rooms.json", "tuned": "rooms_tuned/rooms.json"}
#: the rooms studies the section shows: (result, title, report, what the rooms are)
ROOM_STUDIES = (("rooms", "Random rooms", "rooms.md",
                  "rooms with obstacles more than 2 d+ apart and the start outside every ξ+ of the floor, the "
                  "landmark in view and hidden by nothing, but the start allowed inside the image's envelopes (a "
                  "tall silhouette nearer than D+ to the features, or D-, as in the paper's test 3)"),
                ("outside", "Rooms that start outside every envelope", "rooms_outside/rooms.md",
                 "rooms whose start is outside every envelope, of the image as well (no tall silhouette within D+), "
                 "as it is of the floor"),
                ("tuned", "The same rooms with gains tuned under the hold", "rooms_tuned/rooms.md",
                 "rooms outside every envelope, with the τ_ca and β_ca that `vnav tune` chose under the 100 ms hold "
                 "in other rooms ([rooms_tuned/tuning.md](rooms_tuned/tuning.md))"))


def _read(folder: Path, name: str):
    path = Path(folder) / FILES[name]
    return json.loads(path.read_text()) if path.is_file() else None


def _percent(rate: float, interval) -> str:
    return f"{100 * rate:.1f} % ({100 * interval[0]:.1f}–{100 * interval[1]:.1f} %)"


def least_rate(study: dict) -> str:
    """The sentence that names the lowest success rate of a rooms study, its strategy and control."""
    from .roomreport import _each   # the report's own walk over its controls and strategies
    rows = [(s["rate"], strategy, control, s) for control, strategy, s in _each(study) if s["runs"]]
    if not rows:
        return "No run of the study has a result yet."
    rate, strategy, control, s = min(rows, key=lambda row: row[0])
    how = "continuous control" if control == "continuous" else f"the {control} hold"
    return f"The least success rate of the table: {_percent(rate, s['interval'])}, {strategy} under {how}."


def section(folder: Path) -> list[str]:
    """The section's lines, with the numbers of the studies whose results ``folder`` holds."""
    lines = ["## Beyond the paper's three rooms", ""]
    tune, gainset = (_read(folder, name) for name in ("tune", "gainset"))
    for name, title, link, what in ROOM_STUDIES:
        rooms = _read(folder, name)
        if rooms:
            from .roomreport import gains_text, success_table
            lines += [f"**{title}** (`{rooms['command']}`; [{link}]({link}): pairs, every failure classified, "
                      f"figures): {rooms['count']} {what}, both strategies with {gains_text(rooms)}.", "",
                      *success_table(rooms), "", least_rate(rooms), ""]
        elif name == "rooms":
            lines += ["**Random rooms**: `vnav study --rooms N --docs docs` (rooms.md).", ""]
    if tune:
        lines += [f"**Tuning** (`{tune['command']}`; [tuning.md](tuning.md)): {tune['samples']} settings searched "
                  f"on {tune['rooms']} training rooms, the best and the defaults then run in {tune['test_rooms']} "
                  "rooms the search never saw.", "",
                  "| gains | runs | arrived | success (95 % interval) |", "|---|---:|---:|---:|"]
        names = ["chosen", "defaults"] if len(tune["test"]) == 2 else ["defaults"]
        for name, measured in zip(names, tune["test"]):
            lines.append(f"| {name} | {measured['runs']} | {measured['arrived']} | "
                         f"{_percent(measured['rate'], measured['interval'])} |")
        lines.append("")
    else:
        lines += ["**Tuning**: `vnav tune --docs docs` (tuning.md).", ""]
    if gainset:
        lines += [f"**One gain set for section 4** (`{gainset['command']}`; [gainset.md](gainset.md), and "
                  f"docs/theory.md for why): {gainset['judged']} settings, each judged on the {gainset['claims']} "
                  f"claims the three tests decide. "
                  + (f"All hold together in {gainset['all_hold']} of them." if gainset["all_hold"] else
                     f"No setting gives all of them; the most any gives is {gainset['most']}, and "
                     f"{len(gainset['never'])} hold in none ({', '.join(f'`{k}`' for k in gainset['never'])}).")
                  + " Each claim of the table at the top names the gain set it was measured with.", ""]
    else:
        lines += ["**One gain set for section 4**: `vnav gainset --docs docs` (gainset.md).", ""]
    return lines
