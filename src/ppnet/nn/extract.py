"""From a probability map to a world path: the paper's greedy rule, corridor A*, shortcutting.

All maps are (N, N) float arrays indexed by ``rc`` (row, col) and cover the problem's world
square; ``ppnet.render.xy_to_rc`` / ``rc_to_xy`` convert. Functions return ``None`` when no
path comes out, never a partial path.
"""

from __future__ import annotations

import math

import numpy as np

from ppnet.render import rc_to_xy, xy_to_rc

# 8-neighbourhood offsets (dr, dc) and their lengths
NBRS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)], dtype=np.int64)
NBR_LEN = np.hypot(NBRS[:, 0], NBRS[:, 1])


def greedy_walk(prob: np.ndarray, start_rc, goal_rc, goal_radius: float = 1.5,
                max_steps: int | None = None, exclude_trail: bool = True) -> np.ndarray | None:
    """The paper's rule: step to the unvisited 8-neighbour of highest probability.

    Ties go to the neighbour nearer the goal. Stops once within ``goal_radius`` pixels of the
    goal (the goal is appended) and fails (None) when boxed in or after ``max_steps`` (default
    4 N) steps. Returns the (k, 2) int rc path from start to goal.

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
    vals = P.ravel().tolist()  # flat python list: the walk is a scalar loop
    offs = [int(dr) * w + int(dc) for dr, dc in NBRS]
    gr, gc = int(goal_rc[0]), int(goal_rc[1])
    cur = (int(start_rc[0]) + 1) * w + int(start_rc[1]) + 1
    path = [cur]
    vals[cur] = -math.inf  # visited
    r2 = goal_radius * goal_radius
    for _ in range(max_steps):
        r, c = divmod(cur, w)
        if (r - 1 - gr) ** 2 + (c - 1 - gc) ** 2 <= r2:
            out = np.array([divmod(k, w) for k in path], dtype=np.int64) - 1
            if (out[-1] != (gr, gc)).any():
                out = np.vstack([out, [[gr, gc]]])
            return out
        best, bk, bd = -math.inf, -1, math.inf
        for o in offs:
            k = cur + o
            v = vals[k]
            if v > best or (v == best and v > -math.inf):
                kr, kc = divmod(k, w)
                d = (kr - 1 - gr) ** 2 + (kc - 1 - gc) ** 2
                if v > best or d < bd:
                    best, bk, bd = v, k, d
        if bk < 0:
            return None  # boxed in by visited cells and the border
        if exclude_trail:
            for o in offs:
                if cur + o != bk:
                    vals[cur + o] = -math.inf
        cur = bk
        vals[cur] = -math.inf
        path.append(cur)
    return None


def corridor_astar(mask: np.ndarray, start_rc, goal_rc, prob: np.ndarray | None = None,
                   centre_weight: float = 0.0, edge_px: float = 0.0) -> np.ndarray | None:
    """8-connected shortest path restricted to ``mask`` cells (start and goal always allowed).

    Step cost = length x penalty. With ``prob``: penalty 1 + centre_weight x (1 - prob). With
    ``edge_px`` > 0 instead: 1 + centre_weight x max(0, edge_px - d) / edge_px, d = pixel distance
    to the corridor's edge, so the path keeps to the middle of a corridor of half-width
    ``edge_px`` (the shortest path inside a clearance tube hugs its edge, i.e. the obstacles).
    Solved exactly with Dijkstra on the corridor graph (scipy, in C): the same path A* finds,
    and on a corridor of a few hundred cells faster than a Python A*.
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
    # shortest path on the corridor's 8-connected graph (scipy's Dijkstra, in C)
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    rr, cc = np.nonzero(mask)
    ids = np.full(mask.shape, -1, dtype=np.int64)
    ids[rr, cc] = np.arange(len(rr))
    rows, cols, wts = [], [], []
    for (dr, dc), L in zip(NBRS, NBR_LEN):
        vr, vc = rr + dr, cc + dc
        inside = (vr >= 0) & (vr < n0) & (vc >= 0) & (vc < n1)
        u = np.flatnonzero(inside)
        v = ids[vr[u], vc[u]]
        keep = v >= 0
        u, v = u[keep], v[keep]
        rows.append(u)
        cols.append(v)
        wts.append(L * (pen[rr[v], cc[v]] if pen is not None else np.ones(len(v))))
    graph = csr_matrix((np.concatenate(wts), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(len(rr), len(rr)))
    src, dst = ids[s], ids[g]
    dist, pred = dijkstra(graph, indices=src, return_predecessors=True)
    if not np.isfinite(dist[dst]):
        return None
    out = [dst]
    while out[-1] != src:
        out.append(pred[out[-1]])
    out = np.array(out[::-1])
    return np.stack([rr[out], cc[out]], 1).astype(np.int64)


def rc_path_to_xy(rc: np.ndarray, start_xy, goal_xy, world_size: float, n: int) -> np.ndarray:
    """Pixel centres in world xy, with the exact start and goal as first and last vertex."""
    xy = rc_to_xy(rc, world_size, n)
    xy[0] = start_xy
    xy[-1] = goal_xy
    return xy


def shortcut(path: np.ndarray, checker) -> np.ndarray:
    """Greedy shortcutting: from each kept vertex jump to the farthest vertex in straight sight.

    ``checker`` is a ``ppnet.validity`` checker (``segments_valid``). Segments of the input
    that are themselves invalid are kept as they are (the result is then still invalid).
    """
    P = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(P) <= 2:
        return P
    keep = [0]
    i = 0
    while i < len(P) - 1:
        ok = checker.segments_valid(np.repeat(P[i:i + 1], len(P) - i - 1, axis=0), P[i + 1:])  # (len-i-1,)
        j = i + 1 + int(np.flatnonzero(ok)[-1]) if ok.any() else i + 1
        keep.append(j)
        i = j
    return P[keep]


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


def extract_path(problem, space: np.ndarray | None, prob: np.ndarray | None, decoder: str = "greedy",
                 do_repair: bool = True, do_shortcut: bool = True, goal_radius: float = 1.5,
                 centre_weight: float = 4.0, checker=None) -> tuple[np.ndarray | None, dict]:
    """Decoder + world coordinates + repair + shortcut: (xy path or None, figures).

    ``decoder``: "greedy" walks ``prob`` (the paper's rule); "astar" searches inside ``space``
    keeping to its middle; "hybrid" is greedy, then astar when the walk's path is not valid.
    Figures: cost_raw (the decoder's polyline), waypoints_raw, repaired, decoder_used.
    """
    from ppnet.validity import make_checker

    chk = checker or make_checker(problem)
    if decoder == "hybrid":
        path, figs = extract_path(problem, space, prob, "greedy", do_repair, do_shortcut, goal_radius,
                                  centre_weight, chk)
        if path is not None and chk.check_path(path).valid:
            return path, figs
        return extract_path(problem, space, prob, "astar", do_repair, do_shortcut, goal_radius, centre_weight, chk)
    return _extract_one(problem, space, prob, decoder, do_repair, do_shortcut, goal_radius, centre_weight, chk)


def _extract_one(problem, space, prob, decoder, do_repair, do_shortcut, goal_radius, centre_weight, chk):
    from ppnet.validity import path_length

    m = space if space is not None else prob
    n = m.shape[0]
    s_rc, g_rc = start_goal_rc(problem, n)
    if decoder == "greedy":
        if prob is None:
            raise ValueError("the greedy decoder needs a probability map")
        rc = greedy_walk(prob, s_rc, g_rc, goal_radius=goal_radius)
    elif decoder == "astar":
        rc = corridor_astar(space, s_rc, g_rc, centre_weight=centre_weight,
                            edge_px=problem.clearance * n / problem.world_size)
    else:
        raise ValueError(f"unknown decoder {decoder!r}; valid: greedy, astar, hybrid")
    if rc is None:
        return None, {"decoder_used": decoder}
    path = rc_path_to_xy(rc, problem.start, problem.goal, problem.world_size, n)
    figs = {"cost_raw": path_length(path), "waypoints_raw": len(path), "decoder_used": decoder, "repaired": False}
    raw = path
    if do_shortcut:
        path = shortcut(raw, chk)
    if do_repair and not chk.check_path(path).valid:  # repair only what needs it
        fixed = repair(raw, chk, 0.5 * problem.world_size / n)
        figs["repaired"] = True
        path = shortcut(fixed, chk) if do_shortcut else fixed
        if not chk.check_path(path).valid and do_shortcut:
            path = shortcut(repair(path, chk, 0.5 * problem.world_size / n), chk)  # once more on the result
    return path, figs
