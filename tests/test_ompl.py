"""OMPL planners (both wheels) through the worker processes: solve, valid, seeded, modes."""

import math
import sys

import numpy as np
import pytest

from ppnet.bench.interpreters import ompl17_python, probe_ompl, python_for
from ppnet.bench.workers import run_isolated, to_wire
from ppnet.planners import PLANNERS
from ppnet.planners.optimum import optimum
from ppnet.geometry.validity import check_path
from ppnet.problem import Problem, problem_from_dict

pytestmark = pytest.mark.ompl

OMPL_NAMES = [n for n, s in PLANNERS.items() if s.ompl_class]


def _bound(name):
    spec = PLANNERS[name]
    py = sys.executable if spec.env == "main" else ompl17_python()
    if py is None:
        return False
    return spec.ompl_class in probe_ompl(py).get("planners", [])


def _easy():
    circles = np.array([[25.0, 25.0, 4.0], [12.0, 38.0, 3.0], [38.0, 12.0, 3.0]])
    return Problem("easy", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, circles)


# Budgets with margin for a loaded machine (2 cores shared by several jobs): a planner runs until its
# first path within FIRST of the optimum (measured on the easy problem: 0.1 to 3 ms for every planner),
# with CAP seconds as the cap; it never depends on what a short fixed budget allows.
FIRST, CAP = 2.0, 20.0


def _first_improvement(res) -> list:
    assert res["improvements"], f"no solution at all: {res['reason']!r}"  # a clear message, not an IndexError
    return res["improvements"][0]


@pytest.mark.parametrize("name", OMPL_NAMES)
def test_planner_solves_easy_problem_with_a_valid_path(name):
    if not _bound(name):
        pytest.skip(f"{name}: its ompl build is not installed here")
    p = _easy()
    opt = optimum(p, with_path=False).cost
    p.extra["optimal_cost"] = opt
    [res] = run_isolated(name, [p], {"time_limit": CAP, "until": FIRST, "seed": 1}, timeout_s=3 * CAP,
                         python=python_for(name))
    assert res["success"], res["reason"]
    chk = check_path(p, res["path"])
    assert chk.valid and chk.cost == pytest.approx(res["cost"], rel=1e-9)
    assert opt - 1e-6 <= res["cost"] <= FIRST * opt + 1e-9
    assert res["threshold_reached"] and res["threshold_ms"] <= res["solve_ms"] + 1e-6
    assert _first_improvement(res)[1] >= res["cost"] - 1e-9


def test_a_fixed_budget_is_spent_and_only_improves():
    if not _bound("rrtstar"):
        pytest.skip("ompl 2.0 not installed")
    p = _easy()
    [res] = run_isolated("rrtstar", [p], {"time_limit": 1.0, "seed": 1}, timeout_s=3 * CAP,
                         python=python_for("rrtstar"))
    assert res["success"], res["reason"]
    assert res["solve_ms"] >= 990.0  # no threshold: the whole budget
    costs = [c for _, c in res["improvements"]]
    assert costs and all(b < a for a, b in zip(costs, costs[1:])) and costs[-1] == pytest.approx(res["cost"], rel=1e-9)
    assert res["cost"] >= optimum(p, with_path=False).cost - 1e-6


@pytest.mark.parametrize("name", ["bitstar", "abitstar"])
def test_until_mode_stops_at_the_threshold(name):
    if not _bound(name):
        pytest.skip(f"{name}: its ompl build is not installed here")
    p = _easy()
    opt = optimum(p, with_path=False).cost
    p.extra["optimal_cost"] = opt
    [res] = run_isolated(name, [p], {"time_limit": CAP, "until": 1.10}, timeout_s=3 * CAP, python=python_for(name))
    assert res["success"] and res["threshold_reached"], res["reason"]
    assert res["cost"] <= 1.10 * opt + 1e-9
    assert res["threshold_ms"] <= res["solve_ms"] + 1e-6
    assert res["solve_ms"] < 0.75 * CAP * 1e3  # stopped well before the cap (measured: under 1 ms)


def test_same_seed_same_result_in_fresh_workers():
    if not _bound("rrtstar"):
        pytest.skip("ompl 2.0 not installed")
    p = _easy()
    p.extra["optimal_cost"] = optimum(p, with_path=False).cost
    opts = {"time_limit": CAP, "until": FIRST}  # stops at the first solution: no iteration count left to time
    a, b, other = (run_isolated("rrtstar", [p], dict(opts, seed=s), timeout_s=3 * CAP, python=python_for("rrtstar"))[0]
                   for s in (7, 7, 8))
    assert _first_improvement(a)[1] == _first_improvement(b)[1] and a["path"] == b["path"]
    assert other["path"] != a["path"]  # and the seed is what made them equal (measured: 41.94 vs 52.83)


def test_problem_encoding_round_trips_maps():
    grid = np.zeros((7, 7), bool)
    grid[2:4, 3] = True
    p = Problem("m", 10.0, (1.0, 1.0), (9.0, 9.0), 0.5, None, "a.png", grid,
                {"optimal_cost": 12.0, "path": [[1.0, 1.0], [9.0, 9.0]]})
    q = problem_from_dict(to_wire(p), check=False)  # what a worker process receives: no label path
    assert np.array_equal(q.grid, grid) and q.extra == {"optimal_cost": 12.0} and q.start == p.start
    assert q.map_path == "a.png"
