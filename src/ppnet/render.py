"""Rasterisation of circles, path tubes and waypoint lines onto N x N pixel grids.

Pixel (r, c) is the square [c*px, (c+1)*px) x [r*px, (r+1)*px), px = S / N, and is
judged by its centre ((c + 0.5) px, (r + 0.5) px). All work is windowed per primitive, so
the cost scales with the drawn area, not with N^2 times the number of primitives.
"""

from __future__ import annotations

import math

import numba
import numpy as np

RED = np.array([255, 0, 0], dtype=np.uint8)


def _windows(cx, cy, half, px, n):
    """Per-primitive pixel windows: (m, K) column and row indices around centres."""
    K = int(np.ceil(2 * half.max() / px)) + 2 if len(half) else 1
    c0 = np.floor(cx / px - half / px).astype(np.int64) - 1
    r0 = np.floor(cy / px - half / px).astype(np.int64) - 1
    off = np.arange(K + 1)
    cols = c0[:, None] + off[None, :]
    rows = r0[:, None] + off[None, :]
    return cols, rows


def circles_grid(circles: np.ndarray, world_size: float, n: int) -> np.ndarray:
    """(n, n) bool: pixel centre inside (or on) a circle: (x - cx)^2 + (y - cy)^2 <= r^2 at the
    centre, tested on each circle's bounding rows and columns (compiled)."""
    circles = np.ascontiguousarray(circles, dtype=np.float64).reshape(-1, 3)
    return circles_mask(circles, 0.0, int(n), float(world_size) / n, False)


@numba.njit(cache=True)
def circles_mask(circles, add, n, px, strict):  # pragma: no cover - compiled
    """(n, n) bool: pixel centres within r + ``add`` of a circle (x, y, r): d^2 < (r + add)^2 when
    ``strict``, else <=; each circle tests only its bounding rows and columns. The rasteriser
    of circle worlds (add 0, not strict) and of their clearance masks (ppnet.geometry.fields)."""
    grid = np.zeros((n, n), dtype=np.bool_)
    for k in range(circles.shape[0]):
        cx, cy = circles[k, 0], circles[k, 1]
        R = circles[k, 2] + add
        R2 = R * R
        c0 = max(int(math.floor((cx - R) / px - 0.5)), 0)
        c1 = min(int(math.ceil((cx + R) / px - 0.5)), n - 1)
        r0 = max(int(math.floor((cy - R) / px - 0.5)), 0)
        r1 = min(int(math.ceil((cy + R) / px - 0.5)), n - 1)
        for row in range(r0, r1 + 1):
            dy = (row + 0.5) * px - cy
            for col in range(c0, c1 + 1):
                dx = (col + 0.5) * px - cx
                d2 = dx * dx + dy * dy
                if d2 < R2 or (not strict and d2 == R2):
                    grid[row, col] = True
    return grid


def polygons_grid(polys: np.ndarray, world_size: float, n: int) -> np.ndarray:
    """(n, n) bool: pixel centre inside (or on) a convex polygon; polys (p, k, 2) xy vertices."""
    grid = np.zeros((n, n), dtype=bool)
    px = world_size / n
    for poly in np.asarray(polys, dtype=np.float64).reshape(-1, *np.shape(polys)[1:]):
        lo = np.clip(np.floor(poly.min(axis=0) / px).astype(int), 0, n - 1)
        hi = np.clip(np.ceil(poly.max(axis=0) / px).astype(int), 0, n - 1)
        X, Y = np.meshgrid((np.arange(lo[0], hi[0] + 1) + 0.5) * px, (np.arange(lo[1], hi[1] + 1) + 0.5) * px)
        e = np.roll(poly, -1, axis=0) - poly  # (k, 2)
        side = e[:, None, None, 0] * (Y[None] - poly[:, None, None, 1]) - e[:, None, None, 1] * (X[None] - poly[:, None, None, 0])
        inside = np.all(side >= 0, axis=0) | np.all(side <= 0, axis=0)
        grid[lo[1]:hi[1] + 1, lo[0]:hi[0] + 1] |= inside
    return grid


def tube_mask(path: np.ndarray, clearance: float, world_size: float, n: int) -> np.ndarray:
    """(n, n) bool: pixel centre within ``clearance`` of the polyline (round caps included)."""
    P = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    px = world_size / n
    # split long segments so each window stays small
    P = densify(P, step=2.0 * px)
    a, b = P[:-1], P[1:]
    if len(a) == 0:
        a = b = P[:1]
    mid = (a + b) / 2
    half = np.hypot(*(b - a).T) / 2 + clearance
    cols, rows = _windows(mid[:, 0], mid[:, 1], half, px, n)  # (m, K)
    K = cols.shape[1]
    X = np.broadcast_to((cols + 0.5)[:, None, :] * px, (len(a), K, K))
    Y = np.broadcast_to((rows + 0.5)[:, :, None] * px, (len(a), K, K))
    # distance of each window pixel to its own segment
    ab = b - a
    L2 = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    apx = X - a[:, 0, None, None]
    apy = Y - a[:, 1, None, None]
    t = np.clip((apx * ab[:, 0, None, None] + apy * ab[:, 1, None, None]) / L2[:, None, None], 0, 1)
    dx = apx - t * ab[:, 0, None, None]
    dy = apy - t * ab[:, 1, None, None]
    ok = (dx * dx + dy * dy) <= clearance * clearance
    ok &= (cols[:, None, :] >= 0) & (cols[:, None, :] < n) & (rows[:, :, None] >= 0) & (rows[:, :, None] < n)
    mask = np.zeros((n, n), dtype=bool)
    m, i, j = np.nonzero(ok)
    mask[rows[m, i], cols[m, j]] = True
    return mask


