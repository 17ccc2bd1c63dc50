"""Grid A* by an outside library: ``pyastar2d`` (C++ A* on a weight grid, on PyPI), the search
behind the planner ``astar_cpp``. The one module that imports it.

The same free cells as ppnet's own search (:func:`ppnet.geometry.search.seeded_search`): blocked
cells weigh infinity, free cells 1, 8-connected (``allow_diagonal``). Start and goal join the
grid through the nearest free centre they see (pyastar2d takes one cell each; ppnet's search
takes every centre within the seed radius). pyastar2d charges a diagonal move as much as a
straight one (its heuristic is the L-infinity distance), so its cell paths are shortest in
moves, not in length; the shortcut and the exact re-check that follow are ppnet's, as for
``astar``.
"""

from __future__ import annotations

import numpy as np

from ppnet.geometry.search import _seeds


def _pyastar2d():
    try:
        import pyastar2d
    except ImportError:
        raise ValueError("the planner 'astar_cpp' needs pyastar2d: pip install 'ppnet[cpp]' (or pyastar2d)") from None
    return pyastar2d


def cpp_seeded_search(free: np.ndarray, start, goal, world_size: float, checker=None, seed_radius: float = 2.5,
                      stats: dict | None = None) -> np.ndarray | None:
    """(k, 2) xy path start, centres..., goal over the ``free`` cells of the world square, or None."""
    astar = _pyastar2d()
    px = world_size / free.shape[0]
    n1 = free.shape[1]
    start = np.asarray(start, dtype=np.float64)
    goal = np.asarray(goal, dtype=np.float64)
    ends = []
    for point in (start, goal):
        idx, dist = _seeds(point, free, px, seed_radius, checker)
        if len(idx) == 0:
            return None
        k = int(idx[np.argmin(dist)])
        ends.append((k // n1, k % n1))
    weights = np.where(free, np.float32(1.0), np.float32(np.inf)).astype(np.float32)
    cells = astar.astar_path(weights, ends[0], ends[1], allow_diagonal=True)
    if stats is not None:
        stats["expanded"] = 0  # pyastar2d does not report it
    if cells is None:
        return None
    ctr = np.stack([(cells[:, 1] + 0.5) * px, (cells[:, 0] + 0.5) * px], axis=1)
    return np.vstack([start[None], ctr, goal[None]])
