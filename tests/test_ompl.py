"""OMPL planners (both wheels) through the worker processes: solve, valid, seeded, modes."""

import math
import sys

import numpy as np
import pytest

from ppnet.bench.run import _wire, ompl17_python, probe_ompl, python_for, run_isolated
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


@pytest.mark.parametrize("name", OMPL_NAMES)
def test_planner_solves_easy_problem_with_a_valid_path(name):
    if not _bound(name):
        pytest.skip(f"{name}: its ompl build is not installed here")
    p = _easy()
    [res] = run_isolated(name, [p], {"time_limit": 0.3, "seed": 1}, timeout_s=60, python=python_for(name))
    assert res["success"], res["reason"]
    chk = check_path(p, res["path"])
    assert chk.valid and chk.cost == pytest.approx(res["cost"], rel=1e-9)
    assert res["cost"] >= optimum(p, with_path=False).cost - 1e-6


@pytest.mark.parametrize("name", ["bitstar", "abitstar"])
def test_until_mode_stops_at_the_threshold(name):
    if not _bound(name):
        pytest.skip(f"{name}: its ompl build is not installed here")
    p = _easy()
    opt = optimum(p, with_path=False).cost
    p.extra["optimal_cost"] = opt
    [res] = run_isolated(name, [p], {"time_limit": 5.0, "until": 1.10}, timeout_s=60, python=python_for(name))
    assert res["success"] and res["threshold_reached"]
    assert res["cost"] <= 1.10 * opt + 1e-9
    assert res["threshold_ms"] <= res["solve_ms"] + 1e-6
    assert res["solve_ms"] < 4000  # stopped well before the 5 s cap


def test_same_seed_same_result_in_fresh_workers():
    if not _bound("rrtstar"):
        pytest.skip("ompl 2.0 not installed")
    p = _easy()
    a = run_isolated("rrtstar", [p], {"time_limit": 0.05, "seed": 7}, python=python_for("rrtstar"))
    b = run_isolated("rrtstar", [p], {"time_limit": 0.05, "seed": 7}, python=python_for("rrtstar"))
    # a time budget makes iteration counts vary; the first solution of a seeded run does not
    assert a[0]["improvements"][0][1] == b[0]["improvements"][0][1]


def test_problem_encoding_round_trips_maps():
    grid = np.zeros((7, 7), bool)
    grid[2:4, 3] = True
    p = Problem("m", 10.0, (1.0, 1.0), (9.0, 9.0), 0.5, None, "a.png", grid,
                {"optimal_cost": 12.0, "path": [[1.0, 1.0], [9.0, 9.0]]})
    q = problem_from_dict(_wire(p), check=False)  # what a worker process receives: no label path
    assert np.array_equal(q.grid, grid) and q.extra == {"optimal_cost": 12.0} and q.start == p.start
    assert q.map_path == "a.png"
