"""Mode graphs: export to DOT, Mermaid, GraphML, SVG and PNG (pictures: :mod:`hybrid.picture`, or Graphviz).

The graph is ``automaton.graph`` (a :class:`networkx.MultiDiGraph`); these
functions only format it.  Each edge is labelled with the transition's name,
guard and direction (``↑`` rising, ``↓`` falling, ``↕`` either), its ``when``
condition in brackets and its reset after a slash.  Given a run (a
:class:`~hybrid.trace.Trace` or the dict of its JSON), nodes show visits and
time spent and edges show how often they fired.

>>> from hybrid import load_model
>>> m = load_model("m.yaml", text="states: [x]\\nmodes: {a: {flow: {x: '1'}}, b: {}}\\n"
...     "transitions: [{name: go, from: a, to: b, guard: x - 1, direction: rising}]\\n"
...     "initial: {mode: a, state: {x: 0}}")
>>> print(to_mermaid(m).splitlines()[2])
    a --> b : go [x - 1 ↑]
"""

from __future__ import annotations

import shutil
import subprocess
from collections import Counter
from collections.abc import Mapping
from pathlib import Path

import networkx as nx

from .model import Automaton, Transition
from .outputs import atomic_path, write_text
from .tasks import ENTRY_NOTE, enters_task

ARROWS = {1: "↑", -1: "↓", 0: "↕"}


def _source(fn) -> str:
    return getattr(fn, "source", None) or getattr(fn, "__name__", "f")


def conditions(tr: Transition, guard: str = "[{} {}]", priority: str = "prio {}") -> list[str]:
    """When a transition fires, in words: its period, its guard (``guard`` formats the guard's text and the
    arrow of its direction), its ``when`` and its priority."""
    parts = []
    if tr.is_clock:
        parts.append(f"every {tr.period} s" if isinstance(tr.period, str) else f"every {tr.period:g} s")
    if tr.guard is not None:
        parts.append(guard.format(_source(tr.guard), ARROWS[tr.direction]))
    if tr.when is not None:
        parts.append(f"when {_source(tr.when)}")
    if tr.priority:
        parts.append(priority.format(tr.priority))
    return parts


def transition_label(tr: Transition, resets: bool = True, task_entry: bool = False) -> str:
    """One-line description of a transition (``task_entry``: it sets its target's task, said after the reset)."""
    parts = [tr.name, *conditions(tr)]
    if resets and (tr.reset or task_entry):
        done = []
        if isinstance(tr.reset, Mapping):
            done += [f"{k} := {_source(v)}" for k, v in tr.reset.items()]
        elif tr.reset:
            done.append(_source(tr.reset))
        parts.append("/ " + ", ".join(done + ([ENTRY_NOTE] if task_entry else [])))
    return " ".join(parts)


def run_statistics(run) -> tuple[dict, dict, Counter]:
    """Visits per mode, time per mode and firings per transition of a run."""
    if run is None:
        return {}, {}, Counter()
    data = run.to_dict() if hasattr(run, "to_dict") else run
    visits: Counter = Counter()
    for stay in data.get("timeline", []):
        visits[stay["mode"]] += 1
    firings = Counter(e["name"] for e in data.get("events", []))
    return dict(visits), dict(data.get("time_in_modes", {})), firings


def _edges(automaton: Automaton, firings, resets: bool):
    """``(source, target, label)`` of every transition, with its firing count."""
    for source, target, key, data in automaton.graph.edges(keys=True, data=True):
        label = transition_label(data["transition"], resets, enters_task(automaton, data["transition"]))
        if key in firings:
            label += f" ×{firings[key]}"
        yield source, target, label


def _node_label(name: str, automaton: Automaton, visits, times) -> str:
    label = name
    if automaton.modes[name].terminal:
        label += " (terminal)"
    if name in visits or name in times:
        label += f"\nvisits {visits.get(name, 0)}, {times.get(name, 0.0):.3g} s"
    return label


