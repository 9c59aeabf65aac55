"""The shape the docs keep for a newcomer (issue "First hour"): a short README with its claims table, the
theory as an equation table then short sections, and results whose prose lines and table cells stay short."""

import re

from conftest import ROOT
from vnav.study.markdown import PROSE_WIDTH
from vnav.study.report import README_CLAIMS

#: the most words a section of docs/theory.md (between two headings) holds, the equation table apart
SECTION_WORDS = 400
#: the most words a cell of a table of docs/results.md holds: numbers in columns, the prose in notes below
CELL_WORDS = 30


def _sections(text: str) -> list[str]:
    return re.split(r"\n(?=#+ )", text)


def test_the_readme_is_short_and_holds_the_claims_table():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 120
    begin, end = README_CLAIMS
    table = text.split(begin, 1)[1].split(end, 1)[0].strip().splitlines()
    assert table[0].startswith("| claim") and len(table) >= 10 and all(row.count("|") == 5 for row in table)


def test_the_theory_opens_with_the_equation_table_and_no_section_is_long():
    sections = _sections((ROOT / "docs" / "theory.md").read_text())
    table = next(k for k, s in enumerate(sections) if s.startswith("## The equations, where they are in the code"))
    assert table <= 1 and "| eq | quantity | code [tests] | explained in |" in sections[table]
    long = {s.splitlines()[0]: len(s.split()) for k, s in enumerate(sections) if k != table
            and len(s.split()) > SECTION_WORDS}
    assert not long, long


def test_the_results_break_prose_and_keep_table_cells_short():
    fenced, long_lines, long_cells = False, [], []
    for number, line in enumerate((ROOT / "docs" / "results.md").read_text().splitlines(), 1):
        if line.startswith("```"):
            fenced = not fenced
        if fenced:
            continue
        if line.startswith("|"):
            long_cells += [(number, cell.strip()[:40]) for cell in line.strip("|").split("|")
                           if len(cell.split()) > CELL_WORDS]
        elif len(line) > PROSE_WIDTH and not line.startswith(("#", "![", "<!--", " ")):
            long_lines.append(number)
    assert not long_lines and not long_cells, (long_lines[:5], long_cells[:5])
