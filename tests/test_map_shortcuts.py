"""The map shortcuts (``shortcut_field``, ``shortcut_cells``) and the windowed ``seeded_search``
against references written here: a plain-Python greedy shortcut with the same sight rule (the
same kept vertices), the exact checker (a valid input stays valid, never longer), and a plain
heapq Dijkstra over a window of the grid (the windowed search's cost)."""

import heapq
import math

import numpy as np
import pytest

from ppnet.geometry.fields import los_field_many, move_margin
from ppnet.geometry.paths import FINE_WINDOW, SHORTCUT_WINDOW, shortcut_cells, shortcut_field
from ppnet.geometry.search import Window, seeded_search, window_search
from ppnet.geometry.validity import GridChecker, path_length
from ppnet.problem import Problem

S, N, C = 50.0, 64, 1.0
PX = S / N


def _random_map(rng, n=N, blocks=7):
    g = np.zeros((n, n), bool)
    for _ in range(blocks):
        r, c = rng.integers(0, n - 8, 2)
        h, w = rng.integers(2, 14, 2)
        g[r:r + h, c:c + w] = True
    return g


def _cell_paths(seed, count):
    """(checker, valid path of neighbouring cell centres, start, goal) on seeded random maps: the
    input the shortcuts get from a grid search (hundreds of vertices)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        chk = GridChecker(_random_map(rng), S, C)
        free = chk.centre_clearance(N) >= C + move_margin(PX, 8, C)
        s, g = rng.uniform(1, 49, (2, 2))
        if np.hypot(*(s - g)) < 25 or not chk.points_valid(np.array([s, g])).all():
            continue
        P = seeded_search(free, s, g, S, 8, chk)
        if P is not None and chk.check_path(P, s, g).valid:
            out.append((chk, P, s, g))
    return out


def _reference_shortcut(P, D, window):
    """The greedy rule in plain Python: from each kept vertex, the farthest vertex at most
    ``window`` ahead that the field's line of sight sees (the next one when none)."""
    keep, i = [0], 0
    while i < len(P) - 1:
        j = min(len(P) - 1, i + window)
        while j > i + 1 and not los_field_many(D, S, C, P[i][None], P[j][None])[0]:
            j -= 1
        keep.append(j)
        i = j
    return P[keep]


@pytest.mark.parametrize("window", [3, FINE_WINDOW, SHORTCUT_WINDOW])
def test_shortcut_field_matches_the_reference_stays_valid_and_never_lengthens(window):
    shortened = 0
    for chk, P, s, g in _cell_paths(1, 6):
        D = chk.centre_bound()
        got = shortcut_field(P, D, S, C, window)
        want = _reference_shortcut(P, D, window)
        assert np.array_equal(got, want)
        rows = [int(np.flatnonzero((P == v).all(1))[0]) for v in got]  # a subsequence of the input's vertices
        assert rows[0] == 0 and rows[-1] == len(P) - 1 and all(0 < b - a <= window for a, b in zip(rows, rows[1:]))
        chk_got = chk.check_path(got, s, g)
        assert chk_got.valid, chk_got.reason
        assert chk_got.cost <= path_length(P) + 1e-9
        shortened += chk_got.cost < path_length(P) - 0.1
    assert shortened >= 4  # a staircase of cell centres does get shorter


def test_shortcut_cells_is_two_passes_valid_and_never_longer_than_one():
    for chk, P, s, g in _cell_paths(2, 6):
        D = chk.centre_bound()
        got = shortcut_cells(P, D, S, C)
        first = _reference_shortcut(P, D, FINE_WINDOW)
        want = _reference_shortcut(first, D, SHORTCUT_WINDOW) if len(first) > 2 else first
        assert np.array_equal(got, want)
        c = chk.check_path(got, s, g)
        assert c.valid, c.reason
        assert c.cost <= path_length(first) + 1e-9 <= path_length(P) + 2e-9
        assert len(got) <= len(first) <= len(P)


def test_shortcut_of_a_straight_free_run_is_its_two_ends():
    chk = GridChecker(np.zeros((N, N), bool) | (np.arange(N)[:, None] > 60), S, C)  # a strip along the bottom
    P = np.stack([(np.arange(5, 50) + 0.5) * PX, np.full(45, 20.0)], 1)
    got = shortcut_field(P, chk.centre_bound(), S, C)
    assert got.tolist() == [P[0].tolist(), P[-1].tolist()]


# ------------------------------------------------------------------ windowed seeded_search


def _dijkstra_window(free, origin, start, goal, chk, radius):
    """Cheapest cost in cells from ``start`` to ``goal`` (xy) over the free cells of the window
    ``free`` (cell (0, 0) is cell ``origin`` of the N x N grid): both points join the free centres
    within ``radius`` cells that they see; 8-connected moves."""
    n0, n1 = free.shape

    def joins(pt):
        out = {}
        for r in range(n0):
            for c in range(n1):
                if not free[r, c]:
                    continue
                ctr = np.array([(c + origin[1] + 0.5) * PX, (r + origin[0] + 0.5) * PX])
                d = float(np.hypot(*(ctr - pt)))
                if d <= radius * PX and chk.segments_valid(pt[None], ctr[None])[0]:
                    out[(r, c)] = d / PX
        return out

    seeds, exits = joins(start), joins(goal)
    dist = dict(seeds)
    heap = [(d, rc) for rc, d in seeds.items()]
    heapq.heapify(heap)
    best = math.inf
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if d > dist[(r, c)]:
            continue
        if (r, c) in exits:
            best = min(best, d + exits[(r, c)])
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                rr, cc = r + dr, c + dc
                if (dr or dc) and 0 <= rr < n0 and 0 <= cc < n1 and free[rr, cc]:
                    nd = d + math.hypot(dr, dc)
                    if nd < dist.get((rr, cc), math.inf):
                        dist[(rr, cc)] = nd
                        heapq.heappush(heap, (nd, (rr, cc)))
    return best


