"""The problems of a benchmark: a problems ``.jsonl`` or a MovingAI ``.scen``, optionally
with another planner's costs as targets."""

from __future__ import annotations

from ppnet.bench.rows import read_rows
from ppnet.problem import Problem, read_problems


def bench_problems(path, limit: int | None = None, targets=None,
                   scen_clearance: float | None = None) -> tuple[list[Problem], dict]:
    """The problems of a benchmark: the first ``limit`` of ``path`` (a problems .jsonl, or with
    ``scen_clearance`` a MovingAI .scen: one problem per query at that clearance, in cells, see
    :mod:`ppnet.scenario`); with ``targets`` (another planner's results) each gets
    ``extra["target_cost"]`` and the ones it did not solve are left out. Returns (problems, what
    summary.json's meta records about them)."""
    if limit is not None and limit < 1:
        raise ValueError(f"--limit must be >= 1, got {limit}")
    meta = {"problems_file": str(path)}
    if scen_clearance is not None:
        from ppnet.scenario import read_scenario

        problems = read_scenario(path, scen_clearance)[:limit]
        meta.update(scenario=str(path), clearance=scen_clearance)
    else:
        problems = read_problems(path)[:limit]
    if targets is not None:
        problems, left_out = attach_targets(problems, targets)
        meta.update(targets=str(targets), left_out_without_target=left_out)
    return problems, meta


def attach_targets(problems: list[Problem], results_path) -> tuple[list[Problem], int]:
    """Set ``extra["target_cost"]`` from another planner's results (by id); keep only the
    problems it solved. Returns (problems, number left out)."""
    cost = {r.id: r.cost for r in read_rows(results_path) if r.success and r.cost}
    kept = []
    for p in problems:
        if p.id in cost:
            p.extra["target_cost"] = float(cost[p.id])
            kept.append(p)
    if not kept:
        raise ValueError(f"{results_path} has no successful result for any of the {len(problems)} problems")
    return kept, len(problems) - len(kept)
