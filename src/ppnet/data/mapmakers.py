"""Map makers: the kinds of maps users bring (mazes, bug traps, rooms with doors, rectangles, walls,
narrow doorways, forests, doorway rooms at any side), each a seeded function of an rng, and the
grid-A* label every map-kind problem gets (:func:`astar_label`), and how a problem's start and
goal are drawn on a map (:func:`draw_ends`).

Used by the held-out suites (:mod:`ppnet.data.mapsuites`) and the map-kind training data
(:mod:`ppnet.data.maptraining`). All are pure functions of their rng.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

KINDS = ("maze", "bugtrap", "rooms", "rectangles", "walls")  # the makers of MAKERS
SCALING_DOOR = (0.1, 0.6)  # doorway_rooms: a doorway is 2c + this much wider (world units), rounded up to whole pixels


def _rect(g: np.ndarray, x0: float, y0: float, x1: float, y1: float) -> None:
    """Block the world-fraction rectangle [x0, x1] x [y0, y1] (fractions of the side)."""
    n = g.shape[0]
    c0, c1 = sorted((int(round(x0 * n)), int(round(x1 * n))))
    r0, r1 = sorted((int(round(y0 * n)), int(round(y1 * n))))
    g[max(r0, 0):min(max(r1, r0 + 1), n), max(c0, 0):min(max(c1, c0 + 1), n)] = True


def maze(rng, n: int, cells: int = 6, wall: float = 0.02) -> tuple[np.ndarray, None]:
    """A perfect maze of cells x cells (recursive backtracker), walls of ``wall`` x side."""
    g = np.zeros((n, n), dtype=bool)
    seen = np.zeros((cells, cells), dtype=bool)
    right = np.ones((cells, cells), dtype=bool)  # wall on the right of cell (r, c)
    down = np.ones((cells, cells), dtype=bool)
    stack = [(0, 0)]
    seen[0, 0] = True
    while stack:
        r, c = stack[-1]
        nb = [(r + dr, c + dc) for dr, dc in ((0, 1), (1, 0), (0, -1), (-1, 0))
              if 0 <= r + dr < cells and 0 <= c + dc < cells and not seen[r + dr, c + dc]]
        if not nb:
            stack.pop()
            continue
        r2, c2 = nb[int(rng.integers(len(nb)))]
        if r2 == r:
            right[r, min(c, c2)] = False
        else:
            down[min(r, r2), c] = False
        seen[r2, c2] = True
        stack.append((r2, c2))
    h = 1.0 / cells
    for r in range(cells):
        for c in range(cells):
            if right[r, c] and c < cells - 1:
                _rect(g, (c + 1) * h - wall / 2, r * h - wall / 2, (c + 1) * h + wall / 2, (r + 1) * h + wall / 2)
            if down[r, c] and r < cells - 1:
                _rect(g, c * h - wall / 2, (r + 1) * h - wall / 2, (c + 1) * h + wall / 2, (r + 1) * h + wall / 2)
    return g, None


def bugtrap(rng, n: int) -> tuple[np.ndarray, tuple | None]:
    """One or two U-shaped traps opening in random directions, plus a few blocks. The
    first trap's centre (fractions of the side) is returned as the start hint."""
    g = np.zeros((n, n), dtype=bool)
    inside = None
    for _ in range(int(rng.integers(1, 3))):
        cx, cy = rng.uniform(0.3, 0.7, 2)
        w, h, t = rng.uniform(0.2, 0.35), rng.uniform(0.2, 0.35), 0.025
        sides = [(cx - w / 2, cy - h / 2, cx + w / 2, cy - h / 2 + t),  # top
                 (cx - w / 2, cy + h / 2 - t, cx + w / 2, cy + h / 2),  # bottom
                 (cx - w / 2, cy - h / 2, cx - w / 2 + t, cy + h / 2),  # left
                 (cx + w / 2 - t, cy - h / 2, cx + w / 2, cy + h / 2)]  # right
        del sides[int(rng.integers(4))]  # the opening
        if inside is None:
            inside = (cx, cy)
        for s in sides:
            _rect(g, *s)
    _blocks(g, rng, int(rng.integers(0, 4)), 0.9, (0.03, 0.1))
    return g, inside


def rooms(rng, n: int) -> tuple[np.ndarray, None]:
    """A grid of rooms separated by walls, each wall with one or two door gaps."""
    g = np.zeros((n, n), dtype=bool)
    k = int(rng.integers(2, 4))
    _walls_with_doors(g, rng, k, lambda: rng.uniform(-0.05, 0.05), lambda: rng.uniform(0.08, 0.14))
    return g, None


