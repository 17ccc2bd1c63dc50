"""Map-kind training data: ``ppnet generate --obstacles maps`` (:func:`map_sample`: a map of the
kinds of :mod:`ppnet.data.mapmakers` with wider parameter ranges plus a random rotation / mirror,
a start and goal, and the grid-A* path (+ shortcut) as the label; not EDaGe-PP: the obstacles
come first and a planner makes the label, the manifest names it ``map-kind-astar/1``) and
``--obstacles cspace`` (:func:`cspace_sample`: large maps seen in their clearance view, the
large-map model's data, ``map-kind-cspace/1``).

All are pure functions of their seed and index.
"""

from __future__ import annotations

import numpy as np

from ppnet.data.mapmakers import MAKERS, EndsRule, astar_label, doorway_rooms, draw_ends, forest, maze, narrow
from ppnet.data.sample import Sample, labelled_sample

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
    from ppnet.problem import Problem

    rng = np.random.default_rng([int(seed), int(index), 11])
    S, c, N = cfg.world_size, cfg.clearance, cfg.image_size
    m = CSPACE_CELLS * N
    for attempt in range(cfg.max_restarts):
        kind, grid = cspace_map(rng, m, c, S)
        grid = np.ascontiguousarray(grid)
        ends = draw_ends(rng, grid, S, c, EndsRule(far=0.35, random_goal=True))
        if ends is None:
            continue
        s, g = ends
        problem = Problem(int(index), S, tuple(map(float, s)), tuple(map(float, g)), c, grid=grid)
        label = astar_label(problem, AStarConfig(resolution=0))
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

    rng = np.random.default_rng([int(seed), int(index), 7])
    S, c, N = cfg.world_size, cfg.clearance, cfg.image_size
    astar = AStarConfig(resolution=2 * N)
    for attempt in range(cfg.max_restarts):
        kind, grid, hint = training_map(rng, N, c, S)
        ends = draw_ends(rng, grid, S, c, EndsRule(points=300, far=0.35, hint_p=0.8, random_goal=True), hint)
        if ends is None:
            continue
        s, g = ends
        if rng.random() < 0.5:
            s, g = g, s
        label = astar_label(Problem(int(index), S, tuple(map(float, s)), tuple(map(float, g)), c, grid=grid), astar)
        if label is not None:
            break
    else:  # pragma: no cover - would mean impossible settings
        raise RuntimeError(f"maps: no solvable problem after {cfg.max_restarts} draws ({cfg})")
    return labelled_sample(index, label, grid, cfg, extra={"map_kind": kind},
                           stats={"restarts": attempt, "kind": kind})

