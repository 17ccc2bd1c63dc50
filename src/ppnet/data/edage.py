"""EDaGe-PP: the paper's data generator (Alg. 1-4), pure and seeded.

``edage_sample(seed, index, cfg)`` returns one training sample: a circle world (or, with
``obstacles="mixed"``, circles + rectangles + walls as a map problem) in which a generated
path is a near-optimal solution, rendered (:func:`ppnet.data.sample.labelled_sample`) as

* ``image``     I_Prob, (N, N, 3) uint8 RGB: white free, black obstacles, red start/goal squares;
* ``space``     I_S, (N, N) bool: pixels whose centre is within ``clearance`` of the path
                (the exact tube of half-width c with round caps, Alg. 2);
* ``waypoints`` I_P, (N, N) bool: the path as an 8-connected 1-px line without gaps;

and a :class:`~ppnet.problem.Problem` whose ``extra`` holds ``path`` and ``cost``.

Steps (paper Section III):

1. GeneratePath: ``n_segments`` polynomials of order ``order`` in their own frames, each
   fitted (least squares) to random points under the constraints y(0) = 0, y'(0) = 0 and
   y''(0) = curvature at the end of the previous segment, then rotated onto the previous
   end tangent: the path has continuous tangent *and* curvature. Waypoints at equal arc
   length ``waypoint_step``. Paths whose heading range exceeds ``max_heading_range`` are
   redrawn (no loops, no self-approach of the tube).
2. CalcuSpace: the tube of half-width c around the waypoint polyline.
3. SetObstacles: convex hull of the waypoints; each hull edge that skips waypoints bounds a
   pocket (the path leaves the hull there). Along the pocket normal, starting at its deepest
   path point, circles are chained until their diameters add up to twice the pocket's
   width; a circle that would touch the tube is shrunk to fit or dropped.
4. RandomStateSpace (``n_states`` = Alg. 1's n_I times per path): random rotation; the translation is drawn inside the range for which
   the tube's bounding box fits the world (retry other rotations, then redraw the path);
   up to ``max_random_circles`` random circles, kept only when they leave the tube free.
   I_Prob is the obstacle map with the tube forced free (the paper's I_Prob ⊙ I_S).

Beyond the paper (``tighten=True``, default): the label is pulled taut against the final
obstacles (:func:`tighten_path`: the shortest chain of chords between waypoints, found by
dynamic programming over the waypoints in path order, every chord checked exactly for
clearance), and the space/waypoint masks are drawn around the tightened path. This removes
the slack that the pocket obstacles leave (see docs/generator.md for the measured effect on
label cost over the exact optimum). Every stored path is valid under the exact checker.

All randomness comes from ``numpy.random.default_rng([seed, index])`` and the arithmetic
avoids LAPACK (closed-form 2 x 2 solves), so sample i of seed s is the same bytes on any
machine and for any worker count.

``EdageConfig`` is the settings of every generator of :mod:`ppnet.data.registry`;
``obstacles="maps"`` selects the map-kind generator (:mod:`ppnet.data.maptraining`), which is
not EDaGe-PP: ``ppnet.data.registry.generate_sample`` picks the generator of a config.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import numpy as np

from ppnet.data.families import OBSTACLES
from ppnet.data.sample import Sample, labelled_sample
from ppnet.geometry.distance import point_segment_distance, segment_polygon_distance
from ppnet.render import circles_grid, polygons_grid



@dataclass
class EdageConfig:
    clearance: float = 1.0  # required clearance c (tube half-width), world units
    world_size: float = 50.0  # side S of the world [0, S]^2
    image_size: int = 224  # N: images are N x N pixels covering the world
    n_segments: int = 10  # l: polynomial segments per path
    order: int = 4  # r: polynomial order of each segment (>= 3)
    segment_length: tuple[float, float] = (1.0, 5.0)  # x-extent of a segment in its frame
    amplitude: float = 0.2  # random fit points: |y| <= amplitude * segment x-extent
    fit_points: int = 6  # random points each segment is fitted to
    waypoint_step: float = 0.25  # arc length between stored waypoints (world units)
    max_heading_range: float = 0.9 * np.pi  # redraw paths that turn more than this
    max_curvature: float = 0.4  # segments ending with |curvature| above this are redrawn
    max_segment_turn: float = np.pi / 4  # segments turning more than this are redrawn
    pocket_min_gap: float = 1.0  # hull edges longer than this that skip waypoints are pockets
    max_obstacle_radius: float = 6.0  # cap on pocket circle radii
    min_obstacle_radius: float = 0.3  # pocket circles shrunk below this are dropped
    pocket_margin: float = 0.05  # gap between pocket circles and the tube (slack for tightening)
    pocket_attempts: int = 30  # tries per pocket before giving up on its fill
    max_random_circles: int = 50  # random circles drawn per problem (0..this)
    random_radius: tuple[float, float] = (0.2, 5.0)  # radius range of random circles
    placement_retries: int = 50  # rotations tried before the path is redrawn
    obstacles: str = "circles"  # "circles" (the paper), "mixed" (+ rectangles, walls), "maps" (map-kind, A*-labelled)
    #                          or "cspace" (large maps seen in their clearance view, A*-labelled)
    max_random_boxes: int = 8  # mixed: random rectangles drawn per problem (0..this)
    box_size: tuple[float, float] = (1.5, 10.0)  # mixed: side range of rectangles
    max_random_walls: int = 8  # mixed: random walls (thin rectangles) per problem (0..this)
    wall_length: tuple[float, float] = (4.0, 25.0)  # mixed: wall length range
    wall_thickness: tuple[float, float] = (0.4, 1.5)  # mixed: wall thickness range
    axis_aligned: float = 0.7  # mixed: probability that a rectangle/wall is axis-aligned
    marker: int = 7  # side of the red start/goal squares, pixels
    tighten: bool = True  # pull the label taut against the final obstacles (False: the paper's
    #                       continuous-curvature path itself is the label, ``--labels paper``)
    n_states: int = 1  # n_I of Alg. 1: state spaces (placement + random obstacles) drawn per generated
    #                    path; samples n_I k .. n_I k + n_I - 1 share path k (the paper does not state n_I)
    max_restarts: int = 100  # path redraws before giving up (a bug if ever reached)

    def __post_init__(self):
        if not (self.clearance > 0 and np.isfinite(self.clearance)):
            raise ValueError(f"clearance must be a positive number, got {self.clearance}")
        if not (self.world_size > 0 and np.isfinite(self.world_size)):
            raise ValueError(f"world_size must be a positive number, got {self.world_size}")
        if int(self.image_size) < 16:
            raise ValueError(f"image_size must be >= 16, got {self.image_size}")
        if self.order < 3:
            raise ValueError(f"order must be >= 3, got {self.order}")
        if self.n_segments < 1:
            raise ValueError(f"n_segments must be >= 1, got {self.n_segments}")
        if not isinstance(self.n_states, int) or isinstance(self.n_states, bool) or self.n_states < 1:
            raise ValueError(f"n_states (n_I) must be an int >= 1, got {self.n_states!r}")
        self.segment_length = tuple(float(v) for v in self.segment_length)
        self.random_radius = tuple(float(v) for v in self.random_radius)
        for k in ("box_size", "wall_length", "wall_thickness"):
            setattr(self, k, tuple(float(v) for v in getattr(self, k)))
        if self.obstacles not in OBSTACLES:
            raise ValueError(f"obstacles must be one of {', '.join(OBSTACLES)}, got {self.obstacles!r}")
        self.image_size = int(self.image_size)

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}

    @classmethod
    def from_dict(cls, d: dict) -> "EdageConfig":
        known = set(cls.__dataclass_fields__)
        unknown = set(d) - known
        if unknown:
            raise ValueError(f"unknown generator settings {sorted(unknown)}; valid: {sorted(known)}")
        return cls(**d)


# The paper's own settings where ppnet's defaults differ (a dataset's manifest states them, with
# what the paper leaves unstated): its label is the generated continuous-curvature path itself.
PAPER_SETTINGS = {"tighten": False}
PAPER_UNSTATED = ("n_states",)  # n_I of Alg. 1: the paper names it but gives no value


def paper_comparison(cfg: EdageConfig) -> dict:
    """For a manifest: the settings of ``cfg`` that differ from the paper's (with the paper's value),
    and the ones the paper does not state."""
    return {"differs_from_paper": {k: {"here": getattr(cfg, k), "paper": v} for k, v in PAPER_SETTINGS.items()
                                   if getattr(cfg, k) != v},
            "not_stated_by_paper": {k: getattr(cfg, k) for k in PAPER_UNSTATED}}


# ---------------------------------------------------------------- 1. GeneratePath

def _segment_coeffs(rng, cfg: EdageConfig, kappa0: float, k: int):
    """k candidate polynomials y(x) = kappa0/2 x^2 + w3 x^3 + w4 x^4 on [0, L] with
    y(0) = 0, y'(0) = 0, y''(0) = kappa0, each least-squares fitted to random points (2 x 2
    normal equations solved in closed form: no LAPACK, so bytes are machine-independent).
    Returns arrays L, w3, w4, end slope, end curvature, each (k,)."""
    L = rng.uniform(*cfg.segment_length, k)[:, None]  # (k, 1)
    xs = L * rng.uniform(0.15, 1.0, (k, cfg.fit_points))  # (k, m)
    ys = L * rng.uniform(-cfg.amplitude, cfg.amplitude, (k, cfg.fit_points))
    t = ys - 0.5 * kappa0 * xs**2
    a3 = xs**3
    a4 = a3 * xs
    s33, s34, s44 = (a3 * a3).sum(1), (a3 * a4).sum(1), (a4 * a4).sum(1)
    b3, b4 = (a3 * t).sum(1), (a4 * t).sum(1)
    det = s33 * s44 - s34 * s34
    if cfg.order == 3:
        w3, w4 = b3 / s33, np.zeros(k)
    else:
        det = np.where(np.abs(det) > 1e-12 * s33 * s44, det, np.inf)
        w3 = (b3 * s44 - b4 * s34) / det
        w4 = (s33 * b4 - s34 * b3) / det
    L = L[:, 0]
    d1 = kappa0 * L + 3 * w3 * L**2 + 4 * w4 * L**3
    d2 = kappa0 + 6 * w3 * L + 12 * w4 * L**2
    return L, w3, w4, d1, d2 / (1.0 + d1 * d1) ** 1.5


def _segment(rng, cfg: EdageConfig, kappa0: float) -> tuple[float, float, float, float, float]:
    """One accepted segment (L, w3, w4, end turn, end curvature). Candidates that curl
    (end curvature or turn above the limits) are skipped."""
    for _ in range(10):
        L, w3, w4, d1, kap = _segment_coeffs(rng, cfg, kappa0, 16)
        turn = np.arctan(d1)
        ok = np.nonzero((np.abs(kap) <= cfg.max_curvature) & (np.abs(turn) <= cfg.max_segment_turn))[0]
        if len(ok):
            break
    i = int(ok[0]) if len(ok) else int(np.argmin(np.abs(kap)))
    return float(L[i]), float(w3[i]), float(w4[i]), float(turn[i]), float(kap[i])


def _rotate(P: np.ndarray, a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return P @ np.array([[c, s], [-s, c]])  # rows rotated by +a


def _resample(P: np.ndarray, step: float) -> np.ndarray:
    """Points at equal arc length ``step`` along a polyline (ends kept)."""
    seg = np.hypot(*np.diff(P, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(int(np.ceil(s[-1] / step)), 1)
    q = np.linspace(0.0, s[-1], n + 1)
    return np.stack([np.interp(q, s, P[:, 0]), np.interp(q, s, P[:, 1])], axis=1)


@dataclass
class Piece:
    """One polynomial segment y = k0/2 x^2 + w3 x^3 + w4 x^4, x in [0, L], placed at
    ``origin`` rotated by ``heading``."""
    origin: np.ndarray  # (2,) xy of x = 0
    heading: float  # rotation of the segment frame
    k0: float  # curvature at x = 0 (= end curvature of the previous piece)
    L: float
    w3: float
    w4: float

    def points(self, m: int = 64) -> np.ndarray:
        x = np.linspace(0.0, self.L, m)
        y = (0.5 * self.k0 + (self.w3 + self.w4 * x) * x) * x * x
        return _rotate(np.stack([x, y], axis=1), self.heading) + self.origin


def generate_pieces(rng, cfg: EdageConfig) -> list[Piece]:
    """The C2 chain: each piece starts where, in the direction and with the curvature with
    which the previous one ends."""
    kappa = rng.uniform(-0.1, 0.1)
    end = np.zeros(2)
    heading = 0.0
    pieces = []
    for _ in range(cfg.n_segments):
        L, w3, w4, turn, kappa_end = _segment(rng, cfg, kappa)
        pc = Piece(end, heading, kappa, L, w3, w4)
        pieces.append(pc)
        end = pc.points(2)[-1]
        heading += turn
        kappa = kappa_end
    return pieces


def generate_path(rng, cfg: EdageConfig) -> np.ndarray:
    """Waypoints (k, 2) at equal arc length along a C2 chain of polynomial segments."""
    dense = [np.zeros((1, 2))] + [pc.points()[1:] for pc in generate_pieces(rng, cfg)]
    return _resample(np.vstack(dense), cfg.waypoint_step)


def heading_range(P: np.ndarray) -> float:
    d = np.diff(P, axis=0)
    th = np.unwrap(np.arctan2(d[:, 1], d[:, 0]))
    return float(th.max() - th.min())


# ---------------------------------------------------------------- 3. SetObstacles

def _polyline_distance(P: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Distance from each point (k, 2) to the polyline P."""
    return point_segment_distance(pts, P[:-1], P[1:]).min(axis=0)