def to_dot(automaton: Automaton, run=None, resets: bool = True) -> str:
    """Graphviz DOT text of the mode graph."""
    visits, times, firings = run_statistics(run)

    def quote(text: str) -> str:
        return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'

    start = "__start"   # the initial arrow's tail: a node of its own, whatever the modes are called
    while start in automaton.modes:
        start += "_"
    lines = [f"digraph {quote(automaton.name)} {{", "  rankdir=LR;",
             '  node [shape=box, style="rounded", fontname="Helvetica"];',
             '  edge [fontname="Helvetica", fontsize=10];',
             f'  {quote(start)} [shape=point, label=""];',
             f"  {quote(start)} -> {quote(automaton.initial_mode)};"]
    for name in automaton.graph.nodes:
        shape = ', peripheries=2' if automaton.modes[name].terminal else ""
        lines.append(f"  {quote(name)} [label={quote(_node_label(name, automaton, visits, times))}{shape}];")
    for source, target, label in _edges(automaton, firings, resets):
        lines.append(f"  {quote(source)} -> {quote(target)} [label={quote(label)}];")
    lines.append("}")
    return "\n".join(lines) + "\n"


#: words Mermaid's state-diagram lexer takes as keywords at the start of a statement, whatever follows
#: (``defaultMode`` lexes as ``default`` + ``Mode``), case-insensitive; and those it takes as keywords
#: when a space follows (``state --> b`` opens a state declaration)
MERMAID_PREFIX_WORDS = ("default", "click", "href")
MERMAID_WORDS = ("state", "note", "class", "classdef", "style", "scale", "statediagram", "direction", "hide",
                 "end")


def mermaid_ids(names) -> dict:
    """A Mermaid state id for each mode name: the name itself where Mermaid reads it as an id, else
    ``mode_<i>`` (made unique), shown with the name as its label."""
    def plain(name: str) -> bool:
        low = name.lower()
        return (name.isidentifier() and low not in MERMAID_WORDS
                and not any(low.startswith(word) for word in MERMAID_PREFIX_WORDS))
    names = list(names)
    ids = {name: name for name in names if plain(name)}
    taken = set(ids.values())
    for i, name in enumerate(names):
        if name not in ids:
            ident = f"mode_{i}"
            while ident in taken:
                ident += "_"
            ids[name] = ident
            taken.add(ident)
    return {name: ids[name] for name in names}


#: characters a Mermaid label cannot hold as they are (a quote ends a state's label, ``#`` starts an entity
#: code, ``:`` and ``;`` end a statement, ``<`` ``>`` are read as markup), written as entity codes
_MERMAID_ESCAPES = str.maketrans({"#": "#35;", ";": "#59;", '"': "#quot;", "<": "#lt;", ">": "#gt;",
                                  ":": "#58;", "\n": " "})


def _mermaid_text(text: str) -> str:
    return text.translate(_MERMAID_ESCAPES)


def to_mermaid(automaton: Automaton, run=None, resets: bool = True) -> str:
    """Mermaid ``stateDiagram-v2`` text, for Markdown docs."""
    visits, times, firings = run_statistics(run)
    ids = mermaid_ids(automaton.modes)
    lines = ["stateDiagram-v2", f"    [*] --> {ids[automaton.initial_mode]}"]
    edges = list(_edges(automaton, firings, resets))
    linked = {automaton.initial_mode} | {mode for source, target, _ in edges for mode in (source, target)}
    for name, ident in ids.items():
        label = _node_label(name, automaton, visits, times)
        if label != name or ident != name:
            lines.append(f"    state \"{_mermaid_text(label)}\" as {ident}")
        elif name not in linked:   # a mode no transition reaches or leaves is shown all the same
            lines.append(f"    {ident}")
    for source, target, label in edges:
        lines.append(f"    {ids[source]} --> {ids[target]} : {_mermaid_text(label)}")
    for name, mode in automaton.modes.items():
        if mode.terminal:
            lines.append(f"    {ids[name]} --> [*]")
    return "\n".join(lines) + "\n"


