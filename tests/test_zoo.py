"""Shipped models: chosen by nearest clearance, warn when not exact, plan verified paths."""

import numpy as np
import pytest

from ppnet.planners.ppnet.planner import AutoPPNetPlanner, ModelView
from ppnet.nn.zoo import shipped_cards
from ppnet.planners.ppnet.cascade import cascade_for_clearance, model_for_clearance
from ppnet.problem import problem_from_dict

pytestmark = pytest.mark.skipif(not shipped_cards(), reason="no shipped weights in this checkout")


def test_nearest_clearance():
    assert model_for_clearance(1.0) == ("ppnet-c1-tiny", 1.0)  # the first of the cascade
    assert model_for_clearance(3.0) == ("ppnet-c3-tiny", 3.0)
    assert model_for_clearance(2.6)[0] == "ppnet-c3-tiny"
    # the tiny 64 px pair, the 64 px pair, then 96 px
    assert cascade_for_clearance(1.0) == (["ppnet-c1-tiny", "ppnet-c1-64", "ppnet-c1"], 1.0)
    assert cascade_for_clearance(3.0) == (["ppnet-c3-tiny", "ppnet-c3-64", "ppnet-c3"], 3.0)
    for card in shipped_cards().values():
        assert {"seg", "gen", "training", "clearance"} <= set(card)
        if card.get("default", True) is False:  # a kept older model says where it is still better;
            assert "superseded" in card or "architecture" in card  # the paper's own model, beside the paper's
    assert shipped_cards()["ppnet-c1"]["image_size"] == 96 and shipped_cards()["ppnet-c1-64"]["image_size"] == 64
    assert shipped_cards()["ppnet-c1-tiny"]["image_size"] == 64


def test_model_follows_the_clearance_relative_to_the_world():
    # what the network sees: c / S. 0.3 m on a 20 m floor plan is c = 0.75 of a 50-unit world
    assert model_for_clearance(0.3, 20.0)[0] == "ppnet-c1-tiny"
    assert model_for_clearance(3.0, 150.0)[0] == "ppnet-c1-tiny"  # 3 units, but 1 in a 50-unit world
    assert model_for_clearance(12.0, 200.0)[0] == "ppnet-c3-tiny"
    with pytest.raises(ValueError, match="must be > 0"):
        model_for_clearance(1.0, 0.0)


def _problem(c, y=25.0, more=()):
    return problem_from_dict({"id": "t", "world_size": 50.0, "start": [5.0, y], "goal": [45.0, 50.0 - y],
                              "clearance": c, "circles": [[25.0, 27.0, 6.0], [30.0, 10.0, 4.0], *more]})


def test_auto_planner_plans_a_verified_path():
    from ppnet.geometry.validity import check_path

    p = _problem(1.0)
    res = AutoPPNetPlanner().plan(p)
    assert res.success, res.reason
    assert check_path(p, res.path).valid and res.cost > 40.5  # around the circle, not through it
    assert res.extras["seg_ms"] > 0 and res.time_ms > 0


def test_auto_planner_warns_for_other_clearances(capsys):
    from ppnet.geometry.validity import check_path

    rng = np.random.default_rng(0)
    probs = [_problem(1.2)] + [
        _problem(1.2, float(rng.uniform(5, 45)),
                 [[float(rng.uniform(10, 40)), float(rng.uniform(10, 40)), float(rng.uniform(1, 4))] for _ in range(3)])
        for _ in range(7)]
    pl = AutoPPNetPlanner()
    results = [pl.plan(p) for p in probs]
    assert "no shipped model for clearance 1.2 in a 50-unit world" in capsys.readouterr().err
    for p, res in zip(probs, results):
        assert res.extras["model"] in ("ppnet-c1-tiny", "ppnet-c1-64", "ppnet-c1") and res.extras["model_size"] > 0  # c = 1, judged at 1.2
        assert res.extras["models_tried"][0] == "ppnet-c1-tiny"
        if res.success:
            assert check_path(p, res.path).valid  # a success keeps the asked clearance, not the model's
            assert res.extras["solved_by"] and res.cost == pytest.approx(check_path(p, res.path).cost)
        else:
            assert res.reason and res.cost == float("inf") and res.extras.get("solved_by") is None
    # measured: 8 of 8 (7 by the greedy walk, 1 by the corridor search), all with ppnet-c1-tiny; a margin of 2
    assert sum(r.success for r in results) >= 6, [r.reason for r in results]


class _Fixed:
    """A stand-in planner whose answer is fixed: success or failure in ``ms``."""

    view_max = 512

    def __init__(self, ok: bool, ms: float, stage: str = "greedy"):
        self.ok, self.ms, self.stage, self.calls = ok, ms, stage, 0

    def view_size(self, p):
        return 128

    def result(self, p):
        from ppnet.planners.base import PlanResult

        self.calls += 1
        if self.ok:
            path = [list(p.start), list(p.goal)]
            return PlanResult(p.id, True, path, 40.0, self.ms, "", {"solved_by": self.stage})
        return PlanResult(p.id, False, [], float("inf"), self.ms, "no path extracted", {})

    def plan(self, p):
        return self.result(p)

    def plan_with_maps(self, p):
        return self.result(p), ("maps of", self.ms)

    def plan_batch(self, problems, batch=16, workers=1):
        return [self.result(p) for p in problems]


