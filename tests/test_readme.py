"""The README's Python examples run as written and say what the code gives."""

import math
import re

import pytest

from conftest import ROOT
from test_examples import bounce_times


def python_blocks():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


@pytest.fixture
def in_a_scratch_copy(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)   # the examples name built-in models and scenarios: no file of the checkout needed
    return tmp_path


def test_the_readme_has_its_two_python_examples():
    blocks = python_blocks()
    assert len(blocks) == 2 and "bouncing_ball" in blocks[0] and "vnav.runner" in blocks[1]


def test_the_bouncing_ball_example_gives_the_closed_form_bounces(in_a_scratch_copy):
    ns = {}
    exec(python_blocks()[0], ns)                     # noqa: S102 - our own README
    trace = ns["trace"]
    assert trace.status == "zeno" and (in_a_scratch_copy / "ball.csv").exists()
    h0, g, e = trace.automaton.initial_state["h"], trace.params["g"], trace.params["e"]
    exact = bounce_times(h0, g, e, 3)
    assert [ev.t for ev in trace.events[:3]] == pytest.approx(exact, abs=1e-9)
    # the README quotes them to 4 decimals, and the Zeno time, the sum of the geometric series
    quoted = [float(v) for v in re.findall(r"exact bounce instants: ([\d.]+), ([\d.]+), ([\d.]+)", python_blocks()[0])[0]]
    assert quoted == [round(t, 4) for t in exact]
    zeno = math.sqrt(2 * h0 / g) * (1 + 2 * e / (1 - e))
    assert f"t = {zeno:.4f} s" in python_blocks()[0]


def test_the_navigation_example_runs_and_reports_what_it_says(in_a_scratch_copy):
    ns = {}
    exec(python_blocks()[1], ns)                     # noqa: S102 - our own README
    m = ns["m"]
    quoted = re.search(r"# \('(\w+)', ([\d.]+)\.\.\., (\d+)\)", python_blocks()[1])
    assert m["status"] == quoted.group(1) and m["manoeuvres"] == int(quoted.group(3))
    assert f"{m['t_final_s']}".startswith(quoted.group(2))
    assert ns["trace"].automaton.name == "vnav_convex" and ns["trace"].params["lambda_ca"] == 2.0


def test_the_quick_start_is_two_commands_whose_times_the_benchmark_writes(tmp_path):
    """benchmarks/bench_quickstart.py reads the README's two commands and writes their measured times between
    the README's markers, leaving the rest of the file as it is."""
    import importlib.util
    spec = importlib.util.spec_from_file_location("bench_quickstart", ROOT / "benchmarks" / "bench_quickstart.py")
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    commands = bench.quick_start_commands(ROOT / "README.md")
    assert commands == ["pip install -e . && vnav reproduce", 'pip install -e ".[test]" && python -m pytest -n auto']
    result = {"commit": "abc1234", "study_s": 130, "commands": [
        {"command": commands[0], "wall_s": 152.4, "last": "", "clean": True},
        {"command": commands[1], "wall_s": 131.0, "last": "== 710 passed, 2 warnings in 114.98s (0:01:54) ==",
         "clean": True}], "ci": {"wall_s": 159.0, "last": "== 710 passed, 2 warnings in 126.05s =="}}
    text = bench.sentence(result)
    assert "of abc1234: the first took 2 min 32 s (the study 130 s), the second 2 min 11 s (710 tests in 115 s)" in text
    assert "`bash .ci/run` on a fresh clone took 2 min 39 s with the install (710 tests in 126 s)" in text
    readme = tmp_path / "README.md"
    original = (ROOT / "README.md").read_text()
    readme.write_text(original)
    bench.update(readme, text)
    begin, end = bench.MARKERS
    written = readme.read_text()
    assert " ".join(written.split(begin)[1].split(end)[0].split()) == text
    assert written.split(begin)[0] == original.split(begin)[0] and written.split(end)[1] == original.split(end)[1]
