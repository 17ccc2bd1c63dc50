"""Benchmark statistics: ratios to the optimum, quantiles, and the per-planner summary.

The summary reads only the rows' generic fields (:class:`ppnet.bench.rows.BenchRow`) and
extras any planner may report: ``solved_by`` (the stage that produced a success),
``no_path`` (a failure proven to have no path: ``ppnet.geometry.reach``),
``threshold_reached`` / ``threshold_ms`` (until mode: when the cost first reached the
target), ``cost_planned`` / ``polish_ms`` (``polish=true``: :func:`ppnet.bench.polish.polish_row`;
``cost_ratio`` is then the polished path's, ``cost_ratio_planned`` the planned one's). Groups come from the problems, not from their ids: ``Problem.family`` (a map kind, or a
MovingAI scenario's bucket). A proven "no path" is a failure like any other; on a problem whose
reference optimum is finite (so a path exists) it is also counted as ``no_path_on_solvable``, which
should always be 0.
"""

from __future__ import annotations

import math

import numpy as np

from ppnet.bench.rows import BenchRow
from ppnet.problem import Problem
from ppnet.scenario import OCTILE_KEY

ROW_LABELS = ("bucket", OCTILE_KEY)  # problem extras a benchmark copies into its rows


def optimal_costs(problems: list[Problem]) -> list[float]:
    """The reference optimum per problem: its ``optimal_cost`` when present, else
    :func:`ppnet.planners.optimum.optimum` (exact on circle worlds, a fine-grid estimate on maps)."""
    from ppnet.planners.optimum import optimum

    out = []
    for p in problems:
        v = p.extra.get("optimal_cost")
        out.append(float(v) if v is not None else float(optimum(p, with_path=False).cost))
    return out


def add_ratios(rows: list[BenchRow], optima: list[float]) -> list[BenchRow]:
    """Set each row's ``optimal_cost`` (None unless finite) and ``cost_ratio`` (successes);
    a polished row (extras ``cost_planned``) also gets ``extras["cost_ratio_planned"]``, the
    ratio of the path as planned (``cost_ratio`` is that of the path reported, the polished one)."""
    for row, opt in zip(rows, optima):
        ok = row.success and row.cost is not None and math.isfinite(opt) and opt > 0
        row.optimal_cost = opt if math.isfinite(opt) else None
        row.cost_ratio = row.cost / opt if ok else None
        if "cost_planned" in row.extras:
            planned = row.extras["cost_planned"]
            row.extras["cost_ratio_planned"] = planned / opt if ok and planned is not None else None
    return rows


def add_labels(rows: list[BenchRow], problems: list[Problem]) -> list[BenchRow]:
    """Copy the problems' :data:`ROW_LABELS` into their rows' extras; with a scenario's octile
    optimum, ``octile_ratio`` = cost / octile optimum for successes (not a ratio to the optimum:
    the octile length is a grid length of a point agent, see ppnet.scenario)."""
    for row, p in zip(rows, problems):
        for k in ROW_LABELS:
            if k in p.extra:
                row.extras[k] = p.extra[k]
        octile = p.extra.get(OCTILE_KEY)
        if octile:
            row.extras["octile_ratio"] = row.cost / octile if row.success and row.cost is not None else None
    return rows


def stats(values) -> dict:
    """n, mean, std, median, p90, p95, p99, max of the finite values (None for n = 0)."""
    v = np.asarray([x for x in values if x is not None and math.isfinite(x)], dtype=np.float64)
    if len(v) == 0:
        return {"n": 0, "mean": None, "std": None, "median": None, "p90": None, "p95": None, "p99": None,
                "max": None}
    return {"n": int(len(v)), "mean": float(v.mean()), "std": float(v.std()), "median": float(np.median(v)),
            "p90": float(np.percentile(v, 90)), "p95": float(np.percentile(v, 95)),
            "p99": float(np.percentile(v, 99)), "max": float(v.max())}


