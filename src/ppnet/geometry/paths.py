"""Path simplification any planner's result can take: shortcut, repair, pull-taut.

Each step takes a polyline (k, 2) in world xy and a checker (:mod:`ppnet.geometry.validity`).
Shortcut and pull-taut never lengthen a path and never make a valid path invalid (pull-taut
on maps judges sight on the conservative centre field, so the exact re-check has the last
word); repair pushes vertices off the obstacles. :func:`simplify_checked` is the one checked
sequence of them (shortcut, check, repair where needed, pull-taut, check): PPNet's extraction
ends with it, and :func:`simplify` (its form without repair) is the post-processing a benchmark
applies to every planner alike (``polish=true``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from ppnet.geometry.distance import segment_point_sq
from ppnet.geometry.fields import centre_clearance, field_need, los_field
from ppnet.geometry.validity import EPS, CircleChecker, GridChecker, _grid_point
from ppnet.render import densify


SHORTCUT_WINDOW = 512  # vertices: the farthest a shortcut looks ahead (paths on 256 px maps are shorter)


def shortcut_exact(path: np.ndarray, checker) -> np.ndarray:
    """Greedy shortcut judged by the exact checker: from each kept vertex jump to the farthest
    vertex in sight among the next ``SHORTCUT_WINDOW`` (``checker.segments_valid``; compiled
    for circle worlds, scanning back, which finds the same farthest one)."""
    P = np.ascontiguousarray(path, dtype=np.float64).reshape(-1, 2)
    circles = getattr(checker, "circles", None)
    if circles is not None:
        keep = _shortcut(P, circle_obstacles(circles, checker.clearance, checker.world_size), SHORTCUT_WINDOW)
        return P[keep]
    out = [0]
    i = 0
    last = len(P) - 1
    while i < last:
        cand = P[i + 1:i + 1 + SHORTCUT_WINDOW]
        ok = checker.segments_valid(np.broadcast_to(P[i], cand.shape), cand)
        vis = np.nonzero(ok)[0]
        j = i + 1 + int(vis[-1]) if len(vis) else i + 1  # a grid move is always valid
        out.append(j)
        i = j
    return P[out]


def circle_obstacles(circles, clearance: float, world_size: float) -> tuple:
    """The obstacle description the compiled kernels take (:func:`_segment_ok`), for a circle
    world: (mode 0, circles (k, 3), clearance, world side, unused field, 1.0, 0.0)."""
    return (0, np.ascontiguousarray(circles, dtype=np.float64).reshape(-1, 3), float(clearance), float(world_size),
            np.zeros((1, 1)), 1.0, 0.0)


def field_obstacles(D: np.ndarray, clearance: float, world_size: float) -> tuple:
    """The same for a clearance field ``D`` over the world square (mode 1: sight by ``los_field``
    at ``field_need``)."""
    D = np.ascontiguousarray(D, dtype=np.float64)
    return (1, np.zeros((0, 3)), float(clearance), float(world_size), D, world_size / D.shape[0],
            field_need(world_size, D.shape[0], clearance))


@numba.njit(cache=True)
def _shortcut(P, obs, window):  # pragma: no cover
    """Kept vertex indices of the greedy shortcut; sight by :func:`_segment_ok` on ``obs``
    (:func:`circle_obstacles` or :func:`field_obstacles`), scanning back from the last vertex, or
    from ``window`` vertices ahead on longer paths (a 2048 px maze's 6,000-cell path otherwise
    costs seconds)."""
    keep = np.zeros(P.shape[0], dtype=np.int64)
    m = 1
    i = 0
    last = P.shape[0] - 1
    while i < last:
        j = min(last, i + window)
        while j > i + 1 and not _segment_ok(P[i, 0], P[i, 1], P[j, 0], P[j, 1], obs):
            j -= 1
        keep[m] = j
        m += 1
        i = j
    return keep[:m]


def shortcut_field(path: np.ndarray, D: np.ndarray, world_size: float, clearance: float,
                   window: int = SHORTCUT_WINDOW) -> np.ndarray:
    """Greedy shortcut with line of sight judged on a clearance field (fast on maps; the
    exact re-check still has the last word), looking ``window`` vertices ahead."""
    P = np.ascontiguousarray(path, dtype=np.float64)
    keep = _shortcut(P, field_obstacles(D, clearance, world_size), int(window))
    return P[keep]


FINE_WINDOW = 32  # shortcut_cells' first pass: vertices looked ahead on a cell path


def shortcut_cells(path: np.ndarray, D: np.ndarray, world_size: float, clearance: float,
                   checker=None) -> np.ndarray:
    """:func:`shortcut_field` for a long path of neighbouring cell centres (a fine search's on a
    1024 px map has thousands): a first pass looking FINE_WINDOW vertices ahead, then the
    usual one on its far fewer vertices. Scanning back from 512 cells ahead on every vertex
    of a maze's path costs more than the search that found it.

    ``checker``: the map's :class:`GridChecker` on the grid of ``D`` (the fine search's): sight is
    then judged on its exact point distances (:func:`shortcut_grid`) instead of the conservative
    field. A cheapest cell path hugs the walls at little more than the clearance, where the
    field's half-cell Lipschitz loss refuses all but single steps: the first pass then keeps
    nearly every cell (a 2048 px maze: 7,630 of 18,970) and the second costs half a second."""
    if isinstance(checker, GridChecker) and not checker.empty and checker.n == D.shape[0]:
        P = shortcut_grid(path, checker, FINE_WINDOW)
        return shortcut_grid(P, checker) if len(P) > 2 else P
    P = shortcut_field(path, D, world_size, clearance, FINE_WINDOW)
    return shortcut_field(P, D, world_size, clearance) if len(P) > 2 else P


def shortcut_grid(path: np.ndarray, checker, window: int = SHORTCUT_WINDOW) -> np.ndarray:
    """Greedy shortcut (scan back from ``window`` vertices ahead, as :func:`shortcut_field`) with
    sight judged on a map's :class:`GridChecker`: samples every ``checker.SAMPLE`` pixels (the
    exact check's own step) at the exact point distance, each at least the clearance plus the
    margin that keeps the piece between two samples clear (:func:`ppnet.geometry.fields.move_margin`'s
    argument): stricter than the exact check, so what it accepts passes it."""
    P = np.ascontiguousarray(path, dtype=np.float64).reshape(-1, 2)
    if len(P) < 3:
        return P
    step = checker.SAMPLE * checker.px
    c = float(checker.clearance)
    need = c + (math.sqrt(c * c + step * step / 4) - c)
    keep = _shortcut_grid(P, checker._feat, (int(checker.n), float(checker.px), float(step), float(need)),
                          int(window))
    return P[keep]


@numba.njit(cache=True, nogil=True)
def _sight_grid(ax, ay, bx, by, feat, grid):  # pragma: no cover - compiled
    """Every sample of a-b (``step`` apart, a few spread along it first) keeps ``need`` at the
    exact point distance; ``grid`` = (n, px, step, need)."""
    n, px, step, need = grid
    dx, dy = bx - ax, by - ay
    k = max(int(math.ceil(math.sqrt(dx * dx + dy * dy) / step)), 1)
    stride = max(k // 16, 1)
    for s in range(stride, k, stride):
        t = s / k
        if _grid_point(ax + t * dx, ay + t * dy, feat, n, px) < need:
            return False
    for s in range(k + 1):
        t = s / k
        if _grid_point(ax + t * dx, ay + t * dy, feat, n, px) < need:
            return False
    return True


@numba.njit(cache=True, nogil=True)
def _shortcut_grid(P, feat, grid, window):  # pragma: no cover - compiled
    """Kept vertex indices of the greedy shortcut, sight by :func:`_sight_grid` (as :func:`_shortcut`)."""
    keep = np.zeros(P.shape[0], dtype=np.int64)
    m = 1
    i = 0
    last = P.shape[0] - 1
    while i < last:
        j = min(last, i + window)
        while j > i + 1 and not _sight_grid(P[i, 0], P[i, 1], P[j, 0], P[j, 1], feat, grid):
            j -= 1
        keep[m] = j
        m += 1
        i = j
    return keep[:m]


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
    against an obstacle at exactly the clearance. Compiled for both checkers (each vertex moves
    on its own, so the loop runs per vertex; ``tests/test_geometry.py`` holds it to the
    all-vertices-at-once numpy loop).
    """
    P = densify(np.asarray(path, dtype=np.float64), step).copy()
    c = checker.clearance + margin
    h = 0.25 * step
    if not isinstance(checker, (CircleChecker, GridChecker)):
        raise ValueError(f"repair needs a CircleChecker or GridChecker, got {type(checker).__name__}")
    grid = isinstance(checker, GridChecker)
    if grid and checker.empty:
        return P
    circles = np.zeros((0, 3)) if grid else np.ascontiguousarray(checker.circles, dtype=np.float64)
    feat = checker._feat if grid else np.zeros((2, 1, 1), np.int32)
    obs = (int(grid), circles, feat, checker.n if grid else 1, checker.px if grid else 1.0)
    _repair(P, (c, h, iters), float(checker.world_size), obs)
    return P


