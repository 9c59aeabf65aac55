"""Markdown as the report writes it: prose broken into lines of a readable length, the rest left whole."""

from __future__ import annotations

import re
import textwrap

#: the longest line of prose the report writes (tables, headings, figures and code blocks are left whole)
PROSE_WIDTH = 110
_LIST_ITEM = re.compile(r"^((?:[-*]|\d+\.) )")


def wrapped(lines, width: int = PROSE_WIDTH) -> list[str]:
    """``lines`` of Markdown with each paragraph or list item longer than ``width`` broken at spaces (a list
    item's next lines indented under its text), so that the file reads in an editor and diffs line by line."""
    out, fenced = [], False
    for line in lines:
        if line.startswith("```"):
            fenced = not fenced
        if fenced or len(line) <= width or line.startswith(("|", "#", "![", "<!--", "```", " ")):
            out.append(line)
            continue
        match = _LIST_ITEM.match(line)
        indent = " " * len(match.group(1)) if match else ""
        out += textwrap.wrap(line, width, subsequent_indent=indent, break_long_words=False, break_on_hyphens=False)
    return out
