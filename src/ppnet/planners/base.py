"""The one planner contract: ``planner.plan(problem) -> PlanResult``.

Every planner, classical or learned, returns a :class:`PlanResult`. A success is only
reported after :func:`finish` has re-checked the path with the exact validity checker of
the problem (``ppnet.geometry.validity``); an invalid path becomes a failure with its reason.

A failure whose reason is :data:`NO_PATH` ("no path exists", with ``extras["no_path"]`` True) is
a proof that the problem has no valid path (:mod:`ppnet.geometry.reach`), never a time-out or a
planner giving up; such a result never carries a path.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from ppnet.problem import Problem
from ppnet.geometry.validity import check_path

NO_PATH = "no path exists"  # the reason of a failure proven by ppnet.geometry.reach


@dataclass
class PlanResult:
    id: Any  # problem id
    success: bool  # True only for a re-checked valid path
    path: list  # [[x, y], ...] world units; [] on failure without a path
    cost: float  # path length (inf on failure)
    time_ms: float  # wall time of the planner, validity re-check included
    reason: str = ""  # why it failed ("" on success)
    extras: dict = field(default_factory=dict)  # planner-specific figures

    def to_dict(self) -> dict:
        d = {"id": self.id, "success": bool(self.success), "path": self.path,
             "cost": float(self.cost) if np.isfinite(self.cost) else None,
             "time_ms": float(self.time_ms), "reason": self.reason}
        d.update(self.extras)
        return d


class Planner(Protocol):
    name: str

    def plan(self, problem: Problem) -> PlanResult: ...


def finish(problem: Problem, path, t0: float, extras: dict | None = None,
           reason_if_none: str = "no path found", checker=None) -> PlanResult:
    """Re-check ``path`` exactly and build the result; ``t0`` is ``time.perf_counter()`` at start.
    ``checker``: the problem's ``make_checker(problem)``, when the planner built it already."""
    extras = dict(extras or {})
    if path is None or len(path) == 0:
        dt = (time.perf_counter() - t0) * 1e3
        return PlanResult(problem.id, False, [], float("inf"), dt, reason_if_none, extras)
    P = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    chk = check_path(problem, P, checker)
    dt = (time.perf_counter() - t0) * 1e3
    pl = P.tolist()
    if not chk.valid:
        extras["invalid_cost"] = chk.cost
        return PlanResult(problem.id, False, pl, float("inf"), dt, f"path invalid: {chk.reason}", extras)
    return PlanResult(problem.id, True, pl, chk.cost, dt, "", extras)