def _hull_indices(P: np.ndarray) -> np.ndarray:
    """Indices of the convex hull vertices of P, counter-clockwise (Qhull, deterministic)."""
    from scipy.spatial import ConvexHull

    return ConvexHull(P).vertices


def pockets(P: np.ndarray, cfg: EdageConfig) -> list[tuple[int, int]]:
    """Waypoint index pairs (u, v), u < v, of hull edges that skip waypoints (the pockets)."""
    H = _hull_indices(P)
    out = []
    for f in range(len(H)):
        u, v = int(H[f]), int(H[(f + 1) % len(H)])
        u, v = min(u, v), max(u, v)
        if v - u > 1 and np.hypot(*(P[u] - P[v])) > cfg.pocket_min_gap:
            out.append((u, v))
    return out


def set_obstacles(rng, P: np.ndarray, cfg: EdageConfig) -> np.ndarray:
    """Pocket circles (n, 3) that make P locally shortest (Alg. 3)."""
    c, m = cfg.clearance, cfg.pocket_margin
    circles: list[tuple[float, float, float]] = []
    for u, v in pockets(P, cfg):
        a, b = P[u], P[v]
        z = (b - a) / np.hypot(*(b - a))  # chord direction
        n = np.array([z[1], -z[0]])
        sub = P[u:v + 1]
        depth = (sub - a) @ n
        if np.abs(depth).max() < 1e-9:
            continue
        k = int(np.argmax(np.abs(depth)))
        if depth[k] < 0:
            n = -n  # n points from the chord into the pocket, towards the path
        w = float(np.abs(depth[k]))
        deep = sub[k]
        total = 0.0
        prev = None
        for _ in range(cfg.pocket_attempts):
            if total >= 2 * w:
                break
            r = rng.uniform(0.0, 1.0) * min(2 * w, cfg.max_obstacle_radius)
            r = max(r, cfg.min_obstacle_radius)
            ez = rng.uniform(-1.0, 1.0)
            if prev is None:
                centre = deep - (c + m + r) * n + ez * r * z * 0.5
            else:
                en = rng.uniform(0.5, 1.0)
                centre = prev[:2] - en * (r + prev[2]) * n + ez * r * z * 0.5
            # lower bound of the distance to the polyline (waypoints are waypoint_step apart)
            dist = float(np.sqrt(((P - centre) ** 2).sum(1).min())) - 0.5 * cfg.waypoint_step
            if dist - c - m < r:  # would touch the tube: shrink to fit
                r = dist - c - m
                if r < cfg.min_obstacle_radius:
                    continue
            prev = np.array([centre[0], centre[1], r])
            circles.append((centre[0], centre[1], r))
            total += 2 * r
    return np.array(circles, dtype=np.float64).reshape(-1, 3)


