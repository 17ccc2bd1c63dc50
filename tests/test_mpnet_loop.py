"""MPNet's planning loop (ppnet.planners.mpnet) with a scripted network: the bidirectional
steps alternate ends, a segment that is not valid is re-planned between its pair, a state in
collision is dropped, the budgets end the loop with their reasons, and a success is the exact
checker's."""

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from ppnet.geometry.validity import check_path, make_checker
from ppnet.nn.mpnet import from_unit, to_unit
from ppnet.planners.mpnet import MPNetPlanner
from ppnet.problem import Problem

S = 50.0
START, GOAL = (5.0, 25.0), (45.0, 25.0)
# one disc of radius 5 at the centre, clearance 1: a state needs distance >= 6 from (25, 25)
PROBLEM = Problem("scripted", S, START, GOAL, 1.0, np.array([[25.0, 25.0, 5.0]]))
CHK = make_checker(PROBLEM)


class ScriptedNet:
    """Stands in for Enet + Pnet: ``step`` returns the next scripted state (world xy, as Pnet's
    unit coordinates) and records what it was asked (the growing end and the other end, world xy)."""

    def __init__(self, states):
        self.cfg = SimpleNamespace(points=16)
        self.script = [to_unit(s, S) for s in states]
        self.asked = []

    def encode(self, cloud):
        assert cloud.shape == (2 * self.cfg.points,)  # the obstacle cloud, flattened
        return np.zeros(4, np.float32)

    def step(self, z, x, g, rng):
        self.asked.append((from_unit(x, S).round(4).tolist(), from_unit(g, S).round(4).tolist()))
        if not self.script:
            raise AssertionError("the loop asked for more steps than scripted")
        return self.script.pop(0)


def _planner(states, **kw):
    net = ScriptedNet(states)
    pl = MPNetPlanner(**kw)
    pl.net_for = lambda clearance, world_size=S: (net, Path("scripted") / "mpnet.pt")
    return pl, net


def _seg(a, b) -> bool:
    return bool(CHK.segments_valid(np.array([a], float), np.array([b], float))[0])


def _pt(a) -> bool:
    return bool(CHK.points_valid(np.array([a], float))[0])


def test_the_scripted_geometry_is_what_the_tests_say():
    assert not _seg(START, GOAL)
    assert _pt((10.0, 35.0)) and _pt((40.0, 35.0)) and not _pt((25.0, 30.5))
    assert not _seg(START, (40.0, 35.0)) and not _seg((10.0, 35.0), GOAL)
    assert _seg(START, (10.0, 35.0)) and _seg((10.0, 35.0), (40.0, 35.0)) and _seg((40.0, 35.0), GOAL)
    assert not _seg(START, (35.0, 24.0)) and _seg((35.0, 24.0), (40.0, 22.0)) and _seg((35.0, 24.0), GOAL)
    assert _seg(START, (20.0, 10.0)) and _seg((20.0, 10.0), (35.0, 24.0)) and _seg((20.0, 10.0), GOAL)


def test_bidirectional_planning_alternates_ends_and_stops_when_they_see_each_other():
    pl, net = _planner([(10.0, 35.0), (40.0, 35.0)])
    r = pl.plan(PROBLEM)
    assert r.success and r.extras["solved_by"] == "neural planning"
    assert r.extras["steps_plan"] == 2 and r.extras["steps_replan"] == 0 and r.extras["replans"] == 0
    # the start's end grows first, towards the goal's end; then the goal's end, towards the new state
    assert net.asked == [([5.0, 25.0], [45.0, 25.0]), ([45.0, 25.0], [10.0, 35.0])]
    assert np.allclose(r.path, [START, (10.0, 35.0), (40.0, 35.0), GOAL], atol=1e-5)
    chk = check_path(PROBLEM, r.path)
    assert chk.valid and r.cost == pytest.approx(chk.cost) and not net.script


def test_a_state_in_collision_is_dropped_and_an_invalid_segment_replanned():
    # planning: start -> (25, 30.5) (in collision), goal -> (40, 22), then (25, 30.5) -> (35, 24), which
    # sees (40, 22): the two ends meet. (35, 24) is not in sight of the start: re-planned between them
    # through (20, 10); the lazy contraction then skips (35, 24).
    pl, net = _planner([(25.0, 30.5), (40.0, 22.0), (35.0, 24.0), (20.0, 10.0)])
    r = pl.plan(PROBLEM)
    assert r.success and r.extras["solved_by"] == "neural replanning", r.reason
    assert r.extras["steps_plan"] == 3 and r.extras["replans"] == 1 and r.extras["steps_replan"] == 1
    assert net.asked == [([5.0, 25.0], [45.0, 25.0]), ([45.0, 25.0], [25.0, 30.5]), ([25.0, 30.5], [40.0, 22.0]),
                         ([5.0, 25.0], [35.0, 24.0])]  # the replanning step: from the start towards (35, 24)
    assert np.allclose(r.path, [START, (20.0, 10.0), GOAL], atol=1e-5)
    assert check_path(PROBLEM, r.path).valid and not net.script


def test_planning_budget_spent_is_a_failure_with_its_reason():
    inside = (25.0, 25.0)  # never in sight of anything
    pl, net = _planner([inside] * 3, plan_steps=3)
    r = pl.plan(PROBLEM)
    assert not r.success and r.path == [] and r.cost == float("inf")
    assert r.reason == "no feasible connection: the two ends did not meet in 3 neural steps"
    assert r.extras["steps_plan"] == 3 and "solved_by" not in r.extras
    assert [a[0] for a in net.asked] == [[5.0, 25.0], [45.0, 25.0], [25.0, 25.0]]  # start, goal, start's new end


def test_replanning_budget_spent_is_a_failure_with_its_reason():
    # planned: start -> (40, 22), in sight of the goal; the first segment is not valid, and the two
    # replanning steps allowed go nowhere
    pl, net = _planner([(40.0, 22.0), (25.0, 25.0), (25.0, 25.0)], replan_steps=2)
    r = pl.plan(PROBLEM)
    assert not r.success and r.path == []
    assert r.reason == "iterations exhausted: 2 replanning steps spent, 1 segments still infeasible"
    assert r.extras["steps_plan"] == 1 and r.extras["steps_replan"] == 2 and r.extras["replans"] == 1
    assert not net.script


def test_states_are_clipped_to_the_world_and_a_bad_start_is_refused():
    pl, net = _planner([(80.0, 90.0)])  # Pnet's answer outside [-1, 1]^2: clipped to the world's corner
    r = pl.plan(PROBLEM)
    assert r.success and r.extras["steps_plan"] == 1 and net.asked == [([5.0, 25.0], [45.0, 25.0])]
    assert r.path == [[5.0, 25.0], [50.0, 50.0], [45.0, 25.0]] and check_path(PROBLEM, r.path).valid
    pl, net = _planner([])
    bad = Problem("bad", S, (22.0, 25.0), GOAL, 1.0, PROBLEM.circles)  # the start inside the disc
    r = pl.plan(bad)
    assert not r.success and r.reason == "start or goal violates the clearance" and net.asked == []
