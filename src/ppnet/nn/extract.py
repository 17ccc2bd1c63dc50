"""From a probability map to a world path: the paper's greedy rule, corridor A*, shortcutting.

All maps are (N, N) float arrays indexed by ``rc`` (row, col) and cover the problem's world
square; ``ppnet.render.xy_to_rc`` / ``rc_to_xy`` convert. Functions return ``None`` when no
path comes out, never a partial path.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from ppnet.render import rc_to_xy, xy_to_rc

# 8-neighbourhood offsets (dr, dc) and their lengths
NBRS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)], dtype=np.int64)
NBR_LEN = np.hypot(NBRS[:, 0], NBRS[:, 1])


def greedy_walk(prob: np.ndarray, start_rc, goal_rc, goal_radius: float = 1.5,
                max_steps: int | None = None) -> np.ndarray | None:
    """The paper's rule: step to the unvisited 8-neighbour of highest probability.

    Ties go to the neighbour nearer the goal. Stops once within ``goal_radius`` pixels of the
    goal (the goal is appended) and fails (None) when boxed in or after ``max_steps`` (default
    4 N) steps. Returns the (k, 2) int rc path from start to goal.
    """
    prob = np.asarray(prob, dtype=np.float64)
    n0, n1 = prob.shape
    max_steps = max_steps if max_steps is not None else 4 * max(n0, n1)
    P = np.full((n0 + 2, n1 + 2), -np.inf)  # padded: the border is never chosen
    P[1:-1, 1:-1] = prob
    g = np.asarray(goal_rc, dtype=np.int64)
    cur = np.asarray(start_rc, dtype=np.int64)
    path = [cur.copy()]
    P[cur[0] + 1, cur[1] + 1] = -np.inf  # visited
    for _ in range(max_steps):
        if math.hypot(*(cur - g)) <= goal_radius:
            if (cur != g).any():
                path.append(g.copy())
            return np.array(path)
        nb = cur + NBRS  # (8, 2)
        vals = P[nb[:, 0] + 1, nb[:, 1] + 1]
        best = vals.max()
        if best == -np.inf:
            return None  # boxed in by visited cells and the border
        cand = np.flatnonzero(vals == best)
        if len(cand) > 1:  # tie: nearest to the goal
            d = np.hypot(*(nb[cand] - g).T)
            cand = cand[[int(np.argmin(d))]]
        cur = nb[cand[0]]
        P[cur[0] + 1, cur[1] + 1] = -np.inf
        path.append(cur.copy())
    return None


def corridor_astar(mask: np.ndarray, start_rc, goal_rc, prob: np.ndarray | None = None,
                   centre_weight: float = 0.0, edge_px: float = 0.0) -> np.ndarray | None:
    """8-connected A* restricted to ``mask`` cells (start and goal always allowed).

    Step cost = length x penalty. With ``prob``: penalty 1 + centre_weight x (1 - prob). With
    ``edge_px`` > 0 instead: 1 + centre_weight x max(0, edge_px - d) / edge_px, d = pixel distance
    to the corridor's edge, so the path keeps to the middle of a corridor of half-width
    ``edge_px`` (the shortest path inside a clearance tube hugs its edge, i.e. the obstacles).
    The Euclidean heuristic stays admissible.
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
    dist = {s: 0.0}
    parent = {s: None}
    heap = [(math.hypot(s[0] - g[0], s[1] - g[1]), 0.0, s)]
    closed = set()
    while heap:
        _, d, u = heapq.heappop(heap)
        if u in closed:
            continue
        if u == g:
            out = []
            while u is not None:
                out.append(u)
                u = parent[u]
            return np.array(out[::-1], dtype=np.int64)
        closed.add(u)
        for (dr, dc), L in zip(NBRS.tolist(), NBR_LEN.tolist()):
            v = (u[0] + dr, u[1] + dc)
            if not (0 <= v[0] < n0 and 0 <= v[1] < n1) or not mask[v] or v in closed:
                continue
            nd = d + (L * pen[v] if pen is not None else L)
            if nd < dist.get(v, math.inf):
                dist[v] = nd
                parent[v] = u
                heapq.heappush(heap, (nd + math.hypot(v[0] - g[0], v[1] - g[1]), nd, v))
    return None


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


def repair(path: np.ndarray, checker, step: float, margin: float = 0.02, iters: int = 30) -> np.ndarray:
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
    keeping to its middle. Figures: cost_raw (the decoder's polyline), waypoints_raw.
    """
    from ppnet.validity import make_checker, path_length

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
        raise ValueError(f"unknown decoder {decoder!r}; valid: greedy, astar")
    if rc is None:
        return None, {}
    path = rc_path_to_xy(rc, problem.start, problem.goal, problem.world_size, n)
    figs = {"cost_raw": path_length(path), "waypoints_raw": len(path)}
    chk = checker or make_checker(problem)
    if do_repair:
        path = repair(path, chk, problem.world_size / n)
    if do_shortcut:
        path = shortcut(path, chk)
    return path, figs
