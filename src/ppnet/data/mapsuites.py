"""Held-out map suites: the **map suite** (:func:`map_suite`, ``ppnet map-suite``): a
``problems.jsonl`` of map problems whose start and goal are reachable with the clearance (checked
with grid A*), for measuring how a planner generalises beyond the worlds it was trained on; and
the **scaling benchmark**'s maps (:func:`scaled_map`, :func:`scaling_suite`,
``benchmarks/bench_scaling.py``): rooms, mazes and forests at any side (128 .. 2048 px) at the
256 px suite's scale (50/256 world units per pixel), with the same structure per pixel at every side.

All are pure functions of their seed (and index).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ppnet.data.mapmakers import (KINDS, MAKERS, SCALING_DOOR, EndsRule, astar_label, doorway_rooms,  # noqa: F401
                                  draw_ends, forest, maze, narrow)

# the map suite's further families: doorways only slightly wider than 2c, forests of
# discs, and large maps (1024 px, 200 world units: the 256 px suite's scale, 16 times the area)
SUITE_EXTRA = ("narrow", "forest", "large_rooms", "large_maze", "large_forest")
SUITE_KINDS = KINDS + SUITE_EXTRA
LARGE_SIZE, LARGE_WORLD = 1024, 200.0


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
SCALING_WALL = 1.0  # wall thickness of rooms and mazes, world units (the suite's 2 % of a 50-unit world)
SCALING_MAZE_CELLS = 6  # maze cells per 256 px (the suite's maze), limited by the clearance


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
    from ppnet.problem import Problem

    if kind not in SCALING_KINDS:
        raise ValueError(f"unknown scaling map kind {kind!r}; valid: {', '.join(SCALING_KINDS)}")
    rng = np.random.default_rng([int(seed), int(side), SCALING_KINDS.index(kind), int(index)])
    pid = f"{kind}_{side}_{index:03d}"
    for _ in range(draws):
        grid, S = scaled_map(kind, rng, side, clearance)
        ends = draw_ends(rng, grid, S, clearance, EndsRule(far=far))
        if ends is None:
            continue
        s, g = ends
        p = Problem(pid, S, tuple(map(float, s)), tuple(map(float, g)), float(clearance), grid=grid,
                    map_path=f"maps/{pid}.png", extra={"map_kind": kind, "side": int(side)})
        # no shortcut: the cell path is the proof, and shortcutting a long maze path on a
        # 2048 grid takes seconds (the planner's shortcut scans back from the path's end)
        if astar_label(p, AStarConfig(resolution=int(side), shortcut=False)) is not None:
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

    out = Path(out)
    recs = []
    for kind in kinds:
        if kind not in SUITE_KINDS:
            raise ValueError(f"unknown map-suite kind {kind!r}; valid: {', '.join(SUITE_KINDS)}")
        for i in range(per_kind):
            rng = np.random.default_rng([seed, SUITE_KINDS.index(kind), i])
            for _ in range(50):
                grid, hint, side, S = suite_map(kind, rng, n, clearance, world_size)
                ends = draw_ends(rng, grid, S, clearance, EndsRule(), hint)  # hint: e.g. start inside the bug trap
                if ends is None:
                    continue
                s, g = ends
                pid = f"{kind}_{i:03d}"
                p = Problem(pid, S, tuple(map(float, s)), tuple(map(float, g)), clearance,
                            grid=grid, map_path=f"maps/{pid}.png", extra={"map_kind": kind})
                cfg = None if kind in KINDS else AStarConfig(resolution=side)
                if astar_label(p, cfg) is not None:
                    save_map_png(out / p.map_path, grid)
                    recs.append(p.to_dict())
                    break
    write_problems(out / "problems.jsonl", recs)
    return recs

