"""One compiled grid search: A* over the cells of a mask, with a per-cell cost map.

A move from cell u into cell v costs its length (1, sqrt 2, or sqrt 5 for knight moves)
times ``pen[v]`` (pen >= 1, so the octile / Euclidean distance is an admissible, consistent
heuristic and the first expansion of the goal is optimal). The search starts from several
*seed* cells with initial costs and ends at any of several *goal* cells, each with a cost to
the goal point: grid A* joins the start and goal points to nearby free centres this way.
Every grid search of ppnet is a configuration of :func:`search`:

- grid A* (:mod:`ppnet.planners.astar`): pen = 1, seeds / goals = the free centres the start
  and goal see (:func:`seeded_search`);
- PPNet's fine corridor search: the same over a window of the map's grid, pen from P(space)
  (:func:`window_search`);
- PPNet's corridor decoder: mask = predicted path space, pen rising towards its edge, one seed
  and one goal cell (:func:`corridor_search`);
- PPNet's bridge decoder: mask = safe cells, pen = 1 + w (1 - P(space)) (:func:`corridor_search`).

Compiled with numba (``cache=True``); :func:`reference_search` is a plain heapq Dijkstra that
the tests hold it to.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numba
import numpy as np

SQRT2 = math.sqrt(2.0)

# (dr, dc) of the 8-neighbourhood, then the 8 knight moves of the 16-neighbourhood
MOVES = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1),
                  (-1, -2), (-1, 2), (1, -2), (1, 2), (-2, -1), (-2, 1), (2, -1), (2, 1)], dtype=np.int64)


@numba.njit(cache=True)
def _search(free, pen, seeds, goals, aim, conn16):  # pragma: no cover
    """(pred, cost, expanded); ``seeds`` / ``goals`` = (flat indices, costs), ``aim`` = the
    heuristic's (row, col). pred has n0 * n1 + 1 entries, the last one the virtual goal node
    (pred = the goal cell it was reached from); a seed's pred is -2; cost is inf when no goal
    cell is reachable."""
    seed_idx, seed_g = seeds
    goal_idx, goal_g = goals
    goal_r, goal_c = aim
    n0, n1 = free.shape
    N = n0 * n1
    VIRTUAL = N
    g = np.full(N + 1, np.inf)
    pred = np.full(N + 1, -1, dtype=np.int64)
    closed = np.zeros(N + 1, dtype=np.bool_)
    goal_cost = np.full(N, np.inf)
    for k in range(goal_idx.shape[0]):
        goal_cost[goal_idx[k]] = min(goal_cost[goal_idx[k]], goal_g[k])
    nm = 16 if conn16 else 8
    w = np.empty(nm)
    for m in range(nm):
        w[m] = math.sqrt(MOVES[m, 0] * MOVES[m, 0] + MOVES[m, 1] * MOVES[m, 1])
    heap = [(0.0, np.int64(0))]
    heap.pop()
    for k in range(seed_idx.shape[0]):
        i = seed_idx[k]
        if seed_g[k] < g[i]:
            g[i] = seed_g[k]
            pred[i] = -2  # joined to the start
            ar = abs(i // n1 - goal_r)
            ac = abs(i % n1 - goal_c)
            h = math.sqrt(ar * ar + ac * ac) if conn16 else max(ar, ac) + (SQRT2 - 1.0) * min(ar, ac)
            heapq.heappush(heap, (g[i] + h, np.int64(i)))
    expanded = 0
    while len(heap) > 0:
        f, i = heapq.heappop(heap)
        if closed[i]:
            continue
        closed[i] = True
        if i == VIRTUAL:
            return pred, g[VIRTUAL], expanded
        expanded += 1
        gi = g[i]
        if goal_cost[i] < np.inf:
            ng = gi + goal_cost[i]
            if ng < g[VIRTUAL]:
                g[VIRTUAL] = ng
                pred[VIRTUAL] = i
                heapq.heappush(heap, (ng, np.int64(VIRTUAL)))
        r = i // n1
        c = i % n1
        for m in range(nm):
            rr = r + MOVES[m, 0]
            cc = c + MOVES[m, 1]
            if rr < 0 or rr >= n0 or cc < 0 or cc >= n1:
                continue
            if not free[rr, cc]:
                continue
            j = rr * n1 + cc
            if closed[j]:
                continue
            ng = gi + w[m] * pen[rr, cc]
            if ng < g[j]:
                g[j] = ng
                pred[j] = i
                ar = abs(rr - goal_r)
                ac = abs(cc - goal_c)
                h = math.sqrt(ar * ar + ac * ac) if conn16 else max(ar, ac) + (SQRT2 - 1.0) * min(ar, ac)
                heapq.heappush(heap, (ng + h, np.int64(j)))
    return pred, np.inf, expanded


@numba.njit(cache=True)
def _trace(pred, last):  # pragma: no cover - compiled
    """Flat cell indices from the seed to ``last`` along ``pred``."""
    k, i = 0, last
    while i >= 0:
        k += 1
        i = pred[i]
    out = np.empty(k, dtype=np.int64)
    i = last
    for q in range(k - 1, -1, -1):
        out[q] = i
        i = pred[i]
    return out


_ONES: dict = {}


def _unit_pen(shape) -> np.ndarray:
    """A cached read-only all-ones cost map (grid A* searches the same sizes again and again)."""
    if shape not in _ONES:
        a = np.ones(shape)
        a.setflags(write=False)
        _ONES[shape] = a
    return _ONES[shape]


def search(free: np.ndarray, seeds, goals, goal_rc, pen: np.ndarray | None = None,
           connectivity: int = 8, stats: dict | None = None) -> np.ndarray | None:
    """Cheapest path over ``free`` cells from any seed to any goal cell: ``seeds`` and
    ``goals`` are (flat indices into the mask, their entry / exit costs in cells) pairs;
    ``goal_rc`` is the cell the heuristic aims at. Returns the flat indices seed ... goal, or
    None. ``stats`` gets "expanded" and "cost" (including the seed and goal costs). The result is the cheapest when every goal
    cost is at least that goal cell's heuristic distance to ``goal_rc`` (always so for one goal
    cell); grid A*'s goal joins (distances to the goal point) can fall short of it by under a
    cell, so its paths are within a cell of the cheapest."""
    free = np.ascontiguousarray(free, dtype=np.bool_)
    pen = _unit_pen(free.shape) if pen is None else np.ascontiguousarray(pen, dtype=np.float64)
    if connectivity not in (8, 16):
        raise ValueError(f"connectivity must be 8 or 16, got {connectivity!r}")
    pred, cost, expanded = _search(free, pen, (np.asarray(seeds[0], np.int64), np.asarray(seeds[1], np.float64)),
                                   (np.asarray(goals[0], np.int64), np.asarray(goals[1], np.float64)),
                                   (int(goal_rc[0]), int(goal_rc[1])), connectivity == 16)
    if stats is not None:
        stats["expanded"] = int(expanded)
        stats["cost"] = float(cost)
    if not np.isfinite(cost):
        return None
    return _trace(pred, int(pred[free.size]))


def corridor_search(mask: np.ndarray, start_rc, goal_rc, pen: np.ndarray | None = None) -> np.ndarray | None:
    """8-connected cheapest path from cell ``start_rc`` to cell ``goal_rc`` inside ``mask``
    (both end cells always allowed): (k, 2) int rc cells, or None."""
    mask = np.asarray(mask, dtype=bool).copy()
    n1 = mask.shape[1]
    s = (int(start_rc[0]), int(start_rc[1]))
    g = (int(goal_rc[0]), int(goal_rc[1]))
    mask[s] = mask[g] = True
    flat = search(mask, ([s[0] * n1 + s[1]], [0.0]), ([g[0] * n1 + g[1]], [0.0]), g, pen)
    if flat is None:
        return None
    return np.stack([flat // n1, flat % n1], 1).astype(np.int64)


def _seeds(point, free, px, radius_cells, checker, origin=(0, 0)):
    """Free cell centres within ``radius_cells`` that ``point`` sees: flat indices, lengths (cells).
    Cell (r, c) of ``free`` is cell (r + origin[0], c + origin[1]) of a grid of ``px`` cells."""
    n0, n1 = free.shape
    r0, c0 = int(point[1] // px) - origin[0], int(point[0] // px) - origin[1]
    R = int(math.ceil(radius_cells))
    rows, cols = np.meshgrid(np.arange(r0 - R, r0 + R + 1), np.arange(c0 - R, c0 + R + 1), indexing="ij")
    rows, cols = rows.ravel(), cols.ravel()
    ok = (rows >= 0) & (rows < n0) & (cols >= 0) & (cols < n1)
    rows, cols = rows[ok], cols[ok]
    ok = free[rows, cols]
    rows, cols = rows[ok], cols[ok]
    ctr = np.stack([(cols + origin[1] + 0.5) * px, (rows + origin[0] + 0.5) * px], axis=1)
    d = np.hypot(*(ctr - point).T)
    ok = d <= radius_cells * px
    rows, cols, ctr, d = rows[ok], cols[ok], ctr[ok], d[ok]
    if len(d) and checker is not None:
        vis = checker.segments_valid(np.broadcast_to(point, ctr.shape), ctr)
        rows, cols, d = rows[vis], cols[vis], d[vis]
    return (rows * n1 + cols).astype(np.int64), d / px


@dataclass(frozen=True)
class Window:
    """Which cells a mask covers: cell (r, c) of the mask is cell (r + origin[0], c + origin[1])
    of a grid of ``px``-wide cells over the world square."""

    px: float  # world units per cell
    origin: tuple[int, int] = (0, 0)  # (row, col) of the mask's cell (0, 0) in that grid


def seeded_search(free: np.ndarray, start, goal, world_size: float, connectivity: int = 8,
                  checker=None, seed_radius: float = 2.5, stats: dict | None = None) -> np.ndarray | None:
    """Search over free cell centres from the point ``start`` to the point ``goal`` (xy): both
    join the grid through the free centres within ``seed_radius`` cells that they see
    (``checker.segments_valid``; None: all). ``free`` covers the world square (cells of
    world_size / side). Returns the (k, 2) xy path start, centres..., goal, or None."""
    return _seeded(free, (start, goal), Window(world_size / free.shape[0]), checker, None,
                   (seed_radius, connectivity), stats)


def window_search(free: np.ndarray, start, goal, window: Window, checker=None, pen: np.ndarray | None = None,
                  seed_radius: float = 2.5, stats: dict | None = None) -> np.ndarray | None:
    """:func:`seeded_search` (8-connected) over a window of a grid (:class:`Window`: ``free``'s
    cell (0, 0) is the grid's ``window.origin``), each step costing its length times ``pen``
    of the cell entered (None: 1); ``stats`` as :func:`search`'s. Returns the (k, 2) xy path
    start, centres..., goal, or None."""
    return _seeded(free, (start, goal), window, checker, pen, (seed_radius, 8), stats)


def _seeded(free, ends, window: Window, checker, pen, settings, stats):
    """The search of :func:`seeded_search` / :func:`window_search`; ``ends`` = (start, goal) xy,
    ``settings`` = (seed radius in cells, connectivity)."""
    px = float(window.px)
    o = (int(window.origin[0]), int(window.origin[1]))
    seed_radius, connectivity = settings
    n1 = free.shape[1]
    start = np.asarray(ends[0], dtype=np.float64)
    goal = np.asarray(ends[1], dtype=np.float64)
    s_idx, s_g = _seeds(start, free, px, seed_radius, checker, o)
    t_idx, t_g = _seeds(goal, free, px, seed_radius, checker, o)
    if len(s_idx) == 0 or len(t_idx) == 0:
        return None
    seq = search(free, (s_idx, s_g), (t_idx, t_g), (int(goal[1] // px) - o[0], int(goal[0] // px) - o[1]), pen,
                 connectivity=connectivity, stats=stats)
    if seq is None:
        return None
    ctr = np.stack([(seq % n1 + o[1] + 0.5) * px, (seq // n1 + o[0] + 0.5) * px], axis=1)
    return np.vstack([start[None], ctr, goal[None]])


def reference_search(free: np.ndarray, seeds, seed_costs, goals, goal_costs, pen: np.ndarray | None = None,
                     connectivity: int = 8) -> float:
    """The cheapest cost by a plain heapq Dijkstra (no heuristic, no numba): the reference that
    :func:`search` is tested against."""
    free = np.asarray(free, dtype=bool)
    n0, n1 = free.shape
    pen = np.ones(free.shape) if pen is None else np.asarray(pen, dtype=np.float64)
    moves = MOVES[:connectivity]
    dist = {int(s): float(c) for s, c in zip(seeds, seed_costs)}
    heap = [(c, s) for s, c in dist.items()]
    heapq.heapify(heap)
    exit_cost = {}
    for t, c in zip(goals, goal_costs):
        exit_cost[int(t)] = min(exit_cost.get(int(t), math.inf), float(c))
    best, done = math.inf, set()
    while heap:
        d, i = heapq.heappop(heap)
        if i in done or d > dist.get(i, math.inf):
            continue
        done.add(i)
        if i in exit_cost:
            best = min(best, d + exit_cost[i])
        r, c = divmod(i, n1)
        for dr, dc in moves:
            rr, cc = r + int(dr), c + int(dc)
            if 0 <= rr < n0 and 0 <= cc < n1 and free[rr, cc]:
                j = rr * n1 + cc
                nd = d + math.hypot(dr, dc) * pen[rr, cc]
                if nd < dist.get(j, math.inf):
                    dist[j] = nd
                    heapq.heappush(heap, (nd, j))
    return best
