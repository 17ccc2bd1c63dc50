"""Grid A*: valid results, optimum within the documented grid bound on open maps."""

import math

import numpy as np
import pytest

from ppnet.geometry.fields import move_margin
from ppnet.geometry.paths import shortcut_exact as shortcut
from ppnet.geometry.search import seeded_search as grid_search
from ppnet.planners.astar import AStarConfig, AStarPlanner
from ppnet.planners.optimum import optimum
from ppnet.problem import Problem
from ppnet.geometry.validity import CircleChecker, check_path


def _map_problem(grid, start, goal, c=1.0, S=50.0):
    return Problem("m", S, start, goal, c, None, "x.png", grid)


def test_open_map_gives_the_straight_segment():
    p = _map_problem(np.zeros((64, 64), bool), (2.0, 3.0), (47.0, 41.0))
    res = AStarPlanner(resolution=64).plan(p)
    assert res.success
    assert res.cost == pytest.approx(math.dist(p.start, p.goal), rel=1e-9)


def test_square_block_within_bound_of_map_optimum():
    grid = np.zeros((50, 50), bool)
    grid[20:30, 20:30] = True
    p = _map_problem(grid, (5.0, 25.0), (45.0, 25.0))
    ref = optimum(p).cost
    res = AStarPlanner(resolution=50).plan(p)
    assert res.success and check_path(p, res.path).valid
    # 8-connected, shortcut: within 1/cos(pi/8) of the optimum, in practice within a few %
    assert ref * (1 - 1e-6) <= res.cost <= ref / math.cos(math.pi / 8)
    assert res.cost <= ref * 1.03


def test_circle_world_matches_exact_optimum_closely():
    p = Problem("c", 50.0, (10.0, 25.0), (40.0, 25.0), 1.0, np.array([[25.0, 25.0, 4.0]]))
    ref = optimum(p, with_path=False).cost
    res = AStarPlanner().plan(p)
    assert res.success
    assert ref <= res.cost <= ref * 1.03


def test_move_margin_keeps_moves_valid():
    # a free-centre pair straddling a point obstacle at exactly the bound
    c, px = 1.0, 0.5
    m = move_margin(px, 8, c)
    L = px * math.sqrt(2)
    a, b = np.array([0.0, 0.0]), np.array([L, 0.0])
    q = np.array([L / 2, math.sqrt((c + m) ** 2 - L * L / 4)])  # both ends at c + m from q
    chk = CircleChecker(np.array([[q[0] + 10, q[1] + 10, 0.0]]), 100.0, c)
    seg = chk.segment_clearance(a[None] + 10, b[None] + 10)[0]
    assert seg == pytest.approx(c, abs=1e-12)
    assert m < L / 2  # much tighter than half a move


def test_blocked_problem_fails_without_a_path():
    grid = np.zeros((40, 40), bool)
    grid[18:22, :] = True
    p = _map_problem(grid, (25.0, 5.0), (25.0, 45.0))
    res = AStarPlanner(resolution=40).plan(p)
    assert not res.success and res.path == []


def test_shortcut_only_keeps_visible_jumps():
    chk = CircleChecker(np.array([[5.0, 5.0, 1.0]]), 10.0, 0.5)
    P = np.array([[1.0, 5.0], [3.0, 2.0], [5.0, 2.0], [7.0, 2.0], [9.0, 5.0]])
    out = shortcut(P, chk)
    assert len(out) < len(P)
    assert np.all(chk.segments_valid(out[:-1], out[1:]))


def test_config_rejects_bad_connectivity():
    with pytest.raises(ValueError, match="connectivity"):
        AStarConfig(connectivity=6)
    assert grid_search(np.zeros((4, 4), bool), (1, 1), (3, 3), 4.0) is None


def test_astar_cpp_plans_what_astar_plans():
    """The outside C++ search (pyastar2d) behind astar's inflation, shortcut and re-check: the
    arena's queries solved and valid, costs near astar's (pyastar2d's diagonal moves cost as much as
    straight ones, so some of its cell paths shortcut to longer ones: 1.022 x astar's mean cost on
    all 129 queries both solve at c = 0.5, at most 1.41 x), the no-path proof kept."""
    pytest.importorskip("pyastar2d", reason="pip install 'ppnet[cpp]'")
    from pathlib import Path

    from ppnet.planners import make_planner_local
    from ppnet.scenario import read_scenario

    problems = read_scenario(Path(__file__).parent / "data" / "movingai" / "arena.map.scen", clearance=0.5)[::10]
    ours, cpp = make_planner_local("astar"), make_planner_local("astar_cpp")
    assert cpp.name == "astar_cpp"
    ratios = []
    for p in problems:
        a, b = ours.plan(p), cpp.plan(p)
        assert a.success and b.success, (p.id, a.reason, b.reason)
        assert check_path(p, b.path).valid
        ratios.append(b.cost / a.cost)
    assert len(ratios) == 13 and np.mean(ratios) <= 1.06 and max(ratios) <= 1.5, ratios
    grid = np.zeros((40, 40), bool)
    grid[18:22, :] = True
    res = make_planner_local("astar_cpp").plan(_map_problem(grid, (25.0, 5.0), (25.0, 45.0)))
    assert not res.success and res.reason == "no path exists" and res.extras["no_path"]
    with pytest.raises(ValueError, match="engine"):
        make_planner_local("astar_cpp", engine="numba")
