"""Could any path have kept the landmark in view?  The room's side of a Remark-1 stop.

A Remark-1 stop says that the controller found no way past an occlusion, not that there is none.  Here the
floor is cut into square cells of :data:`CELL_M`; a cell is *free* where the body centred there is
farther than d- from every obstacle (outside every ξ-, which the method's collision avoidance is to keep
out of: a path that grazes an obstacle keeps nothing the paper asks for), and *in view* from a heading
where, with the camera panned onto the landmark's centre, every feature is inside the image, in front of
the landmark's face and farther than the models' ``lost_px`` (the threshold of Remark 1) from the image
sides and from every tall obstacle's silhouette (2.4.1, as :class:`vnav.batch.Batch` computes them).  The
headings are :data:`HEADINGS` evenly spaced ones: the camera sits off the base's centre (``Dx``, ``Cx``), so
where it sees from turns with the base.

A differential-drive base moves along its heading, forwards or backwards, and turns on the spot, and the
pan keeps the camera on the landmark; with headings 45° apart, driving along one moves the base to a
neighbouring cell.  So:

* if a sequence of such moves and turns takes the base from the start to the goal through free cells, with
  the landmark in view at each cell and heading it passes, some motion reaches the goal with the landmark
  in view all the way: the stop is the controller's;
* if the start and the goal are not joined even through free cells in view from *some* heading, moving
  as one likes, every motion loses the landmark on the way: the occlusion is the room's;
* otherwise the grid does not decide.

Both claims hold at the grid's resolution (a cell and a heading are judged at one point), not beyond it.
"""

from __future__ import annotations

import math

import numpy as np

#: the side of a cell (m)
CELL_M = 0.05
#: headings of the base sampled in each cell
HEADINGS = 8
#: around the start, the goal and the obstacles, the floor looked at (m)
MARGIN_M = 1.5
#: the verdicts
KEPT, LOST, UNDECIDED = "a path keeps it in view", "no path keeps it in view", "the grid does not decide"


def _context(scene):
    """The run's constants of ``scene`` (the models' parameters with the scenario's) and the models' lost_px."""
    from ..runner import load, scenario_params, strategy_model
    from ..system import Context
    params = dict(load(strategy_model("convex")).params)
    params.update(scenario_params(scene))
    return Context.from_params(params), float(params["lost_px"])


def goal_centre(scene) -> tuple[float, float]:
    """The base's centre with the camera at its goal (pan 0, as :meth:`Scenario.goal_clearance` puts it)."""
    position, phi = scene.goal_camera_pose()
    reach = scene.geometry.Dx + scene.geometry.Cx
    return float(position[0] - reach * math.cos(phi)), float(position[1] - reach * math.sin(phi))


def floor_grid(scene, cell: float = CELL_M) -> tuple[np.ndarray, np.ndarray]:
    """The cell centres: ``(xs, ys)``, over the start, the goal and the obstacles with :data:`MARGIN_M`, one
    of them on the start itself."""
    gx, gy = goal_centre(scene)
    x0, y0 = scene.start[0], scene.start[1]
    px = [x0, gx] + [o.x + s * o.radius for o in scene.obstacles for s in (-1, 1)]
    py = [y0, gy] + [o.y + s * o.radius for o in scene.obstacles for s in (-1, 1)]

    def axis(origin, values):
        low = math.floor((min(values) - MARGIN_M - origin) / cell)
        high = math.ceil((max(values) + MARGIN_M - origin) / cell)
        return origin + cell * np.arange(low, high + 1)
    return axis(x0, px), axis(y0, py)


def view_grids(scene, cell: float = CELL_M) -> dict:
    """``free`` (shape (len(ys), len(xs))) and ``seen`` (shape (HEADINGS, len(ys), len(xs)): the landmark in
    view with the base at heading ``2 pi k / HEADINGS``), boolean arrays, with the cell centres ``xs``, ``ys``."""
    from ..batch import Batch
    ctx, lost_px = _context(scene)
    xs, ys = floor_grid(scene, cell)
    X, Y = np.meshgrid(xs, ys)
    cx, cy = X.reshape(-1), Y.reshape(-1)
    centre = np.asarray(ctx.landmark_points, dtype=float)[:, :2].mean(axis=0)
    g = ctx.geometry
    seen = []
    for k in range(HEADINGS):
        theta = 2 * math.pi * k / HEADINGS
        # the pan that puts the camera, Cx ahead of the pan axis, on the line from the axis to the centre
        ax, ay = cx + g.Dx * math.cos(theta), cy + g.Dx * math.sin(theta)
        phi = np.arctan2(centre[1] - ay, centre[0] - ax)
        batch = Batch(ctx, np.column_stack([cx, cy, np.full_like(cx, theta), phi - theta]), {"side": 1})
        seen.append(_in_view(batch, scene, lost_px / scene.camera.focal_px))
        if k == 0:
            free = batch.true_clearance > scene.envelopes.d_minus
    return {"xs": xs, "ys": ys, "free": free.reshape(X.shape), "seen": np.array(seen).reshape((HEADINGS, *X.shape))}