def densify(P: np.ndarray, step: float) -> np.ndarray:
    """Insert vertices so that no segment is longer than ``step`` (keeps the originals): segment
    i of length d gets k = max(ceil(d / step), 1) pieces, vertices P[i] + (j / k) (P[i+1] - P[i]).
    Compiled (a repair densifies a short path a few times per problem: numpy's per-call overhead
    was most of it); ``tests/test_geometry.py`` holds it to the numpy form."""
    P = np.asarray(P, dtype=np.float64).reshape(-1, 2)
    if len(P) < 2:
        return P
    return _densify(np.ascontiguousarray(P), float(step))


@numba.njit(cache=True)
def _densify(P, step):  # pragma: no cover - compiled
    m = P.shape[0] - 1
    k = np.empty(m, np.int64)
    for i in range(m):
        k[i] = max(int(math.ceil(math.hypot(P[i + 1, 0] - P[i, 0], P[i + 1, 1] - P[i, 1]) / step)), 1)
    out = np.empty((k.sum() + 1, 2))
    q = 0
    for i in range(m):
        dx, dy = P[i + 1, 0] - P[i, 0], P[i + 1, 1] - P[i, 1]
        for j in range(k[i]):
            t = j / k[i]
            out[q, 0] = P[i, 0] + t * dx
            out[q, 1] = P[i, 1] + t * dy
            q += 1
    out[q] = P[m]
    return out


def xy_to_rc(xy: np.ndarray, world_size: float, n: int) -> np.ndarray:
    """World xy -> integer (row, col) of the containing pixel, clipped to the grid."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    px = world_size / n
    rc = np.floor(xy[:, ::-1] / px).astype(np.int64)
    return np.minimum(np.maximum(rc, 0), n - 1)  # np.clip's, without its per-call overhead


def pixel_rc(pt, world_size: float, n: int) -> tuple[int, int]:
    """:func:`xy_to_rc` of one point, in plain Python (the same floor of the same float64
    quotient): no numpy call for the two ends of a problem."""
    px = world_size / n
    return (min(max(math.floor(float(pt[1]) / px), 0), n - 1), min(max(math.floor(float(pt[0]) / px), 0), n - 1))


def rc_to_xy(rc: np.ndarray, world_size: float, n: int) -> np.ndarray:
    """Integer (row, col) -> world xy of the pixel centre."""
    rc = np.asarray(rc, dtype=np.float64).reshape(-1, 2)
    return (rc[:, ::-1] + 0.5) * (world_size / n)


def waypoint_mask(path: np.ndarray, world_size: float, n: int) -> np.ndarray:
    """(n, n) bool: the polyline as an 8-connected line of pixels, without gaps."""
    P = densify(np.asarray(path, dtype=np.float64), step=0.45 * world_size / n)
    rc = xy_to_rc(P, world_size, n)
    mask = np.zeros((n, n), dtype=bool)
    mask[rc[:, 0], rc[:, 1]] = True
    return mask


def _marker_windows(start, goal, world_size: float, n: int, marker: int):
    """The (row slice, col slice) of the start and goal marker squares."""
    h = marker // 2
    out = []
    for pt in (start, goal):
        r, c = pixel_rc(pt, world_size, n)
        out.append((slice(max(r - h, 0), r + h + 1), slice(max(c - h, 0), c + h + 1)))
    return out


def problem_image(grid: np.ndarray, start, goal, world_size: float, marker: int = 7) -> np.ndarray:
    """(n, n, 3) uint8 RGB: white free, black blocked, red marker squares at start and goal."""
    n = grid.shape[0]
    img = np.where(grid[..., None], np.uint8(0), np.uint8(255)).repeat(3, axis=2)
    for rows, cols in _marker_windows(start, goal, world_size, n, marker):
        img[rows, cols] = RED
    return img


def problem_tensor(grid: np.ndarray, start, goal, world_size: float, marker: int = 7,
                   out: np.ndarray | None = None) -> np.ndarray:
    """(3, n, n) float32: ``problem_image(...).transpose(2, 0, 1) / 255`` (the networks' input),
    written directly (into ``out`` when given)."""
    n = grid.shape[0]
    x = np.empty((3, n, n), np.float32) if out is None else out
    np.logical_not(grid, out=x[0], casting="unsafe")
    x[1] = x[0]
    x[2] = x[0]
    for rows, cols in _marker_windows(start, goal, world_size, n, marker):
        x[0, rows, cols] = 1.0
        x[1:, rows, cols] = 0.0
    return x


@numba.njit(cache=True)
def _any_pool(grid, edges):  # pragma: no cover - compiled
    """(n, n) bool: output (i, j) blocked when any input pixel of rows edges[i]:edges[i + 1] and
    columns edges[j]:edges[j + 1] is (in one compiled pass, not numpy's two reduceat passes)."""
    n = edges.shape[0] - 1
    rows = np.zeros((n, grid.shape[1]), np.bool_)
    for i in range(n):
        for r in range(edges[i], edges[i + 1]):
            for c in range(grid.shape[1]):
                rows[i, c] |= grid[r, c]
    out = np.zeros((n, n), np.bool_)
    for i in range(n):
        for j in range(n):
            for c in range(edges[j], edges[j + 1]):
                if rows[i, c]:
                    out[i, j] = True
                    break
    return out


def resample_grid(grid: np.ndarray, n: int) -> np.ndarray:
    """Occupancy grid resampled to n x n; an output pixel is blocked if any input pixel it covers is."""
    grid = np.asarray(grid, dtype=bool)
    N = grid.shape[0]
    if N == n:
        return grid.copy()
    if N > n:
        return _any_pool(np.ascontiguousarray(grid), (np.arange(n + 1) * N) // n)
    idx = (np.arange(n) * N) // n  # upsampling: nearest
    return grid[idx][:, idx]
