"""Output files of the command-line tools: checked before a run, rescued after it.

A run can take minutes; an output path that cannot be written should be
refused before it starts, and a write that still fails (disk full, a
directory removed meanwhile) must not lose what was computed.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Callable


def json_text(data, indent: int = 2) -> str:
    """``data`` as JSON that any reader takes: a number that is not finite becomes the string ``"inf"``,
    ``"-inf"`` or ``"nan"`` (Python's json writes the bare words Infinity and NaN, which JSON has not, and
    which jq, JavaScript or a strict parser refuse), numpy scalars and arrays plain numbers and lists."""
    def plain(value):
        if isinstance(value, dict):
            return {key: plain(v) for key, v in value.items()}
        if isinstance(value, (list, tuple)):
            return [plain(v) for v in value]
        if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):   # numpy scalar or array
            return plain(value.tolist())
        if isinstance(value, float) and not math.isfinite(value):
            return "nan" if value != value else ("inf" if value > 0 else "-inf")
        return value
    return json.dumps(plain(data), indent=indent, allow_nan=False) + "\n"


class OutputError(OSError):
    """An output path that cannot be written, named by its option."""


#: what a figure file may end with (the formats matplotlib writes without extra software)
FIGURE_SUFFIXES = (".png", ".svg", ".pdf", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp")


def check_output(option: str, path, *, directory: bool = False, suffixes=None) -> None:
    """Raise :class:`OutputError` unless ``path`` (a file, or a directory if
    ``directory``) can be created or overwritten, and ends with one of
    ``suffixes`` when they are given.

    Missing parent directories are fine as long as the nearest existing one is
    a writable directory: the writers create them.
    """
    p = Path(path)
    if suffixes and p.suffix.lower() not in suffixes:
        raise OutputError(f"{option} {path}: the file name must end with {' or '.join(suffixes)}")
    if p.exists():
        if directory and not p.is_dir():
            raise OutputError(f"{option} {path}: exists and is not a directory")
        if not directory and p.is_dir():
            raise OutputError(f"{option} {path}: is a directory; give a file name")
        if not os.access(p, os.W_OK):
            raise OutputError(f"{option} {path}: not writable")
        return
    ancestor = p.absolute().parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    if not ancestor.is_dir():
        raise OutputError(f"{option} {path}: {ancestor} is a file, not a directory")
    if not os.access(ancestor, os.W_OK | os.X_OK):
        raise OutputError(f"{option} {path}: cannot create it, {ancestor} is not writable")


def check_outputs(args, options: dict) -> None:
    """:func:`check_output` for each ``--option`` of ``args`` that is set;
    ``options`` maps the option to True when it names a directory, False
    for any file, or the suffixes its file may have."""
    files: dict = {}   # resolved path -> the option that writes it
    for option, kind in options.items():
        value = getattr(args, option.lstrip("-").replace("-", "_"), None)
        if value:
            check_output(option, value, directory=kind is True,
                         suffixes=None if isinstance(kind, bool) else tuple(kind))
            if kind is not True:   # two directories may be one; two files may not
                target = Path(value).resolve()
                if target in files:
                    raise OutputError(f"{files[target]} and {option} both write {value}: the second would "
                                      f"overwrite the first; give each its own file")
                files[target] = option


def write_or_rescue(option: str, path, write: Callable[[Path], None]) -> bool:
    """Call ``write(path)``; if it fails, write to a temporary file instead and
    say where on stderr.  Returns True when ``path`` itself was written."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write(path)
        return True
    except OSError as exc:
        handle, rescue = tempfile.mkstemp(prefix=f"{path.stem}-", suffix=path.suffix)
        os.close(handle)
        write(Path(rescue))
        print(f"error: {option} {path}: {exc.strerror or exc}; the results are in {rescue}", file=sys.stderr)
        return False
