"""The planner ``astar``: grid A* (:func:`ppnet.geometry.gridpath.grid_astar`, where the
method is described) behind the planner contract, every success re-checked exactly."""

from __future__ import annotations

import time

from ppnet.geometry.gridpath import AStarConfig, grid_astar
from ppnet.geometry.validity import make_checker
from ppnet.planners.base import PlanResult, finish
from ppnet.problem import Problem


class AStarPlanner:
    """8-connected grid A* at the model resolution + line-of-sight shortcut (name ``astar``)."""

    name = "astar"

    def __init__(self, config: AStarConfig | None = None, **kwargs):
        self.config = config or AStarConfig(**kwargs)

    def plan(self, problem: Problem) -> PlanResult:
        t0 = time.perf_counter()
        checker = make_checker(problem)
        path, extras = grid_astar(problem, self.config, checker)
        return finish(problem, path, t0, extras, reason_if_none="no grid path", checker=checker)
