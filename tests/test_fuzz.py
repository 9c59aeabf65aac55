"""Property-based fuzzing of the model and scenario loaders (hypothesis).

Each input is one of the project's own files with random mutations of its text: characters that mean
something to YAML, tokens that have broken loaders elsewhere (numbers past the floats, ``.nan``, aliases,
merge keys, Python tags), lines deleted, repeated or swapped.  Every mutant must load, or be refused with
a ModelError whose every line is located in the file; a model that loads must run a short simulation to a
status (or a SimulationError); nothing may raise anything else, take more than the deadline, or run code
(a Python tag that would create a file never does).

The number of inputs is bounded (``FUZZ_EXAMPLES`` each, 200 by default: well under a minute in all on the
2-core CI machine); ``FUZZ_EXAMPLES=2000 pytest tests/test_fuzz.py`` searches further.
"""

import os
import warnings
from pathlib import Path

import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings, strategies as st   # noqa: E402

from hybrid import ModelError, SimulationError, load_model, simulate   # noqa: E402
from conftest import EXAMPLES, MODELS   # noqa: E402

MUTANTS = int(os.environ.get("FUZZ_EXAMPLES", "200"))
#: where a Python tag of a mutant would write if YAML ran it
MARKER = Path(os.environ.get("TMPDIR", "/tmp")) / f"hybrid-fuzz-pwned-{os.getpid()}"
TOKENS = [":", "-", "[", "]", "{", "}", ",", "&a", "*a", "<<: *a", "!", "!!python/object/apply:os.system",
          f"!!python/object/apply:os.system ['touch {MARKER}']", "'", '"', "#", " ", "\n", "\n  ", "\t", "0",
          "-1", "1e400", "1" + "0" * 400, ".nan", ".inf", "-.inf", "null", "~", "[]", "{}", "true", "yes",
          "x" * 300, "**", "1/0", "__import__('os')", "lambda: 0", "a.b", "vnav.cli:main", "os:system",
          "helpers_models:exploding_flow", "every: 1e-9", "priority: 1e30", "terminal: maybe", "\u00e9", "\x00"]

MODEL_FILES = sorted(EXAMPLES.glob("*.yaml")) + [MODELS / "controllers" / "vs.yaml"]
SCENARIO_FILES = sorted((MODELS / "scenarios").glob("*.yaml"))
VNAV_MODELS = sorted(MODELS.glob("vnav_*.yaml")) + sorted((MODELS / "controllers").glob("*.yaml"))


@st.composite
def mutants(draw, files):
    """A file's text with one to four random edits."""
    path = draw(st.sampled_from(files))
    text = path.read_text()
    for _ in range(draw(st.integers(1, 4))):
        lines = text.split("\n")
        kind = draw(st.sampled_from(["insert", "replace", "delete", "repeat", "swap", "delete_line"]))
        at = draw(st.integers(0, max(len(text) - 1, 0)))
        if kind == "insert":
            text = text[:at] + draw(st.sampled_from(TOKENS)) + text[at:]
        elif kind == "replace":
            text = text[:at] + draw(st.sampled_from(TOKENS)) + text[at + draw(st.integers(1, 12)):]
        elif kind == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 40)):]
        elif kind == "repeat":
            i = draw(st.integers(0, len(lines) - 1))
            text = "\n".join(lines[: i + 1] + [lines[i]] * draw(st.integers(1, 3)) + lines[i + 1:])
        elif kind == "swap" and len(lines) > 1:
            i, j = draw(st.integers(0, len(lines) - 1)), draw(st.integers(0, len(lines) - 1))
            lines[i], lines[j] = lines[j], lines[i]
            text = "\n".join(lines)
        elif kind == "delete_line":
            i = draw(st.integers(0, len(lines) - 1))
            text = "\n".join(lines[:i] + lines[i + 1:])
    return path.name, text


#: values a structured mutation puts in place of one in a file's data
VALUES = [None, True, False, -1, 0, 1, 2.5, -1e-300, 1e308, 10 ** 400, float("inf"), float("nan"), "", "x", "t",
          "x**x**x", "9**9**9**9", "1/0", "x[0]", "x.real", "__class__", "t > 1 and", "vnav.cli:main",
          "os:system", "vnav.model:clearance", "array([1, 2])", "-" * 200 + "x", [], {}, [1, [2]], [[]], {"a": 1},
          ["a", "b"], {"x": "-x"}, {"from": "nowhere"}, "every", "?", "a b", "abs(x) - 0.5"]


