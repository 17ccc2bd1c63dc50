"""The no-path proof (ppnet.geometry.reach): sound against brute force and against the planners,
tight enough to close a gap narrower than 2c, and wired into astar / ppnet_astar as its own
outcome ("no path exists", extras no_path, never a path)."""

import math

import numpy as np
import pytest
from scipy import ndimage

from ppnet.bench.rows import BenchRow
from ppnet.bench.stats import summarize
from ppnet.geometry.reach import no_path_exists, possibly_free
from ppnet.geometry.validity import GridChecker, make_checker
from ppnet.planners import make_planner_local
from ppnet.planners.astar import AStarPlanner
from ppnet.planners.base import NO_PATH
from ppnet.planners.optimum import OptimumPlanner
from ppnet.problem import Problem


def _true_distance(grid: np.ndarray, px: float, pts: np.ndarray) -> np.ndarray:
    """Brute force: distance from each point to the union of the blocked pixel squares."""
    rows, cols = np.nonzero(grid)
    lo = np.stack([cols * px, rows * px], 1)  # (b, 2) square corners (x, y)
    d = np.maximum(np.maximum(lo[None] - pts[:, None], 0.0), pts[:, None] - (lo[None] + px))
    return np.sqrt((d ** 2).sum(-1)).min(1)


def _wall(gap: int, c: float, n: int = 64) -> Problem:
    """A two-pixel vertical wall across a 64-unit map, with one gap of ``gap`` pixels."""
    g = np.zeros((n, n), dtype=bool)
    g[:, 30:32] = True
    g[20:20 + gap, 30:32] = False
    return Problem(f"gap{gap}", float(n), (10.0, 32.0), (54.0, 32.0), c, grid=g)


def test_the_checkers_distance_never_falls_below_the_true_one():
    """What the map proof rests on: GridChecker's point distance is an upper bound (brute force)."""
    rng = np.random.default_rng(1)
    for _ in range(20):
        n = int(rng.integers(4, 14))
        grid = rng.random((n, n)) < 0.25
        if not grid.any():
            continue
        S = float(rng.uniform(3, 30))
        pts = rng.uniform(0, S, size=(300, 2))
        chk = GridChecker(grid, S, 1.0)
        assert np.all(chk.point_clearance(pts) >= _true_distance(grid, S / n, pts) - 1e-12)


def test_a_gap_narrower_than_2c_is_proven_closed_and_a_wider_one_is_found():
    c = 2.0
    for gap in (1, 2, 3):  # 3 px < 2c = 4 px (and under 1.65 c: the proof's resolution)
        p = _wall(gap, c)
        assert no_path_exists(p)
        r = AStarPlanner().plan(p)
        assert not r.success and r.reason == NO_PATH and r.extras["no_path"] and r.path == []
    for gap in (5, 8):  # wider than 2c: a path exists; not proven closed, and the planners find it
        p = _wall(gap, c)
        assert not no_path_exists(p)
        r = AStarPlanner().plan(p)
        assert r.success and not r.extras["no_path"]


def test_ppnet_astar_says_no_path_exists_without_a_path_and_finds_the_open_gap():
    planner = make_planner_local("ppnet_astar")
    closed = planner.plan(_wall(3, 2.0))
    assert not closed.success and closed.reason == NO_PATH and closed.path == [] and closed.cost == math.inf
    assert closed.extras["no_path"] and closed.extras["fallback_used"] and closed.extras["ppnet_reason"]
    assert closed.extras["reach_cells"] >= 64
    opened = planner.plan(_wall(6, 2.0))
    assert opened.success and opened.extras["no_path"] is False
    assert make_checker(_wall(6, 2.0)).check_path(opened.path, np.array([10.0, 32.0]), np.array([54.0, 32.0])).valid


