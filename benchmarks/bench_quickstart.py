"""The README's quick start on a fresh clone and a new virtual environment, timed, and CI's script too.

Run:  python benchmarks/bench_quickstart.py [--update README.md] [--skip-ci]

Clones the repository's HEAD into a temporary folder, makes a virtual environment there with the Python that
runs this script, and runs each command of the README's quick start (the two lines of its first ``bash``
block) in it, timing each and checking that ``git status`` is clean after it; then ``bash .ci/run`` on another
fresh clone. Prints the times; ``--update README.md`` writes the sentence that states them between the
README's markers, so that the times the README gives are the ones measured (a few minutes in all).
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: the README's lines between which --update writes the measured times
MARKERS = ("<!-- quickstart: written by `python benchmarks/bench_quickstart.py --update README.md` -->",
           "<!-- /quickstart -->")


def quick_start_commands(readme: Path) -> list[str]:
    """The commands of the README's quick start: the lines of the first ``bash`` block after "Quick start"."""
    text = readme.read_text(encoding="utf-8")
    block = re.search(r"## Quick start.*?```bash\n(.*?)```", text, flags=re.S)
    if block is None:
        raise SystemExit(f"{readme}: no ```bash block under '## Quick start'")
    return [line.split("  #")[0].strip() for line in block.group(1).splitlines() if line.strip()]


def _clone(where: Path) -> str:
    subprocess.run(["git", "clone", "--quiet", str(ROOT), str(where)], check=True)
    return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=where, check=True, capture_output=True,
                          text=True).stdout.strip()


def _status(where: Path) -> list[str]:
    out = subprocess.run(["git", "status", "--short"], cwd=where, check=True, capture_output=True, text=True).stdout
    return out.splitlines()


def _timed(command: str, cwd: Path, venv: Path | None = None) -> tuple[float, str]:
    """Wall time of ``command`` in ``bash`` (inside ``venv`` when given) and the last line of its standard output
    that says how many tests passed (else its last line)."""
    script = (f". {venv}/bin/activate && " if venv else "") + command
    start = time.perf_counter()
    done = subprocess.run(["bash", "-c", script], cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"`{command}` failed (exit {done.returncode}):\n{done.stdout[-2000:]}{done.stderr[-2000:]}")
    lines = done.stdout.strip().splitlines()
    passed = [line for line in lines if re.search(r"\d+ passed", line)]
    return wall, (passed or lines or [""])[-1]


def _minutes(seconds: float) -> str:
    return f"{int(seconds // 60)} min {round(seconds % 60):d} s"


def _tests(line: str) -> str:
    """``710 tests in 115 s`` from pytest's last line."""
    found = re.search(r"(\d+) passed.* in ([\d.]+)s", line)
    return f"{found.group(1)} tests in {float(found.group(2)):.0f} s" if found else line


def measure(skip_ci: bool) -> dict:
    commands = quick_start_commands(ROOT / "README.md")
    result = {"commands": []}
    with tempfile.TemporaryDirectory() as tmp:
        clone = Path(tmp, "clone")
        result["commit"] = _clone(clone)
        venv = Path(tmp, "venv")
        subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
        for command in commands:
            wall, last = _timed(command, clone, venv)
            dirty = _status(clone)
            result["commands"].append({"command": command, "wall_s": wall, "last": last, "clean": not dirty})
            print(f"{_minutes(wall):>12}  {'clean' if not dirty else 'CHANGED ' + ', '.join(dirty)}  {command}",
                  flush=True)
        study = Path(clone, "out", "study", "results.md")
        took = re.search(r"the study took (\d+) s", study.read_text()) if study.exists() else None
        result["study_s"] = int(took.group(1)) if took else None
        if not skip_ci:
            ci = Path(tmp, "ci")
            _clone(ci)
            wall, last = _timed("bash .ci/run", ci)
            result["ci"] = {"wall_s": wall, "last": last}
            print(f"{_minutes(wall):>12}  bash .ci/run  ({_tests(last)})", flush=True)
    return result


def sentence(result: dict) -> str:
    first, second = result["commands"][:2]
    study = f" (the study {result['study_s']} s)" if result.get("study_s") else ""
    clean = "each left `git status` clean" if first["clean"] and second["clean"] else "`git status` was NOT clean"
    text = (f"Measured by `python benchmarks/bench_quickstart.py` on a shared 2-core machine, on a fresh clone and "
            f"virtual environment of {result['commit']}: the first took {_minutes(first['wall_s'])}{study}, the "
            f"second {_minutes(second['wall_s'])} ({_tests(second['last'])}); {clean}.")
    if "ci" in result:
        text += (f" `bash .ci/run` on a fresh clone took {_minutes(result['ci']['wall_s'])} with the install "
                 f"({_tests(result['ci']['last'])}).")
    return text + (" The same machine gives times up to a third longer on busier days (docs/performance.md: how "
                   "fast a run is, and why).")


def update(readme: Path, text: str) -> None:
    body = readme.read_text(encoding="utf-8")
    begin, end = MARKERS
    if begin not in body or end not in body:
        raise SystemExit(f"{readme}: the markers {begin!r} and {end!r} are not both there")
    head, rest = body.split(begin, 1)
    _, tail = rest.split(end, 1)
    wrapped = "\n".join(_wrap(text, 118))
    readme.write_text(head + begin + "\n" + wrapped + "\n" + end + tail, encoding="utf-8")


def _wrap(text: str, width: int) -> list[str]:
    lines, line = [], ""
    for word in text.split(" "):
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}" if line else word
    return lines + ([line] if line else [])


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--update", type=Path, default=None, metavar="README",
                        help="write the measured times between the README's markers")
    parser.add_argument("--skip-ci", action="store_true", help="the quick start only, not `bash .ci/run`")
    args = parser.parse_args(argv)
    result = measure(args.skip_ci)
    text = sentence(result)
    print(text)
    if args.update is not None:
        update(args.update, text)
        print(f"wrote the times into {args.update}")
    return 0 if all(c["clean"] for c in result["commands"]) else 1


if __name__ == "__main__":
    sys.exit(main())
