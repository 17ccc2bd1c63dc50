"""The driver: one planner over a run's problems into typed rows (:func:`run_planner`), in
this process, in forked workers (:mod:`ppnet.bench.forked`), in isolated worker processes
(:mod:`ppnet.bench.workers`) or on an executor
(:mod:`ppnet.bench.remote`), then the bench's own post-processing (:mod:`ppnet.bench.polish`).
"""

from __future__ import annotations

import threading
from collections.abc import Sequence

from ppnet.bench.forked import run_forked
from ppnet.bench.inprocess import plan_chunk, warm_up
from ppnet.bench.interpreters import python_for
from ppnet.bench.polish import polish_row, warm_polish
from ppnet.bench.remote import solve_remote
from ppnet.bench.rows import BenchRow
from ppnet.bench.settings import RunConfig, batch_workers, forks, needs_isolation, post_process, resolve_planner
from ppnet.bench.workers import run_isolated
from ppnet.planners import make_planner_local
from ppnet.problem import Problem


def run_planner(name: str, problems: Sequence[Problem], cfg: RunConfig, progress: bool = True) -> list[BenchRow]:
    """One row per problem, in problem order (no ratios: :func:`ppnet.bench.stats.add_ratios`).
    ``problems``: a list, or a :class:`ppnet.problem.ProblemFile` (forked workers parse their own
    records; everywhere else it is read here first).

    In this process, a planner with ``plan_batch(problems, batch)`` gets ``cfg.batch``
    problems at a time when ``cfg.batch > 1``, and a learned planner its ``cfg.workers`` worker
    processes (:func:`batch_workers`); otherwise worker processes plan one by one. With
    ``polish`` (:class:`PostProcess`) every row then goes through :func:`polish_row`, here in
    the parent, whichever interpreter planned it.
    """
    label = name
    name, opts = resolve_planner(label, cfg)
    post = post_process(label, cfg)
    rows = _run_rows(label, name, opts, problems, cfg, progress)
    if post.polish:
        problems = list(problems)
        warm_polish()
        rows = [polish_row(p, r) for p, r in zip(problems, rows)]
    return rows


def _run_rows(label: str, name: str, opts: dict, problems: Sequence[Problem], cfg: RunConfig,
              progress: bool) -> list[BenchRow]:
    """:func:`run_planner`'s rows as the planner returned them."""
    fork = cfg.executor is None and forks(name, cfg, opts)
    problems = problems if fork else list(problems)  # a ProblemFile is parsed here, but for the forked workers
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(problems), desc=label, unit="problem", leave=True)
    lock = threading.Lock()

    def tick(_k=None, _res=None, n=1):
        if bar is not None:
            with lock:
                bar.update(n)

    try:
        if fork:
            res = run_forked(name, problems, opts, cfg.workers, on_result=tick, batch=cfg.batch)
            return [BenchRow.from_dict({"planner": label, **r}) for r in res]
        if cfg.executor is not None:
            res = solve_remote(name, problems, opts, cfg, on_result=tick)
            return [BenchRow.from_dict({"planner": label, **r}) for r in res]
        if needs_isolation(name, cfg):
            res = run_isolated(name, problems, opts, workers=cfg.workers, timeout_s=cfg.hard_timeout(),
                               python=python_for(name), on_result=tick)
            return [BenchRow.from_dict({"planner": label, **r}) for r in res]
        planner = make_planner_local(name, **opts)
        warm_up(planner, problems[0] if problems else None)  # set-up stays out of the timings
        step = cfg.batch if cfg.batch > 1 and hasattr(planner, "plan_batch") else 1
        workers = batch_workers(name, cfg) if step > 1 else 1
        chunk_len = step * workers * (4 if workers > 1 else 1)  # each worker gets whole batches
        rows = []
        try:
            for a in range(0, len(problems), chunk_len):
                chunk = problems[a:a + chunk_len]
                rows += [BenchRow.from_dict({"planner": label, **res})
                         for res in plan_chunk(planner, chunk, step, workers)]
                tick(n=len(chunk))
        finally:
            if hasattr(planner, "close"):
                planner.close()
        return rows
    except BaseException:
        if bar is not None:
            bar.leave = False  # a bad record met by a forked worker: its error line is all that stays
        raise
    finally:
        if bar is not None:
            bar.close()
