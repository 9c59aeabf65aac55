from pathlib import Path

import pytest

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
