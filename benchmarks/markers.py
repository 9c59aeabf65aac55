"""Writing a benchmark's measured output into a document between two markers, with the commit and command
that gave it, so that the numbers in the docs come from the script and not from a hand copying them."""

from __future__ import annotations

import subprocess
from pathlib import Path


def commit_of(tree: Path) -> str:
    """The short commit of the checkout ``tree`` ("?" where git cannot tell)."""
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=tree, capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


def write_between(path: Path, tool: str, section: str, body: str) -> None:
    """Replace what ``path`` holds between ``<!-- TOOL:SECTION -->`` and ``<!-- /TOOL:SECTION -->`` by ``body``."""
    start, end = f"<!-- {tool}:{section} -->", f"<!-- /{tool}:{section} -->"
    text = path.read_text(encoding="utf-8")
    if start not in text or end not in text:
        raise SystemExit(f"{path}: no '{start}' ... '{end}' markers to write between")
    head, rest = text.split(start, 1)
    _, tail = rest.split(end, 1)
    path.write_text(f"{head}{start}\n{body}{end}{tail}", encoding="utf-8")
    print(f"\nwrote the measurements into {path} ({section})")
