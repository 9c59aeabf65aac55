"""docs/tutorial.md: every command runs as written, and what the page quotes is what they give (the tank's
switching instants also against their closed form)."""

import csv
import json
import re
import shlex

import pytest

from conftest import ROOT
from test_search_script import script

TEXT = (ROOT / "docs" / "tutorial.md").read_text()


def blocks(kind: str) -> list[str]:
    return re.findall(rf"```{kind}\n(.*?)```", TEXT, flags=re.S)


def quoted_after(marker: str) -> str:
    """The first plain block (no language) after ``marker``, a command or a phrase of the page: the output
    the page quotes for it."""
    at = TEXT.index(marker)
    fenced = re.finditer(r"```(\w*)\n(.*?)```", TEXT, flags=re.S)   # opening and closing fences in pairs
    return next(m.group(2) for m in fenced if m.end() > at and m.start() > at - 1 and m.group(1) == "")


def commands(prefix: str) -> list[list[str]]:
    return [shlex.split(line) for block in blocks("bash") for line in block.splitlines()
            if line.startswith(prefix + " ")]


def run_cli(argv, capsys):
    """A `hybrid` or `vnav` command line, in process: (exit code, stdout, stderr)."""
    from hybrid.cli import main as hybrid_main
    from vnav.cli import main as vnav_main
    code = {"hybrid": hybrid_main, "vnav": vnav_main}[argv[0]](argv[1:])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture
def scratch(tmp_path, monkeypatch):
    """An empty folder with the repository's scripts/ beside, as in a checkout (models and scenarios are named:
    they come with the packages)."""
    for name in ("scripts",):
        (tmp_path / name).symlink_to(ROOT / name)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tank.yaml").write_text(blocks("yaml")[0])
    (tmp_path / "my_room.yaml").write_text(blocks("yaml")[1])
    return tmp_path


def tank_instants(h0, q_in, k_out, high, low, t_end):
    """The tank's events by hand: fill at q_in - k_out up to high, drain at k_out down to low."""
    t, events, mode = (high - h0) / (q_in - k_out), [], "filling"
    while t <= t_end:
        events.append(("pump_off" if mode == "filling" else "pump_on", t))
        mode = "draining" if mode == "filling" else "filling"
        t += (high - low) / (k_out if mode == "draining" else q_in - k_out)
    return events


