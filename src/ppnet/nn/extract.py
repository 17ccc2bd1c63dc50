"""From a probability map to a world path: the paper's greedy rule, corridor A*, shortcutting.

All maps are (N, N) float arrays indexed by ``rc`` (row, col) and cover the problem's world
square; ``ppnet.render.xy_to_rc`` / ``rc_to_xy`` convert. Functions return ``None`` when no
path comes out, never a partial path.
"""

from __future__ import annotations

import heapq
import math

import numba
import numpy as np

from ppnet.render import rc_to_xy, xy_to_rc
from ppnet.validity import path_length

# 8-neighbourhood offsets (dr, dc) and their lengths
NBRS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)], dtype=np.int64)
NBR_LEN = np.hypot(NBRS[:, 0], NBRS[:, 1])


@numba.njit(cache=True)
def _walk(vals, w, cur, gr, gc, r2, max_steps, exclude_trail, offs):  # pragma: no cover - compiled
    """The greedy walk on the padded flat map ``vals`` (visited / border = -inf, edited in
    place): flat indices of the path, or an empty array when it fails."""
    path = np.empty(max_steps + 1, dtype=np.int64)
    path[0] = cur
    k_path = 1
    vals[cur] = -np.inf
    for _ in range(max_steps):
        r, c = cur // w, cur % w
        if (r - 1 - gr) ** 2 + (c - 1 - gc) ** 2 <= r2:
            return path[:k_path]
        best, bk, bd = -np.inf, -1, np.inf
        for o in offs:
            k = cur + o
            v = vals[k]
            if v > best or (v == best and v > -np.inf):
                kr, kc = k // w, k % w
                d = (kr - 1 - gr) ** 2 + (kc - 1 - gc) ** 2
                if v > best or d < bd:
                    best, bk, bd = v, k, d
        if bk < 0:
            return path[:0]  # boxed in by visited cells and the border
        if exclude_trail:
            for o in offs:
                if cur + o != bk:
                    vals[cur + o] = -np.inf
        cur = bk
        vals[cur] = -np.inf
        path[k_path] = cur
        k_path += 1
    return path[:0]


