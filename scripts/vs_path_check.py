"""Visual servoing alone from test 2's start, written again from the paper's equations, against vnav's run.

An independent reading of eq (1)-(3) and (13), sharing no code with ``vnav``: the scenario is read with
PyYAML, the camera pose, the projection of the landmark's corners, the reduced interaction matrix and
eq (13)'s ``q̇ = -λ (L(s*)^+ L(s) J_r)^-1 L(s*)^+ (s - s*)`` are written out here with numpy and integrated by
scipy.  Eq (13) makes q̇ proportional to λ_vs, so the path is the same curve for every λ_vs, only run faster
or slower; what it shows is how near that curve takes the body to the obstacle O1, against d- of section 4
(dynamical sequencing enters collision avoidance only at d_coll <= d-, section 3.2.3).

    python scripts/vs_path_check.py                  # test 2, λ_vs 0.05 0.2 0.5
    python scripts/vs_path_check.py --compare        # and vnav's dynamical run of test 2 beside it

The robot geometry a scenario file leaves out is vnav's documented default (docs/scenarios.md).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import yaml
from scipy.integrate import solve_ivp

ROOT = Path(__file__).resolve().parents[1]
#: docs/scenarios.md: the platform's constants when a scenario does not give them (m)
GEOMETRY = {"Dx": 0.103, "Cx": 0.05, "Cy": 0.0, "camera_height": 0.4, "body_radius": 0.25}
FOCAL_PX = 554.3


def world(path: Path) -> dict:
    doc = yaml.safe_load(path.read_text())
    start = doc["robot"]["start"]
    lm = doc["landmark"]
    geometry = {**GEOMETRY, **doc["robot"].get("geometry", {})}
    facing = math.radians(lm.get("facing_deg", 180.0))
    half = lm.get("size", 0.3) / 2
    tangent = np.array([-math.sin(facing), math.cos(facing)])
    corners = [(lm["x"] + a * tangent[0], lm["y"] + a * tangent[1], lm.get("height", 0.4) + b)
               for a in (-half, half) for b in (-half, half)]
    goal = np.array([lm["x"], lm["y"]]) + doc["goal"]["distance"] * np.array([math.cos(facing), math.sin(facing)])
    return {"q0": np.array([start.get("x", 0.0), start.get("y", 0.0), math.radians(start.get("theta_deg", 0.0)),
                            math.radians(start.get("pan_deg", 0.0))]),
            "corners": corners, "goal": goal, "goal_heading": facing + math.pi, "geometry": geometry,
            "obstacles": doc.get("obstacles", []), "d_minus": doc["envelopes"]["distance_m"]["d_minus"]}


def camera(q, g):
    """The camera centre and heading: the pan axis Dx ahead of M, the centre (Cx, Cy) in the pan frame."""
    x, y, theta, pan = q
    phi = theta + pan
    px, py = x + g["Dx"] * math.cos(theta), y + g["Dx"] * math.sin(theta)
    return (px + g["Cx"] * math.cos(phi) - g["Cy"] * math.sin(phi),
            py + g["Cx"] * math.sin(phi) + g["Cy"] * math.cos(phi), phi)


def image(corners, cx, cy, phi, height):
    """Normalized (X down, Y left) and depth z of each corner (f = 1)."""
    out = []
    for wx, wy, wz in corners:
        z = (wx - cx) * math.cos(phi) + (wy - cy) * math.sin(phi)
        lateral = -(wx - cx) * math.sin(phi) + (wy - cy) * math.cos(phi)
        out.append(((height - wz) / z, lateral / z, z))
    return out


def interaction(points) -> np.ndarray:
    """Eq (2): per point the rows of L over the camera screw (V_y, V_z, Ω_x)."""
    rows = []
    for X, Y, z in points:
        rows.append([0.0, X / z, X * Y])
        rows.append([-1.0 / z, Y / z, 1.0 + Y * Y])
    return np.array(rows)


def J_r(pan, g) -> np.ndarray:
    """Eq (1)."""
    s, c = math.sin(pan), math.cos(pan)
    return np.array([[-s, g["Dx"] * c + g["Cx"], g["Cx"]], [c, g["Dx"] * s - g["Cy"], -g["Cy"]], [0.0, -1.0, -1.0]])


def servo(w: dict, lam: float, t_end: float = 400.0, goal_px: float = 0.5):
    """Eq (13) integrated from the start until every corner is within ``goal_px`` of its goal."""
    g = w["geometry"]
    gx, gy = w["goal"] - (g["Dx"] + g["Cx"]) * np.array([math.cos(w["goal_heading"]), math.sin(w["goal_heading"])])
    star = image(w["corners"], *camera((gx, gy, w["goal_heading"], 0.0), g), g["camera_height"])
    s_star = np.array([v for X, Y, _ in star for v in (X, Y)])
    L_star_pinv = np.linalg.pinv(interaction(star))

    def rate(t, q):
        pts = image(w["corners"], *camera(q, g), g["camera_height"])
        s = np.array([v for X, Y, _ in pts for v in (X, Y)])
        qdot = -lam * np.linalg.solve(L_star_pinv @ interaction(pts) @ J_r(q[3], g), L_star_pinv @ (s - s_star))
        v, w_, varpi = qdot
        return [v * math.cos(q[2]), v * math.sin(q[2]), w_, varpi]

    def arrived(t, q):
        pts = image(w["corners"], *camera(q, g), g["camera_height"])
        s = np.array([v for X, Y, _ in pts for v in (X, Y)])
        return np.max(np.hypot(*(s - s_star).reshape(-1, 2).T)) * FOCAL_PX - goal_px
    arrived.terminal = True
    return solve_ivp(rate, (0.0, t_end), w["q0"], events=arrived, rtol=1e-10, atol=1e-12, dense_output=True,
                     max_step=0.5 / lam)


def clearance(w: dict, path: np.ndarray) -> dict:
    """The least distance from the body to each obstacle's surface along ``path`` (rows x, y)."""
    r = w["geometry"]["body_radius"]
    return {o["name"]: float(np.min(np.hypot(path[:, 0] - o["x"], path[:, 1] - o["y"]) - o["radius"] - r))
            for o in w["obstacles"]}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=str(ROOT / "vnav" / "models" / "scenarios" / "test2.yaml"))
    parser.add_argument("--lambdas", type=float, nargs="+", default=[0.05, 0.2, 0.5])
    parser.add_argument("--compare", action="store_true", help="also run vnav's dynamical sequencing there")
    args = parser.parse_args(argv)
    w = world(Path(args.scenario))
    paths = {}
    for lam in args.lambdas:
        sol = servo(w, lam)
        ts = np.linspace(0.0, sol.t[-1], 20001)
        path = sol.sol(ts).T
        paths[lam] = path
        near = clearance(w, path)
        print(f"lambda_vs={lam:g}: arrived at {sol.t[-1]:.1f} s (lambda_vs * t = {lam * sol.t[-1]:.2f}); least "
              f"clearance " + ", ".join(f"{k} {v:.4f} m" for k, v in near.items()) + f"; d- = {w['d_minus']:g} m")
    first = paths[args.lambdas[0]]
    for lam, path in paths.items():   # the same curve: each point of one path lies on the first
        gap = max(float(np.min(np.hypot(first[:, 0] - px, first[:, 1] - py))) for px, py in path[::200, :2])
        print(f"lambda_vs={lam:g}: farthest point from the lambda_vs={args.lambdas[0]:g} path {gap:.2e} m")
    if args.compare:
        sys.path.insert(0, str(ROOT))
        import warnings
        warnings.simplefilter("ignore")
        from vnav.runner import run
        from vnav.study.metrics import run_metrics
        scene, trace = run(args.scenario, "dynamical")
        m = run_metrics(scene, trace, "dynamical")
        print(f"vnav, dynamical sequencing: {m['status']} at {m['t_final_s']:.1f} s, least clearance "
              f"{m['min_clearance_m']:.4f} m, time in each controller {m['time_in_controller_s']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
