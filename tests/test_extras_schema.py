"""Every key a planner puts in a result's ``extras`` is documented in docs/extras.md."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from ppnet.api import grid_problem
from ppnet.data.edage import EdageConfig
from ppnet.data.registry import generate_sample
from ppnet.planners import make_planner_local
from ppnet.problem import map_problem

DOC = Path(__file__).resolve().parents[1] / "docs" / "extras.md"


def documented() -> set[str]:
    keys = set()
    for row in re.findall(r"^\| (`[^|]+`) \|", DOC.read_text(), re.M):
        keys |= set(re.findall(r"`([a-z_]+)`", row))
    return keys


def problems():
    circles = generate_sample(3, 0, EdageConfig(image_size=96)).problem
    circles.extra = {}
    arena = map_problem(Path(__file__).parent / "data" / "movingai" / "arena.map", (5, 5), (40, 40), 1.0)
    wall = np.zeros((256, 256), bool)
    wall[30:226, 120:136] = True
    large = grid_problem(wall, (20.0, 128.0), (236.0, 128.0), 1.0)  # the large-map models
    blocked = np.zeros((60, 60), bool)
    blocked[:, 28:32] = True
    return [circles, arena, large, grid_problem(blocked, (5.0, 30.0), (55.0, 30.0), 1.0)]


PLANNERS = [("astar", {}), ("astar_cpp", {}), ("optimum", {}), ("ppnet", {}), ("ppnet_astar", {}),
            ("ppnet", {"decoder": "paper"}), ("ppnet", {"decoder": "greedy"}), ("mpnet", {}),
            ("bitstar", {"time_limit": 0.5})]


@pytest.mark.parametrize("name, options", PLANNERS, ids=[n + "".join(f"-{v}" for v in o.values()) for n, o in PLANNERS])
def test_every_extras_key_is_documented(name, options):
    if name == "astar_cpp":
        pytest.importorskip("pyastar2d")
    if name == "bitstar":
        pytest.importorskip("ompl")
    doc = documented()
    planner = make_planner_local(name, **options)
    seen = set()
    for p in problems():
        if name == "mpnet" and p.circles is None:
            continue  # MPNet plans circle worlds only
        seen |= set(planner.plan(p).extras)
    assert seen, name
    assert seen <= doc, f"{name}: undocumented extras {sorted(seen - doc)} (add them to docs/extras.md)"
