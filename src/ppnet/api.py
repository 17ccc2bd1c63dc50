"""The Python API: plan on a map, a NumPy occupancy grid or a :class:`~ppnet.problem.Problem`.

    import numpy as np
    import ppnet

    grid = np.zeros((200, 200), bool)          # True = blocked, row 0 at the top (an image)
    grid[40:160, 95:105] = True
    res = ppnet.plan(grid, start=(2, 10), goal=(18, 10), clearance=0.3, resolution=0.1)
    res.success, res.cost, res.path           # path in metres, in the grid's map frame
    res = ppnet.plan(grid, (2, 10), (18, 10), 0.3, resolution=0.1, origin=(-5.0, -5.0, 0.0))  # a ROS origin

    res = ppnet.plan("room.png", (5, 5), (45, 45), clearance=1.0)      # world units, [0, 50]^2
    res = ppnet.plan("room.png", (1, 1), (9, 9), 0.3, resolution=0.05)  # the image as a grid, metres
    res = ppnet.plan("map.yaml", (1.0, 2.0), (8.5, 3.0), clearance=0.3)  # ROS map frame, metres
    planner = ppnet.load_planner("astar")      # reuse one planner for many problems
    res = ppnet.plan(problem, planner=planner)

Every success is re-checked by the exact checker (the planner contract). Where the problem
lies in a map frame (a ROS YAML, a grid, an image given a ``resolution``), ``path`` is in that
frame and ``extras["path_world"]`` holds the world-unit path the planner returned.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from ppnet.planners import DEFAULT_PLANNER, make_planner_local
from ppnet.planners.base import PlanResult
from ppnet.problem import Problem, framed_problem, map_problem

MapLike = Problem | str | os.PathLike | np.ndarray


def load_planner(name: str = DEFAULT_PLANNER, **options):
    """A planner by name (``ppnet plan --list-planners``) with its options, e.g.
    ``load_planner("ppnet", decoder="greedy")``; a bad name or option raises ValueError listing
    the valid ones. OMPL 1.7 planners (ABIT*, AIT*, EIT*) run only through ``ppnet bench``."""
    return make_planner_local(name, **options)


def grid_problem(grid: np.ndarray, start, goal, clearance: float, resolution: float = 1.0,
                 origin=(0.0, 0.0), yaw: float = 0.0, id: str = "grid") -> Problem:
    """A problem on an occupancy grid: ``grid[r, c]`` True (or nonzero) = blocked, row 0 at the
    top as in an image; cells of ``resolution`` metres, the grid's lower-left corner at map-frame
    ``origin`` turned by ``yaw`` (a ROS map's origin pose). Start, goal, clearance in metres in
    that frame."""
    from ppnet.maps import MapFrame, pad_square

    g = np.asarray(grid)
    if g.ndim != 2 or g.size == 0:
        raise ValueError(f"grid must be a non-empty 2-D array, got shape {g.shape}")
    if not (np.isfinite(resolution) and resolution > 0):
        raise ValueError(f"resolution must be a positive number, got {resolution!r}")
    h, w = g.shape
    frame = MapFrame(float(resolution), (float(origin[0]), float(origin[1])), float(yaw), int(w), int(h))
    return framed_problem(id, pad_square(g.astype(bool)), frame, start, goal, clearance)


def plan(map: MapLike, start=None, goal=None, clearance: float | None = None, planner=DEFAULT_PLANNER,
         resolution: float | None = None, origin=(0.0, 0.0, 0.0), **options) -> PlanResult:
    """Plan one problem. ``map``: a Problem (then no start / goal / clearance); a map file (PNG or
    other image, MovingAI ``.map``: the world [0, 50]^2 in world units; ROS ``.yaml``: metres in
    its own frame); or a NumPy grid (see :func:`grid_problem`). A grid or an image file given a
    ``resolution`` (metres per cell) and an ``origin`` ``(x, y, yaw)`` of its lower-left corner, as
    a ROS map's YAML states them, is planned in metres in that map frame. ``planner``: a name
    (with ``options``) or a planner from :func:`load_planner`."""
    problem = as_problem(map, start, goal, clearance, resolution, origin)
    if isinstance(planner, str):
        planner = load_planner(planner, **options)
    elif options:
        raise ValueError(f"options {sorted(options)} go with a planner name, not a planner object")
    result = planner.plan(problem)
    frame = problem.frame
    if frame is not None:
        result.extras["path_world"] = result.path
        result.extras["frame"] = "map"
        result.path = frame.to_map(result.path).tolist() if result.path else []
    return result


def as_problem(map: MapLike, start=None, goal=None, clearance: float | None = None, resolution: float | None = None,
               origin=(0.0, 0.0, 0.0)) -> Problem:
    """The :class:`Problem` that :func:`plan` solves (the same arguments)."""
    if isinstance(map, Problem):
        if start is not None or goal is not None or clearance is not None:
            raise ValueError("a Problem carries its own start, goal and clearance; pass none of them")
        return map
    if start is None or goal is None or clearance is None:
        raise ValueError("start, goal and clearance are required with a map or a grid")
    if len(origin) not in (2, 3):
        raise ValueError(f"origin must be (x, y) or (x, y, yaw), got {origin!r}")
    x0, y0, yaw = (*origin, 0.0)[:3]
    from ppnet.maps import ROS_SUFFIXES, read_grid

    if isinstance(map, (str, os.PathLike)) and (resolution is None or Path(map).suffix.lower() in ROS_SUFFIXES):
        if resolution is not None:
            raise ValueError("a ROS YAML states its own resolution and origin")
        return map_problem(Path(map), start, goal, clearance)
    if isinstance(map, (str, os.PathLike)):
        map = read_grid(map)
    if isinstance(map, np.ndarray):
        return grid_problem(map, start, goal, clearance, 1.0 if resolution is None else resolution, (x0, y0), yaw)
    raise ValueError(f"map must be a Problem, a map file or a NumPy grid, got {type(map).__name__}")
