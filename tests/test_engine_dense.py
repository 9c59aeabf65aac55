"""hybrid.engine.dense: a step's dense output at an instant, bit for bit scipy's."""

import numpy as np
import pytest
from scipy.integrate import BDF, DOP853, LSODA, RK23, RK45, OdeSolution, Radau

from hybrid.engine.dense import SCALAR_STATES, Steps, at_instant, at_instants


def _flow(t, y):
    # a coupled, time-varying flow, so that every coefficient of the interpolants differs from zero
    return np.sin(t) * y[::-1] - 0.3 * y + np.arange(len(y))


def _steps(method, n, count=6):
    solver = method(_flow, 0.0, np.linspace(1.0, 2.0, n), 10.0, rtol=1e-6, atol=1e-9)
    ends, interpolants = [0.0], []
    for _ in range(count):
        solver.step()
        ends.append(solver.t)
        interpolants.append(solver.dense_output())
    return ends, interpolants


@pytest.mark.parametrize("method", [RK23, RK45, DOP853, Radau, BDF, LSODA])
@pytest.mark.parametrize("n", [1, 3, 5, SCALAR_STATES, SCALAR_STATES + 4])
def test_an_instant_and_many_instants_are_scipys_values_to_the_bit(method, n):
    _, interpolants = _steps(method, n)
    for dense in interpolants:
        points = np.linspace(dense.t_min, dense.t_max, 13)
        at = at_instant(dense)
        for t in points.tolist():
            assert np.array_equal(at(t), dense(t))
        assert np.array_equal(at_instants(dense, points), dense(points).T)
        assert at_instants(dense, points).shape == (len(points), n)


@pytest.mark.parametrize("method, alt", [(RK45, False), (DOP853, False), (BDF, True), (LSODA, True)])
def test_steps_pick_the_step_scipys_solution_picks_at_shared_ends_and_beyond(method, alt):
    ends, interpolants = _steps(method, 2)
    solution, steps = OdeSolution(ends, interpolants, alt_segment=alt), Steps(ends, interpolants, alt)
    inside = [0.5 * (a + b) for a, b in zip(ends[:-1], ends[1:])]
    outside = [ends[0] - 0.1, ends[-1] + 0.1]   # extrapolated by the first and the last step, as scipy does
    for t in ends + inside + outside:
        assert np.array_equal(steps(t), solution(t)), t


@pytest.mark.parametrize("method, alt", [(RK45, False), (DOP853, False), (BDF, True), (LSODA, True)])
def test_a_step_alone_gives_what_a_solution_of_that_one_step_gives_to_the_bit(method, alt):
    """A segment of one step keeps that step's interpolant instead of an OdeSolution over it
    (``Integration.dense``): the same values at an instant and at many (in any order), inside the step and
    beyond its ends."""
    ends, interpolants = _steps(method, 3)
    for k, dense in enumerate(interpolants):
        solution = OdeSolution(ends[k:k + 2], [dense], alt_segment=alt)
        a, b = ends[k], ends[k + 1]
        instants = [a - 0.3 * (b - a), a, 0.5 * (a + b), b, b + 0.2 * (b - a)]
        for t in instants:
            assert np.array_equal(dense(t), solution(t))
        shuffled = np.array(instants)[[3, 0, 4, 2, 1]]
        assert np.array_equal(dense(shuffled), solution(shuffled))