# ---------------------------------------------------------------- 4. RandomStateSpace

def place(rng, P: np.ndarray, O: np.ndarray, cfg: EdageConfig):
    """Random rotation + translation putting the tube inside the world, or None."""
    S, c = cfg.world_size, cfg.clearance
    for _ in range(cfg.placement_retries):
        ang = rng.uniform(0.0, 2 * np.pi)
        Q = _rotate(P, ang)
        lo, hi = Q.min(axis=0) - c, Q.max(axis=0) + c
        span = hi - lo
        if np.any(span >= S):
            continue
        t = rng.uniform(-lo, S - hi)  # tube bounding box inside [0, S]^2
        OQ = O.copy()
        if len(O):
            OQ[:, :2] = _rotate(O[:, :2], ang) + t
        return Q + t, OQ
    return None


def random_circles(rng, P: np.ndarray, cfg: EdageConfig) -> np.ndarray:
    k = int(rng.integers(0, cfg.max_random_circles + 1))
    xy = rng.uniform(0.0, cfg.world_size, (k, 2))
    r = rng.uniform(*cfg.random_radius, k)
    if k == 0:
        return np.zeros((0, 3))
    keep = _polyline_distance(P, xy) - r >= cfg.clearance + 1e-6
    return np.column_stack([xy, r])[keep]