def test_part_1_commands_print_what_the_page_quotes_and_the_closed_form_instants(scratch, capsys):
    check, simulate, with_set, sweep, graph = commands("hybrid")
    code, out_check, _ = run_cli(check, capsys)
    assert code == 0
    code, out_sim, _ = run_cli(simulate, capsys)
    assert code == 0
    assert out_check + out_sim == quoted_after("hybrid check tank.yaml")
    run = json.loads((scratch / "tank.json").read_text())
    exact = tank_instants(1.5, 1.0, 0.5, 2.0, 1.0, 10.0)
    assert [(e["name"], e["t"]) for e in run["events"]] == [(n, pytest.approx(t, abs=1e-9)) for n, t in exact]
    assert (scratch / "tank.png").read_bytes()[:4] == b"\x89PNG"
    # --set k_out=0.25: the page's 0.667 and 4.667
    code, out, _ = run_cli(with_set, capsys)
    first, second = tank_instants(1.5, 1.0, 0.25, 2.0, 1.0, 10.0)[:2]
    assert f"t={first[1]:.12g}  pump_off" in out and f"t={second[1]:.12g}  pump_on" in out
    assert f"{first[1]:.3f}" == "0.667" and f"{second[1]:.3f}" == "4.667" and "4.667" in TEXT
    # the sweep: the page's table, and each run's events as many as the closed form gives
    code, out, _ = run_cli(sweep, capsys)
    assert code == 0 and out == quoted_after("The second line is a sweep")
    with open(scratch / "sweep.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [(float(r["k_out"]), float(r["high"])) for r in rows] == [(0.25, 2), (0.25, 3), (0.5, 2), (0.5, 3)]
    for r in rows:
        exact = tank_instants(1.5, 1.0, float(r["k_out"]), float(r["high"]), 1.0, 9.5)
        assert int(r["events"]) == len(exact) and float(r["final_h"]) > 0
    code, _, _ = run_cli(graph, capsys)
    assert code == 0 and (scratch / "tank.mmd").read_text().strip() == blocks("mermaid")[0].strip()


def test_part_1_python_gives_the_values_in_its_comments(scratch):
    ns = {}
    exec(blocks("python")[0], ns)                     # noqa: S102 - our own page
    trace = ns["trace"]
    assert [(e.name, round(e.t, 12)) for e in trace.events[:2]] == [("pump_off", 1.0), ("pump_on", 3.0)]
    assert abs(trace.events[0].t - 1.0) < 1e-14
    assert trace.at(2.0)[0] == pytest.approx(1.5, abs=1e-12) and trace.final_discrete["starts"] == 2
    assert "[('pump_off', 1.0), ('pump_on', 3.0)]" in blocks("python")[0] and "array([1.5])" in blocks("python")[0]


def test_part_1_mistakes_are_reported_as_the_page_quotes(scratch, capsys):
    text = blocks("yaml")[0].replace('    guard: "h - high"', '    gaurd: "h - high"', 1).replace(
        '"q_in - k_out"', '"q_inn - k_out"')
    (scratch / "tank.yaml").write_text(text)
    code, _, err = run_cli(["hybrid", "check", "tank.yaml"], capsys)
    assert code == 1 and err == quoted_after("answers (exit 1)")


def test_part_2_commands_run_and_the_room_gives_what_the_page_says(scratch, capsys):
    run1, compare = commands("vnav")[:2]
    code, out, _ = run_cli(run1, capsys)
    m = json.loads((scratch / "m.json").read_text())
    assert code == 0 and m["success"] and (scratch / "figs" / "test1_dynamical.png").exists()
    names = [s["name"] for s in m["switches"]]
    assert names[0] == "occ" and m["switches"][0]["t"] == 0.0 and "coll_vs" in names and "coll_end" in names
    # the room as written: the two warnings of the page
    code, out, err = run_cli(compare[:3] + ["--t-end", "0.5"], capsys)
    assert code == 4 and err == quoted_after("the run still goes ahead")
    # O3 moved as the page says: no warning, both arrive at the quoted times
    moved = blocks("yaml")[1].replace("{name: O3, x: 4.4, y: 0.9,", "{name: O3, x: 4.2, y: 1.6,")
    assert moved != blocks("yaml")[1]
    (scratch / "my_room.yaml").write_text(moved)
    code, out, err = run_cli(compare + ["--json", "c.json"], capsys)
    assert code == 0 and "warning" not in err and (scratch / "figs" / "my_room_compare.png").exists()
    convex, dynamical = json.loads((scratch / "c.json").read_text())
    said = re.search(r"convex combination at ([\d.]+) s and dynamical sequencing at ([\d.]+) s", TEXT)
    assert convex["status"] == dynamical["status"] == "arrived"
    assert (f"{convex['t_final_s']:.1f}", f"{dynamical['t_final_s']:.1f}") == said.groups()
    # the avoidances' ends the page quotes for --time-window
    ends = re.search(r"`coll_end`\s+at ([\d.]+) s, `leave` at ([\d.]+) s", TEXT)
    coll_end = [s["t"] for s in dynamical["switches"] if s["name"] == "coll_end"][-1]
    leave = [s["t"] for s in convex["switches"] if s["name"] == "leave"][-1]
    assert (f"{coll_end:.1f}", f"{leave:.1f}") == ends.groups()


def test_part_2_sweep_python_and_tolerance_check_run_as_written(scratch, capsys):
    (scratch / "my_room.yaml").write_text(
        blocks("yaml")[1].replace("{name: O3, x: 4.4, y: 0.9,", "{name: O3, x: 4.2, y: 1.6,"))
    (sweep,) = commands("vnav")[2:]
    code, _, _ = run_cli(sweep + ["--quiet"], capsys)
    rows = list(csv.DictReader((scratch / "tau.csv").open()))
    assert code == 0 and sorted((r["strategy"], float(r["tau_ca"])) for r in rows) == [
        (st, tau) for st in ("convex", "dynamical") for tau in (2.0, 3.0, 6.0)]
    assert all(r["status"] == "arrived" for r in rows)
    ns = {}
    exec(blocks("python")[1], ns)                     # noqa: S102 - our own page
    switches = [(s["t"], s["to"]) for s in ns["m"]["switches"]]
    assert switches and ns["trace"].params["tau_ca"] == 6.0 and (scratch / "my_room.png").exists()
    # the tolerance check of the last paragraph, on the room
    command = re.search(r"`python\s+scripts/(\w+)\.py([^`]*)`", TEXT)
    assert command.group(1) == "tolerance_check"
    assert script(command.group(1)).main(command.group(2).split() + ["--quiet"]) == 0
    assert "my_room" in capsys.readouterr().out