def test_a_wall_of_circles_with_narrow_gaps_is_proven_closed():
    def world(r):  # circles at x = 25, every 10 units: gaps 10 - 2r between them, 5 - r at the borders
        return Problem("c", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0,
                       circles=np.array([[25.0, 5.0 + 10 * k, r] for k in range(5)]))

    closed = world(4.3)  # gaps 1.4 and 0.7, under 1.65 c
    assert no_path_exists(closed)
    assert OptimumPlanner().plan(closed).success is False
    r = AStarPlanner().plan(closed)
    assert r.reason == NO_PATH and r.path == []
    opened = world(3.5)  # gaps 3 > 2c
    assert not no_path_exists(opened) and OptimumPlanner().plan(opened).success


def test_sound_against_dense_brute_force_on_small_maps():
    """Where a dense grid of points at clearance c + the move margin connects start and goal
    (so a valid path truly exists: every move between 8-neighbours keeps c), the proof must not
    say "no path"; and it does prove some of the disconnected cases."""
    rng = np.random.default_rng(7)
    step = 0.1
    proven = connected = 0
    for _ in range(12):
        n = 10
        grid = rng.random((n, n)) < 0.35
        S = float(n)
        c = float(rng.choice([0.3, 0.6, 1.0]))
        ctr = (np.arange(int(S / step)) + 0.5) * step
        X, Y = np.meshgrid(ctr, ctr)
        pts = np.stack([X.ravel(), Y.ravel()], 1)
        m = math.sqrt(c * c + step * step / 2) - c
        ok = (_true_distance(grid, 1.0, pts) >= c + m).reshape(X.shape)
        labels, _ = ndimage.label(ok, structure=np.ones((3, 3)))
        cand = np.argwhere(ok)
        if len(cand) < 2:
            continue
        for _ in range(6):
            (r0, c0), (r1, c1) = cand[rng.choice(len(cand), 2, replace=False)]
            p = Problem("d", S, (float(ctr[c0]), float(ctr[r0])), (float(ctr[c1]), float(ctr[r1])), c, grid=grid)
            same = labels[r0, c0] == labels[r1, c1]
            says_none = no_path_exists(p)
            assert not (same and says_none), (c, p.start, p.goal)
            connected += bool(same)
            proven += bool(says_none)
    assert connected > 5 and proven > 5


@pytest.mark.parametrize("kind", ["map", "circles"])
def test_never_no_path_where_astar_or_the_optimum_finds_one(kind):
    rng = np.random.default_rng({"map": 11, "circles": 12}[kind])
    proven = solved = 0
    for i in range(24):
        c = float(rng.uniform(0.4, 2.0))
        if kind == "map":
            n = 24
            grid = np.zeros((n, n), dtype=bool)
            for _ in range(int(rng.integers(1, 3))):  # walls across, each with one random gap
                col = int(rng.integers(6, 18))
                gap0, gap = int(rng.integers(0, n - 4)), int(rng.integers(1, 6))
                grid[:, col:col + 2] = True
                grid[gap0:gap0 + gap, col:col + 2] = False
            grid |= rng.random((n, n)) < 0.05
            base = Problem(i, float(n), (0, 0), (0, 0), c, grid=grid)
        else:
            circles = np.column_stack([rng.uniform(0, 20, 14), rng.uniform(0, 20, 14), rng.uniform(0.5, 3.0, 14)])
            base = Problem(i, 20.0, (0, 0), (0, 0), c, circles=circles)
        chk = make_checker(base)
        pts = rng.uniform(0, base.world_size, size=(400, 2))
        pts = pts[chk.points_valid(pts)]
        if len(pts) < 2:
            continue
        p = Problem(i, base.world_size, tuple(pts[0]), tuple(pts[-1]), c, base.circles, None, base.grid)
        says_none = no_path_exists(p)
        results = [AStarPlanner().plan(p), OptimumPlanner().plan(p)]
        if any(r.success for r in results):
            assert not says_none, (kind, i)
            solved += 1
        if says_none:
            assert results[0].reason == NO_PATH and results[0].path == []
            proven += 1
    assert solved > 5 and proven > 0


