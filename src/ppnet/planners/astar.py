"""Grid A*: the fastest honest classical anchor in 2D.

The world is cut into ``resolution`` x ``resolution`` cells (224, the model's input size,
by default). A cell is free when its centre's exact distance to the obstacles is at least
``clearance + margin`` with ``margin = sqrt(c^2 + L^2/4) - c`` for the longest move L
(``px sqrt 2`` for the 8-connected grid, ``px sqrt 5`` for 16): then every move between free
centres keeps the clearance (proof in :func:`move_margin`; 0.012 world units for c = 1 at
224 cells on a 50 world). Distances come from the obstacle model itself: closed form for circles, the
Euclidean feature transform of :class:`ppnet.validity.GridChecker` for maps (a distance
transform). Start and goal join the grid through the nearby free centres they see.

The search is A* with an octile (8) or Euclidean (16) heuristic, compiled with numba
(``cache=True``: the first call in a fresh environment compiles for a few seconds, later
processes load the cache). The cell path is then shortcut greedily (from each vertex, jump
to the farthest vertex in line of sight: the exact checker on circle worlds; on maps a
compiled conservative test on the clearance field, see :func:`shortcut_field`) and
re-checked by the exact checker through :func:`ppnet.planners.base.finish`.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numba
import numpy as np

from ppnet.planners.base import PlanResult, finish
from ppnet.problem import Problem
from ppnet.validity import make_checker

SQRT2 = math.sqrt(2.0)


@dataclass
class AStarConfig:
    resolution: int = 224  # cells per side (the model's input size)
    connectivity: int = 8  # 8 (king moves) or 16 (adds knight moves)
    shortcut: bool = True  # greedy line-of-sight shortcut of the cell path
    seed_radius: float = 2.5  # cells: how far start/goal look for grid centres to join
    retry_unpadded: bool = True  # no path? search again with margin 0 and twice the seed radius
    #                              (moves then unproven; the exact re-check decides)

    def __post_init__(self):
        if self.connectivity not in (8, 16):
            raise ValueError(f"connectivity must be 8 or 16, got {self.connectivity!r}")
        if not isinstance(self.resolution, int) or self.resolution < 4:
            raise ValueError(f"resolution must be an int >= 4, got {self.resolution!r}")


def move_margin(px: float, connectivity: int, clearance: float) -> float:
    """Extra clearance of free centres that keeps every move between them at ``clearance``.

    If both ends of a segment of length L are at distance >= c + m from every obstacle
    point q, the segment passes q at >= sqrt((c + m)^2 - L^2 / 4); that is >= c for
    m = sqrt(c^2 + L^2 / 4) - c (any obstacle shape: the argument is per obstacle point).
    """
    L = px * (SQRT2 if connectivity == 8 else math.sqrt(5.0))
    return math.sqrt(clearance * clearance + L * L / 4) - clearance


# ----------------------------------------------------------------------------- free masks


@numba.njit(cache=True)
def _circle_free_mask(circles, clearance, n, px):  # pragma: no cover - compiled
    free = np.ones((n, n), dtype=np.bool_)
    for k in range(circles.shape[0]):
        cx, cy, r = circles[k, 0], circles[k, 1], circles[k, 2]
        R = r + clearance
        R2 = R * R
        c0 = max(int(math.floor((cx - R) / px - 0.5)), 0)
        c1 = min(int(math.ceil((cx + R) / px - 0.5)), n - 1)
        r0 = max(int(math.floor((cy - R) / px - 0.5)), 0)
        r1 = min(int(math.ceil((cy + R) / px - 0.5)), n - 1)
        for row in range(r0, r1 + 1):
            y = (row + 0.5) * px - cy
            for col in range(c0, c1 + 1):
                x = (col + 0.5) * px - cx
                if x * x + y * y < R2:
                    free[row, col] = False
    return free


def circle_free_mask(circles, world_size: float, n: int, threshold: float) -> np.ndarray:
    """(n, n) bool: cell centre at distance >= ``threshold`` from every circle."""
    C = np.ascontiguousarray(np.asarray(circles, dtype=np.float64).reshape(-1, 3))
    return _circle_free_mask(C, float(threshold), int(n), float(world_size) / n)


def clearance_field(grid: np.ndarray, world_size: float, n: int) -> np.ndarray:
    """(n, n) float for a map: distance of each cell centre to the blocked squares (the
    Euclidean feature transform of :class:`ppnet.validity.GridChecker`)."""
    from ppnet.validity import GridChecker

    return GridChecker(grid, world_size, 0.0).centre_clearance(n)


def exact_free_mask_grid(grid: np.ndarray, world_size: float, n: int, threshold: float) -> np.ndarray:
    """(n, n) bool for a map: cell centre at distance >= ``threshold`` from the blocked squares."""
    return clearance_field(grid, world_size, n) >= threshold


def free_mask(problem: Problem, n: int, margin: float) -> np.ndarray:
    if problem.circles is not None:
        return circle_free_mask(problem.circles, problem.world_size, n, problem.clearance + margin)
    return exact_free_mask_grid(problem.grid, problem.world_size, n, problem.clearance + margin)


# ----------------------------------------------------------------------------- search


@numba.njit(cache=True)
def _astar(free, seed_idx, seed_g, goal_idx, goal_g, goal_r, goal_c, conn16):  # pragma: no cover
    n = free.shape[0]
    N = n * n
    VIRTUAL = N
    g = np.full(N + 1, np.inf)
    pred = np.full(N + 1, -1, dtype=np.int64)
    closed = np.zeros(N + 1, dtype=np.bool_)
    goal_cost = np.full(N, np.inf)
    for k in range(goal_idx.shape[0]):
        goal_cost[goal_idx[k]] = goal_g[k]
    if conn16:
        dr = np.array([-1, -1, -1, 0, 0, 1, 1, 1, -1, -1, 1, 1, -2, -2, 2, 2])
        dc = np.array([-1, 0, 1, -1, 1, -1, 0, 1, -2, 2, -2, 2, -1, 1, -1, 1])
    else:
        dr = np.array([-1, -1, -1, 0, 0, 1, 1, 1])
        dc = np.array([-1, 0, 1, -1, 1, -1, 0, 1])
    nm = dr.shape[0]
    w = np.empty(nm)
    for m in range(nm):
        w[m] = math.sqrt(dr[m] * dr[m] + dc[m] * dc[m])
    heap = [(0.0, np.int64(0))]
    heap.pop()
    for k in range(seed_idx.shape[0]):
        i = seed_idx[k]
        if seed_g[k] < g[i]:
            g[i] = seed_g[k]
            pred[i] = -2  # joined to start
            r = i // n
            c = i % n
            ar = abs(r - goal_r)
            ac = abs(c - goal_c)
            if conn16:
                h = math.sqrt(ar * ar + ac * ac)
            else:
                h = max(ar, ac) + (SQRT2 - 1.0) * min(ar, ac)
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
        r = i // n
        c = i % n
        for m in range(nm):
            rr = r + dr[m]
            cc = c + dc[m]
            if rr < 0 or rr >= n or cc < 0 or cc >= n:
                continue
            if not free[rr, cc]:
                continue
            j = rr * n + cc
            if closed[j]:
                continue
            ng = gi + w[m]
            if ng < g[j]:
                g[j] = ng
                pred[j] = i
                ar = abs(rr - goal_r)
                ac = abs(cc - goal_c)
                if conn16:
                    h = math.sqrt(ar * ar + ac * ac)
                else:
                    h = max(ar, ac) + (SQRT2 - 1.0) * min(ar, ac)
                heapq.heappush(heap, (ng + h, np.int64(j)))
    return pred, np.inf, expanded


def _seeds(point, free, world_size, radius_cells, checker):
    """Free cell centres within ``radius_cells`` that ``point`` sees: flat indices, lengths (cells)."""
    n = free.shape[0]
    px = world_size / n
    r0, c0 = int(point[1] // px), int(point[0] // px)
    R = int(math.ceil(radius_cells))
    rows, cols = np.meshgrid(np.arange(r0 - R, r0 + R + 1), np.arange(c0 - R, c0 + R + 1), indexing="ij")
    rows, cols = rows.ravel(), cols.ravel()
    ok = (rows >= 0) & (rows < n) & (cols >= 0) & (cols < n)
    rows, cols = rows[ok], cols[ok]
    ok = free[rows, cols]
    rows, cols = rows[ok], cols[ok]
    ctr = np.stack([(cols + 0.5) * px, (rows + 0.5) * px], axis=1)
    d = np.hypot(*(ctr - point).T)
    ok = d <= radius_cells * px
    rows, cols, ctr, d = rows[ok], cols[ok], ctr[ok], d[ok]
    if len(d):
        vis = checker.segments_valid(np.broadcast_to(point, ctr.shape), ctr)
        rows, cols, d = rows[vis], cols[vis], d[vis]
    return (rows * n + cols).astype(np.int64), d / px


def grid_search(free: np.ndarray, start, goal, world_size: float, connectivity: int = 8,
                checker=None, seed_radius: float = 2.5, stats: dict | None = None):
    """A* over free cells from ``start`` to ``goal`` (xy). Returns the (k, 2) xy path
    start, cell centres..., goal, or None. ``checker`` (default: none) validates the joins
    of start and goal to the grid. ``stats`` (a dict) receives the number of expansions."""
    n = free.shape[0]
    px = world_size / n
    start = np.asarray(start, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    if checker is None:
        checker = _NoChecker()
    s_idx, s_g = _seeds(start, free, world_size, seed_radius, checker)
    t_idx, t_g = _seeds(goal, free, world_size, seed_radius, checker)
    if len(s_idx) == 0 or len(t_idx) == 0:
        return None
    gr, gc = int(goal[1] // px), int(goal[0] // px)
    pred, cost, expanded = _astar(free, s_idx, s_g, t_idx, t_g, gr, gc, connectivity == 16)
    if stats is not None:
        stats["expanded"] = int(expanded)
    if not np.isfinite(cost):
        return None
    seq = []
    i = int(pred[n * n])
    while i >= 0:
        seq.append(i)
        i = int(pred[i])
    seq = np.array(seq[::-1], dtype=np.int64)
    ctr = np.stack([(seq % n + 0.5) * px, (seq // n + 0.5) * px], axis=1)
    return np.vstack([start[None], ctr, goal[None]])


class _NoChecker:
    def segments_valid(self, a, b):
        return np.ones(len(b), bool)


def shortcut(path: np.ndarray, checker) -> np.ndarray:
    """Greedy line-of-sight shortcut: from each kept vertex jump to the farthest visible one."""
    P = np.asarray(path, dtype=np.float64)
    out = [0]
    i = 0
    last = len(P) - 1
    while i < last:
        cand = P[i + 1:]
        ok = checker.segments_valid(np.broadcast_to(P[i], cand.shape), cand)
        vis = np.nonzero(ok)[0]
        j = i + 1 + int(vis[-1]) if len(vis) else i + 1  # a grid move is always valid
        out.append(j)
        i = j
    return P[out]


@numba.njit(cache=True)
def _los_field(D, px, ax, ay, bx, by, need):  # pragma: no cover - compiled
    """Conservative line of sight on a clearance field: every sample (a quarter cell apart)
    must keep ``need`` after the Lipschitz correction for its distance to its cell centre."""
    n = D.shape[0]
    L = math.hypot(bx - ax, by - ay)
    k = max(int(math.ceil(L / (0.25 * px))), 1)
    for s in range(k + 1):
        t = s / k
        x = ax + t * (bx - ax)
        y = ay + t * (by - ay)
        c = min(max(int(x / px), 0), n - 1)
        r = min(max(int(y / px), 0), n - 1)
        if D[r, c] - math.hypot(x - (c + 0.5) * px, y - (r + 0.5) * px) < need:
            return False
    return True


@numba.njit(cache=True)
def _shortcut_field(P, D, px, need):  # pragma: no cover - compiled
    keep = np.zeros(P.shape[0], dtype=np.int64)
    m = 1
    i = 0
    last = P.shape[0] - 1
    while i < last:
        j = last
        while j > i + 1 and not _los_field(D, px, P[i, 0], P[i, 1], P[j, 0], P[j, 1], need):
            j -= 1
        keep[m] = j
        m += 1
        i = j
    return keep[:m]


@numba.njit(cache=True)
def _los_field_many(D, px, A, B, need):  # pragma: no cover - compiled
    out = np.empty(A.shape[0], dtype=np.bool_)
    for i in range(A.shape[0]):
        out[i] = _los_field(D, px, A[i, 0], A[i, 1], B[i, 0], B[i, 1], need)
    return out


def field_need(world_size: float, n: int, clearance: float) -> float:
    """The clearance a quarter-cell-sampled line of sight must keep at its samples."""
    step = 0.25 * world_size / n
    return clearance + (math.sqrt(clearance * clearance + step * step / 4) - clearance)


def los_field_many(D: np.ndarray, world_size: float, clearance: float, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(m,) bool: conservative line of sight of segments A -> B on the clearance field D."""
    need = field_need(world_size, D.shape[0], clearance)
    return _los_field_many(D, world_size / D.shape[0], np.ascontiguousarray(A, dtype=np.float64).reshape(-1, 2),
                           np.ascontiguousarray(B, dtype=np.float64).reshape(-1, 2), need)


