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
