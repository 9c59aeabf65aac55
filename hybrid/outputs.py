"""Output files of the command-line tools: checked before a run, rescued after it.

A run can take minutes; an output path that cannot be written should be
refused before it starts, and a write that still fails (disk full, a
directory removed meanwhile) must not lose what was computed.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator


def json_text(data, indent: int = 2, inline: int | None = None) -> str:
    """``data`` as JSON that any reader takes: a number that is not finite becomes the string ``"inf"``,
    ``"-inf"`` or ``"nan"`` (Python's json writes the bare words Infinity and NaN, which JSON has not, and
    which jq, JavaScript or a strict parser refuse), numpy scalars and arrays plain numbers and lists.

    Indented by ``indent``; with ``inline``, each list or mapping ``inline`` levels down is written on one
    line (a trace's events one per line: json's C encoder writes them, and its indenting encoder, in Python,
    took most of the time of writing a run of thousands of events).

    >>> print(json_text({"events": [{"t": 0.5, "x": [1, float("inf")]}], "n": 1}, inline=2), end="")
    {
      "events": [
        {"t": 0.5, "x": [1, "inf"]}
      ],
      "n": 1
    }
    """
    data = _plain_json(data)
    if inline is None:
        return json.dumps(data, indent=indent, allow_nan=False) + "\n"
    return _indented(data, 0, indent, inline) + "\n"


def _plain_json(value):
    """``value`` with numpy's scalars and arrays as Python's, and the numbers that are not finite as strings."""
    kind = type(value)
    if kind is float:
        return value if value - value == 0.0 else _non_finite(value)   # inf - inf and nan - nan are nan
    if kind in _LEAVES:
        return value
    if kind is dict:   # the leaves that need nothing, without a call each (a trace has 10^5)
        return {key: v if type(v) in _LEAVES or (type(v) is float and v - v == 0.0) else _plain_json(v)
                for key, v in value.items()}
    if kind is list or kind is tuple:
        return [v if type(v) in _LEAVES or (type(v) is float and v - v == 0.0) else _plain_json(v) for v in value]
    if isinstance(value, dict):
        return {key: _plain_json(v) for key, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain_json(v) for v in value]
    if hasattr(value, "tolist") and not isinstance(value, (str, bytes)):   # numpy scalar or array
        return _plain_json(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return _non_finite(value)
    return value


#: the types json writes as they are
_LEAVES = frozenset({str, int, bool, type(None)})


def _non_finite(value: float) -> str:
    return "nan" if value != value else ("inf" if value > 0 else "-inf")


#: json's C encoder (json.dumps makes a new encoder at each call given any option)
_ONE_LINE = json.JSONEncoder(allow_nan=False).encode


def _indented(value, depth: int, indent: int, inline: int) -> str:
    """``value`` (plain) as json.dumps(value, indent=indent) writes it, its containers ``inline`` levels down on one line."""
    if depth >= inline or not isinstance(value, (dict, list)) or not value:
        return _ONE_LINE(value)
    pad, close = " " * (indent * (depth + 1)), " " * (indent * depth)
    if isinstance(value, dict):
        items = [f"{pad}{_key(key)}: {_indented(v, depth + 1, indent, inline)}" for key, v in value.items()]
        return "{\n" + ",\n".join(items) + "\n" + close + "}"
    items = [pad + _indented(v, depth + 1, indent, inline) for v in value]
    return "[\n" + ",\n".join(items) + "\n" + close + "]"


def _key(key) -> str:
    """A mapping's key as json writes it: a string, a number or a truth value in quotes (json's TypeError for
    any other key)."""
    if isinstance(key, str):
        return _ONE_LINE(key)
    if key is not None and not isinstance(key, (int, float)):
        raise TypeError(f"keys must be str, int, float, bool or None, not {type(key).__name__}")
    return _ONE_LINE(_ONE_LINE(key))


@contextmanager
def atomic_path(path) -> Iterator[Path]:
    """A temporary name beside ``path`` (same folder, same suffix, so writers that read the format from the
    suffix still do) to write to; renamed onto ``path`` when the block ends normally, removed otherwise.  A
    reader sees the old file or the whole new one, never an empty or half-written one, and an interrupted
    write leaves the old file in place."""
    path = Path(path)
    handle, temporary = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".part{path.suffix}",
                                         dir=path.parent if str(path.parent) else ".")
    os.close(handle)
    temporary = Path(temporary)
    WRITING.add(temporary)
    try:
        yield temporary
        if temporary.exists():
            os.chmod(temporary, 0o666 & ~_UMASK)   # mkstemp makes it 0600; a plain write would not
        os.replace(temporary, path)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    finally:
        WRITING.discard(temporary)


#: the temporaries :func:`atomic_path` is writing now, in this process
WRITING: set = set()


def remove_temporaries() -> None:
    """Remove every temporary :func:`atomic_path` is writing now: what a process stopped by a signal it does
    not unwind from (a study's worker, terminated with SIGTERM) calls before it exits, so that no half file
    is left beside the finished ones."""
    for temporary in list(WRITING):
        temporary.unlink(missing_ok=True)


def _read_umask() -> int:
    mask = os.umask(0)   # the only way to read it is to set it: done once, at import
    os.umask(mask)
    return mask


_UMASK = _read_umask()


def write_text(path, text: str) -> None:
    """``text`` into ``path`` atomically (:func:`atomic_path`)."""
    with atomic_path(path) as temporary:
        temporary.write_text(text, encoding="utf-8")


class OutputError(OSError):
    """An output path that cannot be written, named by its option."""


#: what a figure file may end with (the formats matplotlib writes without extra software)
FIGURE_SUFFIXES = (".png", ".svg", ".pdf", ".eps", ".ps", ".jpg", ".jpeg", ".tif", ".tiff", ".webp")


#: what a name may hold to become part of a file name in an output folder: letters, digits and ``_ . + -``
#: (no separator, no leading dot: neither ``/elsewhere`` nor ``..`` leave the folder, nor does a hidden file appear)
FILE_NAME_RULE = "letters, digits and _ . + - only, not starting with a dot"
_FILE_NAME = re.compile(r"[A-Za-z0-9_+\-][A-Za-z0-9_.+\-]*")


def is_file_name(name) -> bool:
    """Whether ``name`` may be used as (part of) a file name in an output folder (:data:`FILE_NAME_RULE`)."""
    return isinstance(name, str) and len(name) <= 128 and _FILE_NAME.fullmatch(name) is not None


def in_folder(folder, name: str) -> Path:
    """``folder / name``, refused (ValueError) unless ``name`` is a plain file name (:func:`is_file_name`): a
    file name made from a scenario's or a model's name never leaves the folder the user gave."""
    if not is_file_name(name):
        raise ValueError(f"{name!r} cannot name a file in {folder}: use {FILE_NAME_RULE}")
    return Path(folder) / name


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
        with atomic_path(path) as temporary:
            write(temporary)
        return True
    except OSError as exc:
        handle, rescue = tempfile.mkstemp(prefix=f"{path.stem}-", suffix=path.suffix)
        os.close(handle)
        write(Path(rescue))
        print(f"error: {option} {path}: {exc.strerror or exc}; the results are in {rescue}", file=sys.stderr)
        return False
