"""Reading a YAML model file's values: each one located, each problem collected with its place.

:class:`Reader` is what :mod:`hybrid.loader` reads a model with: it checks a field's kind (a name, a number,
a mapping, an expression or a ``module:function`` reference, tags, the modes a transition leaves) and records
every problem found as ``(FILE:LINE:COL, message)``, so that one pass reports them all.
"""

from __future__ import annotations

import difflib
import math
import sys

from .errors import Location, ModelError, elide
from .expressions import ExpressionError, compile_expression, is_reference, resolve_callable, trusted_modules
from .model import is_number
from .yamlsource import LocatedDict, LocatedList, as_name, description_problem, kind_of

#: ``from: "*"``: every mode that is not terminal
EVERY_MODE = "*"


class _Unreadable:
    """What :meth:`Reader.function` gives for an expression that does not compile: it reads no names, so
    the checks of the whole model can still run (and report everything else) on a model that is rejected."""

    names = frozenset()

    def __call__(self, ns):  # pragma: no cover - a model with one is never built
        raise ModelError("this expression did not compile")


_FLOAT_MAX = sys.float_info.max


class Reader:
    """Collects located errors while the model is read."""

    def __init__(self, source: str, allow_modules=()):
        self.source = source
        self.errors: list[tuple[Location, str]] = []
        self.allowed = trusted_modules(allow_modules)

    def error(self, where: Location, message: str) -> None:
        self.errors.append((where, message))

    def where(self, container, key=None) -> Location:
        if isinstance(container, (LocatedDict, LocatedList)):
            return container.where(key)
        return Location(self.source, 0, 0)

    def name(self, container, default: str, what: str) -> str:
        """The ``name`` field of ``container`` as text (a number is taken as its digits), ``default`` without
        one; anything else is an error (a list would have been its Python repr)."""
        value = container.get("name", default)
        name = as_name(value)
        if name is None:
            self.error(self.where(container, "name"), f"field 'name' of {what} must be text, got {kind_of(value)}")
        return default if name is None else name

    def where_key(self, container, key) -> Location:
        if isinstance(container, LocatedDict):
            return container.where_key(key)
        return self.where(container)

    def mapping(self, container, key, what: str, required=False) -> LocatedDict | None:
        value = container.get(key) if isinstance(container, dict) else None
        if value is None:
            if required:
                self.error(self.where(container), f"missing field '{key}' ({what})")
            return None
        if not isinstance(value, dict):
            self.error(self.where(container, key), f"field '{key}' must be a mapping ({what}), "
                                                   f"got {kind_of(value)}")
            return None
        return value

    def description(self, container: dict, what: str) -> None:
        problem = description_problem(container.get("description"))
        if problem:
            self.error(self.where(container, "description"), f"{what}: {problem}")

    def unknown_keys(self, mapping: dict, allowed: set, what: str) -> None:
        for key in mapping:
            if key not in allowed:
                close = difflib.get_close_matches(str(key), sorted(allowed), n=1)
                hint = f"; did you mean '{close[0]}'?" if close else f"; allowed: {', '.join(sorted(allowed))}"
                self.error(mapping.where_key(key) if isinstance(mapping, LocatedDict) else self.where(mapping),
                           f"unknown field '{key}' in {what}{hint}")

    def function(self, container, key, what: str):
        """Compile an expression or resolve a reference; on error, record it and give an
        :class:`_Unreadable` in its place."""
        value = container[key]
        where = self.where(container, key)
        try:
            if is_reference(value):
                return resolve_callable(value, self.allowed, where)
            return compile_expression(value, where)
        except ExpressionError as exc:
            self.error(where, f"{what}: {exc}")
            return _Unreadable()

    def functions(self, container, key, what: str, wrong: str):
        """``container[key]`` (absent: empty) as a mode's flow or a transition's reset is written: one
        ``module:function`` reference, or a mapping of names to model functions (``{name: function}``, each
        one that reads named ``what of 'name'``); ``wrong`` is the error for anything else."""
        raw = container.get(key, {})
        if isinstance(raw, str) and is_reference(raw):
            return self.function(container, key, what)
        found = {}
        if isinstance(raw, dict):
            for name in raw:
                fn = self.function(raw, name, f"{what} of '{name}'")
                if fn is not None:
                    found[name] = fn
        else:
            self.error(self.where(container, key), wrong)
        return found

    def tags(self, body, what: str) -> frozenset:
        """A ``tags:`` field: a list of names (or one name)."""
        raw = body.get("tags", [])
        raw = [raw] if isinstance(raw, str) else raw
        if not isinstance(raw, list) or not all(isinstance(tag, str) and tag.strip() for tag in raw):
            self.error(self.where(body, "tags"), f"{what}: 'tags' is a list of names, e.g. tags: [switch], got "
                                                 f"{elide(body.get('tags'))}")
            return frozenset()
        return frozenset(tag.strip() for tag in raw)

    def sources(self, body, name: str, modes) -> list[str]:
        """The source modes of a transition: ``from: MODE``, ``from: [MODE, ...]`` or ``from: "*"`` (every mode
        that is not terminal, in declaration order).  With several, the name must hold ``{from}``, replaced by
        each source, so that each transition has a name of its own (``collide_{from}``)."""
        raw = body.get("from")
        if raw == EVERY_MODE:
            sources = [mode.name for mode in modes if not mode.terminal]
        elif isinstance(raw, list):
            sources = [str(item) for item in raw]
            if not sources or len(set(sources)) != len(sources):
                self.error(self.where(body, "from"), f"transition '{name}': 'from' lists no mode or one twice: "
                                                     f"{elide(raw)}")
        else:
            sources = [str(raw)]
        placeholder = "{from}" in name
        if len(sources) > 1 and not placeholder:
            self.error(self.where(body, "name"), f"transition '{name}' leaves {len(sources)} modes: its name must "
                                                 f"hold {{from}}, each source's name in its place (e.g. "
                                                 f"'{name}_{{from}}'), so that each of its transitions has its own")
        return sources

    def identifier(self, container, key) -> None:
        """An error unless ``key`` names a value expressions can read: a Python identifier, not starting with
        ``_`` (names out of users' reach), and not a keyword (``--csv=out.csv`` was a signal's name)."""
        import keyword
        if not (isinstance(key, str) and key.isidentifier()) or key.startswith("_") or keyword.iskeyword(key):
            self.error(self.where_key(container, key),
                       f"{elide(key)} is not a valid name (letters, digits, '_', not starting with '_', not a "
                       f"Python keyword)")

    def number(self, container, key, what: str, default=None, infinite=False):
        """A number; never nan, and ±inf (``.inf`` in YAML) only where ``infinite`` allows it."""
        value = container.get(key, default)
        if value is None:
            return None
        if not is_number(value):
            self.error(self.where(container, key), f"{what} must be a number, got {elide(value)}")
            return None
        try:
            number = float(value)
        except OverflowError:
            number = math.inf
        if number != number or (math.isinf(number) and not infinite):
            self.error(self.where(container, key), f"{what} must be a {'number' if infinite else 'finite number'}, "
                                                   f"got {elide(value)}")
            return None
        return number

    def value(self, container, key, what: str):
        """A literal value: number, bool or a list of numbers."""
        value = container[key]
        ok = isinstance(value, (bool, int, float)) or (
            isinstance(value, list) and all(is_number(v) for v in value))
        if not ok:
            self.error(self.where(container, key), f"{what} '{key}' must be a number, a bool or a list of numbers, "
                                                   f"got {elide(value)}")
            return 0.0
        items = value if isinstance(value, list) else [value]
        if any(isinstance(v, int) and not isinstance(v, bool) and abs(v) > _FLOAT_MAX for v in items):
            self.error(self.where(container, key), f"{what} '{key}': an integer past the range of floats "
                                                   f"(+-{_FLOAT_MAX:.3g}); write .inf for an unbounded value")
            return 0.0
        if any(v != v for v in items):
            self.error(self.where(container, key), f"{what} '{key}' cannot be .nan (no comparison holds for it); "
                                                   f".inf is allowed")
            return 0.0
        return list(value) if isinstance(value, list) else value
