"""A sweep's table on disk while it runs: one complete row per finished run, appended and flushed.

A sweep of hours must not lose its finished runs to Ctrl-C, SIGTERM, SIGKILL or a power cut of the
shell.  :class:`RowLog` appends each row to the CSV file as its run finishes, with the run's index in the
sweep's grid (column ``run``); a process killed at any instant leaves every row written before it, and
at most a last line cut short, which reading drops.  ``--resume`` reads the rows back (checking that each
one is the run of this sweep its index says), and the sweep makes only the others.  When the sweep ends
the file is replaced, atomically, by the whole table in grid order: a resumed sweep's table is the table
an uninterrupted one writes.
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path

from .outputs import atomic_path

#: the column of a row's index in the sweep's grid
RUN = "run"
#: columns kept as text when a row is read back (the others are numbers, booleans or empty): those of the vnav
#: sweeps and of ``hybrid sweep`` (``final_mode``)
TEXT_COLUMNS = {"scenario", "strategy", "status", "message", "sensing", "model", "final_mode"}
_INTEGER = re.compile(r"-?\d+")


def _value(column: str, text: str):
    """A CSV field as the value the row held: None for an empty field, the row's type otherwise (the
    writer wrote ``str(value)``, which for a float is its shortest exact text)."""
    if text == "":
        return None
    if column in TEXT_COLUMNS:
        return text
    if text in ("True", "False"):
        return text == "True"
    if _INTEGER.fullmatch(text):
        return int(text)
    try:
        return float(text)
    except ValueError:
        return text


def read_rows(path) -> list[dict]:
    """The complete rows of a table :class:`RowLog` wrote (a last line without its end is dropped: the
    process died while writing it), typed; each with its ``run`` index."""
    with open(path, encoding="utf-8", newline="") as handle:
        text = handle.read()
    if not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    reader = csv.DictReader(io.StringIO(text, newline=""))
    rows = []
    for raw in reader:
        if None in raw or None in raw.values() or not _INTEGER.fullmatch(raw.get(RUN) or ""):
            continue   # a line with too few or too many fields is not a row the log wrote whole
        rows.append({column: _value(column, field) for column, field in raw.items()})
    return rows


class RowLog:
    """Rows appended to ``path`` as runs finish (:meth:`add`), the whole table in grid order at the end
    (:meth:`finish`).

    Parameters
    ----------
    path : the CSV file
    columns : the columns of the table, ``run`` put first; a row's other keys are left out of the log
        (and written by :meth:`finish`)
    kept : rows to start with (those :func:`read_rows` read back, to resume); the file is started afresh
        with them, so a table of an earlier sweep never stands as this one's and a cut line is gone
    """

    def __init__(self, path, columns, kept=()):
        self.path = Path(path)
        self.columns = [RUN, *(c for c in dict.fromkeys(columns) if c != RUN)]
        self.path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(self.path) as temporary:   # the rows kept, whole, then appended to
            self._write(temporary, kept, self.columns)
        self.handle = open(self.path, "a", newline="", encoding="utf-8")
        self.writer = csv.DictWriter(self.handle, fieldnames=self.columns, extrasaction="ignore")

    def add(self, index: int, row: dict) -> None:
        self.writer.writerow({RUN: index, **row})
        self.handle.flush()

    def close(self) -> None:
        if not self.handle.closed:
            self.handle.close()

    def finish(self, rows: dict) -> None:
        """Replace the log by the table of ``rows`` (index -> row) in grid order, with every column any
        row has."""
        self.close()
        ordered = [{RUN: index, **rows[index]} for index in sorted(rows)]
        extra = [key for row in ordered for key in row if key not in self.columns]
        with atomic_path(self.path) as temporary:
            self._write(temporary, ordered, [*self.columns, *dict.fromkeys(extra)])

    @staticmethod
    def _write(path, rows, columns) -> None:
        with open(path, "w", newline="", encoding="utf-8") as handle:
            writer = csv.DictWriter(handle, fieldnames=columns, extrasaction="ignore")
            writer.writeheader()
            writer.writerows(rows)


def same_values(row: dict, values: dict) -> bool:
    """Whether a row read back holds ``values`` (compared as numbers, nan equal to nan)."""
    return all(_same(row.get(key), value) for key, value in values.items())


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is b
    try:
        return float(a) == float(b) or (math.isnan(float(a)) and math.isnan(float(b)))
    except (TypeError, ValueError):
        return a == b


def parquet_problem() -> str | None:
    """Why a Parquet table cannot be written here (None: it can): pyarrow is an optional dependency."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return "Parquet tables need pyarrow: pip install 'hybrid-vnav[parquet]' (or pip install pyarrow)"
    return None


def write_parquet(rows: list[dict], path, columns) -> None:
    """The rows as a Parquet table with ``columns`` first (then any other key a row has), whole or absent
    (:func:`hybrid.outputs.atomic_path`); a column's type is inferred from its values, None a null."""
    import pyarrow as pa
    import pyarrow.parquet as pq
    names = list(dict.fromkeys([*columns, *(key for row in rows for key in row)]))
    table = pa.table({name: [row.get(name) for row in rows] for name in names})
    with atomic_path(path) as temporary:
        pq.write_table(table, temporary)
