"""Reading YAML safely while remembering where every value came from.

Only :class:`yaml.SafeLoader` constructors are used, so tags such as
``!!python/object`` are refused before any object exists.  Mappings come
back as :class:`LocatedDict` and sequences as :class:`LocatedList`, which
know the location of each key and item; scalars are plain Python values.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from .errors import Location, ModelError


class LocatedDict(dict):
    """A dict that remembers where it and each of its keys and values stand."""

    location: Location
    key_locations: dict
    value_locations: dict

    def __init__(self, *args, location: Location | None = None, **kwargs):
        super().__init__(*args, **kwargs)
        # one made in code (a missing section's stand-in) stands where it is given, at no key
        self.location = Location() if location is None else location
        self.key_locations, self.value_locations = {}, {}

    def where(self, key=None) -> Location:
        """Location of the value of ``key`` (of the mapping itself if None)."""
        if key is None:
            return self.location
        return self.value_locations.get(key, self.key_locations.get(key, self.location))

    def where_key(self, key) -> Location:
        return self.key_locations.get(key, self.location)


class LocatedList(list):
    """A list that remembers where it and each item stand."""

    location: Location
    item_locations: list

    def where(self, index=None) -> Location:
        if index is None or index >= len(self.item_locations):
            return self.location
        return self.item_locations[index]


def kind_of(value) -> str:
    """What a YAML value is, in the file's terms (a list, not a LocatedList)."""
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list):
        return "a list"
    if isinstance(value, str):
        return "text"
    return type(value).__name__


def as_name(value) -> str | None:
    """A ``name`` field's value as text (a number is taken as its digits), None for anything else: str() of
    a list or a mapping would be its Python repr."""
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        return None
    return str(value)


def description_problem(value) -> str | None:
    """What is wrong with a ``description`` field's value (free text, or absent), None if nothing: a mapping
    or a list there is most likely fields indented under it by mistake."""
    if value is None or isinstance(value, str):
        return None
    return f"'description' is free text, got {kind_of(value)} (fields indented under it?)"


_BOOL = re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$")
#: YAML 1.2 (core schema) floats: a dot or an exponent (1.5, .5, 1., 1e-3, 2E5, -1e+2), or .inf, .nan
_FLOAT = re.compile(r"""^(?:[-+]?(?:[0-9]+\.[0-9]*|\.[0-9]+)(?:[eE][-+]?[0-9]+)?
                        |[-+]?[0-9]+[eE][-+]?[0-9]+
                        |[-+]?\.(?:inf|Inf|INF)
                        |\.(?:nan|NaN|NAN))$""", re.X)


def _location(file: str, mark) -> Location:
    return Location(file, mark.line + 1, mark.column + 1)


#: libyaml's parser where PyYAML has it (about 5 times faster on a model file); the construction, and so every
#: check of a value, is the same Python code on both
_FAST_BASE = getattr(yaml, "CSafeLoader", None)


def _make_loader(file: str, base=yaml.SafeLoader):
    class Loader(base):
        pass

    # YAML 1.2 booleans: only true/false.  YAML 1.1 would read the mode names
    # 'on', 'off', 'yes', 'no' as booleans.
    # and YAML 1.2 floats: 1e-3 is a number (YAML 1.1 wants a dot and a signed exponent, 1.0e-3, and read
    # 1e-3 as the text '1e-3', which every numeric field then refused)
    Loader.yaml_implicit_resolvers = {
        first: [(tag, regexp) for tag, regexp in resolvers
                if tag not in ("tag:yaml.org,2002:bool", "tag:yaml.org,2002:float")]
        for first, resolvers in yaml.SafeLoader.yaml_implicit_resolvers.items()
    }
    Loader.add_implicit_resolver("tag:yaml.org,2002:bool", _BOOL, list("tTfF"))
    Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT, list("-+0123456789."))

    def construct_mapping(loader, node, deep=False):
        result = LocatedDict(location=_location(file, node.start_mark))
        explicit = sum(1 for key_node, _ in node.value if key_node.tag != _MERGE)
        loader.flatten_mapping(node)   # the pairs of '<<: *anchor' first, then the mapping's own
        merged = len(node.value) - explicit
        from_merge = set()   # keys that came from a '<<' merge: the mapping's own key of that name wins
        for index, (key_node, value_node) in enumerate(node.value):
            key = loader.construct_object(key_node, deep=True)
            try:
                hash(key)
            except TypeError:
                raise ModelError("a mapping key must be a plain value", _location(file, key_node.start_mark)) from None
            if key in result and key not in from_merge:
                raise ModelError(f"duplicate key {key!r} (first at line {result.key_locations[key].line})",
                                 _location(file, key_node.start_mark))
            from_merge.discard(key)
            if index < merged:
                from_merge.add(key)
            result[key] = loader.construct_object(value_node, deep=True)
            result.key_locations[key] = _location(file, key_node.start_mark)
            result.value_locations[key] = _location(file, value_node.start_mark)
        return result

    _MERGE = "tag:yaml.org,2002:merge"

    def construct_sequence(loader, node, deep=False):
        result = LocatedList(loader.construct_object(child, deep=True) for child in node.value)
        result.location = _location(file, node.start_mark)
        result.item_locations = [_location(file, child.start_mark) for child in node.value]
        return result

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, construct_mapping)
    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, construct_sequence)
    return Loader