def random_polygons(rng, P: np.ndarray, cfg: EdageConfig, clearance: float) -> np.ndarray:
    """Mixed worlds: random rectangles and walls (p, 4, 2), kept when ``clearance`` from P."""
    nb = int(rng.integers(0, cfg.max_random_boxes + 1))
    nw = int(rng.integers(0, cfg.max_random_walls + 1))
    w = np.r_[rng.uniform(*cfg.box_size, nb), rng.uniform(*cfg.wall_length, nw)]
    h = np.r_[rng.uniform(*cfg.box_size, nb), rng.uniform(*cfg.wall_thickness, nw)]
    k = nb + nw
    if k == 0:
        return np.zeros((0, 4, 2))
    ctr = rng.uniform(0.0, cfg.world_size, (k, 2))
    free = rng.uniform(0.0, np.pi, k)
    ang = np.where(rng.random(k) < cfg.axis_aligned, np.pi / 2 * rng.integers(0, 2, k), free)
    u = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    v = np.stack([-u[:, 1], u[:, 0]], axis=1)
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=np.float64) / 2
    polys = (ctr[:, None, :] + corners[None, :, 0:1] * (w[:, None, None] * u[:, None, :])
             + corners[None, :, 1:2] * (h[:, None, None] * v[:, None, :]))
    d = segment_polygon_distance(P[:-1], P[1:], polys).min(axis=0)
    return polys[d >= clearance + 1e-6]