@numba.njit(cache=True)
def _clearance_at(x, y, obs):  # pragma: no cover - compiled
    """``point_clearance`` of one point; ``obs`` = (mode, circles, feat, n, px): circles (mode 0)
    or the grid checker's features (1)."""
    mode, circles, feat, n, px = obs
    if mode == 1:
        return _grid_point(x, y, feat, n, px)
    best = np.inf
    for k in range(circles.shape[0]):
        dx, dy = abs(x - circles[k, 0]), abs(y - circles[k, 1])
        if max(dx, dy) - circles[k, 2] > best:  # hypot >= max(|dx|, |dy|): cannot be nearer (exact skip)
            continue
        best = min(best, math.hypot(dx, dy) - circles[k, 2])
    return max(best, 0.0)


@numba.njit(cache=True)
def _repair(P, rule, world, obs):  # pragma: no cover - compiled
    """In place: the numpy loop of :func:`repair`, vertex by vertex (inner vertices only);
    ``rule`` = (clearance + margin, gradient step, iterations), ``obs`` as :func:`_clearance_at`."""
    c, h, iters = rule
    for i in range(1, P.shape[0] - 1):
        for _ in range(iters):
            x, y = P[i, 0], P[i, 1]
            d = _clearance_at(x, y, obs)
            if not d < c:
                break
            gx = _clearance_at(x + h, y, obs) - _clearance_at(x - h, y, obs)
            gy = _clearance_at(x, y + h, obs) - _clearance_at(x, y - h, obs)
            norm = math.sqrt(gx * gx + gy * gy)
            if norm > 1e-12:
                gx, gy = gx / max(norm, 1e-12), gy / max(norm, 1e-12)
            else:
                gx, gy = 0.0, 0.0
            P[i, 0] = min(max(x + gx * (c - d), 0.0), world)
            P[i, 1] = min(max(y + gy * (c - d), 0.0), world)


