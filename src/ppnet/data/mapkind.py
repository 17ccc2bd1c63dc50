"""Map kinds: mazes, bug traps, rooms with doors, rectangles, walls (occupancy grids).

The kinds of maps users bring, drawn by seeded makers (``MAKERS``), for three uses:

* the held-out **map suite** (``map_suite``, ``ppnet map-suite``): a ``problems.jsonl`` of map
  problems whose start and goal are reachable with the clearance (checked with grid A*), for
  measuring how a planner generalises beyond the worlds it was trained on;
* **training data** (``map_sample``, ``ppnet generate --obstacles maps``): wider parameter
  ranges plus a random rotation / mirror (``training_map``), a start and goal, and the grid-A*
  path (+ shortcut) as the label. This is not EDaGe-PP: the obstacles come first and a
  planner makes the label; the manifest names it ``map-kind-astar/1``;
* the **scaling benchmark** (``scaled_map``, ``scaling_suite``, ``benchmarks/bench_scaling.py``):
  rooms, mazes and forests at any side (128 .. 2048 px) at the 256 px suite's scale (50/256
  world units per pixel), with the same structure per pixel at every side.

All are pure functions of their seed (and index).
"""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np

from ppnet.data.sample import Sample, labelled_sample

KINDS = ("maze", "bugtrap", "rooms", "rectangles", "walls")
# the map suite's further families (issue 12): doorways only slightly wider than 2c, forests of
# discs, and large maps (1024 px, 200 world units: the 256 px suite's scale, 16 times the area)
SUITE_EXTRA = ("narrow", "forest", "large_rooms", "large_maze", "large_forest")
SUITE_KINDS = KINDS + SUITE_EXTRA
LARGE_SIZE, LARGE_WORLD = 1024, 200.0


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
    for _ in range(int(rng.integers(0, 4))):
        x, y = rng.uniform(0, 0.9, 2)
        _rect(g, x, y, x + rng.uniform(0.03, 0.1), y + rng.uniform(0.03, 0.1))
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


def rectangles(rng, n: int) -> tuple[np.ndarray, None]:
    g = np.zeros((n, n), dtype=bool)
    for _ in range(int(rng.integers(8, 25))):
        x, y = rng.uniform(0, 0.95, 2)
        _rect(g, x, y, x + rng.uniform(0.03, 0.2), y + rng.uniform(0.03, 0.2))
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


def suite_map(kind: str, rng, n: int, clearance: float, world_size: float) -> tuple[np.ndarray, tuple | None, int, float]:
    """(grid, start hint, side, world size) of one map-suite map of ``kind`` (SUITE_KINDS)."""
    if kind in MAKERS:
        grid, hint = MAKERS[kind](rng, n)
        return grid, hint, n, world_size
    if kind == "narrow":
        return narrow(rng, n, clearance, world_size), None, n, world_size
    if kind == "forest":
        return forest(rng, n, world_size), None, n, world_size
    N, S = LARGE_SIZE, LARGE_WORLD
    if kind == "large_rooms":
        return narrow(rng, N, clearance, S, k=(4, 8)), None, N, S
    if kind == "large_maze":
        return maze(rng, N, cells=int(rng.integers(10, 17)), wall=0.006)[0], None, N, S
    if kind == "large_forest":
        return forest(rng, N, S), None, N, S
    raise ValueError(f"unknown map-suite kind {kind!r}; valid: {', '.join(SUITE_KINDS)}")


# ---------------------------------------------------------------- maps at any side (scaling benchmark)

SCALING_KINDS = ("rooms", "maze", "forest")  # rooms: doorway_rooms (not MAKERS' rooms)
SCALING_PX = 50.0 / 256  # world units per pixel at every side: the 256 px suite's scale
SCALING_DOOR = (0.1, 0.6)  # a doorway is 2c + this much wider (world units), rounded up to whole pixels
SCALING_WALL = 1.0  # wall thickness of rooms and mazes, world units (the suite's 2 % of a 50-unit world)
SCALING_MAZE_CELLS = 6  # maze cells per 256 px (the suite's maze), limited by the clearance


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


