"""The ROS 2 node's conversions and planning core, without rclpy (tests/test_ros2_node.py runs the
node itself on the middleware)."""

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ppnet.geometry.validity import check_path, freeze_grid, make_checker
from ppnet.maps import load_map
from ppnet.problem import Problem
from ppnet.ros2.convert import (GridMessage, blocked_from_occupancy, float32_decimal, frame_from_info, grid_and_frame,
                                occupancy_from_blocked, path_poses, quaternion_from_yaw, yaw_from_quaternion)
from ppnet.ros2.planning import MapPlanner, NodeSettings

ARENA = Path(__file__).parent / "data" / "movingai" / "arena.map"


def test_quaternion_round_trip():
    for yaw in (-3.0, -1.0, 0.0, 0.4, 2.5):
        assert yaw_from_quaternion(*quaternion_from_yaw(yaw)) == pytest.approx(yaw)


def test_float32_resolution_reads_as_its_yaml_decimal():
    for r in (0.05, 0.2, 0.025, 0.1, 1.0, 0.0123):
        assert float32_decimal(float(np.float32(r))) == r


def test_occupancy_rows_and_thresholds():
    # OccupancyGrid row 0 is the bottom (at the origin); ppnet's row 0 is the top
    data = np.array([[0, 64, 65], [-1, 100, 10]], dtype=np.int8)  # rows bottom -> top
    b = blocked_from_occupancy(data.ravel(), 3, 2)
    assert b.tolist() == [[True, True, False], [False, False, True]]
    assert blocked_from_occupancy(data.ravel(), 3, 2, occupied_thresh=64)[1, 1]
    g = np.random.default_rng(0).random((5, 7)) < 0.3
    assert np.array_equal(blocked_from_occupancy(occupancy_from_blocked(g), 7, 5), g)
    with pytest.raises(ValueError, match="empty"):
        blocked_from_occupancy([], 0, 0)
    with pytest.raises(ValueError, match="6 cells"):
        blocked_from_occupancy(data.ravel(), 4, 2)


def test_frame_puts_a_cell_where_the_message_says():
    """Cell (row i from the origin, column j) of a grid at origin (x0, y0, yaw) has its centre at
    origin + R(yaw) ((j + 0.5) r, (i + 0.5) r) in the map frame: there the planner sees the block."""
    h, w, r, origin = 6, 9, 0.5, (-2.0, 3.0, 0.7)
    data = np.zeros((h, w), dtype=np.int8)
    i, j = 1, 6
    data[i, j] = 100
    gm = GridMessage("map", r, origin[:2], quaternion_from_yaw(origin[2]), w, h, data.ravel())
    blocked, frame = grid_and_frame(gm)
    c, s = math.cos(origin[2]), math.sin(origin[2])
    u, v = (j + 0.5) * r, (i + 0.5) * r
    centre = (origin[0] + c * u - s * v, origin[1] + s * u + c * v)
    col, row = (frame.to_world([centre])[0] / r).astype(int)
    assert blocked[row, col] and blocked.sum() == 1


def test_frame_refuses_bad_info():
    q = quaternion_from_yaw(0.0)
    for res in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match="resolution"):
            frame_from_info(res, (0, 0), q, 4, 4)
    with pytest.raises(ValueError, match="finite"):
        frame_from_info(0.1, (float("nan"), 0), q, 4, 4)
    with pytest.raises(ValueError, match="zero quaternion"):
        frame_from_info(0.1, (0, 0), (0, 0, 0, 0), 4, 4)


def test_path_poses_face_along_the_path():
    P = np.array([[0, 0], [1, 0], [1, 0], [1, 2]], dtype=float)
    poses = path_poses(P)
    assert poses[:, 2].tolist() == pytest.approx([0.0, 0.0, math.pi / 2, math.pi / 2])
    assert path_poses(np.zeros((0, 2))).shape == (0, 3)


def test_frozen_grid_shares_one_checker():
    g = freeze_grid(load_map(ARENA))
    p = Problem("a", 49.0, (10.5, 10.5), (30.5, 30.5), 1.0, None, None, g, {})
    c1 = make_checker(p)
    assert make_checker(Problem("b", 49.0, (12.5, 10.5), (30.5, 31.5), 1.0, None, None, g, {})) is c1
    c2 = make_checker(p, clearance=2.0)
    assert c2 is not c1 and c2._feat is c1._feat and c2.clearance == 2.0
    # a writeable grid gets its own checker, as before
    w = load_map(ARENA)
    assert make_checker(Problem("c", 49.0, (10.5, 10.5), (30.5, 30.5), 1.0, None, None, w, {})) is not \
        make_checker(Problem("d", 49.0, (10.5, 10.5), (30.5, 30.5), 1.0, None, None, w, {}))


def _arena_planner(origin=(1.0, -2.0, 0.5), res=0.2, **kw):
    mp = MapPlanner(NodeSettings(planner="astar", **kw))
    g = load_map(ARENA)
    m = mp.set_map(GridMessage.from_blocked(g, res, origin))
    return mp, m, g


