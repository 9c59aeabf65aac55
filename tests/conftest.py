import os
from pathlib import Path

import pytest

# the workers the tests' studies and sweeps start keep the Python functions: the compiled kernel of a point gives
# the same numbers to the bit (tests/test_point_kernel.py, which asks for it itself), and loading it in each of
# some forty short-lived workers would cost the suite more than their runs (a second each, eight on a fresh
# install before numba's cache holds it)
os.environ.setdefault("VNAV_NUMBA", "0")

ROOT = Path(__file__).resolve().parents[1]
MODELS = ROOT / "vnav" / "models"
EXAMPLES = ROOT / "hybrid" / "examples"


def tick_and_crossing(guard: str, period: float) -> str:
    """A model of a clock beside a crossing: x' = 1, a self-loop ``cross`` on ``guard`` (rising) that counts
    its firings in n, and a self-loop ``tick`` every ``period`` that resets nothing."""
    return f"""
states: [x]
discrete: {{n: 0}}
modes: {{a: {{flow: {{x: "1"}}}}}}
transitions:
  - {{name: cross, from: a, to: a, guard: "{guard}", direction: rising, reset: {{n: "n + 1"}}}}
  - {{name: tick, from: a, to: a, every: {period}}}
initial: {{mode: a, state: {{x: 0}}}}
"""


@pytest.fixture
def models_dir():
    return MODELS


def untimed_csv(text: str) -> str:
    """A sweep's CSV table without its wall-time column (vnav.study.sweep.TIMING), which differs from run to run."""
    import csv
    import io
    from vnav.study.sweep import TIMING
    rows = list(csv.reader(io.StringIO(text)))
    if not rows or TIMING not in rows[0]:
        return text
    k = rows[0].index(TIMING)
    return "\n".join(",".join(row[:k] + row[k + 1:]) for row in rows)