def scaled_map(kind: str, rng, side: int, clearance: float) -> tuple[np.ndarray, float]:
    """(grid, world size) of a ``side`` x ``side`` map of ``kind`` (SCALING_KINDS) at
    ``SCALING_PX`` world units per pixel, with the same structure per pixel at every side:

    * ``rooms``: :func:`doorway_rooms`, about one room per 73..128 px (``side`` / 256 x 2..3.5
      rooms per side, at least 2), walls ``SCALING_WALL`` thick, doorways 2c + 0.1..0.6 wide;
    * ``maze``: :func:`maze` with ``SCALING_MAZE_CELLS`` cells per 256 px (at least 2, and at
      most what leaves corridors of 2c + 2 units), walls ``SCALING_WALL`` thick;
    * ``forest``: :func:`forest` at its fixed density per unit area (0.012 trees per unit^2).
    """
    if kind not in SCALING_KINDS:
        raise ValueError(f"unknown scaling map kind {kind!r}; valid: {', '.join(SCALING_KINDS)}")
    if not (isinstance(side, (int, np.integer)) and side >= 16):
        raise ValueError(f"map side must be an int >= 16 px, got {side!r}")
    if not clearance > 0:
        raise ValueError(f"clearance must be > 0, got {clearance!r}")
    n, S = int(side), side * SCALING_PX
    wall_px = max(int(round(SCALING_WALL / SCALING_PX)), 1)
    if kind == "rooms":
        k = max(2, int(round(n / 256 * rng.uniform(2.0, 3.5))))
        return doorway_rooms(rng, n, clearance, S, k, wall_px), S
    if kind == "maze":
        most = int(S // (2 * clearance + 2 + SCALING_WALL))
        cells = max(2, min(int(round(SCALING_MAZE_CELLS * n / 256)), most))
        return maze(rng, n, cells=cells, wall=SCALING_WALL / S)[0], S
    return forest(rng, n, S), S


def scaled_problem(kind: str, side: int, index: int, clearance: float = 1.0, seed: int = 0,
                   far: float = 0.4, draws: int = 50):
    """Problem ``index`` of (``kind``, ``side``): a :func:`scaled_map`, a start and a goal at
    least ``far`` x the world's side apart, reachable: grid A* on the map's own grid
    (``AStarConfig(resolution=side)``, unshortcut) finds a path that passes the exact checker. Pure function
    of its arguments; id ``<kind>_<side>_<index:03d>``, map ``maps/<id>.png``, extras
    ``map_kind`` and ``side``. Raises ValueError when ``draws`` maps give no such problem."""
    from ppnet.geometry.gridpath import AStarConfig
    from ppnet.geometry.validity import GridChecker
    from ppnet.problem import Problem

    if kind not in SCALING_KINDS:
        raise ValueError(f"unknown scaling map kind {kind!r}; valid: {', '.join(SCALING_KINDS)}")
    rng = np.random.default_rng([int(seed), int(side), SCALING_KINDS.index(kind), int(index)])
    pid = f"{kind}_{side}_{index:03d}"
    for _ in range(draws):
        grid, S = scaled_map(kind, rng, side, clearance)
        pts = rng.uniform(0, S, (400, 2))
        pts = pts[GridChecker(grid, S, clearance).points_valid(pts)]
        if len(pts) < 2:
            continue
        s = pts[0]
        apart = np.nonzero(np.hypot(*(pts - s).T) >= far * S)[0]
        if len(apart) == 0:
            continue
        g = pts[apart[0]]
        p = Problem(pid, S, tuple(map(float, s)), tuple(map(float, g)), float(clearance), grid=grid,
                    map_path=f"maps/{pid}.png", extra={"map_kind": kind, "side": int(side)})
        # no shortcut: the cell path is the proof, and shortcutting a long maze path on a
        # 2048 grid takes seconds (the planner's shortcut scans back from the path's end)
        if _astar_label(p, AStarConfig(resolution=int(side), shortcut=False)) is not None:
            return p
    raise ValueError(f"no reachable {kind} problem at side {side}, clearance {clearance} in {draws} draws")


def scaling_suite(out: str | os.PathLike | None, sides=(128, 256, 512, 1024, 2048), kinds=SCALING_KINDS,
                  per_kind: int = 20, clearance: float = 1.0, seed: int = 0, progress: bool = True) -> list:
    """The scaling benchmark's problems: :func:`scaled_problem` ``0 .. per_kind - 1`` of every
    (side, kind), in that order. With ``out``: ``out/maps/<id>.png`` and ``out/problems.jsonl``
    (``ppnet bench --problems out/problems.jsonl`` repeats a run). Returns the problems."""
    from ppnet.maps import save_map_png
    from ppnet.problem import write_problems

    bad = [k for k in kinds if k not in SCALING_KINDS]
    if bad:
        raise ValueError(f"unknown scaling map kind(s) {bad}; valid: {', '.join(SCALING_KINDS)}")
    if per_kind < 1:
        raise ValueError(f"per_kind must be >= 1, got {per_kind}")
    jobs = [(side, kind, i) for side in sides for kind in kinds for i in range(per_kind)]
    if progress:
        from tqdm import tqdm

        jobs = tqdm(jobs, desc="maps", unit="problem")
    problems = []
    for side, kind, i in jobs:
        p = scaled_problem(kind, int(side), i, clearance, seed)
        if out is not None:
            save_map_png(Path(out) / p.map_path, p.grid)
        problems.append(p)
    if out is not None:
        write_problems(Path(out) / "problems.jsonl", problems)
    return problems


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


def _astar_label(problem, cfg=None) -> np.ndarray | None:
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


def map_suite(out: str | os.PathLike, per_kind: int = 20, clearance: float = 1.0, seed: int = 0,
              n: int = 256, world_size: float = 50.0, kinds=KINDS) -> list[dict]:
    """Write ``out/maps/<kind>_<i>.png`` and ``out/problems.jsonl`` (reachable problems).

    ``kinds``: any of ``SUITE_KINDS``; the large ones are 1024 px over 200 units whatever ``n``.
    Reachability: grid A* at 224 cells for the original five kinds (as before: their problems
    stay the same bytes), at the map's own resolution for the others (narrow doorways vanish
    on a coarser grid), its path passing the exact checker."""
    from ppnet.geometry.gridpath import AStarConfig
    from ppnet.maps import save_map_png
    from ppnet.problem import Problem, write_problems
    from ppnet.geometry.validity import GridChecker

    out = Path(out)
    recs = []
    for kind in kinds:
        if kind not in SUITE_KINDS:
            raise ValueError(f"unknown map-suite kind {kind!r}; valid: {', '.join(SUITE_KINDS)}")
        for i in range(per_kind):
            rng = np.random.default_rng([seed, SUITE_KINDS.index(kind), i])
            for _ in range(50):
                grid, hint, side, S = suite_map(kind, rng, n, clearance, world_size)
                chk = GridChecker(grid, S, clearance)
                pts = rng.uniform(0, S, (400, 2))
                pts = pts[chk.points_valid(pts)]
                if len(pts) < 2:
                    continue
                s = pts[0]
                if hint is not None:  # e.g. start inside the bug trap
                    inner = np.hypot(*(pts / S - np.array(hint)).T)
                    s = pts[int(np.argmin(inner))]
                far = np.hypot(*(pts - s).T) >= 0.4 * S
                if not far.any():
                    continue
                g = pts[np.nonzero(far)[0][0]]
                pid = f"{kind}_{i:03d}"
                p = Problem(pid, S, tuple(map(float, s)), tuple(map(float, g)), clearance,
                            grid=grid, map_path=f"maps/{pid}.png", extra={"map_kind": kind})
                cfg = None if kind in KINDS else AStarConfig(resolution=side)
                if _astar_label(p, cfg) is not None:
                    save_map_png(out / p.map_path, grid)
                    recs.append(p.to_dict())
                    break
    write_problems(out / "problems.jsonl", recs)
    return recs


# ---------------------------------------------------------------- clearance-view training data ("cspace")

CSPACE_CELLS = 4  # map cells per view pixel of a "cspace" training map (a 128 px view of a 512 px map)
CSPACE_SPACE_PX = 1.5  # the path space label: the tube of at least this many view pixels about the label
CSPACE_KINDS = ("rooms", "doorway_rooms", "maze", "forest", "maps")
CSPACE_WEIGHTS = (0.25, 0.15, 0.25, 0.15, 0.2)


def cspace_map(rng, n: int, clearance: float, world_size: float) -> tuple[str, np.ndarray]:
    """A random large map for the "cspace" family: rooms with doorways 2c + 0.1..0.6 wide (3..8
    per side), doorway rooms with thin walls (2..8 per side), mazes of up to 16 cells, forests,
    or a ``training_map`` (bug traps, rectangles, walls, rooms with wide doors). (kind, grid)."""
    kind = CSPACE_KINDS[int(rng.choice(len(CSPACE_KINDS), p=CSPACE_WEIGHTS))]
    S, c = world_size, clearance
    if kind == "rooms":
        return kind, narrow(rng, n, c, S, k=(3, 9))
    if kind == "doorway_rooms":
        wall_px = max(1, int(round(float(rng.uniform(0.8, 2.0)) * n / S)))
        return kind, doorway_rooms(rng, n, c, S, int(rng.integers(2, 9)), wall_px=wall_px)
    if kind == "maze":
        wall = float(rng.uniform(0.005, 0.015))
        most = int(np.clip(S / (2 * c + 2 + wall * S), 4, 16))
        return kind, maze(rng, n, cells=int(rng.integers(4, most + 1)), wall=wall)[0]
    if kind == "forest":
        return kind, forest(rng, n, S, density=float(rng.uniform(0.006, 0.02)))
    return training_map(rng, n, c, S)[:2]


def cspace_arrays(grid: np.ndarray, path: np.ndarray, start, goal, world_size: float, clearance: float,
                  n: int, marker: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(problem image, path space, waypoints) at n x n of a "cspace" sample: the map's
    clearance view (``ppnet.geometry.fields.clearance_view``) with the label's pixel line
    kept open, the tube of max(c, CSPACE_SPACE_PX view pixels) about the label, its pixel line."""
    from ppnet.geometry.fields import clearance_view
    from ppnet.render import problem_image, tube_mask, waypoint_mask

    S = world_size
    wp = waypoint_mask(path, S, n)
    view = clearance_view(grid, S, clearance, n) & ~wp
    space = tube_mask(path, max(clearance, CSPACE_SPACE_PX * S / n), S, n)
    return problem_image(view, start, goal, S, marker), space, wp


def cspace_sample(seed: int, index: int, cfg) -> Sample:
    """Sample ``index`` of a "cspace" dataset (``cfg``: an ``EdageConfig`` with
    ``obstacles="cspace"``): a ``cspace_map`` of CSPACE_CELLS x ``cfg.image_size`` cells over
    ``cfg.world_size``, a start and goal at least 35 % of the side apart, labelled by grid A*
    on the map's own cells + its shortcut (the label passes the exact check on the map). The
    problem is the map itself; the image is its clearance view at the image size
    (:func:`cspace_arrays`), what ``ppnet.planners.ppnet.planner.PPNetPlanner`` shows a model trained on
    this family. Pure function of (seed, index, cfg)."""
    from ppnet.geometry.gridpath import AStarConfig
    from ppnet.geometry.validity import GridChecker
    from ppnet.problem import Problem

    rng = np.random.default_rng([int(seed), int(index), 11])
    S, c, N = cfg.world_size, cfg.clearance, cfg.image_size
    m = CSPACE_CELLS * N
    for attempt in range(cfg.max_restarts):
        kind, grid = cspace_map(rng, m, c, S)
        grid = np.ascontiguousarray(grid)
        pts = rng.uniform(0, S, (400, 2))
        pts = pts[GridChecker(grid, S, c).points_valid(pts)]
        if len(pts) < 2:
            continue
        s = pts[0]
        far = np.nonzero(np.hypot(*(pts - s).T) >= 0.35 * S)[0]
        if len(far) == 0:
            continue
        g = pts[far[int(rng.integers(len(far)))]]
        problem = Problem(int(index), S, tuple(map(float, s)), tuple(map(float, g)), c, grid=grid)
        label = _astar_label(problem, AStarConfig(resolution=0))
        if label is not None:
            break
    else:  # pragma: no cover - would mean impossible settings
        raise RuntimeError(f"cspace: no solvable problem after {cfg.max_restarts} draws ({cfg})")
    image, space, wp = cspace_arrays(grid, label, s, g, S, c, N, cfg.marker)
    cost = float(np.sum(np.hypot(*np.diff(label, axis=0).T)))
    problem.extra = {"path": label.tolist(), "cost": cost, "map_kind": kind}
    return Sample(int(index), problem, image, space, wp, label, {"restarts": attempt, "kind": kind})


# ---------------------------------------------------------------- training maps ("maps" obstacles)

TRAIN_KINDS = ("maze", "bugtrap", "rooms", "rectangles", "walls")
TRAIN_WEIGHTS = (0.25, 0.25, 0.2, 0.15, 0.15)  # mazes and traps need the most examples


def training_map(rng, n: int, clearance: float, world_size: float) -> tuple[str, np.ndarray, tuple | None]:
    """A random occupancy map of one of ``TRAIN_KINDS`` for training data: wider parameter
    ranges than the test suite (maze cells 3..8 limited by the clearance, wall thickness
    1-4 % of the side), then a random rotation / mirror. Returns (kind, grid, start hint)."""
    kind = TRAIN_KINDS[int(rng.choice(len(TRAIN_KINDS), p=TRAIN_WEIGHTS))]
    if kind == "maze":
        wall = float(rng.uniform(0.01, 0.04))
        most = int(np.clip(world_size / (2 * clearance + 2 + wall * world_size), 3, 8))
        grid, hint = maze(rng, n, cells=int(rng.integers(3, most + 1)), wall=wall)
    else:
        grid, hint = MAKERS[kind](rng, n)
    k, flip = int(rng.integers(4)), bool(rng.random() < 0.5)
    grid = np.rot90(grid, k)
    if flip:
        grid = grid[:, ::-1]
    if hint is not None:  # follow the hint (x, y fractions; row = y) through the same transform
        x, y = hint
        for _ in range(k):  # np.rot90 maps (row, col) -> (n-1-col, row): (x, y) -> (y, 1-x)
            x, y = y, 1.0 - x
        if flip:
            x = 1.0 - x
        hint = (x, y)
    return kind, np.ascontiguousarray(grid), hint


def map_sample(seed: int, index: int, cfg) -> Sample:
    """Sample ``index`` of a "maps" dataset (``cfg``: an ``EdageConfig`` with
    ``obstacles="maps"``; its world size, clearance, image size, marker and ``max_restarts``
    are used): a random training map (maze, bug trap, rooms, rectangles, walls), a start and
    goal at least 35 % of the side apart (with a bug trap, 80 % of the time the start or the
    goal is the point nearest the trap's centre), labelled with grid A* at twice the image
    resolution + its shortcut (the A* planner's result passes its exact grid re-check).
    Pure function of (seed, index, cfg)."""
    from ppnet.geometry.gridpath import AStarConfig
    from ppnet.problem import Problem
    from ppnet.geometry.validity import GridChecker

    rng = np.random.default_rng([int(seed), int(index), 7])
    S, c, N = cfg.world_size, cfg.clearance, cfg.image_size
    astar = AStarConfig(resolution=2 * N)
    for attempt in range(cfg.max_restarts):
        kind, grid, hint = training_map(rng, N, c, S)
        pts = rng.uniform(0, S, (300, 2))
        pts = pts[GridChecker(grid, S, c).points_valid(pts)]
        if len(pts) < 2:
            continue
        s = pts[0]
        if hint is not None and rng.random() < 0.8:
            s = pts[int(np.argmin(np.hypot(*(pts / S - np.asarray(hint)).T)))]
        far = np.nonzero(np.hypot(*(pts - s).T) >= 0.35 * S)[0]
        if len(far) == 0:
            continue
        g = pts[far[int(rng.integers(len(far)))]]
        if rng.random() < 0.5:
            s, g = g, s
        label = _astar_label(Problem(int(index), S, tuple(map(float, s)), tuple(map(float, g)), c, grid=grid), astar)
        if label is not None:
            break
    else:  # pragma: no cover - would mean impossible settings
        raise RuntimeError(f"maps: no solvable problem after {cfg.max_restarts} draws ({cfg})")
    return labelled_sample(index, label, grid, c, S, cfg.marker,
                           extra={"map_kind": kind}, stats={"restarts": attempt, "kind": kind})