def _chords_clear(A, B, circles, polys, clearance) -> np.ndarray:
    ok = np.ones(len(A), dtype=bool)
    if len(circles):
        d = point_segment_distance(circles[:, :2], A, B) - circles[None, :, 2]
        ok &= d.min(axis=1) >= clearance + 1e-6
    if len(polys):
        ok &= segment_polygon_distance(A, B, polys).min(axis=1) >= clearance + 1e-6
    return ok


def tighten_path(P: np.ndarray, circles: np.ndarray, clearance: float, stride: int = 3,
                 polys: np.ndarray | None = None) -> np.ndarray:
    """Shortest polyline through a subset of the waypoints of a valid path P, in P's order.

    Candidates are every ``stride``-th waypoint and both ends; a chord i -> j, i < j, is an
    edge when the straight segment keeps ``clearance`` from every circle and polygon, exactly,
    with a 1e-6 margin. Dynamic programming over this DAG (relaxed in order of j) gives the
    shortest chain of edges from the first to the last candidate. Each chord is no longer
    than the stretch of P it replaces, so the result is never longer than P. When the sparse
    candidates admit no chain (a chord would cut a corner) it reruns on all waypoints, where
    P's own edges are always allowed. A chord may pass an obstacle on the other side from P
    (one lying between P and the chord), so the result need not be homotopic to P."""
    idx = np.unique(np.r_[np.arange(0, len(P), stride), len(P) - 1])
    V = P[idx]
    n = len(V)
    # only circles reaching the path's bounding box (grown by c) can block a chord
    lo, hi = P.min(axis=0), P.max(axis=0)
    gap = np.maximum(np.maximum(lo - circles[:, :2], circles[:, :2] - hi), 0.0)
    circles = circles[np.hypot(gap[:, 0], gap[:, 1]) < circles[:, 2] + clearance + 1e-6]
    polys = np.zeros((0, 4, 2)) if polys is None else polys
    if len(polys):
        plo, phi = polys.min(axis=1), polys.max(axis=1)
        polys = polys[np.all((plo <= hi + clearance) & (phi >= lo - clearance), axis=1)]
    if len(circles) == 0 and len(polys) == 0:
        return V[[0, -1]].copy()
    I, J = np.triu_indices(n, k=1)
    ok = np.empty(len(I), dtype=bool)
    for a in range(0, len(I), 4096):  # bounded memory
        sl = slice(a, a + 4096)
        ok[sl] = _chords_clear(V[I[sl]], V[J[sl]], circles, polys, clearance)
    if stride == 1:
        ok[J == I + 1] = True  # the edges of P itself (valid by construction)
    length = np.hypot(*(V[J] - V[I]).T)
    best = np.full(n, np.inf)
    best[0] = 0.0
    prev = np.zeros(n, dtype=np.int64)
    # edges are sorted by i then j; relax in order of j so best[i] is final when used
    order = np.lexsort((I, J))
    I, J, ok, length = I[order], J[order], ok[order], length[order]
    starts = np.searchsorted(J, np.arange(n))
    ends = np.searchsorted(J, np.arange(n), side="right")
    for j in range(1, n):
        sl = slice(starts[j], ends[j])
        cand = np.where(ok[sl], best[I[sl]] + length[sl], np.inf)
        k = int(np.argmin(cand))
        best[j] = cand[k]
        prev[j] = I[sl][k]
    if not np.isfinite(best[-1]):  # a chord of the sparse candidates cut a corner: use all waypoints
        return tighten_path(P, circles, clearance, stride=1, polys=polys)
    chain = [n - 1]
    while chain[-1] != 0:
        chain.append(int(prev[chain[-1]]))
    return V[chain[::-1]].copy()


