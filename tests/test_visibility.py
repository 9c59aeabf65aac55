"""vnav.study.visibility: could any motion have kept the landmark in view?  Checked against the sensing of one
state at a time (vnav.sensors, vnav.camera) and against networkx's graphs, both independent of the arrays."""

import math

import networkx as nx
import numpy as np
import pytest

from vnav.camera import project, visible
from vnav.robot import camera_pose
from vnav.scenario import load_scenario
from vnav.sensors import occlusion_candidates, proximity_exact
from vnav.study import visibility as V
from vnav.study.rooms import START_OCCLUSION_PX, Knobs, generate

LOST_PX = 0.5   # the models' lost_px (vnav_base.yaml), read by the module from the model itself


def rooms(count, seed, knobs):
    return [load_scenario(f"{name}.yaml", text=text) for name, text in generate(count, seed, knobs)]


def scalar_state(scene, x, y, theta) -> tuple[bool, bool]:
    """(out of every ξ-, landmark in view) at one state, by the one-state sensing the controllers use."""
    g = scene.geometry
    obstacles = [(o.x, o.y, o.radius, o.height) for o in scene.obstacles]
    free = proximity_exact(x, y, theta, obstacles, g.body_radius).d_coll > scene.envelopes.d_minus
    centre = scene.landmark.points()[:, :2].mean(axis=0)
    phi = math.atan2(centre[1] - (y + g.Dx * math.sin(theta)), centre[0] - (x + g.Dx * math.cos(theta)))
    position, phi = camera_pose(np.array([x, y, theta, phi - theta]), g)
    X, Y, z = project(scene.landmark.points(), position, phi, g.camera_height)
    normal = scene.landmark.normal
    front = (position[0] - scene.landmark.x) * normal[0] + (position[1] - scene.landmark.y) * normal[1] > 0
    if not (front and np.all(visible(X, Y, z, scene.camera))):
        return free, False
    found = occlusion_candidates(Y, z, obstacles, position, phi, scene.camera.y_max,
                                 float(np.min(scene.landmark.points()[:, 2])))
    return free, all(c.d_occ * scene.camera.focal_px > LOST_PX and not c.occluded for c in found)


def test_the_grids_are_the_one_state_sensing_at_every_sampled_state():
    scene = rooms(1, 4, Knobs(clear_px=START_OCCLUSION_PX))[0]
    grids = V.view_grids(scene, 0.1)
    rng = np.random.default_rng(0)
    for _ in range(300):
        k, r, c = (int(rng.integers(n)) for n in grids["seen"].shape)
        free, seen = scalar_state(scene, grids["xs"][c], grids["ys"][r], 2 * math.pi * k / V.HEADINGS)
        assert grids["free"][r, c] == free and grids["seen"][k, r, c] == seen


def test_joined_is_connectivity_through_the_region():
    rng = np.random.default_rng(1)
    for _ in range(20):
        region = rng.random((12, 15)) < 0.55
        graph = nx.Graph()
        graph.add_nodes_from(map(tuple, np.argwhere(region)))
        for r, c in np.argwhere(region):
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    if (dr or dc) and 0 <= r + dr < 12 and 0 <= c + dc < 15 and region[r + dr, c + dc]:
                        graph.add_edge((r, c), (r + dr, c + dc))
        a, b = (0, 0), (11, 14)
        graph.add_node(a), graph.add_node(b)
        for cell in (a, b):   # counted in the region, as joined() counts them
            for dr in (-1, 0, 1):
                for dc in (-1, 0, 1):
                    r, c = cell[0] + dr, cell[1] + dc
                    if 0 <= r < 12 and 0 <= c < 15 and (region[r, c] or (r, c) in (a, b)) and (r, c) != cell:
                        graph.add_edge(cell, (r, c))
        assert V.joined(region, a, b) == nx.has_path(graph, a, b)


def test_the_base_moves_along_its_heading_and_turns_on_the_spot():
    ok = np.zeros((V.HEADINGS, 3, 6), bool)
    ok[0, 1, :] = True            # a corridor along +x, driven at heading 0
    assert V.moves_from(ok, (0, 1, 0))[0, 1, 5] == 5
    sideways = np.zeros_like(ok)
    sideways[2, 1, :] = True      # the same cells, but only at heading 90°: the base cannot move along x
    assert (V.moves_from(sideways, (2, 1, 0))[:, 1, 1:] < 0).all()
    turn = ok.copy()
    turn[:, 1, 3] = True          # every heading at one cell: a turn there, then up along heading 90°
    turn[2, 2, 3] = True
    count = V.moves_from(turn, (0, 1, 0))
    assert count[2, 2, 3] == 3 + 2 + 1   # three cells, two turns of 45°, one cell up
    path = V.path_back(count, (2, 2, 3))
    assert path[0] == (0, 1, 0) and path[-1] == (2, 2, 3) and len(path) == 7


