"""From PPNet's maps to a world path: the decoders (the paper's greedy walk on M, the corridor
search in the path space, the bridge over the safe cells) as configurations of one
:class:`ExtractConfig` (its home: :mod:`ppnet.planners.ppnet.config`), then the one checked
simplification (:func:`ppnet.geometry.paths.simplify_checked`, which ``polish=true`` applies too). Decoder "paper"
(:func:`paper_path`) is the paper's rule alone: the walk on M, pixel centres to world xy,
nothing else.

All maps are (N, N) arrays indexed by ``rc`` (row, col) over the problem's world square;
``ppnet.render.xy_to_rc`` / ``rc_to_xy`` convert. Functions return ``None`` when no path comes
out, never a partial path. The searches are :mod:`ppnet.geometry.search`'s one compiled grid
search; safe cells and line of sight come from :mod:`ppnet.geometry.fields`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numba
import numpy as np

from ppnet.geometry.fields import clearance_view, move_margin, safe_cells, sure_view
from ppnet.geometry.paths import pull_taut, shortcut_cells, simplify_checked
from ppnet.geometry.search import Window, corridor_search, window_search
from ppnet.geometry.validity import _grid_point, make_checker, path_length
from ppnet.planners.ppnet.config import DECODERS, ExtractConfig
from ppnet.render import pixel_rc, rc_to_xy

__all__ = ["DECODERS", "ExtractConfig", "extract_path", "fine_search", "greedy_walk", "paper_path"]

# a fact, not a knob: the 8-neighbourhood offsets (dr, dc)
NBRS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)], dtype=np.int64)


@numba.njit(cache=True)
def _walk(vals, w, cur, goal, max_steps, exclude_trail, offs):  # pragma: no cover - compiled
    """The greedy walk on the padded flat map ``vals`` (visited / border = -inf, edited in
    place) from flat index ``cur`` to ``goal`` = (row, col, squared radius): flat indices of the
    path, or an empty array when it fails."""
    gr, gc, r2 = goal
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


def blur(img: np.ndarray, sigma: float) -> np.ndarray:
    """``scipy.ndimage.gaussian_filter(img, sigma, mode="nearest")`` in float64 (the same kernel:
    radius int(4 sigma + 0.5), rows then columns), compiled: one call per problem without scipy's
    per-call overhead."""
    return _blur(np.ascontiguousarray(img, dtype=np.float64), _gauss_kernel(float(sigma)))


@functools.lru_cache(maxsize=8)
def _gauss_kernel(sigma: float) -> np.ndarray:
    """The normalised 1-D Gaussian of :func:`blur` (radius int(4 sigma + 0.5)), made once per sigma
    (read only by the kernel)."""
    r = int(4.0 * sigma + 0.5)
    x = np.arange(-r, r + 1, dtype=np.float64)
    w = np.exp(-0.5 * x * x / (sigma * sigma))
    return w / w.sum()


@numba.njit(cache=True)
def _blur(img, w):  # pragma: no cover - compiled
    n0, n1 = img.shape
    m = w.shape[0]
    r = (m - 1) // 2
    tmp = np.zeros((n0, n1 + 2 * r))  # rows blurred, columns padded by edge values for the second pass
    for i in range(n0):
        for k in range(m):
            src = img[min(max(i + k - r, 0), n0 - 1)]
            dst = tmp[i, r:r + n1]
            wk = w[k]
            for j in range(n1):  # contiguous rows: vectorised
                dst[j] += wk * src[j]
        for j in range(r):
            tmp[i, j] = tmp[i, r]
            tmp[i, n1 + r + j] = tmp[i, n1 + r - 1]
    out = np.zeros_like(img)
    for i in range(n0):
        dst = out[i]
        for k in range(m):
            src = tmp[i, k:k + n1]
            wk = w[k]
            for j in range(n1):
                dst[j] += wk * src[j]
    return out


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
    flat = _walk(P.ravel(), w, cur, (gr, gc, float(goal_radius) ** 2), int(max_steps), bool(exclude_trail), offs)
    if len(flat) == 0:
        return None
    out = np.stack([flat // w, flat % w], axis=1) - 1
    if (out[-1] != (gr, gc)).any():
        out = np.vstack([out, [[gr, gc]]])
    return out.astype(np.int64)


def corridor_astar(mask: np.ndarray, start_rc, goal_rc, prob: np.ndarray | None = None,
                   centre_weight: float = 0.0, edge_px: float = 0.0) -> np.ndarray | None:
    """8-connected cheapest path restricted to ``mask`` cells (start and goal always allowed).

    Step cost = length x penalty. With ``prob``: penalty 1 + centre_weight x (1 - prob). With
    ``edge_px`` > 0 instead: 1 + centre_weight x max(0, edge_px - d) / edge_px, d = pixel distance
    to the corridor's edge, so the path keeps to the middle of a corridor of half-width
    ``edge_px`` (the shortest path inside a clearance tube hugs its edge, i.e. the obstacles).
    """
    mask = np.asarray(mask, dtype=bool).copy()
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
    return corridor_search(mask, s, g, pen)


def rc_path_to_xy(rc: np.ndarray, start_xy, goal_xy, world_size: float, n: int) -> np.ndarray:
    """Pixel centres in world xy, with the exact start and goal as first and last vertex."""
    xy = rc_to_xy(rc, world_size, n)
    xy[0] = start_xy
    xy[-1] = goal_xy
    return xy


def start_goal_rc(problem, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixels of the start and goal on an n x n map of the problem's world (``xy_to_rc``'s, by ``pixel_rc``)."""
    return (np.array(pixel_rc(problem.start, problem.world_size, n)),
            np.array(pixel_rc(problem.goal, problem.world_size, n)))


