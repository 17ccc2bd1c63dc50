"""Proving that no path exists: reachability over a conservative over-approximation of the free
space, on the checker's own grid.

A problem has no valid path when its goal cannot be reached from its start even through a
region larger than the free space. That region is made of *possibly free* cells of a grid over
the world: cells that might hold a point the checker accepts (distance >= c). If no 8-connected
chain of possibly free cells joins a cell holding the start to a cell holding the goal, no path
exists: :func:`no_path_exists` says so, and only then. The chains are the 8-connected
components of the possibly free cells (``scipy.ndimage.label``: a labelling, no path search, about
20 x faster than the A* of :mod:`ppnet.geometry.search` exhausting a component).

Why this never says "no path" of a problem that has one (soundness):

* **Circle worlds.** The checker's obstacle distance d is exact and 1-Lipschitz, so a cell of side
  h holds a point with d >= c only if d(centre) + h / sqrt 2 >= c: the other cells are left out.
  A valid path is a continuous curve of points with d >= c; the closed cells it crosses are
  possibly free, and two closed cells that a curve passes between share an edge or a corner, so
  they form an 8-connected chain from the start's cell to the goal's.
* **Maps.** The checker (:class:`ppnet.geometry.validity.GridChecker`) measures a point's distance
  to the blocked squares among the nearest-obstacle features of the 3 x 3 pixels around the
  point's pixel: an upper bound of the true distance, and within one pixel the minimum of the
  distances to fixed squares, so 1-Lipschitz there. The proof's cells subdivide the map's pixels
  (k x k per pixel, k <= 3), so the same centre + half-diagonal bound holds per cell; cells inside
  a blocked pixel are left out (every point there is at distance 0). The checker judges a path at
  samples at most a quarter pixel apart (its vertices included); two samples that close lie in
  the same or 8-adjacent cells, because a cell is at least a third of a pixel wide. So the samples
  of every path the checker accepts form an 8-connected chain of possibly free cells, and so do
  those of every truly valid path (the checker's distance is an upper bound of the true one).

Resolution: cells of about a quarter of the clearance (:data:`CELLS_PER_CLEARANCE`), at most 3 per
map pixel and at most :data:`MAX_SIDE` per side (a map is never cut coarser than its own pixels).
Then a passage narrower than about 1.65 c (c >= 4/3 pixel on maps) is proven closed; one between
that and 2 c is closed too but not proven so, and the planners report their own failure there.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ppnet.geometry.fields import circle_free_mask
from ppnet.geometry.validity import EPS, ENDPOINT_TOL, GridChecker, make_checker

CELLS_PER_CLEARANCE = 4  # proof cells of side ~ c / 4: passages under ~1.65 c are proven closed
MAX_PER_PIXEL = 3  # maps: at most 3 x 3 cells per pixel (cells wider than the checker's quarter-pixel samples)
MAX_SIDE = 2048  # cells per side at most (a map larger than this is cut at its own pixels)


def possibly_free(problem, checker=None) -> np.ndarray:
    """(n, n) bool: the cells of the proof grid (row 0 at the top, cell (r, c) the square
    [c h, (c + 1) h) x [r h, (r + 1) h), h = S / n) that might hold a point the checker accepts."""
    checker = checker if checker is not None else make_checker(problem)
    S, c = problem.world_size, problem.clearance
    slack = EPS + 1e-9 * S  # the checker's own slack on distances, and rounding
    if problem.circles is None:
        N = problem.grid.shape[0]
        k = min(max(math.ceil(CELLS_PER_CLEARANCE * (S / N) / c), 1), MAX_PER_PIXEL)
        k = max(1, min(k, MAX_SIDE // N))
        n = k * N
        if isinstance(checker, GridChecker) and checker.empty:
            return np.ones((n, n), dtype=bool)
        D = checker.centre_clearance(n)  # distance at the cell centres (an upper bound of the true one)
        blocked = np.repeat(np.repeat(np.asarray(problem.grid, dtype=bool), k, axis=0), k, axis=1)
        return ~blocked & (D + (S / n) / math.sqrt(2.0) >= c - slack)
    n = min(max(math.ceil(CELLS_PER_CLEARANCE * S / c), 1), MAX_SIDE)
    need = c - (S / n) / math.sqrt(2.0) - slack  # centre distance a possibly free cell needs
    if need <= 0 or len(problem.circles) == 0:
        return np.ones((n, n), dtype=bool)
    return circle_free_mask(problem.circles, S, n, need)


def _cells_holding(pt, n: int, h: float, tol: float) -> list[int]:
    """Flat indices of the cells within ``tol`` of a point (1, 2 or 4 cells)."""
    def span(v):
        return sorted({min(max(int(math.floor((v + d) / h)), 0), n - 1) for d in (-tol, 0.0, tol)})

    return [r * n + col for r in span(pt[1]) for col in span(pt[0])]


def no_path_exists(problem, checker=None, stats: dict | None = None) -> bool:
    """True only when no valid path can exist (see the module doc for why); False means "a path
    may exist", not that one does. ``stats`` gets ``reach_cells`` (cells per side) and
    ``reach_ms``."""
    t0 = time.perf_counter()
    free = possibly_free(problem, checker)
    n = free.shape[0]
    h = problem.world_size / n
    tol = ENDPOINT_TOL + 1e-9 * problem.world_size  # a path starts / ends within ENDPOINT_TOL of them
    from scipy.ndimage import label

    labels = label(free, structure=np.ones((3, 3), dtype=bool))[0].ravel()  # 8-connected components, 0 = left out
    # a cell holding the start that is not possibly free holds no valid first vertex: it joins nothing
    reached = {int(labels[i]) for i in _cells_holding(problem.start, n, h, tol)} - {0}
    joined = any(int(labels[j]) in reached for j in _cells_holding(problem.goal, n, h, tol))
    if stats is not None:
        stats["reach_cells"] = n
        stats["reach_ms"] = (time.perf_counter() - t0) * 1e3
    return not joined