def quantile(v: np.ndarray, q: float) -> float:
    """A sample quantile that stays meaningful with +inf entries (unreached targets)."""
    return float(np.quantile(np.sort(v), q, method="inverted_cdf"))


def summarize(rows: list[BenchRow], families: list[str | None] | None = None) -> dict:
    """One planner's summary. ``families``: each row's problem family (``Problem.family``);
    success per family (``by_kind``) when any is named."""
    n = len(rows)
    ok = [r for r in rows if r.success]
    reasons: dict[str, int] = {}
    for r in rows:
        if not r.success:
            key = (r.reason or "?").split(":")[0]
            reasons[key] = reasons.get(key, 0) + 1
    s = {"problems": n, "successes": len(ok), "success_rate": len(ok) / n if n else None,
         "cost": stats([r.cost for r in ok]), "cost_ratio": stats([r.cost_ratio for r in ok]),
         "time_ms": stats([r.time_ms for r in rows if r.time_ms is not None]),
         "failures": reasons}
    if any("no_path" in r.extras for r in rows):
        proven = [r for r in rows if r.extras.get("no_path")]
        s["no_path"] = len(proven)
        s["no_path_on_solvable"] = sum(r.optimal_cost is not None for r in proven)
    if any("octile_ratio" in r.extras for r in rows):
        s["octile_ratio"] = stats([r.extras.get("octile_ratio") for r in ok])
    if any("cost_planned" in r.extras for r in rows):  # polish=true: both ratios, and the time it took
        polished = [r for r in ok if r.extras.get("cost_planned") is not None]
        s["polish"] = {"cost_ratio_planned": stats([r.extras.get("cost_ratio_planned") for r in polished]),
                       "cost_ratio_polished": stats([r.cost_ratio for r in polished]),
                       "polish_ms": stats([r.extras.get("polish_ms") for r in polished]),
                       "shortened": sum(r.cost < r.extras["cost_planned"] for r in polished),
                       "kept_planned": sum("polish_kept" in r.extras for r in polished)}
    stages: dict[str, int] = {}  # which stage produced each success (planners that say)
    for r in ok:
        key = r.extras.get("solved_by")
        if key:
            stages[key] = stages.get(key, 0) + 1
    if stages:
        s["solved_by"] = stages
    if families is not None and any(f is not None for f in families):
        if len(families) != n:
            raise ValueError(f"{len(families)} families for {n} rows")
        by: dict[str, list[BenchRow]] = {}
        for fam, r in zip(families, rows):
            if fam is not None:
                by.setdefault(fam, []).append(r)
        s["by_kind"] = {k: _group(g) for k, g in by.items()}
    if any("threshold_reached" in r.extras for r in rows):
        reached = [r.success and bool(r.extras.get("threshold_reached")) for r in rows]
        hit = [r.extras["threshold_ms"] for r, y in zip(rows, reached) if y]
        # problems that never reached the target count as +inf in the percentiles
        allv = np.array([r.extras["threshold_ms"] if y else np.inf for r, y in zip(rows, reached)])
        s["target"] = {"reached": len(hit), "reached_rate": len(hit) / n if n else None,
                       "time_ms_median": quantile(allv, 0.5) if n else None,
                       "time_ms_p90": quantile(allv, 0.9) if n else None,
                       "time_ms_of_reached": stats(hit)}
    return s


def _group(rows: list[BenchRow]) -> dict:
    """One family's figures: successes, problems, proven no-paths, median time, mean cost ratio
    (and mean octile ratio for scenario problems)."""
    ok = [r for r in rows if r.success]
    g = {"successes": len(ok), "problems": len(rows), "no_path": sum(bool(r.extras.get("no_path")) for r in rows),
         "time_ms_median": stats([r.time_ms for r in rows])["median"],
         "cost_ratio_mean": stats([r.cost_ratio for r in ok])["mean"]}
    if any("octile_ratio" in r.extras for r in rows):
        g["octile_ratio_mean"] = stats([r.extras.get("octile_ratio") for r in ok])["mean"]
    return g