def _leaves(data, path=()):
    """Every (path, value) of a YAML document's mappings and lists."""
    yield path, data
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _leaves(value, (*path, key))
    elif isinstance(data, list):
        for index, value in enumerate(data):
            yield from _leaves(value, (*path, index))


@st.composite
def structured_mutants(draw, files):
    """A file's data with one to three of its values (or keys) replaced, removed or added, written as YAML."""
    import copy
    import yaml
    path = draw(st.sampled_from(files))
    data = copy.deepcopy(yaml.safe_load(path.read_text()))
    for _ in range(draw(st.integers(1, 3))):
        places = [p for p, _ in _leaves(data) if p]
        where = draw(st.sampled_from(places))
        parent = data
        for step in where[:-1]:
            parent = parent[step]
        kind = draw(st.sampled_from(["replace", "remove", "add"]))
        if kind == "replace":
            parent[where[-1]] = copy.deepcopy(draw(st.sampled_from(VALUES)))
        elif kind == "remove":
            del parent[where[-1]]
        elif isinstance(parent, dict):
            parent[draw(st.sampled_from(["x", "k", "flow", "guard", "reset", "every", "priority", "from", "to",
                                         "when", "direction", "terminal", "name", "radius", "seed", "noise_m"]))] = \
                copy.deepcopy(draw(st.sampled_from(VALUES)))
        else:
            parent.append(copy.deepcopy(draw(st.sampled_from(VALUES))))
    return path.name, yaml.safe_dump(data, allow_unicode=True)


def _load(load, name: str, *args, **kwargs):
    """``load(name, *args, **kwargs)``, or None when it refuses the input with lines located in ``name``;
    never a Python tag run (warnings are the inputs' own and are let pass)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return load(name, *args, **kwargs)
        except ModelError as error:
            for line in error.lines:
                assert line.startswith(name), line   # FILE:LINE:COL: ..., or FILE: ... for the whole file
            return None
        finally:
            assert not MARKER.exists(), "a Python tag ran"


FUZZ = settings(max_examples=MUTANTS, deadline=3000, derandomize=os.environ.get("FUZZ_SEED") is None, database=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@FUZZ
@given(st.one_of(mutants(MODEL_FILES), structured_mutants(MODEL_FILES)))
def test_a_mutated_model_loads_and_runs_or_is_refused_with_a_located_error(mutant):
    name, text = mutant
    model = _load(load_model, name, text=text, allow_modules=["helpers_models"])
    if model is None:
        return
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            trace = simulate(model, 1.0, max_steps=2000, max_events=200)
    except SimulationError:
        return
    assert trace.status in ("completed", "terminal", "zeno", "chain", "max_events", "step_limit", "error",
                            "solver_failed", "invariant_violated"), trace.status


@FUZZ
@given(st.one_of(mutants(SCENARIO_FILES), structured_mutants(SCENARIO_FILES)))
def test_a_mutated_scenario_loads_and_runs_or_is_refused_with_a_located_error(mutant):
    from vnav.study.metrics import run_metrics
    from vnav.runner import run
    from vnav.scenario import load_scenario
    name, text = mutant
    scenario = _load(load_scenario, name, text)
    if scenario is None:
        return
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            scenario, trace = run(scenario, "dynamical", t_end=0.3)
    except ValueError as error:   # a gain or setting no run can take: named, as the CLI says it
        assert "'" in str(error), error
        return
    metrics = run_metrics(scenario, trace, "dynamical")
    assert metrics["status"] in ("timeout", "arrived", "collision", "occlusion_unavoidable", "error", "zeno",
                                 "step_limit", "solver_failed", "chain", "max_events", "invariant_violated"), \
        metrics["status"]


@FUZZ
@given(st.one_of(mutants(VNAV_MODELS), structured_mutants(VNAV_MODELS)))
def test_a_mutated_vnav_model_loads_or_is_refused_with_a_located_error(mutant):
    name, text = mutant
    _load(load_model, name, text=text)
