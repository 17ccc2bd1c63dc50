"""Path simplification any planner's result can take: shortcut, repair, pull-taut.

Each step takes a polyline (k, 2) in world xy and a checker (:mod:`ppnet.geometry.validity`).
Shortcut and pull-taut never lengthen a path and never make a valid path invalid (pull-taut
on maps judges sight on the conservative centre field, so the exact re-check has the last
word); repair pushes vertices off the obstacles. :func:`simplify` is shortcut + pull-taut,
the post-processing a benchmark applies to every planner alike.
"""

from __future__ import annotations

import numba
import numpy as np

from ppnet.geometry.fields import centre_clearance, field_need, los_field, visible
from ppnet.geometry.validity import path_length
from ppnet.render import densify


def shortcut_exact(path: np.ndarray, checker) -> np.ndarray:
    """Greedy shortcut judged by the exact checker: from each kept vertex jump to the farthest
    vertex in sight (``checker.segments_valid``)."""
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
def _shortcut_field(P, D, px, need):  # pragma: no cover - compiled
    keep = np.zeros(P.shape[0], dtype=np.int64)
    m = 1
    i = 0
    last = P.shape[0] - 1
    while i < last:
        j = last
        while j > i + 1 and not los_field(D, px, P[i, 0], P[i, 1], P[j, 0], P[j, 1], need):
            j -= 1
        keep[m] = j
        m += 1
        i = j
    return keep[:m]


def shortcut_field(path: np.ndarray, D: np.ndarray, world_size: float, clearance: float) -> np.ndarray:
    """Greedy shortcut with line of sight judged on a clearance field (fast on maps; the
    exact re-check still has the last word)."""
    P = np.ascontiguousarray(path, dtype=np.float64)
    need = field_need(world_size, D.shape[0], clearance)
    return P[_shortcut_field(P, np.ascontiguousarray(D, dtype=np.float64), world_size / D.shape[0], need)]


def shortcut(path: np.ndarray, checker) -> np.ndarray:
    """Greedy shortcutting: from each kept vertex jump to the farthest vertex in straight sight
    (:func:`visible`). Segments of the input not in sight are kept as they are (the result is
    then invalid and the exact re-check says so)."""
    P = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(P) <= 2:
        return P
    D = centre_clearance(checker)
    if D is not None:
        return shortcut_field(P, D, checker.world_size, checker.clearance)
    return shortcut_exact(P, checker)


def repair(path: np.ndarray, checker, step: float, margin: float = 0.05, iters: int = 20) -> np.ndarray:
    """Push vertices that are closer than clearance + ``margin`` away from the obstacles.

    The path is densified to ``step`` (about a pixel) and each offending vertex moves along the
    numerical gradient of the obstacle distance by its deficit; start and goal stay fixed. This
    undoes the half-pixel snapping of a pixel path, which matters where the label is taut
    against an obstacle at exactly the clearance.
    """
    P = densify(np.asarray(path, dtype=np.float64), step).copy()
    c = checker.clearance + margin
    h = 0.25 * step
    ex, ey = np.array([h, 0.0]), np.array([0.0, h])
    for _ in range(iters):
        d = checker.point_clearance(P)
        bad = d < c
        bad[0] = bad[-1] = False
        if not bad.any():
            break
        Q = P[bad]
        gx = checker.point_clearance(Q + ex) - checker.point_clearance(Q - ex)
        gy = checker.point_clearance(Q + ey) - checker.point_clearance(Q - ey)
        g = np.stack([gx, gy], 1)
        norm = np.linalg.norm(g, axis=1, keepdims=True)
        g = np.where(norm > 1e-12, g / np.maximum(norm, 1e-12), 0.0)
        P[bad] = np.clip(Q + g * (c - d[bad])[:, None], 0.0, checker.world_size)
    return P


PULL_STEPS = (1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125)


def pull_taut(path: np.ndarray, checker, passes: int = 4, tol: float = 1e-3) -> np.ndarray:
    """Shorten a valid polyline by moving each inner vertex towards the chord of its two
    neighbours, or along either adjacent segment (fractions ``PULL_STEPS`` of the way): the
    shortest candidate that keeps both adjacent segments valid wins; a vertex whose chord is
    valid is dropped. Every accepted move keeps the path valid and makes it shorter, so the
    result is valid and never longer. Stops after ``passes`` sweeps or once a sweep gains
    less than ``tol`` x the length. Beyond the paper: it recovers the length lost to
    pixel-centre vertices kept a move margin away from the obstacles."""
    P = np.asarray(path, dtype=np.float64).copy()
    ts = np.asarray(PULL_STEPS)[:, None]
    k = 3 * len(PULL_STEPS)
    for _ in range(passes):
        gain = 0.0
        i = 1
        while i < len(P) - 1:
            a, v, b = P[i - 1], P[i], P[i + 1]
            ab = b - a
            L2 = float(ab @ ab)
            t = 0.0 if L2 == 0 else min(max(float((v - a) @ ab) / L2, 0.0), 1.0)
            cand = np.concatenate([v + ts * (tgt - v) for tgt in (a + t * ab, a, b)])  # (k, 2)
            # one call: a -> candidates, candidates -> b, and the chord a -> b
            A = np.concatenate([np.broadcast_to(a, (k, 2)), cand, a[None]])
            B = np.concatenate([cand, np.broadcast_to(b, (k, 2)), b[None]])
            valid = visible(checker, A, B)
            old = np.hypot(*(v - a)) + np.hypot(*(b - v))
            if valid[-1]:
                P = np.delete(P, i, axis=0)
                gain += old - np.sqrt(L2)
                continue
            new = np.hypot(*(cand - a).T) + np.hypot(*(b - cand).T)
            good = valid[:k] & valid[k:2 * k] & (new < old - 1e-9)
            if good.any():
                j = int(np.argmin(np.where(good, new, np.inf)))
                P[i] = cand[j]
                gain += old - new[j]
            i += 1
        if gain <= tol * path_length(P):
            break
    return P


def simplify(path: np.ndarray, checker) -> np.ndarray:
    """Shortcut, then pull-taut (when more than two vertices remain)."""
    P = shortcut(path, checker)
    return pull_taut(P, checker) if len(P) > 2 else P
