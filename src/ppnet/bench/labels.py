"""The ``solve`` that :func:`ppnet.data.planned.generate_planner_dataset` calls (the data
layer sits below the planners and takes it by injection): a planner in isolated worker
processes here (:func:`label_solver`), or in chunks on an executor (:func:`remote_label_solver`)."""

from __future__ import annotations

from ppnet.bench.interpreters import python_for
from ppnet.bench.remote import solve_remote
from ppnet.bench.settings import RunConfig
from ppnet.bench.workers import run_isolated
from ppnet.problem import Problem


def label_solver(method: str, problems: list[Problem], options: dict, workers: int, timeout_s: float) -> list[dict]:
    """The ``solve`` of :func:`ppnet.data.planned.generate_planner_dataset`: planner ``method``
    in isolated worker processes (its own interpreter where it needs one)."""
    return run_isolated(method, problems, options, workers=workers, timeout_s=timeout_s, python=python_for(method))


def remote_label_solver(executor):
    """A ``solve`` for :func:`ppnet.data.planned.generate_planner_dataset` on ``executor``:
    :func:`label_solver`'s planner, in chunks on the cluster (isolated, as there)."""

    def solve(method: str, problems: list[Problem], options: dict, workers: int, timeout_s: float) -> list[dict]:
        return solve_remote(method, problems, options, RunConfig(timeout_s=timeout_s, isolate=True,
                                                                 executor=executor))

    return solve
