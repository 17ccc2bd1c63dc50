"""Reference optimum: the shortest path with clearance, the yardstick of every cost ratio.

Circle worlds (exact). Free space is the square [0, S]^2 minus the discs of radius
``R_i = r_i + c``. A shortest path is made of straight segments that are tangent to the
inflated circles (or end at start / goal / a *wall node*) and of arcs along the inflated
circles. Wall nodes are the points where an inflated circle crosses the world border: they
are convex corners of the free space, so a shortest path may bend there. We build the
tangent visibility graph over these vertices:

* segment edges: the bitangents between every pair of inflated circles (4 at most), the
  tangents from start / goal / wall nodes to every circle, and the direct segments between
  those points; kept when both ends are inside the world and the segment's distance to
  every inflated circle is >= its radius (exact closed form);
* arc edges: between angularly consecutive nodes on the same circle, kept when the open
  arc enters no other inflated disc and stays inside the world;

and run Dijkstra (scipy). ``cost`` is the exact graph length (float rounding aside). The
returned polyline follows the same node sequence on circles inflated by a further
``PATH_MARGIN`` and draws arcs as circumscribed polygons (every edge tangent to the
circle), so it is valid under the exact checker; its length exceeds ``cost`` by at most a
relative ``ARC_STEP**2 / 12`` on the arcs (about 3e-5).

Maps (approximate). For occupancy grids, the optimum is estimated by a 16-connected
Dijkstra on the map upsampled ``MAP_UPSAMPLE`` times, on the cells whose exact distance to
the blocked squares is >= c + m (m = :func:`ppnet.planners.astar.move_margin`, tiny),
followed by the line-of-sight shortcut of :mod:`ppnet.planners.astar`. Error bound
(documented, tested on hand-computed cases): the result is a valid path, so it is >= the
true optimum at clearance c; before shortcutting, a 16-connected grid path is at most
1 / cos(atan(1/2) / 2) = 1.0275 times a path of the optimum's homotopy at clearance
c + m + sqrt(2) h / 2 (h = fine cell), plus 2 h for joining start and goal; shortcutting
only shortens it. Measured on circle worlds (anchors, rasterised) it is far tighter.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ppnet.planners.base import PlanResult, finish
from ppnet.problem import Problem

TOL = 1e-9  # tolerance on distances when keeping segments and nodes (world units)
PATH_MARGIN = 1e-6  # extra inflation of the circles for the returned polyline (world units)
ARC_STEP = 0.02  # angular step (rad) of the circumscribed polygons drawing arcs
MAP_UPSAMPLE = 4  # fine-grid factor of the map optimum
TWO_PI = 2.0 * math.pi


@dataclass
class Optimum:
    cost: float  # shortest length (inf if start and goal are disconnected)
    path: np.ndarray | None  # (k, 2) valid xy polyline, None if no path
    exact: bool  # True for the circle tangent graph, False for the map grid estimate
    extras: dict = field(default_factory=dict)


# ----------------------------------------------------------------------------- circles


def _tangent_graph(centres: np.ndarray, radii: np.ndarray, start, goal, S: float):
    """Nodes and edges of the tangent visibility graph; node 0 = start, node 1 = goal."""
    n = len(radii)
    # discs: inflated circles, then start, goal and wall nodes (radius 0)
    pts = [np.asarray(start, float), np.asarray(goal, float)]
    owners = [-1, -1]
    angles = [0.0, 0.0]
    for i in range(n):
        cx, cy = centres[i]
        R = radii[i]
        # walls: (coordinate value of the centre relative to the wall, outward direction angle)
        for dist, phi in ((cx, math.pi), (S - cx, 0.0), (cy, -math.pi / 2), (S - cy, math.pi / 2)):
            if R > 0 and -R < dist < R:
                a = math.acos(dist / R)
                for th in (phi - a, phi + a):
                    pts.append(np.array([cx + R * math.cos(th), cy + R * math.sin(th)]))
                    owners.append(i)
                    angles.append(th)
    P = np.array(pts)
    P_owner = np.array(owners)
    m = len(P)

    # disc list: index < n are circles, index >= n are points (node id = index - n)
    D_xy = np.vstack([centres.reshape(-1, 2), P])
    D_R = np.concatenate([radii, np.zeros(m)])
    D_owner = np.concatenate([np.arange(n), P_owner])  # circle itself for circles
    N = n + m
    ia, ib = np.triu_indices(N, k=1)
    # skip: a point and the circle it lies on; pairs of circles where one contains the other
    same = (D_owner[ia] == D_owner[ib]) & (D_owner[ia] >= 0)
    keep = ~same
    ia, ib = ia[keep], ib[keep]
    ca, cb = D_xy[ia], D_xy[ib]
    Ra, Rb = D_R[ia], D_R[ib]
    dvec = cb - ca
    d = np.hypot(dvec[:, 0], dvec[:, 1])
    ok = d > 1e-12
    ia, ib, ca, cb, Ra, Rb, dvec, d = ia[ok], ib[ok], ca[ok], cb[ok], Ra[ok], Rb[ok], dvec[ok], d[ok]
    v = dvec / d[:, None]
    vp = np.stack([-v[:, 1], v[:, 0]], axis=1)
    seg_a, seg_b, seg_ia, seg_ib, seg_na, seg_nb = [], [], [], [], [], []
    for s in (1.0, -1.0):
        for sig in (1.0, -1.0):
            both_circles = (Ra > 0) & (Rb > 0)
            if s < 0:
                sel = both_circles  # inner tangents only between two circles
            elif sig < 0:
                sel = ~((Ra == 0) & (Rb == 0))  # point-point: a single segment
            else:
                sel = np.ones(len(d), bool)
            h = (Ra - s * Rb) / d
            sel = sel & (np.abs(h) <= 1.0)
            h = np.clip(h, -1.0, 1.0)
            nrm = h[:, None] * v + sig * np.sqrt(1.0 - h * h)[:, None] * vp
            pa = ca + Ra[:, None] * nrm
            pb = cb + (s * Rb)[:, None] * nrm
            seg_a.append(pa[sel]); seg_b.append(pb[sel])
            seg_ia.append(ia[sel]); seg_ib.append(ib[sel])
            seg_na.append(nrm[sel]); seg_nb.append((s * nrm)[sel])
    A = np.concatenate(seg_a); B = np.concatenate(seg_b)
    IA = np.concatenate(seg_ia); IB = np.concatenate(seg_ib)
    NA = np.concatenate(seg_na); NB = np.concatenate(seg_nb)

    # keep segments inside the world and clear of every inflated circle
    inside = np.all((A >= -TOL) & (A <= S + TOL) & (B >= -TOL) & (B <= S + TOL), axis=1)
    A, B, IA, IB, NA, NB = A[inside], B[inside], IA[inside], IB[inside], NA[inside], NB[inside]
    if n:
        from ppnet.geometry.distance import point_segment_distance

        dist = point_segment_distance(centres, A, B) - radii[None, :]  # (M, n)
        free = np.all(dist >= -TOL, axis=1)
        A, B, IA, IB, NA, NB = A[free], B[free], IA[free], IB[free], NA[free], NB[free]

    # nodes: points first (ids 0..m-1), then one node per segment end on a circle
    node_xy = [P]
    node_owner = [P_owner]
    node_angle = [np.array(angles)]
    M = len(A)
    ids_a = np.where(IA >= n, IA - n, -1)
    ids_b = np.where(IB >= n, IB - n, -1)
    next_id = m
    for ids, X, I, NR in ((ids_a, A, IA, NA), (ids_b, B, IB, NB)):
        on_c = ids < 0
        k = int(on_c.sum())
        ids[on_c] = np.arange(next_id, next_id + k)
        next_id += k
        node_xy.append(X[on_c])
        node_owner.append(I[on_c])
        node_angle.append(np.arctan2(NR[on_c, 1], NR[on_c, 0]))
    node_xy = np.vstack(node_xy)
    node_owner = np.concatenate(node_owner)
    node_angle = np.concatenate(node_angle)
    seg_len = np.hypot(*(B - A).T)
    eu = [ids_a, ids_b]
    ev = [ids_b, ids_a]
    ew = [seg_len, seg_len]

    # wall nodes (and every node) must be inside the world and outside the other discs
    valid = np.all((node_xy >= -TOL) & (node_xy <= S + TOL), axis=1)
    if n:
        dn = np.hypot(node_xy[:, None, 0] - centres[None, :, 0],
                      node_xy[:, None, 1] - centres[None, :, 1]) - radii[None, :]
        own = node_owner[:, None] == np.arange(n)[None, :]
        valid &= np.all((dn >= -TOL) | own, axis=1)
    valid[:2] = True

    # arcs between consecutive nodes of each circle
    arcs = {}
    for i in range(n):
        sel = np.nonzero((node_owner == i) & valid)[0]
        if len(sel) < 2:
            continue
        R = radii[i]
        cx, cy = centres[i]
        # blocked angular intervals (start, width) on circle i
        blk = []
        dc = np.hypot(centres[:, 0] - cx, centres[:, 1] - cy)
        for k in range(n):
            if k == i:
                continue
            dk, Rk = dc[k], radii[k]
            if dk + R <= Rk:
                blk.append((0.0, TWO_PI))  # circle i inside circle k
            elif abs(R - Rk) < dk < R + Rk:
                a = math.acos(np.clip((R * R + dk * dk - Rk * Rk) / (2 * R * dk), -1, 1))
                phi = math.atan2(centres[k, 1] - cy, centres[k, 0] - cx)
                blk.append((phi - a, 2 * a))
        for dist, phi in ((cx, math.pi), (S - cx, 0.0), (cy, -math.pi / 2), (S - cy, math.pi / 2)):
            if dist <= -R:
                blk.append((0.0, TWO_PI))
            elif dist < R:
                a = math.acos(dist / R)
                blk.append((phi - a, 2 * a))
        ang = np.mod(node_angle[sel], TWO_PI)
        order = sel[np.argsort(ang)]
        th = np.sort(ang)
        u = order
        w_ = np.roll(order, -1)
        delta = np.mod(np.roll(th, -1) - th, TWO_PI)
        ok = np.ones(len(order), bool)
        for b0, bw in blk:
            if bw >= TWO_PI:
                ok[:] = False
                break
            s_ = np.mod(b0 - th, TWO_PI)
            ok &= ~((s_ < delta - TOL) | (s_ + bw - TWO_PI > TOL))
        for a_, b_, dl in zip(u[ok], w_[ok], delta[ok]):
            w = R * dl
            for key, sgn in (((a_, b_), 1.0), ((b_, a_), -1.0)):
                if key not in arcs or arcs[key][0] > w:
                    arcs[key] = (w, sgn * dl)
    if arcs:
        keys = np.array(list(arcs.keys()), dtype=np.int64)
        eu.append(keys[:, 0]); ev.append(keys[:, 1])
        ew.append(np.array([arcs[tuple(k)][0] for k in keys]))
    U = np.concatenate(eu); V = np.concatenate(ev); W = np.concatenate(ew)
    good = valid[U] & valid[V]
    return node_xy, node_owner, node_angle, U[good], V[good], W[good], arcs


def _shortest(node_xy, U, V, W):
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import dijkstra

    K = len(node_xy)
    # duplicates: keep the smallest weight (coo -> csr would sum them)
    key = U * K + V
    order = np.lexsort((W, key))
    key, U, V, W = key[order], U[order], V[order], W[order]
    first = np.ones(len(key), bool)
    first[1:] = key[1:] != key[:-1]
    U, V, W = U[first], V[first], W[first]
    G = coo_matrix((W + 1e-12, (U, V)), shape=(K, K)).tocsr()
    dist, pred = dijkstra(G, directed=True, indices=0, return_predecessors=True)
    if not np.isfinite(dist[1]):
        return float("inf"), None
    seq = [1]
    while seq[-1] != 0:
        seq.append(int(pred[seq[-1]]))
    return float(dist[1]), seq[::-1]


def _arc_polygon(c, R, th0, dth):
    """Circumscribed polygon from angle th0 over signed dth (exclusive of both ends)."""
    k = max(int(math.ceil(abs(dth) / ARC_STEP)), 1)
    step = dth / k
    mids = th0 + step * (np.arange(k) + 0.5)
    r = R / math.cos(step / 2)
    return np.stack([c[0] + r * np.cos(mids), c[1] + r * np.sin(mids)], axis=1)


def circle_optimum(circles, start, goal, clearance: float, world_size: float,
                   with_path: bool = True) -> Optimum:
    """Exact shortest path with clearance among circles in [0, S]^2 (see module doc)."""
    C = np.asarray(circles, dtype=np.float64).reshape(-1, 3)
    S = float(world_size)
    centres, radii = C[:, :2], C[:, 2] + clearance
    g = _tangent_graph(centres, radii, start, goal, S)
    cost, seq = _shortest(g[0], *g[3:6])
    extras = {"graph_nodes": int(len(g[0])), "graph_edges": int(len(g[3]))}
    if seq is None or not with_path:
        return Optimum(cost, None, True, extras)
    # the polyline: same problem with circles inflated by a margin, shrunk where start or
    # goal are closer than that to a circle
    sg = np.array([start, goal], dtype=np.float64)
    gap = np.hypot(sg[:, None, 0] - centres[None, :, 0], sg[:, None, 1] - centres[None, :, 1]) - radii
    margin = np.clip(np.minimum(PATH_MARGIN, gap.min(axis=0) / 2), 0.0, None) if len(radii) else radii
    rp = radii + margin
    node_xy, owner, angle, U, V, W, arcs = _tangent_graph(centres, rp, start, goal, S)
    _, seq = _shortest(node_xy, U, V, W)
    if seq is None:  # margin closed a gap of width < 2e-6: fall back to the exact graph
        rp = radii
        node_xy, owner, angle, U, V, W, arcs = _tangent_graph(centres, rp, start, goal, S)
        _, seq = _shortest(node_xy, U, V, W)
    pts = [node_xy[seq[0]]]
    for a, b in zip(seq[:-1], seq[1:]):
        if owner[a] >= 0 and owner[a] == owner[b] and (a, b) in arcs:
            i = owner[a]
            poly = _arc_polygon(centres[i], rp[i], angle[a], arcs[(a, b)][1])
            pts.extend(poly)
        pts.append(node_xy[b])
    path = np.clip(np.array(pts), 0.0, S)
    return Optimum(cost, path, True, extras)


# ----------------------------------------------------------------------------- maps


def map_optimum(problem: Problem, upsample: int = MAP_UPSAMPLE) -> Optimum:
    """Approximate optimum on an occupancy grid (16-connected fine grid + shortcut)."""
    from ppnet.geometry.fields import move_margin
    from ppnet.geometry.paths import shortcut_field
    from ppnet.geometry.search import seeded_search
    from ppnet.geometry.validity import make_checker

    n = problem.grid.shape[0] * upsample
    h = problem.world_size / n
    c = problem.clearance
    checker = make_checker(problem)
    D = checker.centre_clearance(n)
    cells = seeded_search(D >= c + move_margin(h, 16, c), problem.start, problem.goal, problem.world_size, 16, checker)
    if cells is None:
        return Optimum(float("inf"), None, False, {"grid": n})
    path = shortcut_field(cells, D, problem.world_size, c)
    chk = checker.check_path(path, np.asarray(problem.start), np.asarray(problem.goal))
    if not chk.valid:
        return Optimum(float("inf"), None, False, {"grid": n, "reason": chk.reason})
    return Optimum(chk.cost, path, False, {"grid": n})


def optimum(problem: Problem, with_path: bool = True) -> Optimum:
    """The reference optimum of a problem (exact for circles, grid estimate for maps)."""
    if problem.circles is not None:
        return circle_optimum(problem.circles, problem.start, problem.goal, problem.clearance,
                              problem.world_size, with_path)
    return map_optimum(problem)


class OptimumPlanner:
    """The reference optimum behind the planner contract (name ``optimum``)."""

    name = "optimum"

    def plan(self, problem: Problem) -> PlanResult:
        t0 = time.perf_counter()
        opt = optimum(problem, with_path=True)
        extras = {"optimal_cost": opt.cost if math.isfinite(opt.cost) else None, "exact": opt.exact}
        return finish(problem, opt.path, t0, extras, reason_if_none="start and goal are not connected")
