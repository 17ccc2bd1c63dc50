"""``--workers W`` for planners that run in this process (grid A*, the C++ A*, the optimum, PPNet
on onnxruntime): W forked worker processes, each planning whole runs of consecutive problems
(PPNet with ``--batch B``: runs of B through its ``plan_batch``) and handing back their results in
one message per run.

The isolated protocol (:mod:`ppnet.bench.workers`: one JSON line out and one back per problem)
is what OMPL needs, where a native crash or a hang must cost one problem, not the run. For a
planner of this environment that protection costs more than the planning: on two cores the
parent's reading, encoding and decoding of every problem and result took 38 % of the wall
time of grid A* with two workers (docs/speed.md). Here the problems reach the workers by
``fork`` (the parent's list, not a copy sent over a pipe), and a run of ``RUN`` problems comes
back as one pickled list of result dicts. Given a :class:`ppnet.problem.ProblemFile` (``ppnet
plan --problems``), each worker parses the records of the runs it plans: the reading is shared by
the cores instead of done by the parent before the first plan (a bad record is still one error
line naming it, and nothing is written). A planner error is that problem's failure, as in the
parent; a worker that dies fails the whole call with one clear error (``--isolate`` keeps the
per-problem protocol and its time-out).
"""

from __future__ import annotations

import gc
import multiprocessing as mp
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from ppnet.problem import Problem

RUN = 32  # problems per message: large enough that the hand-over is nothing, small enough to balance

_PROBLEMS: Sequence[Problem] = []  # the parent's problems (or its ProblemFile), inherited by the forked workers
_PLANNER = None  # each worker's planner, made once
_BATCH = 1  # problems per plan_batch call in the workers (1: plan one by one)


def _init(name: str, opts: dict, like: Problem) -> None:  # pragma: no cover - runs in the worker process
    global _PLANNER
    from ppnet.bench.inprocess import warm_up
    from ppnet.planners import make_planner_local

    _PLANNER = make_planner_local(name, **opts)
    warm_up(_PLANNER, like)
    gc.freeze()  # what the worker holds now (modules, the planner, the parent's records) is never scanned again


def _plan_run(a: int, b: int) -> list[dict]:  # pragma: no cover - runs in the worker process
    from ppnet.bench.inprocess import plan_chunk

    if _BATCH > 1 and hasattr(_PLANNER, "plan_batch"):
        return plan_chunk(_PLANNER, [_PROBLEMS[k] for k in range(a, b)], _BATCH)
    out = []
    for k in range(a, b):
        out += plan_chunk(_PLANNER, [_PROBLEMS[k]], 1)
    return out


def run_forked(name: str, problems: Sequence[Problem], opts: dict, workers: int, on_result=None,
               batch: int = 1) -> list[dict]:
    """Result dicts of ``problems`` (a list, or a ProblemFile the workers parse) in order,
    planned by ``workers`` forked processes; ``on_result(None, None, n)`` after each run of n
    problems. ``batch`` > 1: runs of ``batch`` problems (at least ``RUN``), each planned by one
    ``plan_batch(run, batch)`` call. A bad record (ProblemError) stops the run and is raised here."""
    global _PROBLEMS, _BATCH
    if not len(problems):
        return []
    like = problems[0]  # parsed here: the warm-up's problem, and a bad first record fails before any fork
    _PROBLEMS, _BATCH = problems, batch
    step = max(RUN, batch) if batch > 1 else RUN
    runs = [(a, min(a + step, len(problems))) for a in range(0, len(problems), step)]
    out: list[dict] = []
    try:
        with ProcessPoolExecutor(workers, mp_context=mp.get_context("fork"), initializer=_init,
                                 initargs=(name, opts, like)) as pool:
            futures = [pool.submit(_plan_run, a, b) for a, b in runs]
            try:
                for f, (a, b) in zip(futures, runs):
                    out += f.result()
                    if on_result is not None:
                        on_result(None, None, b - a)
            except BaseException:
                pool.shutdown(wait=True, cancel_futures=True)  # the runs not started are dropped
                raise
    except BrokenProcessPool:
        raise RuntimeError(f"a worker process of {name} died; run again with --isolate to plan each problem "
                           f"in its own protected call") from None
    finally:
        _PROBLEMS, _BATCH = [], 1
    return out