def test_core_answers_every_bad_request_with_its_reason():
    mp, m, g = _arena_planner()
    assert "nothing received on /map" in MapPlanner(NodeSettings(planner="astar")).plan((0, 0), (1, 1)).reason
    f = m.frame
    free_pt = f.to_map([[12 * 0.2 + 0.1, 20 * 0.2 + 0.1]])[0]
    r, c = np.argwhere(g)[100]
    wall = f.to_map([[c * 0.2 + 0.1, r * 0.2 + 0.1]])[0]
    cases = {"off the map": ((100.0, 100.0), free_pt, "", ""),
             "not a finite position": ((float("nan"), 0.0), free_pt, "", ""),
             "inside an obstacle": (wall, free_pt, "", ""),
             "in frame 'odom'": (free_pt, free_pt, "", "odom"),
             "no start": (None, free_pt, "", "")}
    for expected, (s, t, fs, ft) in cases.items():
        ans = mp.plan(s, t, fs, ft)
        assert not ans.success and expected in ans.reason, (expected, ans.reason)


def test_core_path_is_valid_in_the_map_frame_and_map_update_takes_effect():
    mp, m, g = _arena_planner()
    f = m.frame
    s, t = f.to_map([[9 * 0.2 + 0.1, 9 * 0.2 + 0.1], [39 * 0.2 + 0.1, 39 * 0.2 + 0.1]])
    ans = mp.plan(s, t, "map", "map")
    assert ans.success, ans.reason
    assert np.allclose(ans.path[0], s) and np.allclose(ans.path[-1], t)
    prob = Problem("x", f.world_size, tuple(f.to_world([s])[0]), tuple(f.to_world([t])[0]), 0.3, None, None, g, {})
    chk = check_path(prob, f.to_world(ans.path))
    assert chk.valid and chk.cost == pytest.approx(ans.cost)
    # a new map blocks the goal: the next request says so
    g2 = g.copy()
    g2[37:42, 37:42] = True
    mp.set_map(GridMessage.from_blocked(g2, 0.2, (1.0, -2.0, 0.5)))
    assert "inside an obstacle" in mp.plan(s, t).reason
    # a bad map leaves no map (never a plan on the old one)
    with pytest.raises(ValueError, match="resolution"):
        mp.set_map(GridMessage.from_blocked(g, 0.0, (0, 0, 0)))
    assert "refused" in mp.plan(s, t).reason
    # settings: a clearance too large for the start, a bad planner refused without change
    mp.set_map(GridMessage.from_blocked(g, 0.2, (1.0, -2.0, 0.5)))
    mp.update(clearance=1.5)
    assert "closer than the clearance 1.5" in mp.plan(s, t).reason
    with pytest.raises(ValueError, match="unknown planner"):
        mp.update(planner="nope")
    with pytest.raises(ValueError, match="clearance"):
        mp.update(clearance=-1.0)
    assert mp.settings.planner == "astar" and mp.settings.clearance == 1.5


def test_missing_ros_is_one_line():
    code = ("import sys; sys.modules['rclpy'] = None; from ppnet.cli import main; sys.exit(main(['ros2']))")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0 and "pip install 'ppnet[ros2]'" in p.stderr


def test_info_is_json_even_with_non_finite_extras():
    import json

    from ppnet.ros2.planning import Answer

    ans = Answer(3, "make_plan", np.zeros((0, 2)), "no path found",
                 extras={"cost_raw": float("inf"), "n": np.int64(4), "v": np.array([1.0, np.nan]), "o": object()})
    d = json.loads(ans.info("ppnet_astar", 1))
    assert d["extras"]["cost_raw"] is None and d["extras"]["n"] == 4 and d["extras"]["v"] == [1.0, None]
    assert d["cost"] is None and d["reason"] == "no path found" and not d["success"]


@pytest.mark.parametrize("model", ["ppnet-c1", "ppnet-large"])  # a pooled view, a clearance view
def test_planner_keeps_a_frozen_maps_view(model):
    from ppnet.planners.ppnet.planner import PPNetPlanner

    planner = PPNetPlanner(model=model)
    g = load_map(ARENA)
    frozen = freeze_grid(g)
    p = Problem("a", 49.0, (10.5, 10.5), (30.5, 30.5), 1.0, None, None, frozen, {})
    q = Problem("b", 49.0, (12.5, 10.5), (35.5, 30.5), 1.0, None, None, frozen, {})
    n = planner.view_size(p)
    v = planner.view_grid(p, n)
    assert planner.view_grid(q, n) is v and not v.flags.writeable
    plain = Problem("c", 49.0, (10.5, 10.5), (30.5, 30.5), 1.0, None, None, g, {})
    assert np.array_equal(planner.view_grid(plain, n), v) and planner.view_grid(plain, n) is not v
    assert planner.plan(p).cost == pytest.approx(planner.plan(plain).cost)
