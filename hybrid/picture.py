"""A readable picture of a mode graph with nothing but matplotlib: modes in layers, edges named, a legend.

A vnav automaton has 7 modes and 34 transitions, 19 of them self-loops; drawn with every guard and reset on
its edge, as Graphviz draws :func:`hybrid.graph.to_dot`, the picture is a line of labels thousands of pixels
wide.  Here the picture says what a reader looks for first — which modes lead to which — and the legend below
it says the rest:

- the modes in columns by their distance from the initial mode, terminal modes in the last column, each
  column ordered by the mean height of the modes that lead into it (fewer crossings);
- one arrow per ordered pair of modes, labelled with the names of its transitions, one per line; a pair
  joined both ways gets two arcs, bent apart;
- a mode's self-loops as a list under its box (``↻ sample_vs, sonar_vs, ...``) instead of stacked loops;
- a table of every transition: its modes, when it fires (guard and direction, period, condition) and
  its reset.
"""

from __future__ import annotations

import textwrap
from collections import defaultdict
from collections.abc import Mapping

import networkx as nx

from .model import Automaton
from .outputs import atomic_path
from .tasks import ENTRY_NOTE, enters_task

#: widths (characters) of the legend's columns and of a self-loop list
NAME_WIDTH, MODES_WIDTH, FIRES_WIDTH, RESET_WIDTH, LOOP_WIDTH = 22, 26, 58, 58, 30
#: distance between columns and between rows of modes (data units; an inch is about one unit)
COLUMN, ROW = 3.4, 2.2
#: the height of a line of the legend (inches, 7-point monospace)
LINE = 0.122


def layers(automaton: Automaton) -> dict:
    """The column of each mode: its distance from the initial mode, the terminal modes after all the
    others, a mode no path reaches after those."""
    graph = automaton.graph
    distance = nx.single_source_shortest_path_length(graph, automaton.initial_mode)
    living = [m for m, mode in automaton.modes.items() if not mode.terminal and m in distance]
    last = max((distance[m] for m in living), default=0) + 1
    column = {}
    for name, mode in automaton.modes.items():
        if name not in distance:
            column[name] = last + 1
        else:
            column[name] = max(last, distance[name]) if mode.terminal else distance[name]
    return column


def positions(automaton: Automaton) -> dict:
    """``(x, y)`` of each mode: x its column, y its place in the column (barycentre order)."""
    column = layers(automaton)
    by_column = defaultdict(list)
    for name in automaton.modes:   # the file's order, then the barycentres
        by_column[column[name]].append(name)
    y: dict = {}
    for c in sorted(by_column):
        names = by_column[c]
        def centre(name):
            sources = [y[s] for s, _ in automaton.graph.in_edges(name) if s in y and s != name]
            return sum(sources) / len(sources) if sources else 0.0
        names.sort(key=centre)
        for i, name in enumerate(names):
            y[name] = (len(names) - 1) / 2 - i
    return {name: (COLUMN * column[name], ROW * y[name]) for name in automaton.modes}


def _fires(tr) -> str:
    from .graph import conditions
    return "; ".join(conditions(tr, "{} = 0 {}", "priority {}")) or "at once"


def _reset(tr) -> str:
    from .graph import _source
    if not tr.reset:
        return ""
    if isinstance(tr.reset, Mapping):
        return ", ".join(f"{k} := {_source(v)}" for k, v in tr.reset.items())
    return _source(tr.reset)


def legend_rows(automaton: Automaton, firings=None) -> list[tuple[str, str, str, str]]:
    """``(name, "source → target", when it fires, reset)`` of each transition, in the file's order."""
    rows = []
    for source, target, key, data in automaton.graph.edges(keys=True, data=True):
        tr = data["transition"]
        name = tr.name + (f" ×{firings[key]}" if firings and key in firings else "")
        reset = _reset(tr)
        if enters_task(automaton, tr):
            reset = f"{reset}; {ENTRY_NOTE}" if reset else ENTRY_NOTE
        rows.append((name, f"{source} → {target}", _fires(tr), reset))
    order = {tr.name: i for i, tr in enumerate(automaton.transitions)}
    return sorted(rows, key=lambda row: order.get(row[0].split(" ×")[0], len(order)))


def _legend_lines(rows) -> list[str]:
    head = f"{'transition':{NAME_WIDTH}} {'modes':{MODES_WIDTH}} {'fires':{FIRES_WIDTH}} reset"
    lines = [head, "─" * (NAME_WIDTH + MODES_WIDTH + FIRES_WIDTH + RESET_WIDTH + 3)]
    for name, modes, fires, reset in rows:
        cells = [textwrap.wrap(text, width) or [""] for text, width in
                 ((name, NAME_WIDTH), (modes, MODES_WIDTH), (fires, FIRES_WIDTH), (reset, RESET_WIDTH))]
        for k in range(max(map(len, cells))):
            part = [c[k] if k < len(c) else "" for c in cells]
            lines.append(f"{part[0]:{NAME_WIDTH}} {part[1]:{MODES_WIDTH}} {part[2]:{FIRES_WIDTH}} {part[3]}")
    return lines


def _box(x, y, text, points, pad=0.03):
    """The box (inches, about data units here) a centred text of ``points`` takes."""
    lines = text.split("\n")
    half_w = 0.6 * points / 72 * max(map(len, lines)) / 2 + pad
    half_h = 1.25 * points / 72 * len(lines) / 2 + pad
    return (x - half_w, y - half_h, x + half_w, y + half_h)