# ---------------------------------------------------------------- Alg. 1

def edage_sample(seed: int, index: int, cfg: EdageConfig | None = None) -> Sample:
    """EDaGe-PP sample ``index`` of dataset ``seed`` (circles or mixed obstacles): pure
    function of (seed, index, cfg)."""
    cfg = cfg or EdageConfig()
    if cfg.obstacles not in ("circles", "mixed"):
        raise ValueError(f"EDaGe-PP makes circles or mixed obstacles, got {cfg.obstacles!r} "
                         "(ppnet.data.registry.generate_sample picks the generator of a config)")
    if cfg.n_states == 1:
        rng = place_rng = np.random.default_rng([int(seed), int(index)])
        group = int(index)
    else:  # Alg. 1's n_I: the path (and its pocket obstacles) of group k, the state space of this index
        group, member = divmod(int(index), cfg.n_states)
        rng = np.random.default_rng([int(seed), group])
        place_rng = np.random.default_rng([int(seed), group, member])
    S, c, N = cfg.world_size, cfg.clearance, cfg.image_size
    mixed = cfg.obstacles == "mixed"
    # mixed worlds are checked on the raster (GridChecker): keep obstacles one pixel further
    ce = c + (S / N if mixed else 0.0)
    gen_cfg = cfg if not mixed else replace(cfg, clearance=ce)
    polys = np.zeros((0, 4, 2))
    for restart in range(cfg.max_restarts):
        P = generate_path(rng, cfg)
        if heading_range(P) > cfg.max_heading_range:
            continue
        O = set_obstacles(rng, P, gen_cfg)
        placed = place(place_rng, P, O, gen_cfg)
        if placed is None:
            continue
        P, O = placed
        R = random_circles(place_rng, P, gen_cfg)
        if mixed:
            polys = random_polygons(place_rng, P, cfg, ce)
        circles = np.vstack([O, R])
        n_pocket = len(O)
        path = tighten_path(P, circles, ce, polys=polys) if cfg.tighten else P
        break
    else:  # pragma: no cover - would mean impossible settings
        raise RuntimeError(f"EDaGe-PP: no sample after {cfg.max_restarts} restarts ({cfg})")
    grid = circles_grid(circles, S, N)
    if mixed:
        grid |= polygons_grid(polys, S, N)
    stats = {"restarts": restart, "path_group": group, "pocket_circles": n_pocket, "random_circles": len(R),
             "polygons": len(polys), "smooth_cost": float(np.sum(np.hypot(*np.diff(P, axis=0).T)))}
    return labelled_sample(index, path, grid, cfg, circles=None if mixed else circles, stats=stats)

