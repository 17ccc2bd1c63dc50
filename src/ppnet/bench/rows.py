"""Benchmark rows: one typed row per (planner, problem), and their ``.jsonl`` files.

:class:`BenchRow` is the planner contract's result (:mod:`ppnet.planners.base`) plus the
planner's name and, in benchmarks, the ratio to the optimum; one line of a results ``.jsonl``
(:func:`read_rows`, :func:`write_rows`). :func:`failure` is the result of a problem the
planner did not answer.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Any, ClassVar

from ppnet.io import atomic_write_text
from ppnet.problem import Problem, dumps_record, iter_records


@dataclass
class BenchRow:
    """One (planner, problem) result. As a results ``.jsonl`` line it is flat, in this order:
    ``planner, id, success, path, cost, time_ms, reason``, the planner's extras, then (in
    benchmarks) ``optimal_cost, cost_ratio``."""

    id: Any  # problem id
    planner: str  # planner name as run
    success: bool  # True only for a re-checked valid path
    path: list = field(default_factory=list)  # [[x, y], ...] world units
    cost: float | None = None  # path length; None on failure
    time_ms: float = float("nan")  # planner wall time, re-check included (nan: never answered)
    reason: str = ""  # why it failed ("" on success)
    optimal_cost: float | None = None  # the reference optimum (benchmarks); None when unknown or infinite
    cost_ratio: float | None = None  # cost / optimal_cost for successes
    extras: dict = field(default_factory=dict)  # planner-specific figures; generic ones the summary
    # reads: solved_by (the stage that produced a success), threshold_reached / threshold_ms (until mode),
    # cost_planned / cost_polished / polish_ms / cost_ratio_planned (polish=true: polish_row)

    CORE: ClassVar[tuple] = ("planner", "id", "success", "path", "cost", "time_ms", "reason")
    RATIOS: ClassVar[tuple] = ("optimal_cost", "cost_ratio")

    @classmethod
    def from_result(cls, planner: str, res) -> "BenchRow":
        """From a :class:`ppnet.planners.base.PlanResult`."""
        return cls.from_dict({"planner": planner, **res.to_dict()})

    @classmethod
    def from_dict(cls, d: dict) -> "BenchRow":
        """From a results line (or a worker's ``PlanResult.to_dict()`` with ``planner`` added);
        keys other than the fields are the extras."""
        if "id" not in d or "success" not in d:
            raise ValueError(f"a result row needs 'id' and 'success', got keys {sorted(d)}")
        time_ms = d.get("time_ms")
        return cls(d["id"], d.get("planner", ""), bool(d["success"]), d.get("path") or [], d.get("cost"),
                   float("nan") if time_ms is None else time_ms, d.get("reason") or "",
                   d.get("optimal_cost"), d.get("cost_ratio"),
                   {k: v for k, v in d.items() if k not in cls.CORE + cls.RATIOS})

    def to_dict(self, ratios: bool = True) -> dict:
        """The results line; ``ratios=False`` leaves out ``optimal_cost`` and ``cost_ratio``
        (``ppnet plan`` rows, which have no reference)."""
        d = {"planner": self.planner, "id": self.id, "success": bool(self.success), "path": self.path,
             "cost": self.cost, "time_ms": self.time_ms, "reason": self.reason}
        d.update(self.extras)
        if ratios:
            d.update(optimal_cost=self.optimal_cost, cost_ratio=self.cost_ratio)
        return d


def read_rows(path) -> list[BenchRow]:
    """The rows of a results ``.jsonl`` (``ppnet plan --out`` or ``ppnet bench``'s DIR/<planner>.jsonl)."""
    try:
        return [BenchRow.from_dict(r) for r in iter_records(path)]
    except (OSError, json.JSONDecodeError, TypeError, ValueError) as e:
        raise ValueError(f"cannot read result rows from {path}: {e}") from None


def write_rows(path, rows: list[BenchRow], ratios: bool = True) -> None:
    atomic_write_text(path, "".join(dumps_record(r.to_dict(ratios)) + "\n" for r in rows))


def failure(problem: Problem, reason: str, time_ms: float = float("nan"), **extras) -> dict:
    """A failure result (``PlanResult.to_dict()`` form) for a problem the planner did not answer."""
    d = {"id": problem.id, "success": False, "path": [], "cost": None, "time_ms": time_ms,
         "reason": reason}
    d.update(extras)
    return d