def to_graphml(automaton: Automaton, path, run=None) -> None:
    """GraphML file with string attributes for labels (and run counts)."""
    visits, times, firings = run_statistics(run)
    graph = nx.MultiDiGraph(name=automaton.name)
    for name, mode in automaton.modes.items():
        graph.add_node(name, terminal=mode.terminal, initial=(name == automaton.initial_mode),
                       visits=int(visits.get(name, 0)), time=float(times.get(name, 0.0)))
    for source, target, key, data in automaton.graph.edges(keys=True, data=True):
        tr = data["transition"]
        graph.add_edge(source, target, key=key, name=tr.name, label=transition_label(tr),
                       guard=_source(tr.guard) if tr.guard is not None else "",
                       priority=int(tr.priority), firings=int(firings.get(key, 0)))
    if hasattr(path, "write"):   # a stream
        nx.write_graphml(graph, path)
        return
    with atomic_path(path) as temporary:
        nx.write_graphml(graph, temporary)


#: the pictures :func:`render` draws: ``layered`` (:mod:`hybrid.picture`, matplotlib alone: modes in columns,
#: edges named, a table of what each transition does) or ``graphviz`` (Graphviz's ``dot`` on :func:`to_dot`,
#: every label on its edge; the ``dot`` program must be installed)
RENDERERS = ("layered", "graphviz")


def render(automaton: Automaton, path, fmt: str | None = None, run=None, resets: bool = True,
           renderer: str = "layered") -> str:
    """Write an SVG or PNG picture; returns the renderer used (:data:`RENDERERS`).  The layered picture needs
    nothing but matplotlib, so a model gives the same picture on every machine."""
    path = Path(path)
    fmt = (fmt or path.suffix.lstrip(".")).lower()
    if fmt not in ("svg", "png"):
        raise ValueError(f"render writes svg or png, not {fmt!r}")
    if renderer not in RENDERERS:
        raise ValueError(f"renderer {renderer!r}: choose {' or '.join(RENDERERS)}")
    if renderer == "graphviz":
        dot = shutil.which("dot")
        if not dot:
            raise ValueError("renderer graphviz: Graphviz's 'dot' program is not on PATH (install Graphviz, e.g. "
                             "apt install graphviz or brew install graphviz), or draw the layered picture, "
                             "which needs nothing but matplotlib")
        with atomic_path(path) as temporary:
            subprocess.run([dot, f"-T{fmt}", "-o", str(temporary)], input=to_dot(automaton, run, resets).encode(),
                           check=True, capture_output=True)
        return "graphviz"
    from .picture import draw
    draw(automaton, path, fmt, run)
    return "layered"


def export(automaton: Automaton, path, fmt: str, run=None, renderer: str = "layered") -> str:
    """Write the mode graph in ``fmt`` (dot, mermaid, graphml, svg, png) to the file ``path``, or to a binary
    stream (``sys.stdout.buffer``; not for the images); returns the format, or the renderer of an image
    (``renderer``: :data:`RENDERERS`)."""
    fmt = fmt.lower()
    stream = hasattr(path, "write")
    if fmt in ("dot", "mermaid"):
        text = (to_dot if fmt == "dot" else to_mermaid)(automaton, run)
        if stream:
            path.write(text.encode("utf-8"))
        else:
            write_text(path, text)
    elif fmt == "graphml":
        to_graphml(automaton, path, run)
    elif fmt in ("svg", "png"):
        if stream:
            raise ValueError(f"{fmt} is an image: it is written to a file, not to a stream")
        return render(automaton, path, fmt, run, renderer=renderer)
    else:
        raise ValueError(f"unknown format {fmt!r}; choose dot, mermaid, graphml, svg or png")
    return fmt