def independent_verdict(scene, cell):
    """The verdict from the one-state sensing and networkx: a directed graph of (heading, cell) states for the
    motion, an undirected graph of cells for the over-approximation."""
    xs, ys = V.floor_grid(scene, cell)
    a, b = V._cell_of(xs, ys, scene.start[:2]), V._cell_of(xs, ys, V.goal_centre(scene))
    state = {}
    for r, y in enumerate(ys):
        for c, x in enumerate(xs):
            for k in range(V.HEADINGS):
                free, seen = scalar_state(scene, x, y, 2 * math.pi * k / V.HEADINGS)
                state[k, r, c] = free and seen
    state[(0, *a)] = True
    motion = nx.Graph()
    for (k, r, c), good in state.items():
        if not good:
            continue
        motion.add_node((k, r, c))
        dr, dc = V.STEPS[k]
        for other in ((k + 1) % V.HEADINGS, r, c), (k, r + dr, c + dc):
            if state.get(other):
                motion.add_edge((k, r, c), other)
    if any(nx.has_path(motion, (0, *a), (k, *b)) for k in range(V.HEADINGS) if (k, *b) in motion):
        return V.KEPT
    some = np.zeros((len(ys), len(xs)), bool)
    for (k, r, c), good in state.items():
        some[r, c] |= good
    cells = nx.Graph()
    cells.add_nodes_from([a, b])
    for r, c in np.argwhere(some):
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                near = (r + dr, c + dc)
                if (dr or dc) and (near in (a, b) or (0 <= near[0] < len(ys) and 0 <= near[1] < len(xs)
                                                     and some[near])):
                    cells.add_edge((int(r), int(c)), near)
    for end in (a, b):   # the robot's own cells count, as joined() counts them
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                near = (end[0] + dr, end[1] + dc)
                if (dr or dc) and 0 <= near[0] < len(ys) and 0 <= near[1] < len(xs) and some[near]:
                    cells.add_edge(end, near)
    return V.UNDECIDED if nx.has_path(cells, a, b) else V.LOST


@pytest.fixture(scope="module")
def seed_0_rooms():
    return rooms(28, 0, Knobs(clear_px=START_OCCLUSION_PX))


# rooms 0, 5 and 27 of seed 0 give the three verdicts at 10 cm cells
@pytest.mark.parametrize("index", [0, 5, 27])
def test_the_verdict_is_the_one_a_graph_of_single_states_gives(seed_0_rooms, index):
    scene = seed_0_rooms[index]
    assert V.verdict(V.view_grids(scene, 0.1), scene.start[:2], V.goal_centre(scene)) == \
        independent_verdict(scene, 0.1)


def test_the_three_verdicts_are_met(seed_0_rooms):
    found = {V.verdict(V.view_grids(seed_0_rooms[i], 0.1), seed_0_rooms[i].start[:2],
                       V.goal_centre(seed_0_rooms[i])) for i in (0, 5, 27)}
    assert found == {V.KEPT, V.LOST, V.UNDECIDED}


def test_a_motion_found_stays_out_of_every_xi_minus_with_the_landmark_in_view():
    for scene in rooms(3, 0, Knobs(clear_px=START_OCCLUSION_PX)):
        grids = V.view_grids(scene)
        states = V.kept_path(grids, scene.start[:2], V.goal_centre(scene))
        if states is None:
            continue
        for k, r, c in states[1:]:
            assert scalar_state(scene, grids["xs"][c], grids["ys"][r], 2 * math.pi * k / V.HEADINGS) == (True, True)
        assert V._cell_of(grids["xs"], grids["ys"], V.goal_centre(scene)) == states[-1][1:]


def test_a_room_without_tall_obstacles_always_keeps_the_landmark_in_view():
    for scene in rooms(2, 5, Knobs(tall=0.0)):
        assert V.room_verdict(scene) == V.KEPT


def test_vnav_views_prints_the_verdict_and_draws_the_map(tmp_path, capsys):
    from vnav.cli import main
    scene = load_scenario("test3")
    expected = V.room_verdict(scene)
    assert main(["views", "test3", "--out", str(tmp_path / "views.png")]) == 0
    assert capsys.readouterr().out.startswith(f"test3: {expected} (map: ")
    assert (tmp_path / "views.png").stat().st_size > 10_000
    for bad in (["--cell", "0"], ["--out", str(tmp_path / "no" / "such" / "views.png")]):
        with pytest.raises(SystemExit):
            main(["views", "test3", *bad])
    err = capsys.readouterr().err
    assert "--cell: the side of a cell in metres, from 0.01 to 0.5, got 0" in err and "does not exist" in err
