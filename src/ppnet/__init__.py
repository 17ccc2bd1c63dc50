"""ppnet: PPNet end-to-end 2D path planning with clearance.

The public API (:mod:`ppnet.api`): ``plan(map_or_problem, start, goal, clearance, planner=...)``,
``load_planner(name, **options)``, ``grid_problem(...)``, with ``Problem``, ``PlanResult`` and the
problem-file readers. The names are imported when first used, so that ``import ppnet`` (and
``ppnet --help``) costs nothing.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_LAZY = {  # public name: the module that defines it
    "plan": "ppnet.api",
    "load_planner": "ppnet.api",
    "grid_problem": "ppnet.api",
    "PlanResult": "ppnet.planners.base",
    "NO_PATH": "ppnet.planners.base",
    "Problem": "ppnet.problem",
    "ProblemError": "ppnet.problem",
    "read_problems": "ppnet.problem",
    "write_problems": "ppnet.problem",
}
__all__ = ["__version__", *_LAZY]


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'ppnet' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