def _overlaps(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


def _free_place(taken, text, start, end, bend):
    """Where on the arc from ``start`` to ``end`` (matplotlib's arc3: a quadratic Bézier whose control point is
    bent off the chord's middle) a label overlaps nothing drawn yet: the middle first, then further along
    either way; the middle when every place overlaps something."""
    (x0, y0), (x1, y1) = start, end
    cx, cy = (x0 + x1) / 2 + bend * (y1 - y0), (y0 + y1) / 2 - bend * (x1 - x0)
    def at(f):
        return ((1 - f) ** 2 * x0 + 2 * f * (1 - f) * cx + f * f * x1,
                (1 - f) ** 2 * y0 + 2 * f * (1 - f) * cy + f * f * y1)
    for f in (0.5, 0.6, 0.4, 0.7, 0.3, 0.78, 0.22, 0.84, 0.16):
        x, y = at(f)
        if not any(_overlaps(_box(x, y, text, 7, pad=0.04), other) for other in taken):
            return x, y
    return at(0.5)


def _modes(ax, automaton, where, loops, visits, times) -> list:
    """Draw each mode's box and its list of self-loops; the boxes they take (data units, about inches)."""
    from .graph import _node_label
    taken = []
    for name, (x, y) in where.items():
        mode = automaton.modes[name]
        style = dict(boxstyle="round,pad=0.45", fc="#e8f0fe" if name == automaton.initial_mode else "white",
                     ec="black", lw=2.2 if mode.terminal else 1.0)
        label = _node_label(name, automaton, visits, times)
        ax.text(x, y, label, ha="center", va="center", fontsize=10, bbox=style, zorder=3)
        taken.append(_box(x, y, label, 10, pad=0.12))
        if loops[name]:   # above a mode in the upper half, below one in the lower: away from the middle
            text = "\n".join(textwrap.wrap("↻ " + ", ".join(loops[name]), LOOP_WIDTH))
            up = y > 0
            ty = y + (0.32 if up else -0.32)
            ax.text(x, ty, text, ha="center", va="bottom" if up else "top", fontsize=7, color="#444444", zorder=3)
            height = _box(0, 0, text, 7)[3] * 2
            taken.append(_box(x, ty + (height / 2 if up else -height / 2), text, 7))
    return taken


def _edges(ax, where, pairs, taken) -> None:
    """Draw an arrow per ordered pair of modes, its transitions' names where nothing is drawn yet."""
    from matplotlib.patches import FancyArrowPatch
    for (source, target), names in pairs.items():
        bend = 0.22 if (target, source) in pairs else 0.08
        (x0, y0), (x1, y1) = where[source], where[target]
        ax.add_patch(FancyArrowPatch((x0, y0), (x1, y1), connectionstyle=f"arc3,rad={bend}", arrowstyle="-|>",
                                     mutation_scale=13, lw=1.0, color="#333333", shrinkA=22, shrinkB=22,
                                     zorder=1))
        text = "\n".join(names)
        lx, ly = _free_place(taken, text, (x0, y0), (x1, y1), bend)
        taken.append(_box(lx, ly, text, 7, pad=0.04))
        ax.text(lx, ly, text, ha="center", va="center", fontsize=7, zorder=2,
                bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="#bbbbbb", lw=0.5, alpha=0.95))


def draw(automaton: Automaton, path, fmt: str, run=None) -> None:
    """Write the picture (svg or png) to ``path``."""
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from .graph import run_statistics
    visits, times, firings = run_statistics(run)
    where = positions(automaton)
    loops, pairs = defaultdict(list), defaultdict(list)
    for source, target, key, _ in automaton.graph.edges(keys=True, data=True):
        name = key + (f" ×{firings[key]}" if key in firings else "")
        (loops[source] if source == target else pairs[(source, target)]).append(name)
    legend = _legend_lines(legend_rows(automaton, firings))
    xs, ys = [p[0] for p in where.values()], [p[1] for p in where.values()]
    # inches: the graph at about an inch per data unit, the legend at its line height, the title above both
    width = max(10.0, (max(xs) - min(xs)) + 3.2, 0.066 * len(legend[1]) + 0.3)
    graph_height = (max(ys) - min(ys)) + 2.2
    total = 0.5 + graph_height + LINE * len(legend) + 0.4
    fig = plt.figure(figsize=(width, total))
    fig.text(0.5, 1 - 0.25 / total, f"{automaton.name}: {len(automaton.modes)} modes, "
             f"{automaton.graph.number_of_edges()} transitions (the table says when each fires)", fontsize=11,
             ha="center", va="center")
    ax = fig.add_axes([0.0, 1 - (0.5 + graph_height) / total, 1.0, graph_height / total])
    _edges(ax, where, pairs, _modes(ax, automaton, where, loops, visits, times))
    ax.set_xlim(min(xs) - width / 2 + (max(xs) - min(xs)) / 2, max(xs) + width / 2 - (max(xs) - min(xs)) / 2)
    ax.set_ylim(min(ys) - 1.1, max(ys) + 1.1)
    ax.set_axis_off()
    fig.text(0.01, 1 - (0.5 + graph_height + 0.1) / total, "\n".join(legend), family="monospace", fontsize=7,
             va="top", ha="left", linespacing=1.2)
    with atomic_path(path) as temporary, matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "hybrid"}):
        # text as text (searchable, a tenth of the size) and no date: the same model gives the same bytes, so
        # a tracked picture changes only with its model
        fig.savefig(temporary, format=fmt, dpi=110, metadata={"Date": None} if fmt == "svg" else {})
    plt.close(fig)
