"""Validity checking: is a path inside the world and at least ``clearance`` from obstacles?

Two checkers behind one interface:

* :class:`CircleChecker` is exact: point-circle and segment-circle distances in closed form
  (:mod:`ppnet.geometry.distance`).
* :class:`GridChecker` works on an occupancy grid (obstacle = union of the blocked pixel
  squares). Segments are sampled every quarter pixel; for each sample the exact distance to
  the nearest blocked squares is taken among the nearest-obstacle features (Euclidean
  feature transform) of the sample's 3 x 3 pixel neighbourhood. Documented tolerance: the
  distance it reports is within half a pixel of the true distance to the blocked squares
  (``tests/test_validity.py`` checks this against brute force), and sampling adds at most
  an eighth of a pixel.

The circle checker is vectorised with numpy; the grid checker's loops are compiled with numba.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from ppnet.geometry.distance import circle_path_clearance, circle_points_clearance, circle_segments_clearance

EPS = 1e-9  # numerical slack on distances (world units)
ENDPOINT_TOL = 1e-6  # a path must start/end within this of start/goal


@dataclass
class PathCheck:
    valid: bool
    reason: str  # "" when valid
    cost: float  # polyline length (inf for an empty path)
    min_clearance: float  # smallest obstacle distance along the path


def path_length(path: np.ndarray) -> float:
    path = np.asarray(path, dtype=np.float64)
    if len(path) < 2:
        return 0.0 if len(path) == 1 else float("inf")
    return _polyline(np.ascontiguousarray(path.reshape(-1, 2)), 0.0)[0]


@numba.njit(cache=True)
def _polyline(P, world):  # pragma: no cover - compiled
    """(length, every coordinate finite, every vertex inside [0, world]^2) of a (k, 2) polyline
    in one pass (the extraction checks a handful of short paths per problem: numpy's per-call
    overhead was most of their cost)."""
    length = 0.0
    finite = True
    inside = True
    for i in range(P.shape[0]):
        x, y = P[i, 0], P[i, 1]
        if not (math.isfinite(x) and math.isfinite(y)):
            finite = False
        elif x < 0.0 or y < 0.0 or x > world or y > world:
            inside = False
        if i:
            length += math.sqrt((x - P[i - 1, 0]) ** 2 + (y - P[i - 1, 1]) ** 2)
    return length, finite, inside


class _Checker:
    world_size: float
    clearance: float

    def point_clearance(self, pts: np.ndarray) -> np.ndarray:  # (k,) obstacle distance
        raise NotImplementedError

    def segment_clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:  # (m,)
        raise NotImplementedError

    def points_valid(self, pts: np.ndarray) -> np.ndarray:
        pts = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
        inside = np.all((pts >= 0.0) & (pts <= self.world_size), axis=1)
        return inside & (self.point_clearance(pts) >= self.clearance - EPS)

    def segments_valid(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
        b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
        inside = np.all((a >= 0) & (a <= self.world_size) & (b >= 0) & (b <= self.world_size), axis=1)
        return inside & (self.segment_clearance(a, b) >= self.clearance - EPS)

    def check_path(self, path, start=None, goal=None) -> PathCheck:
        """Full validity of a polyline (world is convex, so vertices inside => path inside)."""
        try:
            P = np.asarray(path, dtype=np.float64).reshape(-1, 2)
        except (ValueError, TypeError):
            return PathCheck(False, "path is not a list of [x, y]", float("inf"), float("nan"))
        if len(P) < 2:
            return PathCheck(False, "path has fewer than 2 vertices", float("inf"), float("nan"))
        P = np.ascontiguousarray(P)
        cost, finite, inside = _polyline(P, self.world_size)
        if not finite:
            return PathCheck(False, "path has non-finite coordinates", float("inf"), float("nan"))
        if start is not None and math.hypot(P[0, 0] - start[0], P[0, 1] - start[1]) > ENDPOINT_TOL:
            return PathCheck(False, "path does not start at start", cost, float("nan"))
        if goal is not None and math.hypot(P[-1, 0] - goal[0], P[-1, 1] - goal[1]) > ENDPOINT_TOL:
            return PathCheck(False, "path does not end at goal", cost, float("nan"))
        if not inside:
            return PathCheck(False, "path leaves the world", cost, float("nan"))
        dmin, i = self._path_clearance(P)
        if dmin < self.clearance - EPS:
            return PathCheck(False, f"segment {i} is {dmin:.4f} from an obstacle "
                             f"(clearance {self.clearance})", cost, dmin)
        return PathCheck(True, "", cost, dmin)

    def _path_clearance(self, P: np.ndarray) -> tuple[float, int]:
        """(the smallest clearance of the segments of the polyline ``P``, the first segment that has it)."""
        d = self.segment_clearance(P[:-1], P[1:])
        return (float(d.min()), int(np.argmin(d))) if len(d) else (float("inf"), 0)


class CircleChecker(_Checker):
    """Exact checker for circle worlds."""

    def __init__(self, circles: np.ndarray, world_size: float, clearance: float):
        # a C-contiguous, writable copy: what the compiled kernels take as it is (a read-only array
        # would make numba compile another signature of them)
        self.circles = np.array(circles, dtype=np.float64, order="C").reshape(-1, 3)
        self.world_size = float(world_size)
        self.clearance = float(clearance)

    def point_clearance(self, pts: np.ndarray) -> np.ndarray:
        return circle_points_clearance(pts, self.circles)

    def segment_clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        a = np.asarray(a, dtype=np.float64).reshape(-1, 2)
        b = np.asarray(b, dtype=np.float64).reshape(-1, 2)
        if len(self.circles) == 0:
            return np.full(len(a), np.inf)
        return circle_segments_clearance(a, b, self.circles)

    def _path_clearance(self, P: np.ndarray) -> tuple[float, int]:
        if len(self.circles) == 0:
            return float("inf"), 0
        return circle_path_clearance(P, self.circles)


_FEATURES: dict = {}  # recent maps' feature transforms, by content: queries on one map share one
_FEATURES_MAX = 8


def feature_transform(grid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(nearest blocked (row, col) per pixel as (2, N, N) int32, centre distance to it (N, N)) of a
    bool grid with at least one blocked pixel: the exact Euclidean feature transform
    (:func:`_edt`; the same distances as ``scipy.ndimage.distance_transform_edt``, ties between
    equally near pixels may go another way), computed once per map content (the last few maps
    are kept: many queries on one map, as in a MovingAI scenario, pay for it once). The arrays
    are shared between checkers: never write to them."""
    import hashlib

    key = (grid.shape, hashlib.blake2b(np.packbits(grid).tobytes(), digest_size=16).digest())
    if key not in _FEATURES:
        feat, d2 = _edt(np.ascontiguousarray(grid, dtype=np.bool_))
        dist = np.sqrt(d2)
        if len(_FEATURES) >= _FEATURES_MAX:
            _FEATURES.pop(next(iter(_FEATURES)))
        _FEATURES[key] = (feat, dist)
    return _FEATURES[key]