def shortcut_field(path: np.ndarray, D: np.ndarray, world_size: float, clearance: float) -> np.ndarray:
    """Greedy shortcut with line of sight judged on a clearance field (fast on maps; the
    exact re-check still has the last word)."""
    P = np.ascontiguousarray(path, dtype=np.float64)
    need = field_need(world_size, D.shape[0], clearance)
    return P[_shortcut_field(P, np.ascontiguousarray(D, dtype=np.float64), world_size / D.shape[0], need)]


class AStarPlanner:
    """8-connected grid A* at the model resolution + line-of-sight shortcut (name ``astar``)."""

    name = "astar"

    def __init__(self, config: AStarConfig | None = None, **kwargs):
        self.config = config or AStarConfig(**kwargs)

    def plan(self, problem: Problem) -> PlanResult:
        cfg = self.config
        t0 = time.perf_counter()
        n = cfg.resolution
        px = problem.world_size / n
        checker = make_checker(problem)
        margin = move_margin(px, cfg.connectivity, problem.clearance)
        D = None
        if problem.circles is not None:
            free = free_mask(problem, n, margin)
        else:
            D = clearance_field(problem.grid, problem.world_size, n)
            free = D >= problem.clearance + margin
        t1 = time.perf_counter()
        stats: dict = {}
        path = grid_search(free, problem.start, problem.goal, problem.world_size, cfg.connectivity,
                           checker, cfg.seed_radius, stats)
        if path is None and cfg.retry_unpadded:
            free = free_mask(problem, n, 0.0) if D is None else D >= problem.clearance
            path = grid_search(free, problem.start, problem.goal, problem.world_size, cfg.connectivity,
                               checker, 2 * cfg.seed_radius, stats)
            stats["unpadded"] = True
        t2 = time.perf_counter()
        extras = {"grid": n, "unpadded": stats.get("unpadded", False), "expanded": stats.get("expanded", 0),
                  "mask_ms": (t1 - t0) * 1e3, "search_ms": (t2 - t1) * 1e3}
        if path is not None and cfg.shortcut:
            path = shortcut(path, checker) if D is None else shortcut_field(path, D, problem.world_size, problem.clearance)
            extras["shortcut_ms"] = (time.perf_counter() - t2) * 1e3
        return finish(problem, path, t0, extras, reason_if_none="no grid path")
