"""A run told as the paper tells its tests: each avoidance of an obstacle, and the occlusion avoidance the
robot starts with.

Section 4 recounts test 1 and test 2 episode by episode — the robot first avoids an occlusion while it
goes towards the target, μ_occ vanishes after about 30 iterations, μ_coll rises at each obstacle without
reaching 1, dynamical sequencing follows ξ0 round the second obstacle.  These functions measure those
episodes on the metrics' grid, for the claims of :mod:`vnav.study.claims`:

- an *avoidance* is a stretch of the run during which collision avoidance tracks one obstacle (the discrete
  variable ``coll_track``, set when an avoidance starts and cleared when it ends, in both automata);
- the *initial occlusion avoidance* is the stretch from the start during which occlusion avoidance has a
  weight (convex combination: μ_occ > 0; dynamical sequencing: the mode ``oa``).
"""

from __future__ import annotations

import numpy as np

from ..sensors import NONE


def tracked_obstacle(trace, grid) -> np.ndarray:
    """``coll_track`` at each instant of ``grid`` (NONE where nothing is tracked): the value of the segment
    that holds the instant (at an event, the segment that starts there)."""
    starts = np.array([segment.t0 for segment in trace.segments])
    held = np.array([int(segment.discrete.get("coll_track", NONE)) for segment in trace.segments])
    return held[np.clip(np.searchsorted(starts, grid, side="right") - 1, 0, len(starts) - 1)]


def _stretches(mask) -> list[tuple[int, int]]:
    """``(first, last + 1)`` of each run of True in ``mask``."""
    idx = np.flatnonzero(mask)
    if not len(idx):
        return []
    cuts = np.flatnonzero(np.diff(idx) > 1)
    return [(int(part[0]), int(part[-1]) + 1) for part in np.split(idx, cuts + 1)]


def avoidances(scenario, grid, tracked, mu_coll, on_xi0, dt: float) -> list[dict]:
    """Each avoidance, in order: the obstacle's name, when it starts and ends (s), the highest μ_coll in it
    (None for dynamical sequencing, which has no μ) and the time the robot follows ξ0 in it (``on_xi0``: the
    samples of :func:`vnav.study.metrics.on_envelope`)."""
    found = []
    change = np.flatnonzero(np.diff(tracked) != 0) + 1
    for first, end in zip(np.r_[0, change], np.r_[change, len(tracked)]):
        index = int(tracked[first])
        if index == NONE:
            continue
        peak = float(np.nanmax(mu_coll[first:end])) if np.isfinite(mu_coll[first:end]).any() else None
        found.append({"obstacle": scenario.obstacles[index].name, "start_s": float(grid[first]),
                      "end_s": float(grid[end - 1]), "peak_mu_coll": peak,
                      "on_xi0_s": float(dt * np.count_nonzero(on_xi0[first:end]))})
    return found


def initial_occlusion(scenario, grid, states, modes, mus) -> dict | None:
    """The occlusion avoidance the run starts with (None when it does not start with one): μ_occ and μ_coll
    at the start (nan for dynamical sequencing); ``alone_end_s``, when q̇_oa stops acting alone (μ_occ falls
    below 1 or μ_coll rises above 0; dynamical sequencing: the mode ``oa`` is left), and ``alone_nearer_m``,
    how much nearer to the landmark the base is then; ``end_s``, when occlusion avoidance has no weight any
    more (μ_occ back to 0), and ``nearer_m`` then.  An end that never comes is None, and its distance is the
    run's last."""
    mu_occ, mu_coll = mus[:, 0], mus[:, 1]
    dynamical = ~np.isfinite(mu_occ)
    in_oa = np.asarray(modes, dtype=object) == "oa"
    weighted = np.where(dynamical, in_oa, mu_occ > 0)
    alone = np.where(dynamical, in_oa, (mu_occ >= 1) & (mu_coll <= 0))
    if not len(weighted) or not weighted[0]:
        return None
    distance = np.hypot(*(states[:, :2] - np.array([scenario.landmark.x, scenario.landmark.y])).T)

    def ends(mask):
        stretch = _stretches(mask)[0] if mask[0] else (0, 0)
        last = min(stretch[1], len(grid) - 1)
        return (float(grid[last]) if stretch[1] < len(grid) else None), float(distance[0] - distance[last])

    (alone_end, alone_nearer), (end, nearer) = ends(alone), ends(weighted)
    return {"mu_occ_0": float(mu_occ[0]), "mu_coll_0": float(mu_coll[0]), "alone_end_s": alone_end,
            "alone_nearer_m": alone_nearer, "end_s": end, "nearer_m": nearer}
