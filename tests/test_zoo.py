"""Shipped models: chosen by nearest clearance, warn when not exact, plan verified paths."""

import pytest

from ppnet.nn.planner import AutoPPNetPlanner
from ppnet.nn.zoo import model_for_clearance, shipped_cards
from ppnet.problem import problem_from_dict

pytestmark = pytest.mark.skipif(not shipped_cards(), reason="no shipped weights in this checkout")


def test_nearest_clearance():
    assert model_for_clearance(1.0) == ("ppnet-c1", 1.0)
    assert model_for_clearance(3.0) == ("ppnet-c3", 3.0)
    assert model_for_clearance(2.6)[0] == "ppnet-c3"
    for card in shipped_cards().values():
        assert {"seg", "gen", "training", "clearance"} <= set(card)
        if card.get("default", True) is False:  # a kept older model says where it is still better
            assert "superseded" in card
    assert shipped_cards()["ppnet-c1"]["image_size"] == 96


def test_model_follows_the_clearance_relative_to_the_world():
    # what the network sees: c / S. 0.3 m on a 20 m floor plan is c = 0.75 of a 50-unit world
    assert model_for_clearance(0.3, 20.0)[0] == "ppnet-c1"
    assert model_for_clearance(3.0, 150.0)[0] == "ppnet-c1"  # 3 units, but 1 in a 50-unit world
    assert model_for_clearance(12.0, 200.0)[0] == "ppnet-c3"
    with pytest.raises(ValueError, match="must be > 0"):
        model_for_clearance(1.0, 0.0)


def _problem(c):
    return problem_from_dict({"id": "t", "world_size": 50.0, "start": [5.0, 25.0], "goal": [45.0, 25.0],
                              "clearance": c, "circles": [[25.0, 27.0, 6.0], [30.0, 10.0, 4.0]]})


def test_auto_planner_plans_a_verified_path():
    from ppnet.geometry.validity import check_path

    p = _problem(1.0)
    res = AutoPPNetPlanner().plan(p)
    assert res.success, res.reason
    assert check_path(p, res.path).valid and res.cost > 40.5  # around the circle, not through it
    assert res.extras["seg_ms"] > 0 and res.time_ms > 0


def test_auto_planner_warns_for_other_clearances(capsys):
    from ppnet.geometry.validity import check_path

    p = _problem(1.2)
    res = AutoPPNetPlanner().plan(p)
    assert "no shipped model for clearance 1.2 in a 50-unit world" in capsys.readouterr().err
    assert res.extras["model"] == "ppnet-c1" and res.extras["model_size"] > 0  # c = 1 model, judged at 1.2
    if res.success:
        assert check_path(p, res.path).valid  # a success keeps the asked clearance, not the model's
    else:
        assert res.reason and res.cost == float("inf") and res.extras.get("solved_by") is None
