"""The planner ``astar``: grid A* (:func:`ppnet.geometry.gridpath.grid_astar`, where the
method is described) behind the planner contract, every success re-checked exactly. A failure
is "no path exists" (``extras["no_path"]``) only when :mod:`ppnet.geometry.reach` proved it;
otherwise it is the planner's failure ("no grid path")."""

from __future__ import annotations

import time

from ppnet.geometry.gridpath import AStarConfig, grid_astar
from ppnet.geometry.validity import make_checker
from ppnet.planners.base import NO_PATH, PlanResult, finish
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
        reason = NO_PATH if extras["no_path"] else "no grid path"
        return finish(problem, path, t0, extras, reason_if_none=reason, checker=checker)