@numba.njit(cache=True)
def _edt(blocked):  # pragma: no cover - compiled
    """Squared Euclidean distance to the nearest blocked pixel and that pixel's (row, col), for
    every pixel of a 2-D bool grid with at least one blocked pixel: per column the nearest
    blocked row (two sweeps), then per row the lower envelope of the parabolas (j - q)^2 + f(q)
    of the columns q that hold a blocked pixel (Felzenszwalb and Huttenlocher, 2012). O(N^2)."""
    n0, n1 = blocked.shape
    near = np.empty((n0, n1), np.int64)  # nearest blocked row in the same column (or -1); row-major sweeps
    for i in range(n0):
        for j in range(n1):
            near[i, j] = i if blocked[i, j] else (near[i - 1, j] if i > 0 else -1)
    below = np.full(n1, -1, np.int64)
    for i in range(n0 - 1, -1, -1):
        for j in range(n1):
            if blocked[i, j]:
                below[j] = i
            b = below[j]
            if b >= 0 and (near[i, j] < 0 or b - i < i - near[i, j]):
                near[i, j] = b
    cols = np.empty(n1, np.int64)  # the columns holding a blocked pixel (f finite)
    m = 0
    for j in range(n1):
        if near[0, j] >= 0:
            cols[m] = j
            m += 1
    feat = np.empty((2, n0, n1), np.int32)
    d2 = np.empty((n0, n1))
    v = np.empty(m, np.int64)
    z = np.empty(m + 1)
    f = np.empty(n1)
    for i in range(n0):
        for t in range(m):
            q = cols[t]
            dq = i - near[i, q]
            f[q] = float(dq * dq)
        k = 0
        v[0] = cols[0]
        z[0] = -np.inf
        z[1] = np.inf
        for t in range(1, m):
            q = cols[t]
            while True:
                p = v[k]
                s = ((f[q] + q * q) - (f[p] + p * p)) / (2.0 * (q - p))
                if s <= z[k] and k > 0:
                    k -= 1
                else:
                    break
            k += 1
            v[k] = q
            z[k] = s
            z[k + 1] = np.inf
        k = 0
        for j in range(n1):
            while z[k + 1] < j:
                k += 1
            q = v[k]
            d2[i, j] = (j - q) * (j - q) + f[q]
            feat[0, i, j] = near[i, q]
            feat[1, i, j] = q
    return feat, d2


