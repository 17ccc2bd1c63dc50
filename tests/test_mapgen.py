"""Held-out map suite: reachable, loadable map problems of every kind."""

import numpy as np

from ppnet.mapgen import KINDS, hand_made_walls, map_suite
from ppnet.planners.astar import AStarPlanner
from ppnet.problem import read_problems


def test_map_suite_is_reachable_and_reloads(tmp_path):
    recs = map_suite(tmp_path, per_kind=2, clearance=1.0, seed=3, n=128)
    probs = read_problems(tmp_path / "problems.jsonl")  # validates start/goal clearance
    assert len(probs) == len(recs) == 2 * len(KINDS)
    assert {p.id.split("_")[0] for p in probs} == set(KINDS)
    for p in probs:
        assert p.grid.shape == (128, 128) and p.grid.any()
        assert AStarPlanner().plan(p).success


def test_hand_made_map_matches_shipped_asset():
    from importlib.resources import files

    from ppnet.maps import load_map

    shipped = load_map(files("ppnet") / "assets" / "walls.png")
    assert np.array_equal(shipped, hand_made_walls(224))