#: the cost of a file once its aliases are expanded, in values plus characters of text: YAML lets an alias
#: repeat a piece written once, and nine lines of aliases of aliases stand for a billion values, which any use
#: of them (a message quoting one, a walk over them) would spend hours and all the memory on; an alias of a long
#: text costs its length at each use (40 aliases of one 100k-character expression took 74 s to check).  A model
#: written out costs a few tens of thousands.  A module attribute, which a user may raise before loading.
MAX_EXPANDED_VALUES = 2_000_000


def expanded_size(data) -> int:
    """What ``data`` costs with every alias written out (each shared piece counted once per use): one per
    value, plus the length of each text, computed once per distinct piece, so in time linear in the file."""
    sizes: dict[int, int] = {}
    stack = [(data, False)]
    while stack:
        item, children_done = stack.pop()
        if id(item) in sizes:
            continue
        children = list(item.values()) if isinstance(item, dict) else list(item) if isinstance(item, list) else []
        if children_done or not children:
            own = 1 + (len(item) if isinstance(item, str) else 0)
            sizes[id(item)] = own + sum(sizes[id(child)] for child in children)
        else:
            stack.append((item, True))
            stack.extend((child, False) for child in children if id(child) not in sizes)
    return sizes[id(data)]


def _check_expansion(data, name: str) -> None:
    size = expanded_size(data)
    if size <= MAX_EXPANDED_VALUES:
        return
    where, field = Location(name, 0, 0), "the file"
    if isinstance(data, LocatedDict):   # the largest field, at its place
        size, key = max(((expanded_size(value), key) for key, value in data.items()), key=lambda pair: pair[0])
        where, field = data.value_locations[key], f"field {key!r}"
    raise ModelError(f"{field} stands, through YAML aliases, for {size:,} values and characters, more than "
                     f"MAX_EXPANDED_VALUES = {MAX_EXPANDED_VALUES:,} (hybrid.yamlsource): write it out, or alias "
                     f"only pieces that are used a few times", where)


def load_yaml(source: str | Path, text: str | None = None) -> Any:
    """Parse a YAML file (or ``text`` named ``source``) into located data.

    Raises
    ------
    ModelError
        On a syntax error, an unsafe tag, a duplicate key, or a file that
        cannot be read, with ``FILE:LINE:COL``.
    """
    name = str(source)
    if text is None:
        try:
            raw = Path(source).read_bytes()
        except OSError as exc:
            raise ModelError(f"cannot read the file: {exc.strerror}", Location(name, 0, 0)) from None
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:   # at the line and column of the first byte that is not UTF-8
            line_start = raw.rfind(b"\n", 0, exc.start) + 1
            where = Location(name, raw.count(b"\n", 0, exc.start) + 1, exc.start - line_start + 1)
            raise ModelError(f"the file is not UTF-8 text (byte 0x{raw[exc.start]:02x} here); save it as UTF-8",
                             where) from None
    if _FAST_BASE is not None:
        try:
            data = yaml.load(text, Loader=_make_loader(name, _FAST_BASE))  # noqa: S506 - a safe loader subclass
        except Exception:   # noqa: BLE001 - read again by the Python parser, whose messages the errors quote
            pass
        else:
            _check_expansion(data, name)
            return data
    try:
        data = yaml.load(text, Loader=_make_loader(name))  # noqa: S506 - the loader is a SafeLoader subclass
    except RecursionError:
        raise ModelError("the file nests lists or mappings too deeply to be read (a model needs a few levels)",
                         Location(name, 0, 0)) from None
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = _location(name, mark) if mark is not None else Location(name, 0, 0)
        problem = exc.problem or "invalid YAML"
        if "could not determine a constructor" in str(problem):
            problem = f"{problem}; tags such as !!python/... are refused, write plain values"
        raise ModelError(problem, where) from None
    except yaml.YAMLError as exc:
        raise ModelError(f"invalid YAML: {exc}", Location(name, 0, 0)) from None
    _check_expansion(data, name)
    return data