PULL_STEPS = (1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125)


def pull_taut(path: np.ndarray, checker, passes: int = 4, tol: float = 1e-3) -> np.ndarray:
    """Shorten a valid polyline by moving each inner vertex towards the chord of its two
    neighbours, or along either adjacent segment (fractions ``PULL_STEPS`` of the way): the
    shortest candidate that keeps both adjacent segments valid wins; a vertex whose chord is
    valid is dropped. Every accepted move keeps the path valid and makes it shorter, so the
    result is valid and never longer. Stops after ``passes`` sweeps or once a sweep gains
    less than ``tol`` x the length. Beyond the paper: it recovers the length lost to
    pixel-centre vertices kept a move margin away from the obstacles.

    Compiled (numba) for circle worlds (exact segment test) and maps (the conservative line
    of sight on the checker's centre field, :func:`ppnet.geometry.fields.visible`); candidates
    that cannot shorten the path are not tested. ``tests/test_paths.py`` holds it to a plain
    numpy version of the same rule."""
    P = np.ascontiguousarray(path, dtype=np.float64).reshape(-1, 2)
    steps = np.asarray(PULL_STEPS, dtype=np.float64)
    D = centre_clearance(checker)
    if D is None:  # circle world (or an empty map): the exact segment test
        obs = circle_obstacles(getattr(checker, "circles", np.zeros((0, 3))), checker.clearance, checker.world_size)
    else:
        obs = field_obstacles(D, checker.clearance, checker.world_size)
    return _pull_taut(P, (int(passes), float(tol)), steps, obs)


@numba.njit(cache=True)
def _segment_ok(ax, ay, bx, by, obs):  # pragma: no cover
    """Segment a-b in sight on ``obs`` = (mode, circles, clearance, world, D, px, need)
    (:func:`circle_obstacles`, :func:`field_obstacles`): mode 0: ``CircleChecker.segments_valid``
    for one segment; mode 1: ``los_field``."""
    mode, circles, clearance, world, D, px, need = obs
    if mode == 1:
        return los_field(D, px, ax, ay, bx, by, need)
    if not (ax >= 0.0 and ay >= 0.0 and bx >= 0.0 and by >= 0.0 and ax <= world and ay <= world and bx <= world
            and by <= world):
        return False
    # the segment is out of sight when one circle is nearer than the clearance: the first such circle
    # ends the test, and a circle whose centre is more than r + clearance from the segment's bounding
    # box cannot be one (its distance exceeds that by far more than EPS covers of rounding), so the
    # answer is the same as the minimum over every circle's distance (tests/test_geometry.py)
    lox, hix, loy, hiy = min(ax, bx), max(ax, bx), min(ay, by), max(ay, by)
    need = clearance - EPS
    for k in range(circles.shape[0]):
        cx, cy, r = circles[k, 0], circles[k, 1], circles[k, 2]
        R = r + clearance
        if cx + R < lox or cx - R > hix or cy + R < loy or cy - R > hiy:
            continue
        if max(math.sqrt(segment_point_sq(ax, ay, bx, by, cx, cy)) - r, 0.0) < need:
            return False
    return True