def _walls_with_doors(g, rng, k: int, shift, door, t: float = 0.02) -> None:
    """k - 1 vertical and k - 1 horizontal walls (``t`` x side thick) across the map at i / k +
    ``shift()``, each cut by one or two doors of ``door()`` (fractions of the side)."""
    for i in range(1, k):
        p = i / k + shift()
        for vertical in (True, False):
            segs = [(0.0, 1.0)]
            for _ in range(int(rng.integers(1, 3))):
                d = rng.uniform(0.05, 0.95)
                wdt = door()
                segs = [s for a, b in segs for s in ((a, max(a, d - wdt / 2)), (min(b, d + wdt / 2), b)) if s[1] > s[0]]
            for a, b in segs:
                if vertical:
                    _rect(g, p - t / 2, a, p + t / 2, b)
                else:
                    _rect(g, a, p - t / 2, b, p + t / 2)


def _blocks(g: np.ndarray, rng, count: int, corner: float, side: tuple[float, float]) -> None:
    """``count`` axis-aligned blocks: the top-left corner uniform in [0, corner)^2, each side
    uniform in ``side`` (fractions of the map's side)."""
    for _ in range(count):
        x, y = rng.uniform(0, corner, 2)
        _rect(g, x, y, x + rng.uniform(*side), y + rng.uniform(*side))


def rectangles(rng, n: int) -> tuple[np.ndarray, None]:
    g = np.zeros((n, n), dtype=bool)
    _blocks(g, rng, int(rng.integers(8, 25)), 0.95, (0.03, 0.2))
    return g, None


def walls(rng, n: int) -> tuple[np.ndarray, None]:
    g = np.zeros((n, n), dtype=bool)
    for _ in range(int(rng.integers(6, 16))):
        x, y = rng.uniform(0, 1, 2)
        L = rng.uniform(0.1, 0.5)
        t = rng.uniform(0.01, 0.03)
        if rng.random() < 0.5:
            _rect(g, x, y, x + L, y + t)
        else:
            _rect(g, x, y, x + t, y + L)
    return g, None


MAKERS = {"maze": maze, "bugtrap": bugtrap, "rooms": rooms, "rectangles": rectangles, "walls": walls}


def narrow(rng, n: int, clearance: float, world_size: float, k: tuple = (2, 4)) -> np.ndarray:
    """Rooms whose doorways are only 2c + 0.1..0.6 world units wide (one or two per wall):
    the passages a coarse view loses first."""
    g = np.zeros((n, n), dtype=bool)
    m = int(rng.integers(k[0], k[1]))
    _walls_with_doors(g, rng, m, lambda: rng.uniform(-0.3, 0.3) / m,
                      lambda: (2 * clearance + rng.uniform(0.1, 0.6)) / world_size)
    return g


def forest(rng, n: int, world_size: float, density: float = 0.012) -> np.ndarray:
    """Discs ("trees") of radius 0.4..2.5 world units, Poisson(``density`` x area) of them (a
    50-unit world: about 30)."""
    g = np.zeros((n, n), dtype=bool)
    count = int(rng.poisson(density * world_size ** 2))
    px = world_size / n
    yy, xx = (np.mgrid[0:n, 0:n] + 0.5) * px
    for _ in range(count):
        x, y = rng.uniform(0, world_size, 2)
        r = rng.uniform(0.4, 2.5)
        r0, r1 = max(int((y - r) / px), 0), min(int((y + r) / px) + 1, n)
        c0, c1 = max(int((x - r) / px), 0), min(int((x + r) / px) + 1, n)
        g[r0:r1, c0:c1] |= (xx[r0:r1, c0:c1] - x) ** 2 + (yy[r0:r1, c0:c1] - y) ** 2 <= r * r
    return g



