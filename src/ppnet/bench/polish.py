"""Post-processing: what the bench does to any planner's rows (``--option polish=true``):
:func:`polish_row`, the same shortcut + pull-taut for every planner, both costs kept."""

from __future__ import annotations

import time
from dataclasses import dataclass, fields

import numpy as np

from ppnet.bench.inprocess import warmup_problem
from ppnet.bench.rows import BenchRow
from ppnet.geometry.validity import check_path, make_checker
from ppnet.problem import Problem


@dataclass(frozen=True)
class PostProcess:
    """Options the bench takes itself, for every planner alike (``--option KEY=VALUE``, a
    ``--variant``'s options): read out of the merged options before the planner sees them."""

    polish: bool = False  # shortcut + pull-taut of each success, re-checked (polish_row); rows keep both costs

    @classmethod
    def split(cls, opts: dict) -> tuple["PostProcess", dict]:
        """(these settings, the planner's own options) of one merged option dict."""
        polish = opts.get("polish", False)
        if not isinstance(polish, bool):
            raise ValueError(f"option polish must be true or false, got {polish!r}")
        return cls(polish=polish), {k: v for k, v in opts.items() if k not in POST_OPTIONS}


POST_OPTIONS = tuple(f.name for f in fields(PostProcess))  # known to every planner, never passed to one


def polish_row(problem: Problem, row: BenchRow) -> BenchRow:
    """The same post-processing for any planner's success: shortcut + pull-taut
    (:func:`ppnet.geometry.paths.simplify`, the simplification PPNet's extraction ends with),
    then the exact re-check; the polished path replaces the planned one only when it is valid
    and not longer (else ``extras["polish_kept"]`` says why the planned one stayed). ``cost``
    is then the cost of the path reported; extras ``cost_planned`` (as the planner returned it),
    ``cost_polished`` (= ``cost``) and ``polish_ms`` (checker, simplification and re-check; not
    part of ``time_ms``, the planner's own time). A failure is left as it is (both costs None)."""
    from ppnet.geometry.paths import simplify  # here: the worker processes do not need it

    if not row.success or row.cost is None or len(row.path) < 2:
        row.extras.update(cost_planned=None, cost_polished=None)
        return row
    t0 = time.perf_counter()
    planned = float(row.cost)
    P = np.asarray(row.path, dtype=np.float64).reshape(-1, 2)
    kept = None
    if len(P) > 2:  # a single segment has nothing to polish
        chk = make_checker(problem)
        Q = simplify(P, chk)
        res = check_path(problem, Q, chk)
        if not res.valid:
            kept = f"polished path invalid: {res.reason}"
        elif res.cost > planned:
            kept = "polished path longer"
        else:
            row.path, row.cost = Q.tolist(), float(res.cost)
    row.extras.update(cost_planned=planned, cost_polished=row.cost, polish_ms=(time.perf_counter() - t0) * 1e3)
    if kept is not None:
        row.extras["polish_kept"] = kept
    return row


def warm_polish() -> None:
    """Polish once on a circle world and on a map: numba's kernels load here, not in the
    first timed polish."""
    grid = np.zeros((32, 32), dtype=bool)
    grid[:8, :8] = True
    for p in (warmup_problem(), Problem("warmup", 50.0, (5.0, 30.0), (45.0, 40.0), 1.0, grid=grid)):
        path = [list(p.start), [p.start[0], p.goal[1]], list(p.goal)]  # round the corner: pull-taut has work
        polish_row(p, BenchRow(p.id, "warmup", True, path, float(check_path(p, path).cost)))
