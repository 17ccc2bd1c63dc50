"""Obstacle-distance fields on pixel grids, move margins, safe cells and line of sight.

Every planner and decoder that works on a grid of cell centres uses these: grid A*
(:mod:`ppnet.planners.astar`), PPNet's decoders (:mod:`ppnet.planners.ppnet.extract`), the map-kind data
generator. A field is an (n, n) array over the world square, cell (r, c) judged at its centre
((c + 0.5) px, (r + 0.5) px), px = S / n.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from ppnet.geometry.validity import GridChecker, feature_transform
from ppnet.render import circles_mask, resample_grid

SQRT2 = math.sqrt(2.0)


def move_margin(px: float, connectivity: int, clearance: float) -> float:
    """Extra clearance of free centres that keeps every move between them at ``clearance``.

    If both ends of a segment of length L are at distance >= c + m from every obstacle
    point q, the segment passes q at >= sqrt((c + m)^2 - L^2 / 4); that is >= c for
    m = sqrt(c^2 + L^2 / 4) - c (any obstacle shape: the argument is per obstacle point).
    """
    L = px * (SQRT2 if connectivity == 8 else math.sqrt(5.0))
    return math.sqrt(clearance * clearance + L * L / 4) - clearance


# ----------------------------------------------------------------------------- free masks


def circle_free_mask(circles, world_size: float, n: int, threshold: float) -> np.ndarray:
    """(n, n) bool: cell centre at distance >= ``threshold`` from every circle."""
    C = np.ascontiguousarray(np.asarray(circles, dtype=np.float64).reshape(-1, 3))
    return ~circles_mask(C, float(threshold), int(n), float(world_size) / n, True)


def free_mask(problem, n: int, margin: float) -> np.ndarray:
    """(n, n) bool: cell centres at least clearance + ``margin`` from the obstacles of a problem
    (circles: closed form; maps: the feature-transform distance)."""
    if problem.circles is not None:
        return circle_free_mask(problem.circles, problem.world_size, n, problem.clearance + margin)
    return GridChecker(problem.grid, problem.world_size, 0.0).centre_clearance(n) >= problem.clearance + margin


def safe_cells(problem, n: int, checker) -> np.ndarray:
    """(n, n) bool: pixel centres whose distance to the obstacles is at least the clearance
    plus the margin that keeps every 8-neighbour move between two of them valid
    (:func:`move_margin`). A decoder that only steps on these cells yields a
    polyline whose every inner segment is valid, so shortcutting keeps it valid."""
    px = problem.world_size / n
    need = problem.clearance + move_margin(px, 8, problem.clearance)
    if problem.circles is not None:
        return circle_free_mask(problem.circles, problem.world_size, n, need)
    return checker.centre_clearance(n) >= need


# ----------------------------------------------------------------------------- line of sight


@numba.njit(cache=True)
def _sample_blocked(D, px, ax, ay, bx, by, t, need):  # pragma: no cover - compiled
    """Whether the point a + t (b - a) may be closer than ``need`` on the clearance field ``D``
    (its cell's centre value less the Lipschitz correction for its distance to that centre)."""
    n = D.shape[0]
    x = ax + t * (bx - ax)
    y = ay + t * (by - ay)
    c = min(max(int(x / px), 0), n - 1)
    r = min(max(int(y / px), 0), n - 1)
    return D[r, c] - math.hypot(x - (c + 0.5) * px, y - (r + 0.5) * px) < need


@numba.njit(cache=True)
def los_field(D, px, ax, ay, bx, by, need):  # pragma: no cover - compiled
    """Conservative line of sight on a clearance field: every sample (a quarter cell apart)
    must keep ``need`` after the Lipschitz correction for its distance to its cell centre."""
    L = math.hypot(bx - ax, by - ay)
    k = max(int(math.ceil(L / (0.25 * px))), 1)
    stride = max(k // 16, 1)  # a few samples along the whole segment first: a blocked one is found sooner
    for s in range(stride, k, stride):
        if _sample_blocked(D, px, ax, ay, bx, by, s / k, need):
            return False
    for s in range(k + 1):
        if _sample_blocked(D, px, ax, ay, bx, by, s / k, need):
            return False
    return True


@numba.njit(cache=True)
def _los_field_many(D, px, A, B, need):  # pragma: no cover - compiled
    out = np.empty(A.shape[0], dtype=np.bool_)
    for i in range(A.shape[0]):
        out[i] = los_field(D, px, A[i, 0], A[i, 1], B[i, 0], B[i, 1], need)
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


def centre_clearance(checker) -> np.ndarray | None:
    """The field that line of sight on a map is judged on: a lower bound of the obstacle
    distance at the map checker's own pixel centres (``GridChecker.centre_bound``, from the
    checker's own feature transform: no extra pass), or None for circle worlds and empty maps."""
    if not isinstance(checker, GridChecker) or checker.empty:
        return None
    return checker.centre_bound()


def visible(checker, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(m,) bool: segments A -> B keep the clearance. Circle worlds: exact. Maps: the
    conservative compiled line of sight on :func:`centre_clearance` (early exit: long winding
    maze paths need thousands of these)."""
    D = centre_clearance(checker)
    if D is None:
        return checker.segments_valid(A, B)
    return los_field_many(D, checker.world_size, checker.clearance, A, B)


# ----------------------------------------------------------------------------- clearance view


def clearance_view(grid: np.ndarray, world_size: float, clearance: float, n: int) -> np.ndarray:
    """(n, n) bool, True = blocked: a map seen at n x n pixels in its configuration space, the
    input of a model trained on such views (data family "cspace"). A view pixel is free when
    any map cell it covers may be a cell the fine corridor search steps on: its centre's
    distance to the nearest blocked cell centre, less half a cell (an upper bound of its exact
    obstacle distance), is at least the clearance plus the 8-neighbour move margin of the map's
    cells. Every passage the clearance allows on the map's own grid thus stays open in the
    view, however narrow; a wall stays closed where its configuration-space thickness spans a
    whole view pixel (about twice the map cells a view pixel covers)."""
    g = np.asarray(grid, dtype=bool)
    m = g.shape[0]
    px = world_size / m
    if not g.any():
        return np.zeros((n, n), dtype=bool)
    if g.all():
        return np.ones((n, n), dtype=bool)
    dist = feature_transform(g)[1]
    need = (clearance + move_margin(px, 8, clearance)) / px + 0.5  # in cells, on the centre distance
    if m < n:
        return resample_grid(dist < need, n)
    return ~_any_at_least(dist, need, (np.arange(n + 1) * m) // n)


@numba.njit(cache=True)
def _any_at_least(dist, need, edges):  # pragma: no cover - compiled
    """(n, n) bool: some value of the block of rows edges[i]:edges[i + 1] and columns
    edges[j]:edges[j + 1] is >= need (one pass; clearance_view's pooling)."""
    n = edges.shape[0] - 1
    out = np.zeros((n, n), np.bool_)
    for i in range(n):
        for r in range(edges[i], edges[i + 1]):
            for j in range(n):
                if out[i, j]:
                    continue
                for c in range(edges[j], edges[j + 1]):
                    if dist[r, c] >= need:
                        out[i, j] = True
                        break
    return out


def sure_view(D: np.ndarray, need: float, n: int) -> np.ndarray:
    """(n, n) bool, True = every cell of the map grid ``D`` pools into the view pixel keeps
    ``need`` (D: a lower bound of the centre clearance, e.g. ``GridChecker.centre_bound``). The
    converse of :func:`clearance_view`'s test: a path of such pixels (8-connected) holds a path of
    such cells (two diagonal pixels meet at two diagonal cells), so a fine search in a band about
    it finds a path."""
    m = D.shape[0]
    if m < n:
        raise ValueError(f"sure_view pools a finer grid, got a {m} px grid for a {n} px view")
    return _all_at_least(np.ascontiguousarray(D, dtype=np.float64), float(need), (np.arange(n + 1) * m) // n)


@numba.njit(cache=True)
def _all_at_least(D, need, edges):  # pragma: no cover - compiled
    """(n, n) bool: every value of the block of rows edges[i]:edges[i + 1] and columns
    edges[j]:edges[j + 1] is >= need (one pass, row by row)."""
    n = edges.shape[0] - 1
    out = np.ones((n, n), np.bool_)
    for i in range(n):
        for r in range(edges[i], edges[i + 1]):
            for j in range(n):
                if not out[i, j]:
                    continue
                for c in range(edges[j], edges[j + 1]):
                    if D[r, c] < need:
                        out[i, j] = False
                        break
    return out
