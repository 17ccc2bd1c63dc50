"""Planning in this process: the untimed warm-up and one chunk of problems through the
planner contract (``plan``, or ``plan_batch`` where a planner has it). The isolated workers
(:mod:`ppnet.bench.workers`), the driver (:mod:`ppnet.bench.run`) and the executor's chunks
(:mod:`ppnet.bench.remote`) plan through these; the serving and ROS 2 processes warm up with
:func:`warmup_problem`.
"""

from __future__ import annotations

import numpy as np

from ppnet.bench.rows import failure
from ppnet.problem import Problem


def warmup_problem(like: Problem | None = None) -> Problem:
    """The untimed problem a planner solves before the timed ones: ``like`` under another id
    (the run's first problem: the same world, map size and clearance, so the model it needs and
    its kernels are loaded), or a small circle world."""
    if like is not None:
        return Problem("warmup", like.world_size, like.start, like.goal, like.clearance, like.circles,
                       like.map_path, like.grid, {})
    return Problem("warmup", 50.0, (7.5, 7.5), (42.5, 42.5), 1.0, np.array([[25.0, 25.0, 5.0]]))



def warm_up(planner, like: Problem | None = None) -> None:
    """One untimed plan of :func:`warmup_problem` (``like``): set-up (numba compilation, models,
    first OMPL set-up) stays out of the timings; a planner that cannot do the warm-up problem
    still gets the real ones."""
    try:
        planner.plan(warmup_problem(like))
    except Exception:
        pass


def plan_chunk(planner, chunk: list[Problem], batch: int, workers: int = 1) -> list[dict]:
    """Results (``PlanResult.to_dict()`` form) of one problem, or of ``batch`` problems through
    ``plan_batch``; a planner error is a failure of those problems. Either way every success
    went through the planner's ``finish`` (the exact re-check)."""
    try:
        if batch == 1:
            return [planner.plan(chunk[0]).to_dict()]
        res = planner.plan_batch(chunk, batch, workers) if workers > 1 else planner.plan_batch(chunk, batch)
        out = [r.to_dict() for r in res]
        if len(out) != len(chunk):
            raise ValueError(f"plan_batch returned {len(out)} results for {len(chunk)} problems")
        return out
    except Exception as e:  # a planner bug is a failure of those problems
        return [failure(p, f"planner error: {type(e).__name__}: {e}") for p in chunk]