def _in_view(batch, scene, lost: float) -> np.ndarray:
    """At each of ``batch``'s states: every feature in the image, before the landmark's face, and every danger
    of Remark 1 (the image sides, the tall obstacles' silhouettes) farther than ``lost`` (normalized)."""
    _, Yf, z = batch.image
    cx, cy, _ = batch.pose
    normal = scene.landmark.normal
    in_front = (cx - scene.landmark.x) * normal[0] + (cy - scene.landmark.y) * normal[1] > 0.0
    inside = (z > 1e-6).all(axis=1) & (np.abs(Yf) <= scene.camera.y_max).all(axis=1)
    _, d_occ, _, present, hides = batch.candidates
    nearest = np.where(present, d_occ, np.inf).min(axis=0)
    return in_front & inside & ~hides & (nearest > lost)


def _cell_of(xs, ys, point) -> tuple[int, int]:
    return int(np.abs(ys - point[1]).argmin()), int(np.abs(xs - point[0]).argmin())


def joined(region: np.ndarray, a: tuple[int, int], b: tuple[int, int]) -> bool:
    """Are cells ``a`` and ``b`` (row, column) joined through ``region`` (8-connected), both counted in it?"""
    from scipy.ndimage import label
    region = region.copy()
    region[a] = region[b] = True   # the robot is there (a cell is judged at its centre, the robot is not)
    labels, _ = label(region, structure=np.ones((3, 3), dtype=int))
    return bool(labels[a] == labels[b])


#: the neighbouring cell (row, column offset) the base reaches driving along heading k
STEPS = [(round(math.sin(2 * math.pi * k / HEADINGS)), round(math.cos(2 * math.pi * k / HEADINGS)))
         for k in range(HEADINGS)]


def _shifted(layer: np.ndarray, rows: int, columns: int) -> np.ndarray:
    """``layer`` moved by whole cells (what leaves the grid is dropped, nothing comes in)."""
    out = np.zeros_like(layer)
    h, w = layer.shape
    out[max(rows, 0):h + min(rows, 0), max(columns, 0):w + min(columns, 0)] = \
        layer[max(-rows, 0):h + min(-rows, 0), max(-columns, 0):w + min(-columns, 0)]
    return out


def _moves(reached: np.ndarray) -> np.ndarray:
    """The states one move (a turn, or a cell along the heading either way) from those of ``reached``."""
    grown = reached | np.roll(reached, 1, axis=0) | np.roll(reached, -1, axis=0)
    for k, (dr, dc) in enumerate(STEPS):
        grown[k] |= _shifted(reached[k], dr, dc) | _shifted(reached[k], -dr, -dc)
    return grown


def moves_from(ok: np.ndarray, start: tuple[int, int, int]) -> np.ndarray:
    """How many moves (:func:`_moves`) through the (heading, row, column) states of ``ok`` each is from
    ``start``: -1 where it is not reached."""
    reached = np.zeros_like(ok)
    reached[start] = ok[start]
    count = np.where(reached, 0, -1)
    n = 0
    while True:
        grown = _moves(reached) & ok
        n += 1
        new = grown & ~reached
        if not new.any():
            return count
        count[new] = n
        reached = grown


def path_back(count: np.ndarray, end: tuple[int, int, int]) -> list[tuple[int, int, int]]:
    """The states from the start to ``end`` one move apart, from the counts of :func:`moves_from`."""
    found = [end]
    while count[found[-1]] > 0:
        mark = np.zeros(count.shape, bool)
        mark[found[-1]] = True
        before = np.argwhere(_moves(mark) & (count == count[found[-1]] - 1))
        found.append(tuple(int(v) for v in before[0]))
    return found[::-1]


def _motions(grids: dict, start, goal) -> tuple[np.ndarray, list]:
    """:func:`moves_from` the start (heading 0, in view: the rooms' assumption) through the free states in view,
    and the goal's states it reaches."""
    xs, ys, free, seen = grids["xs"], grids["ys"], grids["free"], grids["seen"]
    a, b = _cell_of(xs, ys, start), _cell_of(xs, ys, goal)
    ok = seen & free[None]
    ok[(0, *a)] = True
    count = moves_from(ok, (0, *a))
    return count, [(k, *b) for k in range(HEADINGS) if count[(k, *b)] >= 0]


def kept_path(grids: dict, start, goal) -> list[tuple[int, int, int]] | None:
    """The (heading, row, column) states of a motion from ``start`` to ``goal`` that keeps the landmark in view
    out of every ξ-, fewest moves first; None if none."""
    count, ends = _motions(grids, start, goal)
    return path_back(count, min(ends, key=lambda e: count[e])) if ends else None


def verdict(grids: dict, start, goal) -> str:
    """:data:`KEPT`, :data:`LOST` or :data:`UNDECIDED` for the base's centre going from ``start`` to ``goal``."""
    if _motions(grids, start, goal)[1]:
        return KEPT
    xs, ys = grids["xs"], grids["ys"]
    if not joined(grids["free"] & grids["seen"].any(axis=0), _cell_of(xs, ys, start), _cell_of(xs, ys, goal)):
        return LOST
    return UNDECIDED


def room_verdict(scene, cell: float = CELL_M) -> str:
    """Could the landmark have been kept in view from the start to the goal of ``scene``?"""
    return verdict(view_grids(scene, cell), scene.start[:2], goal_centre(scene))
