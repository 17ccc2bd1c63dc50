"""The public Python API: ppnet.plan on a NumPy grid (map frame), a map file and a Problem."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import ppnet
from ppnet.geometry.validity import check_path

ARENA = Path(__file__).parent / "data" / "movingai" / "arena.map"


def _wall_grid():
    grid = np.zeros((100, 100), bool)  # row 0 at the top
    grid[20:100, 48:52] = True  # a wall from the bottom edge up to 2 m below the top
    return grid


def test_plan_on_a_grid_in_its_map_frame():
    origin, yaw = (3.0, -2.0), math.pi / 2
    res = ppnet.plan(_wall_grid(), start=(1.0, 7.0), goal=(1.0, 1.0), clearance=0.2, resolution=0.1,
                     origin=(*origin, yaw), planner="astar")
    problem = ppnet.grid_problem(_wall_grid(), (1.0, 7.0), (1.0, 1.0), 0.2, 0.1, origin, yaw)
    assert res.success and res.extras["frame"] == "map"
    assert np.allclose(res.path[0], (1.0, 7.0)) and np.allclose(res.path[-1], (1.0, 1.0))
    assert check_path(problem, np.array(res.extras["path_world"])).valid
    assert np.allclose(problem.frame.to_world(res.path), res.extras["path_world"])
    # the wall blocks the straight line: the path climbs over its free top 2 m
    assert res.cost > 6.0 + 1.0


def test_plan_on_a_map_file_matches_the_cli_problem():
    from ppnet.problem import map_problem

    res = ppnet.plan(ARENA, (5, 5), (40, 40), clearance=1.0, planner="astar")
    ref = ppnet.load_planner("astar").plan(map_problem(ARENA, (5, 5), (40, 40), 1.0))
    assert res.success and "frame" not in res.extras
    assert res.cost == pytest.approx(ref.cost) and res.path == ref.path


def test_an_image_with_a_resolution_is_a_grid_in_metres(tmp_path):
    from ppnet.maps import save_map_png

    save_map_png(tmp_path / "wall.png", _wall_grid())
    res = ppnet.plan(tmp_path / "wall.png", (1.0, 7.0), (8.0, 7.0), 0.2, planner="astar", resolution=0.1,
                     origin=(-1.0, 0.0))
    ref = ppnet.plan(_wall_grid(), (1.0, 7.0), (8.0, 7.0), 0.2, planner="astar", resolution=0.1, origin=(-1.0, 0.0))
    assert res.success and res.extras["frame"] == "map" and res.path == ref.path


def test_plan_a_problem_with_a_reused_planner():
    problem = ppnet.grid_problem(_wall_grid(), (1.0, 7.0), (8.0, 7.0), 0.2, 0.1)
    planner = ppnet.load_planner("ppnet_astar")
    res = ppnet.plan(problem, planner=planner)
    assert res.success and check_path(problem, np.array(res.extras["path_world"])).valid


def test_bad_input_raises_one_clear_value_error():
    grid = _wall_grid()
    with pytest.raises(ValueError, match="closer than the clearance"):
        ppnet.plan(grid, (5.0, 1.0), (1.0, 1.0), 0.2, resolution=0.1)  # start on the wall
    with pytest.raises(ValueError, match="outside the map"):
        ppnet.plan(grid, (50.0, 1.0), (1.0, 1.0), 0.2, resolution=0.1)
    with pytest.raises(ValueError, match="required"):
        ppnet.plan(grid, (1.0, 1.0), None, 0.2)
    with pytest.raises(ValueError, match="resolution must be"):
        ppnet.plan(grid, (1.0, 1.0), (2.0, 2.0), 0.2, resolution=0.0)
    with pytest.raises(ValueError, match="unknown planner"):
        ppnet.load_planner("dijkstra")
    with pytest.raises(ValueError, match="planner object"):
        ppnet.plan(grid, (1.0, 7.0), (8.0, 7.0), 0.2, resolution=0.1, planner=ppnet.load_planner("astar"),
                   shortcut=False)


def test_no_path_is_a_proven_failure():
    grid = np.zeros((60, 60), bool)
    grid[:, 28:32] = True  # a full wall
    res = ppnet.plan(grid, (5.0, 30.0), (55.0, 30.0), 1.0)
    assert not res.success and res.reason == ppnet.NO_PATH and res.path == []