class GridChecker(_Checker):
    """Checker on an occupancy grid (True = blocked) covering [0, S]^2."""

    SAMPLE = 0.25  # segment sampling step, in pixels

    def __init__(self, grid: np.ndarray, world_size: float, clearance: float, shared: "GridChecker | None" = None):
        g = np.asarray(grid, dtype=bool)
        if g.ndim != 2 or g.shape[0] != g.shape[1]:
            raise ValueError(f"grid must be square, got shape {g.shape}")
        self.grid = g
        self.n = g.shape[0]
        self.world_size = float(world_size)
        self.clearance = float(clearance)
        self.px = self.world_size / self.n
        self.empty = not g.any()
        if shared is not None and (shared.grid is not g or shared.world_size != self.world_size):
            raise ValueError("a shared checker must be of the same grid and world size")
        if not self.empty:
            # (2, N, N) nearest blocked (row, col) and (N, N) centre distance to it, in pixels
            if shared is not None:
                self._feat, self._centre_dist = shared._feat, shared._centre_dist
            else:
                self._feat, self._centre_dist = feature_transform(g)
        if shared is not None:  # the clearance-free fields too (centre_bound, centre_clearance)
            if "_bound" in shared.__dict__:
                self._bound = shared._bound
            self._centres = shared.__dict__.setdefault("_centres", {})

    def point_clearance(self, pts: np.ndarray) -> np.ndarray:
        pts = np.ascontiguousarray(pts, dtype=np.float64).reshape(-1, 2)
        if self.empty:
            return np.full(len(pts), np.inf)
        return _grid_points(pts, self._feat, self.n, self.px)

    def segment_clearance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        a = np.ascontiguousarray(a, dtype=np.float64).reshape(-1, 2)
        b = np.ascontiguousarray(b, dtype=np.float64).reshape(-1, 2)
        if self.empty or len(a) == 0:
            return np.full(len(a), np.inf)
        return _grid_segments(a, b, self._feat, self.n, self.px, self.SAMPLE)

    def centre_bound(self) -> np.ndarray:
        """(N, N) lower bound of the obstacle distance at this grid's own pixel centres: the
        centre distance to the nearest blocked centre less half a pixel diagonal (a blocked
        square lies within that of its centre), capped at 4 S; free with the feature transform."""
        if "_bound" not in self.__dict__:
            if self.empty:
                b = np.full((self.n, self.n), 4.0 * self.world_size)
            else:
                b = np.clip((self._centre_dist - 0.5 * math.sqrt(2.0)) * self.px, 0.0, 4.0 * self.world_size)
            self._bound = np.ascontiguousarray(b)
        return self._bound

    def centre_clearance(self, n: int) -> np.ndarray:
        """(n, n) obstacle distance at the centres of an n x n pixel grid over the world,
        capped at 4 S (an empty map is all free); cached per n."""
        cache = self.__dict__.setdefault("_centres", {})
        if n not in cache:
            ctr = (np.arange(n) + 0.5) * (self.world_size / n)
            X, Y = np.meshgrid(ctr, ctr)  # X along columns, Y along rows
            d = self.point_clearance(np.stack([X.ravel(), Y.ravel()], axis=1))
            cache[n] = np.ascontiguousarray(np.minimum(d, 4.0 * self.world_size).reshape(n, n))
        return cache[n]


