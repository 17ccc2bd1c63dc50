"""Distances between points, segments, circles and convex polygons, in closed form.

The one home of the segment-circle formula: the checkers (:mod:`ppnet.geometry.validity`),
the OMPL validity callbacks and the data generators all call these.
"""

from __future__ import annotations

import math

import numba
import numpy as np


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances between points p (k, 2) and segments a->b (m, 2): returns (m, k)."""
    ax, ay = a[:, 0:1], a[:, 1:2]  # (m, 1)
    abx, aby = b[:, 0:1] - ax, b[:, 1:2] - ay
    L2 = abx * abx + aby * aby
    L2 = np.where(L2 > 0, L2, 1.0)
    apx = p[None, :, 0] - ax  # (m, k)
    apy = p[None, :, 1] - ay
    t = np.clip((apx * abx + apy * aby) / L2, 0.0, 1.0)
    dx = apx - t * abx
    dy = apy - t * aby
    return np.sqrt(dx * dx + dy * dy)


def _cross(ox, oy, ax, ay, bx, by):
    return (ax - ox) * (by - oy) - (ay - oy) * (bx - ox)


def segment_polygon_distance(a: np.ndarray, b: np.ndarray, polys: np.ndarray) -> np.ndarray:
    """Distances between segments a->b (m, 2) and convex polygons (p, k, 2) given by their
    vertices in order: returns (m, p); 0 where a segment touches or enters a polygon."""
    a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
    b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
    polys = np.asarray(polys, dtype=np.float64)
    m, (p, k) = len(a), polys.shape[:2]
    if p == 0 or m == 0:
        return np.full((m, p), np.inf)
    e0 = polys.reshape(-1, 2)  # (p*k, 2) edge starts
    e1 = np.roll(polys, -1, axis=1).reshape(-1, 2)  # edge ends
    # distance between non-crossing segments: min of the four endpoint-segment distances
    d = np.minimum(point_segment_distance(e0, a, b), point_segment_distance(e1, a, b))  # (m, p*k)
    d = np.minimum(d, point_segment_distance(a, e0, e1).T)
    d = np.minimum(d, point_segment_distance(b, e0, e1).T)
    # proper crossings of the segment with an edge
    ax, ay, bx, by = a[:, 0:1], a[:, 1:2], b[:, 0:1], b[:, 1:2]
    cx, cy, dx, dy = e0[None, :, 0], e0[None, :, 1], e1[None, :, 0], e1[None, :, 1]
    d1 = _cross(ax, ay, bx, by, cx, cy)
    d2 = _cross(ax, ay, bx, by, dx, dy)
    d3 = _cross(cx, cy, dx, dy, ax, ay)
    d4 = _cross(cx, cy, dx, dy, bx, by)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    d = np.where(crossing, 0.0, d).reshape(m, p, k).min(axis=2)
    # segment entirely inside a polygon: its start is on the inner side of every edge
    ex = (e1 - e0).reshape(p, k, 2)
    rel = a[:, None, None, :] - polys[None]  # (m, p, k, 2)
    side = ex[None, :, :, 0] * rel[..., 1] - ex[None, :, :, 1] * rel[..., 0]
    inside = np.all(side >= 0, axis=2) | np.all(side <= 0, axis=2)
    return np.where(inside, 0.0, d)


@numba.njit(cache=True)
def segment_point_sq(ax, ay, bx, by, px, py):  # pragma: no cover - compiled
    """Squared distance from point p to segment a -> b (a point when a == b)."""
    abx, aby = bx - ax, by - ay
    L2 = abx * abx + aby * aby
    if not L2 > 0:
        L2 = 1.0
    apx, apy = px - ax, py - ay
    t = min(max((apx * abx + apy * aby) / L2, 0.0), 1.0)
    dx, dy = apx - t * abx, apy - t * aby
    return dx * dx + dy * dy


@numba.njit(cache=True)
def _circle_points(p, circles):  # pragma: no cover - compiled
    out = np.empty(p.shape[0])
    for i in range(p.shape[0]):
        best = np.inf
        for k in range(circles.shape[0]):
            best = min(best, math.hypot(p[i, 0] - circles[k, 0], p[i, 1] - circles[k, 1]) - circles[k, 2])
        out[i] = max(best, 0.0)
    return out


def circle_points_clearance(pts: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """(k,) min over circles of (point-centre distance - radius), >= 0."""
    pts = _writable(pts, 2)
    C = _writable(circles, 3)
    if len(C) == 0:
        return np.full(len(pts), np.inf)
    return _circle_points(pts, C)


@numba.njit(cache=True)
def segment_circles_clearance(ax, ay, bx, by, circles):  # pragma: no cover - compiled
    """min over circles of (segment-centre distance - radius), >= 0, for one segment a -> b."""
    best = np.inf
    for k in range(circles.shape[0]):
        best = min(best, math.sqrt(segment_point_sq(ax, ay, bx, by, circles[k, 0], circles[k, 1])) - circles[k, 2])
    return max(best, 0.0)


@numba.njit(cache=True)
def _circle_segments(a, b, circles):  # pragma: no cover - compiled
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        out[i] = segment_circles_clearance(a[i, 0], a[i, 1], b[i, 0], b[i, 1], circles)
    return out


@numba.njit(cache=True)
def circle_path_clearance(P, circles):  # pragma: no cover - compiled
    """(the smallest clearance of the segments of the polyline ``P``, the first segment that has it)
    in one pass, each as :func:`circle_segments_clearance` gives it (the exact check of a path
    calls this a handful of times per problem: numpy's per-call overhead was most of its cost)."""
    dmin, imin = np.inf, 0
    for i in range(P.shape[0] - 1):
        d = segment_circles_clearance(P[i, 0], P[i, 1], P[i + 1, 0], P[i + 1, 1], circles)
        if d < dmin:
            dmin, imin = d, i
    return dmin, imin


def circle_segments_clearance(a: np.ndarray, b: np.ndarray, circles: np.ndarray) -> np.ndarray:
    """(m,) min over circles of (segment-centre distance - radius), >= 0, for segments a -> b."""
    a = _writable(a, 2)
    b = _writable(b, 2)
    C = _writable(circles, 3)
    if len(C) == 0:
        return np.full(len(a), np.inf)
    return _circle_segments(a, b, C)


def _writable(x, cols: int) -> np.ndarray:
    """C-contiguous, writable float64 (k, cols): a read-only view (np.broadcast_to) would make
    numba compile a second signature of the kernel in the middle of a timed run."""
    x = np.ascontiguousarray(x, dtype=np.float64).reshape(-1, cols)
    return x if x.flags.writeable else x.copy()


@numba.njit(cache=True)
def segment_clear_of_circles(ax, ay, bx, by, circles, clearance):  # pragma: no cover - compiled
    """True when segment a -> b keeps at least ``clearance`` from every circle (x, y, r); the
    scalar test of planners that call it once per motion (OMPL)."""
    lox, hix = min(ax, bx), max(ax, bx)
    loy, hiy = min(ay, by), max(ay, by)
    for k in range(circles.shape[0]):
        R = circles[k, 2] + clearance
        cx, cy = circles[k, 0], circles[k, 1]
        if cx + R < lox or cx - R > hix or cy + R < loy or cy - R > hiy:
            continue  # bounding boxes apart
        if segment_point_sq(ax, ay, bx, by, cx, cy) < R * R:
            return False
    return True
