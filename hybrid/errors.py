"""Exceptions a user of the framework can cause.

Every error that comes from a model file carries a location, so that a
message reads ``FILE:LINE:COL: what is wrong; what would be right``.
"""

from __future__ import annotations

from dataclasses import dataclass


#: longest quoted value in a message: a 2.7 MB list quoted whole would bury the message that names it
SHOWN_CHARS = 80
#: longest message line: past it the middle is left out (a backstop for text that quotes user input)
MESSAGE_CHARS = 1000
#: problems of a model or scenario shown one by one; past them a line counts the others
SHOWN_PROBLEMS = 50


def elide(value, limit: int = SHOWN_CHARS) -> str:
    """``repr(value)`` for a message, cut past ``limit`` characters with how long it was: a text is cut to
    its first ``limit`` characters (and quoted), anything else its repr."""
    if isinstance(value, str):
        return repr(value) if len(value) <= limit else f"{value[:limit]!r}... ({len(value):,} characters)"
    text = repr(value)
    if len(text) <= limit:
        return text
    return f"{text[:limit - 20]}... ({len(text):,} characters)"


def _bounded(message: str) -> str:
    if len(message) <= MESSAGE_CHARS:
        return message
    half = MESSAGE_CHARS // 2
    return f"{message[:half]} ... [{len(message) - 2 * half:,} characters left out] ... {message[-half:]}"


@dataclass(frozen=True)
class Location:
    """A place in a source file (1-based line and column; line 0: the file as a whole, which is written
    as the file's name alone: there is no line 0 for an editor to jump to)."""

    file: str = "<model>"
    line: int = 0
    col: int = 0

    def __str__(self) -> str:
        return f"{self.file}:{self.line}:{self.col}" if self.line > 0 else self.file


class HybridError(Exception):
    """Base class of the framework's exceptions."""


class ModelError(HybridError):
    """One or more problems in a model, each with its location.

    Parameters
    ----------
    message : str
        What is wrong and what would be right.
    location : Location, optional
        Where; omitted for models built in Python.
    diagnostics : list of (Location, str), optional
        Several problems at once (used by ``hybrid check``).
    """

    def __init__(self, message: str | None = None, location: Location | None = None,
                 diagnostics: list[tuple[Location, str]] | None = None):
        diags = [(loc, _bounded(str(msg))) for loc, msg in diagnostics or []]
        if message is not None:
            diags.insert(0, (location or Location(), _bounded(message)))
        self.diagnostics = diags
        super().__init__("\n".join(self.lines))

    @property
    def lines(self) -> list[str]:
        """One ``LOCATION: message`` line per problem, the first :data:`SHOWN_PROBLEMS` of them and a line
        that counts the others (a file of 600 bad signals is not 600 lines of the same words)."""
        shown = [f"{loc}: {msg}" for loc, msg in self.diagnostics[:SHOWN_PROBLEMS]]
        if len(self.diagnostics) > SHOWN_PROBLEMS:
            left = self.diagnostics[SHOWN_PROBLEMS:]
            shown.append(f"{left[0][0].file}: ... and {len(left):,} more problems ({len(self.diagnostics):,} in all)")
        return shown


class SimulationError(HybridError):
    """A run that cannot start (bad arguments to ``simulate``)."""


class Interrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`hybrid.simulate`: a KeyboardInterrupt (a script stops as it would), carrying the
    run up to the interrupt as ``trace`` (status ``interrupted``): the segments and events completed before
    it, the segment under way up to its last completed solver step."""

    def __init__(self, trace):
        super().__init__(f"simulation interrupted: {trace.message}")
        self.trace = trace