def extract_path(problem, space: np.ndarray | None, prob,
                 config: ExtractConfig | str | None = None, checker=None,
                 space_prob: np.ndarray | None = None,
                 view_free: np.ndarray | None = None,
                 free: np.ndarray | None = None) -> tuple[np.ndarray | None, dict]:
    """Decoder + world coordinates + repair + simplification: (xy path or None, figures).

    ``config``: an :class:`ExtractConfig`, or a decoder name with the other defaults. Decoder
    "paper" is :func:`paper_path` (the paper's walk on ``prob`` alone; none of what follows). With
    ``safe``, a decoder that finds no path on the safe cells runs again unrestricted. "hybrid"
    runs the walk on the safe cells, and the corridor search there when the walk gave no valid
    path (``walk_first``; without it both, and the shorter valid path is kept);
    on circle worlds those two safe-cell stages run only with ``safe_circles`` (the bridge keeps
    to the safe cells either way); failing that, on maps finer than the model, the corridor search at the map's resolution
    (:func:`fine_search`, ``cfg.fine``); then each unrestricted (with repair), then the bridge (``cfg.bridge`` and
    ``space_prob`` = P(space) given); the first valid path ends it. ``space_prob`` also keeps
    the corridor search central; ``view_free``: the map's clearance view when the caller has it
    (:func:`fine_search`). ``smooth_px``: pixel-level noise on a flat-topped ridge
    otherwise turns the walk back on itself (150 held-out c = 3 problems: 113 walks arrive
    unblurred, 143 at 1 px; benchmarks/bench_extraction.py).
    ``prob``: M, or a callable returning it: "hybrid" then runs the corridor search on the safe
    cells (which needs no M) before it asks for M (``PPNetPlanner``'s overlap: WaypointGenNet
    runs in another thread meanwhile; the result is the same). ``free``: the safe cells
    (:func:`ppnet.geometry.fields.safe_cells` at the maps' side) when the caller has them.
    Figures: cost_raw (the decoder's polyline), waypoints_raw, repaired, decoder_used, safe.
    """
    cfg = ExtractConfig(decoder=config) if isinstance(config, str) else (config or ExtractConfig())
    blurred = cfg.smooth_px > 0 and cfg.decoder in ("greedy", "hybrid")

    got: list = []

    def ready():  # M itself (asked for once), blurred where the walk wants it
        if not got:
            m = prob() if callable(prob) else prob
            got.append(blur(m, cfg.smooth_px) if m is not None and blurred else m)
        return got[0]

    if cfg.decoder == "paper":
        return paper_path(problem, prob() if callable(prob) else prob, cfg.goal_radius, cfg.walk_steps,
                          cfg.paper_trail)
    chk = checker or make_checker(problem)
    safe_first = cfg.safe_for(problem)  # hybrid on a circle world: only with safe_circles
    if not cfg.safe:
        free = None
    elif safe_first and free is None:
        m = space if space is not None else ready()
        free = safe_cells(problem, m.shape[0], chk)
    if cfg.decoder != "hybrid":
        return _extract_safe(problem, (space, ready(), space_prob), cfg.decoder, cfg, chk, free)[:2]
    # hybrid: the walk on the safe cells, and the corridor search there where the walk gave no
    # valid path (walk_first; else both, the shorter valid path wins: the walk can follow the
    # longer of two branches of M, the corridor search takes the shortest route inside the
    # predicted space); then each unrestricted with repair; then the bridge over the safe cells.
    # The first stage that gives a valid path ends it.
    first = None
    if free is not None and safe_first:
        if cfg.walk_first:  # the walk; the corridor search only when the walk gave no valid path
            tried = {"greedy": _extract_one(problem, (space, ready(), space_prob), "greedy", cfg, chk, free)}
            if not tried["greedy"][2]:
                tried["astar"] = _extract_one(problem, (space, None, space_prob), "astar", cfg, chk, free)
        else:  # the corridor search first (it needs no M, which may still be on its way), then the walk
            tried = {"astar": _extract_one(problem, (space, None, space_prob), "astar", cfg, chk, free)}
            tried["greedy"] = _extract_one(problem, (space, ready(), space_prob), "greedy", cfg, chk, free)
        found = []
        for decoder in [d for d in ("greedy", "astar") if d in tried]:
            path, figs, valid = tried[decoder]
            figs = {**figs, "safe": True}
            if valid:
                found.append((path_length(path), path, figs))
            elif first is None and path is not None:
                first = (path, figs)
        if found:
            _, path, figs = min(found, key=lambda f: f[0])
            return path, figs
    maps = (space, ready(), space_prob)
    if cfg.fine and space_prob is not None and problem.grid is not None:
        path, figs = fine_search(problem, space_prob, chk, cfg, view_free)
        if path is not None:
            return path, figs
    stages = [("greedy", None), ("astar", None)] + ([("bridge", free)] if cfg.bridge and space_prob is not None else [])
    for decoder, cells in stages:
        if decoder == "bridge" and cells is None and cfg.safe:  # the safe cells, made only now when not first
            n = (space if space is not None else ready()).shape[0]
            cells = safe_cells(problem, n, chk)
        path, figs, valid = _extract_one(problem, maps, decoder, cfg, chk, cells)
        figs = {**figs, "safe": cells is not None}
        if valid:
            return path, figs
        if first is None and path is not None:
            first = (path, figs)  # no valid path at all: report the first one found (the re-check says why)
    return first if first is not None else (None, figs)