def test_windowed_seeded_search_matches_dijkstra_on_the_window():
    rng = np.random.default_rng(5)
    found = missing = 0
    for trial in range(40):
        chk = GridChecker(_random_map(rng, blocks=5), S, C)
        full = chk.centre_clearance(N) >= C + move_margin(PX, 8, C)
        r0, c0 = (int(v) for v in rng.integers(0, N - 24, 2))
        h, w = (int(v) for v in rng.integers(12, 24, 2))
        free = full[r0:r0 + h, c0:c0 + w]
        lo, hi = np.array([c0, r0]) * PX, np.array([c0 + w, r0 + h]) * PX
        s, g = rng.uniform(lo + PX, hi - PX, (2, 2))
        if not chk.points_valid(np.array([s, g])).all():
            continue
        radius = 2.5
        want = _dijkstra_window(free, (r0, c0), s, g, chk, radius)
        path = window_search(free, s, g, Window(PX, (r0, c0)), chk, seed_radius=radius, stats=(st := {}))
        if not math.isfinite(want):
            assert path is None
            missing += 1
            continue
        found += 1
        assert path is not None and path[0].tolist() == s.tolist() and path[-1].tolist() == g.tolist()
        # grid A*'s goal joins can make it miss the cheapest by under a cell (search's doc), never beat it
        assert want - 1e-9 <= st["cost"] < want + 1.0
        assert path_length(path) / PX == pytest.approx(st["cost"], rel=1e-9)
        cells = np.floor(path[1:-1] / PX).astype(int)[:, ::-1]  # (row, col) of the full grid
        assert (cells >= [r0, c0]).all() and (cells < [r0 + h, c0 + w]).all()  # inside the window
        assert full[cells[:, 0], cells[:, 1]].all()
        assert np.allclose(path[1:-1], (cells[:, ::-1] + 0.5) * PX)  # free cell centres of the full grid
        assert (np.abs(np.diff(cells, axis=0)).max(1) == 1).all()  # 8-neighbours
        assert chk.check_path(path, s, g).valid  # the move margin keeps every move at the clearance
    assert found >= 15, (found, missing)


def test_the_window_confines_the_search():
    """A wall across the window with its gap outside it: no path in the window, one in the grid."""
    g = np.zeros((N, N), bool)
    g[10:50, 30:32] = True  # the wall's ends are open above row 10 and below row 50
    chk = GridChecker(g, S, C)
    full = chk.centre_clearance(N) >= C + move_margin(PX, 8, C)
    s, t = np.array([20.0, 25.0]), np.array([30.0, 25.0])
    r0, c0 = 16, 16  # a 30 x 30 window: rows 16..45 lie inside the wall's span
    assert window_search(full[r0:r0 + 30, c0:c0 + 30], s, t, Window(PX, (r0, c0)), chk) is None
    assert math.isinf(_dijkstra_window(full[r0:r0 + 30, c0:c0 + 30], (r0, c0), s, t, chk, 2.5))
    path = seeded_search(full, s, t, S, 8, chk)
    assert path is not None and chk.check_path(path, s, t).valid
    assert path[:, 1].min() < 10 * PX or path[:, 1].max() > 50 * PX  # round an end of the wall


def _reference_shortcut_grid(P, chk, window):
    """The greedy rule with the exact check as sight, at clearance c + the sampling margin."""
    step = chk.SAMPLE * chk.px
    tight = GridChecker(chk.grid, S, C + (math.sqrt(C * C + step * step / 4) - C))
    keep, i = [0], 0
    while i < len(P) - 1:
        j = min(len(P) - 1, i + window)
        while j > i + 1 and not tight.segments_valid(P[i][None], P[j][None])[0]:
            j -= 1
        keep.append(j)
        i = j
    return P[keep]


def test_shortcut_cells_with_the_checker_is_exact_sight_valid_and_no_longer_than_the_field_one():
    fewer = 0
    for chk, P, s, g in _cell_paths(3, 6):
        D = chk.centre_bound()
        got = shortcut_cells(P, D, S, C, chk)
        first = _reference_shortcut_grid(P, chk, FINE_WINDOW)
        want = _reference_shortcut_grid(first, chk, SHORTCUT_WINDOW) if len(first) > 2 else first
        assert np.array_equal(got, want)
        c = chk.check_path(got, s, g)
        assert c.valid, c.reason
        assert c.cost <= path_length(P) + 1e-9
        fewer += len(got) < len(shortcut_cells(P, D, S, C))
    assert fewer >= 1  # exact sight keeps fewer vertices than the conservative field somewhere
