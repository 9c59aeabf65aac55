"""``extends: OTHER.yaml``: a model that is another one with some of its parts changed.

The child's data is merged onto the parent's (itself perhaps a child): a mapping merges key by key, a key
given ``null`` is removed, any other value replaces the parent's; ``transitions`` merge by ``name`` (an
entry whose name is the parent's changes that entry, field by field; a new name is added at the end).
Every value keeps the location it was written at, so an error in an inherited part names the parent's
file and line.  The parent is a path relative to the child's folder, or a built-in model's name.
"""

from __future__ import annotations

from pathlib import Path

from .errors import Location, ModelError
from .yamlsource import LocatedDict, LocatedList, load_yaml

#: parents a chain of ``extends`` may climb (a cycle is reported before this)
MAX_DEPTH = 8


def resolve_extends(data, source: str, depth: int = 0, seen: tuple = ()):
    """``data`` of a model file with its ``extends`` merged in (the key itself removed); data without it as is."""
    if not isinstance(data, LocatedDict) or "extends" not in data:
        return data
    where = data.where("extends")
    parent_name = data["extends"]
    if not isinstance(parent_name, str) or not parent_name.strip():
        raise ModelError(f"'extends' names the model this one changes (a file, or a built-in name), got "
                         f"{parent_name!r}", where)
    from .loader import builtin_path, examples
    base = Path(source).parent
    candidate = base / parent_name if not Path(parent_name).is_absolute() else Path(parent_name)
    try:
        path = candidate if candidate.exists() else builtin_path(parent_name, examples, "model")
        if not Path(path).exists():
            raise FileNotFoundError(f"{parent_name}: no such file beside {Path(source).name}")
    except FileNotFoundError as exc:
        raise ModelError(f"'extends': {exc}", where) from None
    except OSError as exc:   # a name no file system takes (too long, a NUL): no such model either
        raise ModelError(f"'extends': {parent_name[:80]!r}{'...' if len(parent_name) > 80 else ''} names no "
                         f"file ({exc.strerror}); give the parent model's file, beside this one", where) from None
    key = str(Path(path).resolve())
    if key in seen:
        raise ModelError(f"'extends' makes a cycle: {' -> '.join(map(str, (*seen, key)))}", where)
    if depth >= MAX_DEPTH:
        raise ModelError(f"'extends' climbs more than {MAX_DEPTH} models", where)
    parent = resolve_extends(load_yaml(str(path)), str(path), depth + 1, (*seen, key))
    if not isinstance(parent, LocatedDict):
        raise ModelError(f"'extends': {path} is not a model (a YAML mapping)", where)
    child = LocatedDict({k: v for k, v in data.items() if k != "extends"}, location=data.location)
    child.key_locations = {k: v for k, v in data.key_locations.items() if k != "extends"}
    child.value_locations = {k: v for k, v in data.value_locations.items() if k != "extends"}
    return _merge(_copy(parent), child)


def _copy(value):
    """A deep copy that keeps locations (a piece YAML aliased twice becomes two, changed apart)."""
    if isinstance(value, LocatedDict):
        result = LocatedDict({k: _copy(v) for k, v in value.items()}, location=value.location)
        result.key_locations, result.value_locations = dict(value.key_locations), dict(value.value_locations)
        return result
    if isinstance(value, LocatedList):
        result = LocatedList(_copy(v) for v in value)
        result.location, result.item_locations = value.location, list(value.item_locations)
        return result
    return value


def _merge(parent, child, field: str = ""):
    if not (isinstance(parent, dict) and isinstance(child, dict)):
        return child
    for key, value in child.items():
        if value is None:
            parent.pop(key, None)
            parent.key_locations.pop(key, None)
            parent.value_locations.pop(key, None)
            continue
        if field == "" and key == "transitions" and isinstance(value, list) and isinstance(parent.get(key), list):
            parent[key] = _merge_transitions(parent[key], value)
        elif key in parent and isinstance(parent[key], dict) and isinstance(value, dict):
            parent[key] = _merge(parent[key], value, f"{field}.{key}")
        else:
            parent[key] = value
        parent.key_locations[key] = child.key_locations.get(key, child.location)
        if key in child.value_locations:
            parent.value_locations[key] = child.value_locations[key]
    return parent


def _merge_transitions(parent: LocatedList, child: list) -> LocatedList:
    """The parent's transitions with the child's merged in by name, new ones at the end."""
    by_name = {entry.get("name"): i for i, entry in enumerate(parent) if isinstance(entry, dict)}
    for index, entry in enumerate(child):
        name = entry.get("name") if isinstance(entry, dict) else None
        where = child.where(index) if isinstance(child, LocatedList) else Location()
        if name in by_name:
            parent[by_name[name]] = _merge(parent[by_name[name]], entry, "transition")
        else:
            parent.append(entry)
            parent.item_locations.append(where)
    return parent