@numba.njit(cache=True)
def _pull_taut(P0, stop, steps, obs):  # pragma: no cover
    """:func:`pull_taut`'s sweeps; ``stop`` = (passes, tol), sight by :func:`_segment_ok` on ``obs``."""
    passes, tol = stop
    P = P0.copy()
    m = P.shape[0]
    ns = steps.shape[0]
    for _ in range(passes):
        gain = 0.0
        i = 1
        while i < m - 1:
            ax, ay, vx, vy, bx, by = P[i - 1, 0], P[i - 1, 1], P[i, 0], P[i, 1], P[i + 1, 0], P[i + 1, 1]
            abx, aby = bx - ax, by - ay
            L2 = abx * abx + aby * aby
            t = 0.0 if L2 == 0 else min(max(((vx - ax) * abx + (vy - ay) * aby) / L2, 0.0), 1.0)
            old = math.hypot(vx - ax, vy - ay) + math.hypot(bx - vx, by - vy)
            if _segment_ok(ax, ay, bx, by, obs):
                P[i:m - 1] = P[i + 1:m].copy()  # drop the vertex: its chord is valid
                m -= 1
                gain += old - math.sqrt(L2)
                continue
            best, bx_, by_ = np.inf, 0.0, 0.0
            for g in range(3):  # towards the chord's nearest point, then towards a, then towards b
                tx = ax + t * abx if g == 0 else (ax if g == 1 else bx)
                ty = ay + t * aby if g == 0 else (ay if g == 1 else by)
                for s in range(ns):
                    cx = vx + steps[s] * (tx - vx)
                    cy = vy + steps[s] * (ty - vy)
                    new = math.hypot(cx - ax, cy - ay) + math.hypot(bx - cx, by - cy)
                    if new < old - 1e-9 and new < best \
                            and _segment_ok(ax, ay, cx, cy, obs) and _segment_ok(cx, cy, bx, by, obs):
                        best, bx_, by_ = new, cx, cy
            if best < np.inf:
                P[i, 0], P[i, 1] = bx_, by_
                gain += old - best
            i += 1
        length = 0.0
        for q in range(m - 1):
            length += math.sqrt((P[q + 1, 0] - P[q, 0]) ** 2 + (P[q + 1, 1] - P[q, 1]) ** 2)
        if gain <= tol * length:
            break
    return P[:m].copy()


@dataclass(frozen=True)
class Simplified:
    """What :func:`simplify_checked` gives: the path, whether the exact checker passed it, and
    whether it needed a repair."""

    path: np.ndarray  # (k, 2) xy
    valid: bool
    repaired: bool


def simplify_checked(path: np.ndarray, checker, shortcut_first: bool = True, taut: bool = True,
                     repair_step: float | None = None) -> Simplified:
    """The one checked simplification: PPNet's extraction ends with it (on each decoder's raw
    path), and the bench's ``polish=true`` applies it (:func:`simplify`) to any planner's path.

    1. shortcut (``shortcut_first``), then the exact check;
    2. only when that fails and ``repair_step`` is given: repair the *input* (densified to
       ``repair_step``, :func:`repair`) and shortcut it again; still invalid (and shortcutting):
       repair that result and shortcut once more; then the exact check;
    3. ``taut``, more than two vertices and valid: pull-taut, then the exact check again (on maps
       pull-taut judges sight on the centre field; the check has the last word).

    A path that stays invalid is returned as it is (``valid`` False)."""
    raw = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    P = shortcut(raw, checker) if shortcut_first else raw
    valid = checker.check_path(P).valid
    repaired = False
    if repair_step is not None and not valid:  # repair only what needs it
        repaired = True
        fixed = repair(raw, checker, repair_step)
        P = shortcut(fixed, checker) if shortcut_first else fixed
        if shortcut_first and not checker.check_path(P).valid:
            P = shortcut(repair(P, checker, repair_step), checker)  # once more on the result
        valid = checker.check_path(P).valid
    if taut and len(P) > 2 and valid:
        P = pull_taut(P, checker)
        valid = checker.check_path(P).valid
    return Simplified(P, bool(valid), repaired)


def simplify(path: np.ndarray, checker) -> np.ndarray:
    """Shortcut, then pull-taut when valid (:func:`simplify_checked` without repair): the
    simplification PPNet's extraction ends with, for any planner's path."""
    return simplify_checked(path, checker).path