@numba.njit(cache=True)
def _grid_point(x, y, feat, n, px):  # pragma: no cover - compiled
    """Exact distance from (x, y) to the nearest blocked squares of its 3 x 3 neighbourhood's
    features."""
    col = min(max(int(math.floor(x / px)), 0), n - 1)
    row = min(max(int(math.floor(y / px)), 0), n - 1)
    best = np.inf
    for dr in range(-1, 2):
        r = min(max(row + dr, 0), n - 1)
        for dc in range(-1, 2):
            c = min(max(col + dc, 0), n - 1)
            dx = max(abs(x - (feat[1, r, c] + 0.5) * px) - px / 2, 0.0)
            dy = max(abs(y - (feat[0, r, c] + 0.5) * px) - px / 2, 0.0)
            best = min(best, math.sqrt(dx * dx + dy * dy))
    return best


@numba.njit(cache=True)
def _grid_points(pts, feat, n, px):  # pragma: no cover - compiled
    out = np.empty(pts.shape[0])
    for i in range(pts.shape[0]):
        out[i] = _grid_point(pts[i, 0], pts[i, 1], feat, n, px)
    return out


@numba.njit(cache=True)
def _grid_segments(a, b, feat, n, px, sample):  # pragma: no cover - compiled
    """Minimum over samples every ``sample`` pixels (both ends included) of each segment."""
    out = np.empty(a.shape[0])
    for i in range(a.shape[0]):
        ax, ay = a[i, 0], a[i, 1]
        dx, dy = b[i, 0] - ax, b[i, 1] - ay
        k = max(int(math.ceil(math.sqrt(dx * dx + dy * dy) / (sample * px))), 1) + 1
        best = np.inf
        for j in range(k):
            t = j / (k - 1)
            best = min(best, _grid_point(ax + t * dx, ay + t * dy, feat, n, px))
        out[i] = best
    return out


def make_checker(problem, clearance: float | None = None) -> _Checker:
    """The checker for a Problem (exact for circles, grid for maps).

    A map whose grid is frozen (a read-only bool array that owns its data, :func:`freeze_grid`)
    gets the same checker for every problem on it at one world size and clearance: its feature
    transform and distance fields are computed once per map, not once per problem (the ROS 2
    node plans many requests on one map)."""
    c = problem.clearance if clearance is None else clearance
    if problem.circles is not None:
        return CircleChecker(problem.circles, problem.world_size, c)
    g = problem.grid
    if is_frozen(g):
        return _frozen_checker(g, float(problem.world_size), float(c))
    return GridChecker(g, problem.world_size, c)


def is_frozen(grid) -> bool:
    """A frozen grid (:func:`freeze_grid`): a read-only bool array that owns its data, so that
    nothing can change it in place; what is derived from it may be kept with it."""
    return (isinstance(grid, np.ndarray) and grid.dtype == bool and grid.flags.owndata
            and not grid.flags.writeable)


def freeze_grid(grid) -> np.ndarray:
    """A read-only copy of an occupancy grid that owns its data: :func:`make_checker` then
    builds its checker once for all the problems on it."""
    g = np.array(grid, dtype=bool, copy=True)
    g.flags.writeable = False
    return g


_FROZEN: dict = {}  # id(grid) -> (the grid, {(world_size, clearance): GridChecker}); insertion order
_FROZEN_MAPS = 4  # frozen grids kept, the most recent ones (each entry holds its grid: no id is reused)


def _frozen_checker(g: np.ndarray, world_size: float, clearance: float) -> "GridChecker":
    entry = _FROZEN.get(id(g))
    if entry is None or entry[0] is not g:
        while len(_FROZEN) >= _FROZEN_MAPS:
            _FROZEN.pop(next(iter(_FROZEN)))
        entry = _FROZEN[id(g)] = (g, {})
    checkers = entry[1]
    k = (world_size, clearance)
    if k not in checkers:
        other = next(iter(checkers.values()), None)  # the same grid at another clearance
        checkers[k] = GridChecker(g, world_size, clearance, shared=other)
    return checkers[k]


def check_path(problem, path, checker=None) -> PathCheck:
    """Validity of ``path`` for ``problem``: endpoints, world bounds and clearance.
    ``checker``: ``make_checker(problem)`` built already (maps: saves its feature transform)."""
    chk = checker if checker is not None else make_checker(problem)
    return chk.check_path(path, np.asarray(problem.start), np.asarray(problem.goal))
