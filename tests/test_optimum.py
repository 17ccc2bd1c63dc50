"""Reference optimum vs closed-form answers."""

import math

import numpy as np
import pytest

from ppnet.planners.optimum import OptimumPlanner, circle_optimum, optimum
from ppnet.problem import Problem
from ppnet.geometry.validity import check_path


def _single_circle_cost(start, goal, centre, R, through):
    """Tangent + arc + tangent around one circle; ``through`` = angle swept by the arc side."""
    ds = math.dist(start, centre)
    dg = math.dist(goal, centre)
    return (math.sqrt(ds * ds - R * R) + math.sqrt(dg * dg - R * R)
            + R * (through - math.acos(R / ds) - math.acos(R / dg)))


def test_single_circle_between_start_and_goal_matches_closed_form():
    p = Problem("one", 50.0, (10.0, 25.0), (40.0, 25.0), 1.0, np.array([[25.0, 25.0, 4.0]]))
    opt = optimum(p)
    expected = _single_circle_cost(p.start, p.goal, (25.0, 25.0), 5.0, math.pi)
    assert opt.exact
    assert opt.cost == pytest.approx(expected, rel=1e-12)
    chk = check_path(p, opt.path)
    assert chk.valid, chk.reason
    assert chk.cost == pytest.approx(expected, rel=1e-4)  # circumscribed arcs are a bit longer
    assert chk.cost >= expected


def test_free_world_is_the_straight_segment():
    p = Problem("free", 50.0, (1.0, 2.0), (45.0, 30.0), 1.0, np.zeros((0, 3)))
    opt = optimum(p)
    assert opt.cost == pytest.approx(math.dist(p.start, p.goal), rel=1e-12)
    assert len(opt.path) == 2


def test_world_border_forces_the_long_way_round():
    # the circle crosses the border y = 50: the short way round would leave the world
    centre, R = (25.0, 48.0), 4.0
    start, goal = (10.0, 49.0), (40.0, 49.0)
    p = Problem("wall", 50.0, start, goal, 1.0, np.array([[*centre, R - 1.0]]))
    half = math.atan2(15.0, 1.0)  # angle between +y and (15, 1)
    expected = _single_circle_cost(start, goal, centre, R, 2 * math.pi - 2 * half)
    opt = optimum(p)
    assert opt.cost == pytest.approx(expected, rel=1e-12)
    assert check_path(p, opt.path).valid
    # without the border (same geometry shifted into a big world) the short side is used
    big = circle_optimum([[1025.0, 1048.0, 3.0]], (1010.0, 1049.0), (1040.0, 1049.0), 1.0, 2050.0)
    assert big.cost == pytest.approx(_single_circle_cost(start, goal, centre, R, 2 * half), rel=1e-12)
    assert big.cost < opt.cost


def test_disconnected_problem_is_a_failure():
    # a row of overlapping circles across the world separates start from goal
    circles = np.array([[x, 25.0, 2.0] for x in np.arange(0.0, 51.0, 3.0)])
    p = Problem("cut", 50.0, (25.0, 5.0), (25.0, 45.0), 1.0, circles)
    opt = optimum(p)
    assert math.isinf(opt.cost) and opt.path is None
    res = OptimumPlanner().plan(p)
    assert not res.success and res.reason == "start and goal are not connected"
    assert res.path == [] and res.cost == math.inf and res.extras["optimal_cost"] is None


def test_optimum_planner_result_is_rechecked_and_close_to_cost():
    rng = np.random.default_rng(0)
    circles = np.column_stack([rng.uniform(8, 42, 12), rng.uniform(8, 42, 12), rng.uniform(0.5, 3, 12)])
    p = Problem("rand", 50.0, (1.5, 1.5), (48.5, 48.5), 1.0, circles)
    res = OptimumPlanner().plan(p)
    assert res.success
    assert res.cost == pytest.approx(res.extras["optimal_cost"], rel=1e-4)
    assert res.cost >= res.extras["optimal_cost"] - 1e-9


def test_map_optimum_open_map_is_straight():
    grid = np.zeros((32, 32), bool)
    p = Problem("m", 50.0, (3.0, 4.0), (47.0, 40.0), 1.0, None, "x.png", grid)
    opt = optimum(p)
    assert not opt.exact
    assert opt.cost == pytest.approx(math.dist(p.start, p.goal), rel=1e-9)


def test_map_optimum_square_block_within_documented_bound():
    # a blocked square in the middle: the optimum goes around two rounded corners
    n, S, c = 50, 50.0, 1.0
    grid = np.zeros((n, n), bool)
    grid[20:30, 20:30] = True  # the square [20, 30]^2 in world units (1 px = 1 unit)
    start, goal = (5.0, 25.0), (45.0, 25.0)
    p = Problem("sq", S, start, goal, c, None, "x.png", grid)
    # closed form over the top side: tangents to the corner arcs (radius c) at (20, 20), (30, 20)
    d = math.dist(start, (20.0, 20.0))
    tangent = math.sqrt(d * d - c * c)
    turn = math.atan2(5.0, 15.0) + math.asin(c / d)  # direction change at each corner
    exact = 2 * tangent + 2 * c * turn + 10.0
    opt = optimum(p)
    assert check_path(p, opt.path).valid
    assert exact - 1e-6 <= opt.cost <= exact * 1.0275 + 2 * 2.0 / 4
    assert opt.cost <= exact * 1.01  # measured: much tighter than the bound
