"""What the study's figures cost: the time to draw and write each kind, and the size of what is written.

Run:  python benchmarks/bench_figures.py [--scenario vnav/models/scenarios/test2.yaml] [--repeat 3]

Runs the scenario once with each strategy, then draws from those runs, ``--repeat`` times each, a run's
figure (``vnav.study.plots.figure_run``, convex combination) as PNG and as SVG, and the comparison of both
strategies (``figure_compare``) as PNG, and prints the best time of each, the file's size and the number
of lines on the trajectory axes (the path is drawn as one line per stretch under one controller); ``--stiff``
runs at the study's stiff gains, where the tracked danger chatters (hundreds of switches a run).  The
best of several draws is the figure to compare between two versions of the code on a shared machine.
Last, the animation of ``vnav run --animate`` at its default frame rate and speed-up, against the time of
the mission it shows (``vnav.runner.run`` of test 1 with dynamical sequencing, the README's example).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from vnav.cli import ANIMATION_FPS, ANIMATION_SPEEDUP  # noqa: E402
from vnav.study.plots import RunSamples, animate, figure_compare, figure_run  # noqa: E402
from vnav.runner import run  # noqa: E402
from vnav.study.design import STIFF_GAINS  # noqa: E402


def best_time(draw, repeat: int) -> tuple[float, object]:
    """The shortest of ``repeat`` calls of ``draw()`` (s), and what the last one returned (the figure, which
    keeps its axes once written and closed)."""
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = draw()
        times.append(time.perf_counter() - start)
    return min(times), result


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default=str(ROOT / "vnav" / "models" / "scenarios" / "test2.yaml"))
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--stiff", action="store_true",
                        help="the runs at the study's stiff gains (vnav.study.design.STIFF_GAINS): hundreds of switches")
    args = parser.parse_args(argv)
    if args.repeat < 1:
        parser.error(f"--repeat: at least 1, got {args.repeat}")
    warnings.simplefilter("ignore")
    runs = {}
    for strategy in ("convex", "dynamical"):
        scenario, trace = run(args.scenario, strategy, params=STIFF_GAINS if args.stiff else None)
        runs[strategy] = RunSamples.of(trace)
    print(f"{scenario.name}: convex {len(runs['convex'].grid)} samples and {len(runs['convex'].switch_times)} switches, "
          f"dynamical {len(runs['dynamical'].grid)} and {len(runs['dynamical'].switch_times)} (t_final {runs['convex'].grid[-1]:.1f} / {runs['dynamical'].grid[-1]:.1f} s)")
    print(f"{'figure':28s} {'best [s]':>9s} {'size [kB]':>10s} {'path lines':>11s}")
    with tempfile.TemporaryDirectory() as folder:
        cases = [("run (convex), png", lambda p: figure_run(scenario, runs["convex"], "convex", p), "png"),
                 ("run (convex), svg", lambda p: figure_run(scenario, runs["convex"], "convex", p), "svg"),
                 ("compare, png", lambda p: figure_compare(scenario, runs, p), "png")]
        for label, draw, ext in cases:
            path = Path(folder) / f"figure.{ext}"
            seconds, figure = best_time(lambda: draw(path), args.repeat)
            lines = len(figure.axes[0].get_lines())
            print(f"{label:28s} {seconds:9.2f} {path.stat().st_size / 1000:10.0f} {lines:11d}")
        animation(Path(folder), args.repeat)
    return 0


def animation(folder: Path, repeat: int) -> None:
    """The best time of the README's mission (test 1, dynamical) and of its GIF at the default settings."""
    from PIL import Image
    scenario_path = ROOT / "vnav" / "models" / "scenarios" / "test1.yaml"
    mission, (scenario, trace) = best_time(lambda: run(scenario_path, "dynamical"), repeat)
    path = folder / "test1.gif"
    gif, _ = best_time(lambda: animate(scenario, trace, path, ANIMATION_FPS, ANIMATION_SPEEDUP, progress=False),
                       repeat)
    with Image.open(path) as image:
        frames = image.n_frames
    print(f"animation (fps {ANIMATION_FPS:g}, speed-up {ANIMATION_SPEEDUP:g}): {frames} frames, "
          f"{path.stat().st_size / 1000:.0f} kB, written in {gif:.2f} s; the mission it shows {mission:.2f} s "
          f"(GIF / mission {gif / mission:.2f})")


if __name__ == "__main__":
    sys.exit(main())