def paper_path(problem, prob: np.ndarray | None, goal_radius: float = 1.5,
               walk_steps: int = 4, trail: bool = False) -> tuple[np.ndarray | None, dict]:
    """The paper's extraction rule and nothing more: x_next = arg max of M over the 8
    neighbours of the current pixel, from the start pixel (:func:`greedy_walk` with
    ``exclude_trail=False``), on M as WaypointGenNet gave it, then pixel centres to world xy
    with the exact start and goal as end vertices. No safe cells, no blur, no corridor or
    fine search, no repair, no bridge and no shortcut or pull-taut: the paper has none.

    Where the paper is silent: a pixel once visited is not entered again (without that, the
    arg max steps back and forth between two pixels), ties go to the neighbour nearer the
    goal, the walk ends within ``goal_radius`` pixels of the goal pixel (1.5: in its 8
    neighbourhood; the goal is appended) and fails after ``walk_steps`` x N steps (4) or when boxed in. The path
    is returned as walked, valid or not: the planner's exact re-check judges it (an invalid
    one is a failure, "path invalid: ..."). ``trail`` (the knob ``paper_trail``): a pixel left
    behind also takes its 8 neighbours out of the walk's neighbourhood, so that on a ridge two
    pixels wide the walk cannot turn round along the other lane (``greedy_walk``'s
    ``exclude_trail``; docs/paper_model.md measures both readings). Returns (xy path or None,
    figures)."""
    if prob is None:
        raise ValueError("the paper's decoder needs the probability map M (a WaypointGenNet)")
    n = prob.shape[0]
    s_rc, g_rc = start_goal_rc(problem, n)
    figs = {"decoder_used": "paper", "safe": False, "repaired": False, "paper_trail": bool(trail)}
    rc = greedy_walk(prob, s_rc, g_rc, goal_radius=goal_radius, max_steps=walk_steps * n, exclude_trail=bool(trail))
    if rc is None:
        return None, figs
    path = rc_path_to_xy(rc, problem.start, problem.goal, problem.world_size, n)
    figs.update(cost_raw=path_length(path), waypoints_raw=len(path))
    return path, figs