def doorway_rooms(rng, n: int, clearance: float, world_size: float, rooms_per_side: int,
                  wall_px: int = 5) -> np.ndarray:
    """``rooms_per_side`` x ``rooms_per_side`` rooms: walls ``wall_px`` thick on evenly spaced
    lines jittered by up to a quarter room, and one doorway in every wall between two
    neighbouring rooms, 2c + 0.1..0.6 world units wide rounded up to whole pixels (so never
    narrower than 2c + 0.1), placed clear of the walls crossing it where the wall is long enough."""
    if rooms_per_side < 1 or wall_px < 1:
        raise ValueError(f"need rooms_per_side >= 1 and wall_px >= 1, got {rooms_per_side=}, {wall_px=}")
    g = np.zeros((n, n), dtype=bool)
    px = world_size / n
    k, h = int(rooms_per_side), wall_px // 2

    def lines() -> list[int]:  # pixel centres of the walls, with the map's borders at both ends
        return [0] + [int(round((i + rng.uniform(-0.25, 0.25)) * n / k)) for i in range(1, k)] + [n]

    xs, ys = lines(), lines()  # vertical walls at columns xs, horizontal walls at rows ys
    for x in xs[1:-1]:
        g[:, max(x - h, 0):x - h + wall_px] = True
    for y in ys[1:-1]:
        g[max(y - h, 0):y - h + wall_px, :] = True
    for vertical, cuts, across in ((True, xs, ys), (False, ys, xs)):
        for p in cuts[1:-1]:
            for a, b in zip(across[:-1], across[1:]):  # the wall between two neighbouring rooms
                w = int(math.ceil((2 * clearance + rng.uniform(*SCALING_DOOR)) / px))
                lo = a + (wall_px - h if a > 0 else 0)  # first free pixel past the crossing wall
                hi = b - (h if b < n else 0) - w  # last start that keeps the door before the next one
                d = int(rng.integers(lo, hi + 1)) if hi >= lo else max((a + b - w) // 2, 0)
                if vertical:
                    g[d:d + w, max(p - h, 0):p - h + wall_px] = False
                else:
                    g[max(p - h, 0):p - h + wall_px, d:d + w] = False
    return g


def hand_made_walls(n: int = 224) -> np.ndarray:
    """The demo's hand-made map: a wall from the top with a gap below, a U-trap, two blocks."""
    g = np.zeros((n, n), dtype=bool)
    _rect(g, 0.45, 0.00, 0.48, 0.60)  # wall from the top, gap below
    _rect(g, 0.62, 0.55, 0.80, 0.58)  # U-trap opening upwards
    _rect(g, 0.62, 0.40, 0.65, 0.58)
    _rect(g, 0.77, 0.40, 0.80, 0.58)
    _rect(g, 0.70, 0.12, 0.85, 0.22)  # a block
    _rect(g, 0.10, 0.70, 0.24, 0.80)  # a block
    return g


def astar_label(problem, cfg=None) -> np.ndarray | None:
    """Grid A* + shortcut (:func:`ppnet.geometry.gridpath.grid_astar`), kept only when the exact
    checker passes it: the map-kind label, and the map suite's reachability test. Default grid:
    224 cells (what these labels and the original suite were made with: same bytes)."""
    from ppnet.geometry.gridpath import AStarConfig, grid_astar
    from ppnet.geometry.validity import check_path, make_checker

    chk = make_checker(problem)
    path, _ = grid_astar(problem, cfg or AStarConfig(resolution=224), chk)
    if path is None or not check_path(problem, path, chk).valid:
        return None
    return np.asarray(path, dtype=np.float64)



@dataclass(frozen=True)
class EndsRule:
    """How :func:`draw_ends` puts a problem's start and goal on a map."""

    points: int = 400  # uniform points drawn over the world; the free ones (at the clearance) are kept
    far: float = 0.4  # the goal is at least far x the world's side from the start
    hint_p: float = 1.0  # probability that a hint picks the start (below 1: one rng.random() decides)
    random_goal: bool = False  # the goal drawn among the far points (one rng.integers); else the first


def draw_ends(rng, grid: np.ndarray, world_size: float, clearance: float, rule: EndsRule = EndsRule(),
              hint: tuple | None = None) -> tuple[np.ndarray, np.ndarray] | None:
    """(start, goal) xy on ``grid`` (True = blocked) over [0, world_size]^2, both clear by
    ``clearance``, or None when ``rule`` finds no such pair. The start is the first free point,
    or (``hint``: x, y fractions of the side, e.g. a bug trap's inside) the free point nearest
    the hint; the goal a free point at least ``rule.far`` x the side away. The rng's draws, in
    order: the points, the hint's chance (``hint_p`` < 1), the goal (``random_goal``)."""
    from ppnet.geometry.validity import GridChecker

    S = world_size
    pts = rng.uniform(0, S, (rule.points, 2))
    pts = pts[GridChecker(grid, S, clearance).points_valid(pts)]
    if len(pts) < 2:
        return None
    s = pts[0]
    if hint is not None and (rule.hint_p >= 1.0 or rng.random() < rule.hint_p):
        s = pts[int(np.argmin(np.hypot(*(pts / S - np.asarray(hint)).T)))]
    far = np.nonzero(np.hypot(*(pts - s).T) >= rule.far * S)[0]
    if len(far) == 0:
        return None
    return s, pts[far[int(rng.integers(len(far)))]] if rule.random_goal else pts[far[0]]
