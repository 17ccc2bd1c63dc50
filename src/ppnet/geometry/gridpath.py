"""Grid A* between two points of a world: free cell centres at a resolution, one seeded search,
an unpadded retry, line-of-sight shortcut. The planner ``astar`` (:mod:`ppnet.planners.astar`)
and the map-kind data labels both run :func:`grid_astar`.

The world is cut into ``resolution`` x ``resolution`` cells; by default (0) a map's own
grid (a user's map is searched on its own cells: a doorway a few pixels wide stays open) and
224 cells on circle worlds. A cell is free when its centre's exact distance to the obstacles is at least
``clearance + margin`` with ``margin = sqrt(c^2 + L^2/4) - c`` for the longest move L
(``px sqrt 2`` for the 8-connected grid, ``px sqrt 5`` for 16): then every move between free
centres keeps the clearance (proof in :func:`ppnet.geometry.fields.move_margin`; 0.012 world units for c = 1 at
224 cells on a 50 world). Distances come from the obstacle model itself: closed form for circles, the
Euclidean feature transform of :class:`ppnet.geometry.validity.GridChecker` for maps (a distance
transform). Start and goal join the grid through the nearby free centres they see.

The search is :func:`ppnet.geometry.search.seeded_search` (the one compiled grid search) with
an octile (8) or Euclidean (16) heuristic (numba, ``cache=True``: the first call in a fresh
environment compiles for a few seconds, later processes load the cache). The cell path is then
shortcut greedily (from each vertex, jump to the farthest vertex in line of sight: the exact
checker on circle worlds; on maps a compiled conservative test on the clearance field, see
:func:`ppnet.geometry.paths.shortcut_field`) and left to the caller to re-check (the planner does so through
:func:`ppnet.planners.base.finish`).

When the padded search finds nothing, :func:`ppnet.geometry.reach.no_path_exists` tries to prove
that no path exists at all (``stats["no_path"]``); only when it cannot does the unpadded retry run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from ppnet.geometry.fields import free_mask, move_margin
from ppnet.geometry.paths import shortcut_exact, shortcut_field
from ppnet.geometry.reach import no_path_exists
from ppnet.geometry.search import seeded_search
from ppnet.geometry.validity import make_checker


CIRCLE_RESOLUTION = 224  # grid side on circle worlds (the paper's image size)


@dataclass
class AStarConfig:
    resolution: int = 0  # cells per side; 0: a map's own side, 224 on circle worlds
    connectivity: int = 8  # 8 (king moves) or 16 (adds knight moves)
    shortcut: bool = True  # greedy line-of-sight shortcut of the cell path
    seed_radius: float = 2.5  # cells: how far start/goal look for grid centres to join
    retry_unpadded: bool = True  # no path? search again with margin 0 and twice the seed radius
    #                              (moves then unproven; the exact re-check decides)
    prove_no_path: bool = True  # no path? first try to prove none exists (geometry.reach; no retry then)
    engine: str = "numba"  # the cell search: numba (ppnet's, geometry.search) or pyastar2d (C++, geometry.cpp_search)

    def __post_init__(self):
        if self.engine not in ("numba", "pyastar2d"):
            raise ValueError(f"engine must be numba or pyastar2d, got {self.engine!r}")
        if self.engine == "pyastar2d" and self.connectivity != 8:
            raise ValueError(f"the pyastar2d engine is 8-connected, got {self.connectivity=}")
        if self.connectivity not in (8, 16):
            raise ValueError(f"connectivity must be 8 or 16, got {self.connectivity!r}")
        if not isinstance(self.resolution, int) or not (self.resolution == 0 or self.resolution >= 4):
            raise ValueError(f"resolution must be 0 (native) or an int >= 4, got {self.resolution!r}")

    def side(self, problem) -> int:
        """The grid side for ``problem``."""
        if self.resolution:
            return self.resolution
        return CIRCLE_RESOLUTION if problem.grid is None else int(problem.grid.shape[0])


def _search(cfg: AStarConfig, free, problem, checker, seed_radius: float, stats: dict):
    if cfg.engine == "pyastar2d":
        from ppnet.geometry.cpp_search import cpp_seeded_search

        return cpp_seeded_search(free, problem.start, problem.goal, problem.world_size, checker, seed_radius, stats)
    return seeded_search(free, problem.start, problem.goal, problem.world_size, cfg.connectivity,
                         checker, seed_radius, stats)


def grid_astar(problem, cfg: AStarConfig | None = None, checker=None) -> tuple:
    """(path or None, stats) for a problem (start, goal, clearance, circles or grid, world_size).
    ``checker``: the problem's exact checker if built already (maps: its feature transform is
    reused for the cell field). stats: grid, unpadded, expanded, no_path (proven: no path exists),
    mask_ms, search_ms, shortcut_ms (and reach_ms, reach_cells when the proof ran)."""
    cfg = cfg or AStarConfig()
    t0 = time.perf_counter()
    n = cfg.side(problem)
    px = problem.world_size / n
    checker = checker if checker is not None else make_checker(problem)
    margin = move_margin(px, cfg.connectivity, problem.clearance)
    D = None
    if problem.circles is not None:
        free = free_mask(problem, n, margin)
    else:
        D = checker.centre_clearance(n)  # the re-check's own feature transform, at the grid's n
        free = D >= problem.clearance + margin
    t1 = time.perf_counter()
    stats: dict = {}
    path = _search(cfg, free, problem, checker, cfg.seed_radius, stats)
    no_path = path is None and cfg.prove_no_path and no_path_exists(problem, checker, stats)
    if path is None and cfg.retry_unpadded and not no_path:
        free = free_mask(problem, n, 0.0) if D is None else D >= problem.clearance
        path = _search(cfg, free, problem, checker, 2 * cfg.seed_radius, stats)
        stats["unpadded"] = True
    t2 = time.perf_counter()
    out = {"grid": n, "unpadded": stats.get("unpadded", False), "expanded": stats.get("expanded", 0),
           "no_path": bool(no_path), "mask_ms": (t1 - t0) * 1e3, "search_ms": (t2 - t1) * 1e3}
    if "reach_ms" in stats:
        out.update(reach_ms=stats["reach_ms"], reach_cells=stats["reach_cells"])
    if path is not None and cfg.shortcut:
        path = (shortcut_exact(path, checker) if D is None
                else shortcut_field(path, D, problem.world_size, problem.clearance))
        out["shortcut_ms"] = (time.perf_counter() - t2) * 1e3
    return path, out