def test_possibly_free_cells_subdivide_map_pixels_and_leave_blocked_ones_out():
    p = _wall(3, 2.0)
    free = possibly_free(p)
    k = free.shape[0] // 64
    assert free.shape[0] == 64 * k and 1 <= k <= 3
    assert not free[:, 30 * k:32 * k][np.repeat(p.grid[:, 30:32], k, 0).repeat(k, 1)].any()
    assert free[0, 0] and free[-1, -1]


def test_summary_counts_no_path_and_false_ones_on_solvable_problems():
    def row(pid, no_path, opt):
        r = BenchRow(pid, "p", False, [], None, 1.0, NO_PATH if no_path else "no grid path",
                     extras={"no_path": no_path})
        r.optimal_cost = opt
        return r

    s = summarize([row(1, True, None), row(2, True, 12.0), row(3, False, 9.0)])
    assert s["no_path"] == 2 and s["no_path_on_solvable"] == 1 and s["successes"] == 0
    assert s["failures"] == {NO_PATH: 2, "no grid path": 1}


def _circle_distance(circles: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Brute force: distance from each point to the union of the discs (0 inside one)."""
    d = np.hypot(pts[:, None, 0] - circles[None, :, 0], pts[:, None, 1] - circles[None, :, 1]) - circles[None, :, 2]
    return np.maximum(d.min(1), 0.0)


def test_circle_worlds_against_a_dense_flood_fill():
    """On small seeded circle worlds, a fine grid of points (step h) flood-filled over the free
    space inflated by the clearance: where the points at distance >= c + m (m: the margin that keeps
    every move between 8-neighbours at c) join start and goal, a valid path exists and the proof
    must not say "no path"; where even the points at distance >= c - sqrt 2 h_cell - h / sqrt 2 (all
    that a chain of the proof's possibly free cells can pass through) do not join them, the proof
    must say "no path". Both kinds of problems occur."""
    rng = np.random.default_rng(21)
    S, h = 20.0, 0.05
    ctr = (np.arange(int(S / h)) + 0.5) * h
    X, Y = np.meshgrid(ctr, ctr)  # row = y, column = x
    pts = np.stack([X.ravel(), Y.ravel()], 1)
    eight = np.ones((3, 3), dtype=bool)
    connected = proven = closed = 0
    for world in range(24):
        c = float(rng.choice([0.5, 1.0, 1.5]))
        k = int(rng.integers(8, 15))
        circles = np.column_stack([rng.uniform(0, S, k), rng.uniform(0, S, k), rng.uniform(1.0, 4.0, k)])
        d = _circle_distance(circles, pts).reshape(X.shape)
        m = math.sqrt(c * c + h * h / 2) - c
        under, _ = ndimage.label(d >= c + m, structure=eight)  # joined here: a valid path exists
        h_cell = S / possibly_free(Problem("w", S, (1, 1), (2, 2), c, circles)).shape[0]
        over, _ = ndimage.label(d >= c - math.sqrt(2) * h_cell - h / math.sqrt(2) - 1e-9, structure=eight)
        cand = np.argwhere(d >= c + m)
        if len(cand) < 2:
            continue
        for _ in range(6):
            (r0, c0), (r1, c1) = cand[rng.choice(len(cand), 2, replace=False)]
            p = Problem("w", S, (float(ctr[c0]), float(ctr[r0])), (float(ctr[c1]), float(ctr[r1])), c, circles)
            says_none = no_path_exists(p)
            joined = under[r0, c0] == under[r1, c1]
            apart = over[r0, c0] != over[r1, c1]
            assert not (joined and says_none), (world, c, p.start, p.goal)  # sound: never "no path" with a path
            if apart:  # disconnected even through every point a proof chain could pass: proven
                assert says_none, (world, c, p.start, p.goal)
            connected += bool(joined)
            proven += bool(says_none)
            closed += bool(apart)
    assert connected >= 10 and proven >= 10 and closed >= 5, (connected, proven, closed)  # measured: 118, 21, 16