def fine_search(problem, space_prob: np.ndarray, chk, cfg: ExtractConfig,
                view_free: np.ndarray | None = None) -> tuple[np.ndarray | None, dict]:
    """The corridor search at the map's own resolution m (capped at ``cfg.fine``; maps only, and
    only when m exceeds the model's n): 8-connected, over the cells whose centres keep the
    clearance plus the move margin (every move between them is then valid, as in grid A*),
    inside P(space) > t dilated by k model pixels and upsampled to m, each step costing
    1 + centre_weight x (1 - P(space)). The corridors of ``cfg.fine_corridors`` are tried in order,
    each in the window of fine cells under its bounding box, and only when its view pixels join
    start and goal on the map's clearance view (``clearance_view``: a necessary condition, so
    nothing is lost by the skip). On the map's own grid the centre clearances come from the
    checker's feature-transform bounds, exact distances only where the bounds straddle the
    need. Coarse to fine (``cfg.fine_band`` > 0): in each corridor the search first runs only in
    a band of ``fine_band`` view pixels about the corridor's cheapest path of view pixels on the
    clearance view (a necessary condition: the band can still be closed on the fine grid), then,
    when that fails, about one on :func:`ppnet.geometry.fields.sure_view` (pixels whose every cell
    is steppable: such a path holds a fine one), then in the whole corridor (``fine_band`` in the
    figures: whether a band gave the path). On a 2048 px map the whole corridor is up to 4 M
    cells; a band is a few percent of it. The path is shortened by ``shortcut_cells`` (sight on
    the checker's exact point distances) and pulled taut. Passages narrower than
    a model pixel survive here: the model's coarse view only has to say which way to go.
    ``view_free``: that clearance view (free = True) when the caller has it already (a
    clearance-view model's input). Returns (valid path or None, figures; ``fine_corridor``:
    the index of the corridor that gave the path)."""
    from scipy.ndimage import binary_dilation

    n = space_prob.shape[0]
    m = min(problem.grid.shape[0], cfg.fine)
    if m <= n:
        return None, {}
    S, c = problem.world_size, problem.clearance
    px = S / m
    need = c + move_margin(px, 8, c)
    up = np.minimum((np.arange(m) * n) // m, n - 1)  # fine row / col -> model row / col
    pen_view = 1.0 + cfg.centre_weight * (1.0 - space_prob)
    D = np.zeros((m, m))  # centre clearance, computed only inside the corridors (0 elsewhere: blocked)
    # on the map's own grid the checker's feature transform bounds it: from below (centre_bound)
    # and from above by slack more (its nearest blocked cell is within half a cell less than its
    # centre); exact distances are needed only where need falls in between
    bound = chk.centre_bound() if getattr(chk, "n", None) == m and not chk.empty else None
    slack = (0.5 * np.sqrt(2.0) - 0.5) * px
    known = np.zeros((m, m), dtype=bool)
    ends = start_goal_rc(problem, n)
    # a corridor whose view pixels do not join start and goal on the clearance view holds no
    # fine path (every cell the search may step on lies in a free pixel of that view)
    if view_free is None:  # ``view_free``: the caller's, when its networks were shown it
        view_free = ~clearance_view(problem.grid, S, c, n)
    figs = {"decoder_used": "fine", "fine_grid": m, "safe": True, "repaired": False}
    fields = _FineFields(D, known, bound, slack, need)
    sure_free = None  # sure_view of the map, made when a band on the clearance view fails
    for k, (thr, dil) in enumerate(cfg.fine_corridors):
        cv = binary_dilation(space_prob > thr, iterations=dil)
        cv[tuple(ends[0])] = cv[tuple(ends[1])] = True
        if not _joined(cv & view_free, ends):
            continue
        # coarse to fine: first only a band about the corridor's cheapest path of view pixels on the
        # clearance view (every fine path lies in its free pixels), then about one on the pixels
        # whose every cell is free (such a path holds a fine one), then the whole corridor
        tries = []
        if cfg.fine_band > 0:
            for sure in (False, True):
                if sure and bound is None:
                    break
                if sure and sure_free is None:
                    sure_free = sure_view(bound, need, n)
                coarse = corridor_search(cv & (sure_free if sure else view_free), ends[0], ends[1], pen_view)
                if coarse is not None:
                    band = np.zeros((n, n), dtype=bool)
                    band[coarse[:, 0], coarse[:, 1]] = True
                    tries.append(binary_dilation(band, iterations=cfg.fine_band) & cv)
        tries.append(cv)
        for t, mask in enumerate(tries):
            path = _fine_try(problem, mask, (m, up, pen_view), fields, chk, cfg)
            if path is None:
                continue
            figs.update(cost_raw=path_length(path[0]), waypoints_raw=len(path[0]), fine_corridor=k,
                        fine_band=t < len(tries) - 1)
            return path[1], figs
    return None, figs


@dataclass
class _FineFields:
    """The fine search's fields over the whole map, filled only where a corridor has looked:
    centre clearance ``D`` (0 elsewhere: blocked), ``known`` (where D is filled), the checker's
    lower ``bound`` (or None) and its ``slack``, and the centre clearance a cell ``need``s."""

    D: np.ndarray
    known: np.ndarray
    bound: np.ndarray | None
    slack: float
    need: float


def _fine_try(problem, cv, grids, fields: _FineFields, chk, cfg):
    """The fine search in the view mask ``cv``'s window of fine cells: (raw path, shortened
    valid path) or None. ``grids`` = (fine side m, fine row / col -> view row / col, the view's
    step costs)."""
    m, up, pen_view = grids
    n = cv.shape[0]
    S, c = problem.world_size, problem.clearance
    px = S / m
    rows, cols = np.nonzero(cv.any(axis=1))[0], np.nonzero(cv.any(axis=0))[0]
    r0, r1 = (rows[0] * m) // n, min(m, -(-((rows[-1] + 1) * m) // n))
    c0, c1 = (cols[0] * m) // n, min(m, -(-((cols[-1] + 1) * m) // n))
    if fields.bound is not None:  # one compiled pass over the window
        free, pen = _window_cells(cv, up, (r0, r1, c0, c1), (fields.D, fields.known, fields.bound, pen_view),
                                  chk._feat, (fields.need, fields.slack, px))
    else:
        free = _window_cells_numpy(cv, up, (r0, r1, c0, c1), fields, chk)
        pen = pen_view[np.ix_(up[r0:r1], up[c0:c1])]
    raw = window_search(free, problem.start, problem.goal, Window(px, (r0, c0)), chk, pen=pen,
                        seed_radius=cfg.fine_seed_radius)
    if raw is None:
        return None
    path = raw
    if cfg.shortcut:
        path = shortcut_cells(path, fields.D, S, c, chk)
        if cfg.taut and len(path) > 2:
            taut = pull_taut(path, chk)
            path = taut if chk.check_path(taut).valid else path
    return (raw, path) if chk.check_path(path).valid else None


def _window_cells_numpy(cv, up, box, fields: _FineFields, chk):
    """The fine cells of the window ``box`` = (r0, r1, c0, c1) under the view mask ``cv`` whose
    centres keep ``fields.need`` (bool, the window's shape; ``fields.D`` / ``known`` filled there
    on the way, exact distances by the checker): :func:`_window_cells`'s mask where the checker
    gives no bound on the fine grid (a map finer than ``fine``, or an empty one)."""
    r0, r1, c0, c1 = box
    px = chk.world_size / fields.D.shape[0]
    corridor = cv[np.ix_(up[r0:r1], up[c0:c1])]
    Dw, kw = fields.D[r0:r1, c0:c1], fields.known[r0:r1, c0:c1]  # views into the full fields
    rr, cc = np.nonzero(corridor & ~kw)
    Dw[rr, cc] = chk.point_clearance(np.stack([(cc + c0 + 0.5) * px, (rr + r0 + 0.5) * px], axis=1))
    kw |= corridor
    return corridor & (Dw >= fields.need)


@numba.njit(cache=True, nogil=True)
def _window_cells(cv, up, box, arrays, feat, rule):  # pragma: no cover - compiled
    """One pass over the window ``box`` = (r0, r1, c0, c1) of the fine grid: (free, step cost),
    both the window's shape. A cell under a pixel of the view mask ``cv`` (``up``: fine row / col
    -> view row / col) gets its centre clearance in ``D`` once (``known``): the checker's lower
    ``bound`` where that settles it (>= need, or below need by more than ``slack``), else the exact
    distance from its feature transform ``feat``; it is free when that is >= need. ``arrays`` =
    (D, known, bound, the view's step costs), ``rule`` = (need, slack, px). The cost of a cell
    outside is left unset (the search never reads it)."""
    r0, r1, c0, c1 = box
    D, known, bound, pen_view = arrays
    need, slack, px = rule
    n = feat.shape[1]
    free = np.zeros((r1 - r0, c1 - c0), np.bool_)
    pen = np.empty((r1 - r0, c1 - c0))
    for r in range(r0, r1):
        vr = up[r]
        for c in range(c0, c1):
            vc = up[c]
            if not cv[vr, vc]:
                continue
            if not known[r, c]:
                b = bound[r, c]
                if b < need and b + slack >= need:
                    b = _grid_point((c + 0.5) * px, (r + 0.5) * px, feat, n, px)
                D[r, c] = b
                known[r, c] = True
            if D[r, c] >= need:
                free[r - r0, c - c0] = True
                pen[r - r0, c - c0] = pen_view[vr, vc]
    return free, pen


def _joined(mask: np.ndarray, ends) -> bool:
    """Whether one 8-connected component of ``mask`` touches the 3 x 3 pixels about both
    ``ends`` (start, goal rc): the search's seeds lie within them."""
    from scipy.ndimage import label

    lab, _ = label(mask, structure=np.ones((3, 3), dtype=bool))
    n0, n1 = mask.shape

    def near(rc):
        r, c = int(rc[0]), int(rc[1])
        return set(np.unique(lab[max(r - 1, 0):r + 2, max(c - 1, 0):c + 2]).tolist()) - {0}

    return bool(near(ends[0]) & near(ends[1]))


def _extract_safe(problem, maps, decoder, cfg, chk, free):
    """(path, figs, valid): on the safe cells first, unrestricted when that finds no path."""
    if free is not None:
        path, figs, valid = _extract_one(problem, maps, decoder, cfg, chk, free)
        if path is not None:
            return path, {**figs, "safe": True}, valid
    path, figs, valid = _extract_one(problem, maps, decoder, cfg, chk)
    return path, {**figs, "safe": False}, valid


def _decode(problem, maps, decoder, cfg, free):
    """The decoder's cell path (k, 2) rc, or (None, figures of the refusal)."""
    space, prob, space_prob = maps
    n = (space if space is not None else prob).shape[0]
    s_rc, g_rc = start_goal_rc(problem, n)
    if free is not None:  # start and goal pixels stay allowed
        free = free.copy()
        free[tuple(s_rc)] = free[tuple(g_rc)] = True
    if decoder == "greedy":
        if prob is None:
            raise ValueError("the greedy decoder needs a probability map")
        return greedy_walk(prob if free is None else np.where(free, prob, -np.inf), s_rc, g_rc,
                           goal_radius=cfg.goal_radius, max_steps=cfg.walk_steps * n), {}
    if decoder == "astar":  # keep to the corridor's middle: by P(space) when given, else by the edge distance
        mask = space if free is None else space & free
        if space_prob is not None:
            return corridor_astar(mask, s_rc, g_rc, prob=space_prob, centre_weight=cfg.centre_weight), {}
        return corridor_astar(mask, s_rc, g_rc, centre_weight=cfg.centre_weight,
                              edge_px=problem.clearance * n / problem.world_size), {}
    if space_prob is None:
        raise ValueError("the bridge decoder needs P(space)")
    rc = corridor_astar(np.ones((n, n), dtype=bool) if free is None else free, s_rc, g_rc, prob=space_prob,
                        centre_weight=cfg.bridge_weight)
    if rc is not None:
        inside = float(np.mean(space_prob[rc[:, 0], rc[:, 1]] > 0.5))
        if inside < cfg.bridge_min_inside:  # mostly outside the prediction: that is A*, not PPNet
            return None, {"bridge_inside": inside}
    return rc, {}


def _extract_one(problem, maps, decoder, cfg, chk, free=None):
    rc, refusal = _decode(problem, maps, decoder, cfg, free)
    if rc is None:
        return None, {"decoder_used": decoder, **refusal}, False
    n = (maps[0] if maps[0] is not None else maps[1]).shape[0]
    path = rc_path_to_xy(rc, problem.start, problem.goal, problem.world_size, n)
    figs = {"cost_raw": path_length(path), "waypoints_raw": len(path), "decoder_used": decoder}
    # the one checked simplification (ppnet.geometry.paths.simplify_checked; polish=true applies it too)
    out = simplify_checked(path, chk, cfg.shortcut, cfg.shortcut and cfg.taut,
                           cfg.repair_step * problem.world_size / n if cfg.repair else None)
    figs["repaired"] = out.repaired
    return out.path, figs, out.valid