def test_cascade_runs_the_next_model_only_where_the_first_failed():
    p, q = _problem(1.0), _problem(1.0)
    auto = AutoPPNetPlanner()
    auto._chosen[(1.0, 50.0)] = ["fast", "slow"]
    auto._planners = {ModelView("fast"): _Fixed(False, 2.0), ModelView("slow"): _Fixed(True, 5.0, "fine")}
    r = auto.plan(p)
    assert r.success and r.extras["models_tried"] == ["fast", "slow"] and r.extras["model"] == "slow"
    assert r.extras["solved_by"] == "fine (slow)" and r.time_ms == pytest.approx(7.0)
    auto._planners[ModelView("fast")] = _Fixed(True, 2.0)
    rs = auto.plan_batch([p, q], batch=2)
    assert all(x.success and x.extras["models_tried"] == ["fast"] for x in rs)
    assert rs[0].extras["solved_by"] == "greedy" and auto._planners[ModelView("slow")].calls == 1  # not run again
    # ppnet_astar: grid A* only after the last model failed, and its time is added
    fb = AutoPPNetPlanner(fallback="astar")
    fb._chosen[(1.0, 50.0)] = ["fast", "slow"]
    fb._planners = {ModelView("fast"): _Fixed(False, 2.0), ModelView("slow"): _Fixed(False, 5.0)}
    r = fb.plan(p)
    assert r.success and r.extras["fallback_used"] and r.extras["solved_by"] == "fallback astar"
    assert r.extras["models_tried"] == ["fast", "slow"] and r.time_ms > 7.0
    r, maps = fb.plan_with_maps(p)  # what `ppnet plan --png` draws: the cascade and the fallback too
    assert r.extras["fallback_used"] and maps == ("maps of", 5.0)
    with pytest.raises(ValueError, match="unknown fallback"):
        AutoPPNetPlanner(fallback="rrt")


def test_large_maps_go_to_the_large_map_models_first():
    import numpy as np

    from ppnet.planners.ppnet.cascade import is_large_map_model

    assert is_large_map_model({"render": "cspace"}) and not is_large_map_model({"clearance": 1.0})
    assert all(not is_large_map_model(shipped_cards()[n]) for n in cascade_for_clearance(1.0)[0])
    auto = AutoPPNetPlanner()
    auto._chosen[(1.0, 200.0)] = ["fast", "slow"]
    auto._large = ["large"]
    auto._planners = {ModelView("large"): _Fixed(False, 9.0), ModelView("large", 192): _Fixed(False, 20.0),
                      ModelView("fast"): _Fixed(True, 2.0), ModelView("slow"): _Fixed(True, 5.0)}

    def models(problem):  # the labels of the models that plan it (NAME@VIEW: a retry at that view)
        return [str(m) for m in auto.problem_models(problem)]

    def on_map(side):
        from ppnet.problem import Problem

        return Problem("m", 200.0, (5.0, 5.0), (195.0, 195.0), 1.0, grid=np.zeros((side, side), bool))

    assert models(on_map(128)) == ["fast", "slow"]
    assert models(on_map(256)) == ["large", "fast", "slow"]
    assert models(on_map(512)) == ["large", "fast", "slow"]  # 3/16 of 512 = 96: not finer than 128
    assert auto.problem_models(on_map(1024)) == [ModelView("large"), ModelView("large", 192), ModelView("fast"),
                                                 ModelView("slow")]  # again at 192 px
    r = auto.plan(on_map(1024))
    assert r.success and r.extras["models_tried"] == ["large", "large@192", "fast"]
    assert r.extras["solved_by"] == "greedy (fast)" and r.time_ms == pytest.approx(31.0)
    fixed = AutoPPNetPlanner(view=128)
    fixed._large, fixed._chosen = ["large"], auto._chosen
    fixed._planners = auto._planners
    assert [str(m) for m in fixed.problem_models(on_map(1024))] == ["large", "fast", "slow"]  # the caller's view


def test_the_papers_models_are_selectable_not_defaults():
    from ppnet.planners.ppnet.cascade import cascade_for_clearance

    cards = shipped_cards()
    paper = [n for n in cards if n.startswith("ppnet-paper-")]
    for name in paper:
        card = cards[name]
        assert card["default"] is False and card["seg"]["preset"] == "nat-mini" and card["gen"]["preset"] == "gen-mini"
        assert card["architecture"]["paper"]["table_iv"]["success_pct"] == 94.68
        assert name not in cascade_for_clearance(card["clearance"])[0]