def greedy_walk(prob: np.ndarray, start_rc, goal_rc, goal_radius: float = 1.5,
                max_steps: int | None = None, exclude_trail: bool = True) -> np.ndarray | None:
    """The paper's rule: step to the unvisited 8-neighbour of highest probability.

    Ties go to the neighbour nearer the goal. Stops once within ``goal_radius`` pixels of the
    goal (the goal is appended) and fails (None) when boxed in or after ``max_steps`` (default
    4 N) steps. Returns the (k, 2) int rc path from start to goal. Cells of ``prob`` set to
    -inf are never entered (a free-space mask). Compiled with numba.

    ``exclude_trail``: on leaving a cell, also exclude its 8 neighbours, not just the cell. On
    a ridge a few pixels wide the plain rule (False) can turn round and walk back along a
    parallel lane of unvisited cells, doubling the path.
    """
    prob = np.asarray(prob, dtype=np.float64)
    n0, n1 = prob.shape
    w = n1 + 2  # padded width: the border is -inf, never chosen
    max_steps = max_steps if max_steps is not None else 4 * max(n0, n1)
    P = np.full((n0 + 2, w), -np.inf)
    P[1:-1, 1:-1] = prob
    offs = (NBRS[:, 0] * w + NBRS[:, 1]).astype(np.int64)
    gr, gc = int(goal_rc[0]), int(goal_rc[1])
    cur = (int(start_rc[0]) + 1) * w + int(start_rc[1]) + 1
    flat = _walk(P.ravel(), w, cur, gr, gc, float(goal_radius) ** 2, int(max_steps), bool(exclude_trail), offs)
    if len(flat) == 0:
        return None
    out = np.stack([flat // w, flat % w], axis=1) - 1
    if (out[-1] != (gr, gc)).any():
        out = np.vstack([out, [[gr, gc]]])
    return out.astype(np.int64)


def corridor_astar(mask: np.ndarray, start_rc, goal_rc, prob: np.ndarray | None = None,
                   centre_weight: float = 0.0, edge_px: float = 0.0) -> np.ndarray | None:
    """8-connected shortest path restricted to ``mask`` cells (start and goal always allowed).

    Step cost = length x penalty. With ``prob``: penalty 1 + centre_weight x (1 - prob). With
    ``edge_px`` > 0 instead: 1 + centre_weight x max(0, edge_px - d) / edge_px, d = pixel distance
    to the corridor's edge, so the path keeps to the middle of a corridor of half-width
    ``edge_px`` (the shortest path inside a clearance tube hugs its edge, i.e. the obstacles).
    Solved exactly by a compiled A* (numba) with the octile heuristic.
    """
    mask = np.asarray(mask, dtype=bool).copy()
    n0, n1 = mask.shape
    s = tuple(int(v) for v in start_rc)
    g = tuple(int(v) for v in goal_rc)
    mask[s] = mask[g] = True
    pen = None
    if prob is not None and centre_weight > 0:
        pen = 1.0 + centre_weight * (1.0 - np.clip(prob, 0.0, 1.0))
    elif edge_px > 0 and centre_weight > 0:
        from scipy.ndimage import distance_transform_edt

        d = distance_transform_edt(np.pad(mask, 1))[1:-1, 1:-1]
        pen = 1.0 + centre_weight * np.clip(edge_px - d, 0.0, None) / edge_px
    if pen is None:
        pen = np.ones(mask.shape)
    flat = _corridor_search(mask, np.ascontiguousarray(pen, dtype=np.float64), s[0] * n1 + s[1], g[0] * n1 + g[1])
    if len(flat) == 0:
        return None
    return np.stack([flat // n1, flat % n1], 1).astype(np.int64)


@numba.njit(cache=True)
def _corridor_search(mask, pen, s, g):  # pragma: no cover - compiled
    """A* on the 8-connected cells of ``mask``; a move into cell v costs its length x pen[v]
    (pen >= 1, so the octile distance is an admissible, consistent heuristic and the cost is
    Dijkstra's). Returns the flat cell indices from s to g, or an empty array."""
    n0, n1 = mask.shape
    dist = np.full(n0 * n1, np.inf)
    pred = np.full(n0 * n1, -1, dtype=np.int64)
    done = np.zeros(n0 * n1, dtype=np.bool_)
    gr, gc = g // n1, g % n1
    dist[s] = 0.0
    heap = [(0.0, s)]
    while len(heap) > 0:
        _, i = heapq.heappop(heap)
        if done[i]:
            continue
        done[i] = True
        if i == g:
            break
        r, c = i // n1, i % n1
        for m in range(8):
            rr, cc = r + NBRS[m, 0], c + NBRS[m, 1]
            if rr < 0 or rr >= n0 or cc < 0 or cc >= n1 or not mask[rr, cc]:
                continue
            j = rr * n1 + cc
            nd = dist[i] + NBR_LEN[m] * pen[rr, cc]
            if not done[j] and nd < dist[j]:
                dist[j] = nd
                pred[j] = i
                ar, ac = abs(rr - gr), abs(cc - gc)
                heapq.heappush(heap, (nd + max(ar, ac) + (math.sqrt(2.0) - 1.0) * min(ar, ac), j))
    if not done[g]:
        return np.empty(0, dtype=np.int64)
    k, i = 1, g
    while i != s:
        i = pred[i]
        k += 1
    out = np.empty(k, dtype=np.int64)
    i = g
    for q in range(k - 1, -1, -1):
        out[q] = i
        i = pred[i]
    return out


def rc_path_to_xy(rc: np.ndarray, start_xy, goal_xy, world_size: float, n: int) -> np.ndarray:
    """Pixel centres in world xy, with the exact start and goal as first and last vertex."""
    xy = rc_to_xy(rc, world_size, n)
    xy[0] = start_xy
    xy[-1] = goal_xy
    return xy


def centre_clearance(checker) -> np.ndarray | None:
    """A map checker's obstacle distance at its own pixel centres, or None for circle worlds
    and empty maps."""
    from ppnet.validity import GridChecker

    if not isinstance(checker, GridChecker) or checker.empty:
        return None
    return checker.centre_clearance(checker.n)


def visible(checker, A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """(m,) bool: segments A -> B keep the clearance. Circle worlds: exact. Maps: the
    conservative compiled line of sight on :func:`centre_clearance` (early exit: long winding
    maze paths need thousands of these)."""
    D = centre_clearance(checker)
    if D is None:
        return checker.segments_valid(A, B)
    from ppnet.planners.astar import los_field_many

    return los_field_many(D, checker.world_size, checker.clearance, A, B)


def shortcut(path: np.ndarray, checker) -> np.ndarray:
    """Greedy shortcutting: from each kept vertex jump to the farthest vertex in straight sight
    (:func:`visible`). Segments of the input not in sight are kept as they are (the result is
    then invalid and the exact re-check says so)."""
    from ppnet.planners.astar import shortcut as shortcut_exact
    from ppnet.planners.astar import shortcut_field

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
    from ppnet.render import densify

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


def start_goal_rc(problem, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixels of the start and goal on an n x n map of the problem's world."""
    s = xy_to_rc(np.asarray(problem.start), problem.world_size, n)[0]
    g = xy_to_rc(np.asarray(problem.goal), problem.world_size, n)[0]
    return s, g


def safe_cells(problem, n: int, checker) -> np.ndarray:
    """(n, n) bool: pixel centres whose distance to the obstacles is at least the clearance
    plus the margin that keeps every 8-neighbour move between two of them valid
    (``ppnet.planners.astar.move_margin``). A decoder that only steps on these cells yields a
    polyline whose every inner segment is valid, so shortcutting keeps it valid."""
    from ppnet.planners.astar import circle_free_mask, move_margin

    px = problem.world_size / n
    need = problem.clearance + move_margin(px, 8, problem.clearance)
    if problem.circles is not None:
        return circle_free_mask(problem.circles, problem.world_size, n, need)
    return checker.centre_clearance(n) >= need


def extract_path(problem, space: np.ndarray | None, prob: np.ndarray | None, decoder: str = "greedy",
                 do_repair: bool = True, do_shortcut: bool = True, goal_radius: float = 1.5,
                 centre_weight: float = 4.0, checker=None, safe: bool = True,
                 smooth_px: float = 1.0, space_prob: np.ndarray | None = None) -> tuple[np.ndarray | None, dict]:
    """Decoder + world coordinates + repair + shortcut: (xy path or None, figures).

    ``decoder``: "greedy" walks ``prob`` (the paper's rule); "astar" searches inside ``space``
    keeping to its middle; "hybrid" is greedy, then astar when the walk's path is not valid.
    ``safe``: decoders step only on :func:`safe_cells` (beyond the paper: the raw path is then
    valid without repair); a decoder that finds no path that way runs again unrestricted.
    ``smooth_px``: the greedy walk runs on M blurred by a Gaussian of this sigma (pixels; 0 =
    off; beyond the paper): pixel-level noise on a flat-topped ridge otherwise turns the walk
    back on itself (150 held-out c = 3 problems: 113 walks arrive unblurred, 143 at 1 px;
    benchmarks/bench_extraction.py).
    Figures: cost_raw (the decoder's polyline), waypoints_raw, repaired, decoder_used, safe.
    """
    from ppnet.validity import make_checker

    chk = checker or make_checker(problem)
    if prob is not None and smooth_px > 0 and decoder in ("greedy", "hybrid"):
        from scipy.ndimage import gaussian_filter

        prob = gaussian_filter(np.asarray(prob, dtype=np.float64), smooth_px, mode="nearest")
    free = None
    if safe:
        m = space if space is not None else prob
        free = safe_cells(problem, m.shape[0], chk)
    if decoder == "hybrid":
        path, figs, valid = _extract_safe(problem, space, prob, "greedy", do_repair, do_shortcut, goal_radius,
                                          centre_weight, chk, free)
        if valid:
            return path, figs
        path, figs, valid = _extract_safe(problem, space, prob, "astar", do_repair, do_shortcut, goal_radius,
                                          centre_weight, chk, free)
        if space_prob is None or valid:
            return path, figs
        bridged, bfigs, bvalid = _extract_one(problem, space, prob, "bridge", do_repair, do_shortcut, goal_radius,
                                              centre_weight, chk, free, space_prob)
        if bvalid:
            return bridged, {**bfigs, "safe": free is not None}
        return path, figs
    return _extract_safe(problem, space, prob, decoder, do_repair, do_shortcut, goal_radius, centre_weight, chk,
                         free)[:2]


def _extract_safe(problem, space, prob, decoder, do_repair, do_shortcut, goal_radius, centre_weight, chk, free):
    """(path, figs, valid): on the safe cells first, unrestricted when that finds no path."""
    if free is not None:
        path, figs, valid = _extract_one(problem, space, prob, decoder, do_repair, do_shortcut, goal_radius,
                                         centre_weight, chk, free)
        if path is not None:
            return path, {**figs, "safe": True}, valid
    path, figs, valid = _extract_one(problem, space, prob, decoder, do_repair, do_shortcut, goal_radius,
                                     centre_weight, chk)
    return path, {**figs, "safe": False}, valid


BRIDGE_WEIGHT = 10.0  # bridge decoder: a step outside the predicted space costs 11x one inside
BRIDGE_MIN_INSIDE = 0.5  # ... and its path must have at least this fraction of cells inside it


def _extract_one(problem, space, prob, decoder, do_repair, do_shortcut, goal_radius, centre_weight, chk,
                 free=None, space_prob=None):
    m = space if space is not None else prob
    n = m.shape[0]
    s_rc, g_rc = start_goal_rc(problem, n)
    if free is not None:  # start and goal pixels stay allowed
        free = free.copy()
        free[tuple(s_rc)] = free[tuple(g_rc)] = True
    if decoder == "greedy":
        if prob is None:
            raise ValueError("the greedy decoder needs a probability map")
        rc = greedy_walk(prob if free is None else np.where(free, prob, -np.inf), s_rc, g_rc,
                         goal_radius=goal_radius)
    elif decoder == "astar":
        rc = corridor_astar(space if free is None else space & free, s_rc, g_rc, centre_weight=centre_weight,
                            edge_px=problem.clearance * n / problem.world_size)
    elif decoder == "bridge":
        mask = np.ones((n, n), dtype=bool) if free is None else free
        rc = corridor_astar(mask, s_rc, g_rc, prob=space_prob, centre_weight=BRIDGE_WEIGHT)
        if rc is not None:
            inside = float(np.mean(space_prob[rc[:, 0], rc[:, 1]] > 0.5))
            if inside < BRIDGE_MIN_INSIDE:  # mostly outside the prediction: that is A*, not PPNet
                return None, {"decoder_used": decoder, "bridge_inside": inside}, False
    else:
        raise ValueError(f"unknown decoder {decoder!r}; valid: greedy, astar, hybrid")
    if rc is None:
        return None, {"decoder_used": decoder}, False
    path = rc_path_to_xy(rc, problem.start, problem.goal, problem.world_size, n)
    figs = {"cost_raw": path_length(path), "waypoints_raw": len(path), "decoder_used": decoder, "repaired": False}
    raw = path
    if do_shortcut:
        path = shortcut(raw, chk)
    valid = chk.check_path(path).valid
    if do_repair and not valid:  # repair only what needs it
        fixed = repair(raw, chk, 0.5 * problem.world_size / n)
        figs["repaired"] = True
        path = shortcut(fixed, chk) if do_shortcut else fixed
        if not chk.check_path(path).valid and do_shortcut:
            path = shortcut(repair(path, chk, 0.5 * problem.world_size / n), chk)  # once more on the result
        valid = chk.check_path(path).valid
    if do_shortcut and len(path) > 2 and valid:
        path = pull_taut(path, chk)
        valid = chk.check_path(path).valid  # maps: pull_taut judges sight on the centre field
    return path, figs, valid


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
