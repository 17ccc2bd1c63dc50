"""The node ``ppnet_planner`` end to end: a subprocess (``ppnet ros2``), real rclpy, real middleware
(Fast DDS), traffic kept on this machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST) in this test
process's own ROS_DOMAIN_ID. A client node here publishes the maps, calls the service, sets
parameters and reads /plan and /ppnet_planner/info."""

import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from ppnet.ros2.node import localhost_env

os.environ.update(localhost_env(1 + os.getpid() % 100))  # before rclpy reads it; the node inherits it
rclpy = pytest.importorskip("rclpy")

from ppnet.geometry.validity import check_path  # noqa: E402
from ppnet.maps import MapFrame, load_map, pad_square, read_grid, save_map_png  # noqa: E402
from ppnet.problem import Problem, ProblemError, map_problem  # noqa: E402
from ppnet.ros2.convert import GridMessage, yaw_from_quaternion  # noqa: E402

ARENA = Path(__file__).parent / "data" / "movingai" / "arena.map"
RES = 0.2  # m per cell of the test maps
CLEARANCE = 0.3  # the node's default, m


@pytest.fixture(scope="module")
def ros(tmp_path_factory):
    from ppnet.ros2.client import PlanClient

    log_path = tmp_path_factory.mktemp("ros2") / "node.log"
    log = open(log_path, "w")
    proc = subprocess.Popen([sys.executable, "-m", "ppnet.cli", "ros2"], stdout=log, stderr=subprocess.STDOUT)
    client = PlanClient("ppnet_test_client")
    try:
        client.wait_for_node()
        client.proc = proc
        yield client
        assert proc.poll() is None, f"the node died: {log_path.read_text()[-2000:]}"
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            rc = proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            rc = proc.wait()
        client.close()
        log.close()
    text = log_path.read_text()
    assert rc == 0 and "Traceback" not in text, text[-3000:]


def _maps(tmp_path):
    """Two ROS maps as map_server would load them (YAML + image): the MovingAI arena at the origin,
    and a wider (non-square) arena, one room more, with an origin offset and yaw. -> [(yaml, blocked (H, W), origin)]"""
    arena = read_grid(ARENA)
    wide = np.hstack([arena, arena[:, :21]])
    wide[15:35, 47:52] = False  # a wide door between the two halves
    out = []
    for name, grid, origin in (("arena", arena, (0.0, 0.0, 0.0)), ("wide", wide, (-3.2, 1.5, 0.7))):
        save_map_png(tmp_path / f"{name}.png", grid)
        yaml = tmp_path / f"{name}.yaml"
        yaml.write_text(f"image: {name}.png\nresolution: {RES}\norigin: [{origin[0]}, {origin[1]}, {origin[2]}]\n"
                        f"occupied_thresh: 0.65\nfree_thresh: 0.25\nnegate: 0\n")
        out.append((yaml, read_grid(yaml), origin))
    return out


def _frame(blocked, origin) -> MapFrame:
    return MapFrame(RES, origin[:2], origin[2], blocked.shape[1], blocked.shape[0])


def _free_points(blocked, origin, rng, k):
    """k map-frame points at free cell centres."""
    cells = np.argwhere(~blocked)[rng.integers(int((~blocked).sum()), size=k)]
    return _frame(blocked, origin).to_map((cells[:, ::-1] + 0.5) * RES)


def _problem(blocked, origin, start, goal, clearance=CLEARANCE) -> Problem:
    """The test's own world problem of map-frame start and goal on a grid it published."""
    f = _frame(blocked, origin)
    s, g = f.to_world([start, goal])
    return Problem("t", f.world_size, tuple(s), tuple(g), clearance, None, None, pad_square(blocked), {})


def test_no_map_yet(ros):
    path, info, _ = ros.make_plan((1.0, 1.0), (2.0, 2.0))
    assert len(path) == 0 and "nothing received on /map" in info["reason"]


def test_make_plan_matches_ppnet_plan(ros, tmp_path):
    from ppnet.bench.run import run_planner
    from ppnet.bench.settings import RunConfig

    rng = np.random.default_rng(0)
    for yaml, blocked, origin in _maps(tmp_path):
        info = ros.publish_map(GridMessage.from_blocked(blocked, RES, origin))
        assert info["accepted"], info
        candidates = []
        for s, g in zip(_free_points(blocked, origin, rng, 40), _free_points(blocked, origin, rng, 40)):
            try:
                candidates.append((s, g, map_problem(yaml, s, g, CLEARANCE)))  # what `ppnet plan --map` solves
            except ProblemError:
                continue  # start or goal too close to a wall: not a case for the comparison
            if len(candidates) == 8:
                break
        rows = run_planner("ppnet_astar", [c[2] for c in candidates], RunConfig(), progress=False)
        done = 0
        for (s, g, problem), row in zip(candidates, rows):
            if not row.success:
                continue
            path, info, msg = ros.make_plan(s, g)
            assert info["success"], info["reason"]
            assert msg.header.frame_id == "map" and len(msg.poses) == len(path)
            assert np.allclose(path[0], s) and np.allclose(path[-1], g)
            chk = check_path(problem, problem.frame.to_world(path))  # the ROS map as ppnet reads its YAML
            assert chk.valid, chk.reason
            assert chk.cost <= 1.02 * row.cost and row.cost <= 1.02 * chk.cost, (chk.cost, row.cost)
            q = msg.poses[0].pose.orientation  # facing along the first segment
            yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w)
            d = path[1] - path[0]
            assert math.isclose(math.remainder(yaw - math.atan2(d[1], d[0]), math.tau), 0.0, abs_tol=1e-6)
            done += 1
        assert done >= 4, f"only {done} comparable problems on {yaml.name}"


def test_rviz_initialpose_goal_pose_to_plan(ros, tmp_path):
    yaml, blocked, origin = _maps(tmp_path)[1]
    ros.publish_map(GridMessage.from_blocked(blocked, RES, origin))
    f = _frame(blocked, origin)
    s, g = f.to_map([[9 * RES + 0.1, 9 * RES + 0.1], [39 * RES + 0.1, 39 * RES + 0.1]])
    ros.send_initial_pose(s)
    ros.ex.spin_once(timeout_sec=0.5)
    time.sleep(0.5)  # the start must be there before the goal
    n, k = len(ros.plans), len(ros.infos)
    ros.send_goal_pose(g)
    info = ros.info_after(k, "plan")
    ros.spin_until(lambda: len(ros.plans) > n)
    assert info["source"] == "goal_pose" and info["success"], info["reason"]
    from ppnet.ros2.node import path_xy

    path = path_xy(ros.plans[-1])
    assert ros.plans[-1].header.frame_id == "map"
    chk = check_path(map_problem(yaml, s, g, CLEARANCE), f.to_world(path))
    assert chk.valid and chk.cost == pytest.approx(info["cost"]), chk.reason


def test_parameters_while_running(ros, tmp_path):
    yaml, blocked, origin = _maps(tmp_path)[0]
    ros.publish_map(GridMessage.from_blocked(blocked, RES, origin))
    # a start 2 cells (0.4 m) from the arena's outer wall: fine at 0.3 m, too close at 0.5 m
    s, g = _frame(blocked, origin).to_map([[3.0 * RES, 10.5 * RES], [40.0 * RES, 12.0 * RES]])
    assert ros.make_plan(s, g)[1]["success"]
    [res] = ros.set_params(clearance=0.5)
    assert res.successful and ros.get_param("clearance") == 0.5
    info = ros.make_plan(s, g)[1]
    assert not info["success"] and "closer than the clearance 0.5" in info["reason"], info
    bad = ros.set_params(clearance=-1.0) + ros.set_params(planner="no_such_planner") + ros.set_params(
        occupied_thresh=0)
    assert not any(r.successful for r in bad) and "unknown planner" in bad[1].reason
    [res] = ros.set_params(clearance=0.3, planner="astar")[:1]
    assert res.successful and ros.get_param("planner") == "astar"
    info = ros.make_plan(s, g)[1]
    assert info["success"] and info["planner"] == "astar"
    assert ros.set_params(planner="ppnet_astar")[0].successful


def test_bad_maps_keep_it_serving(ros, tmp_path):
    yaml, blocked, origin = _maps(tmp_path)[0]
    s, g = _frame(blocked, origin).to_map([[10.5 * RES, 10.5 * RES], [40.0 * RES, 12.0 * RES]])
    good = GridMessage.from_blocked(blocked, RES, origin)
    for bad, why in ((GridMessage.from_blocked(blocked, 0.0, origin), "resolution"),
                     (GridMessage("map", RES, (0, 0), (0, 0, 0, 1), 0, 0, np.zeros(0, np.int8)), "empty"),
                     (GridMessage("map", RES, (0, 0), (0, 0, 0, 1), 5, 5, np.zeros(7, np.int8)), "7 cells")):
        info = ros.publish_map(bad)
        assert not info["accepted"] and why in info["reason"], info
        path, info, _ = ros.make_plan(s, g)
        assert len(path) == 0 and "refused" in info["reason"], info
    assert ros.publish_map(good)["accepted"]
    assert ros.make_plan(s, g)[1]["success"]


def test_robustness_loop_and_map_update(ros, tmp_path):
    """1,000 seeded requests, 3 in 7 of them bad (200 with ppnet_astar, 800 with astar): each answered, never a path that fails the exact
    check on the map the test published; a map update half-way takes effect at once."""
    yaml, blocked, _ = _maps(tmp_path)[0]
    origin = (4.0, -7.5, -2.0)  # the arena turned and moved
    assert ros.set_params(planner="ppnet_astar")[0].successful  # the default for 200 requests, then grid A*
    ros.publish_map(GridMessage.from_blocked(blocked, RES, origin))
    f = _frame(blocked, origin)
    rng = np.random.default_rng(24)
    walls = np.argwhere(blocked)
    ex_lo, ex_hi = f.to_map([[0, 0], [f.width * RES, f.height * RES]]).min(0) - 5, f.to_map(
        [[0, 0], [f.width * RES, f.height * RES]]).max(0) + 5
    block = (slice(20, 30), slice(20, 30))  # rows, cols blocked by the update
    probe = f.to_map([[25 * RES, 25 * RES]])[0]  # free before the update, inside the block after
    assert not blocked[25, 25]
    def clear_points(blocked):  # free points at least the clearance from every wall (by the test's own checker)
        from ppnet.geometry.validity import make_checker

        pts = _free_points(blocked, origin, rng, 400)
        chk = make_checker(_problem(blocked, origin, pts[0], pts[1]))
        return pts[chk.point_clearance(f.to_world(pts)) >= CLEARANCE + 0.01]

    counts = {}
    clear = clear_points(blocked)
    t0 = time.monotonic()
    for i in range(1000):
        if i == 200:
            assert ros.set_params(planner="astar")[0].successful  # a fast planner for the other 800
        if i == 500:
            blocked = blocked.copy()
            blocked[block] = True
            assert ros.publish_map(GridMessage.from_blocked(blocked, RES, origin))["accepted"]
            clear = clear_points(blocked)
            info = ros.make_plan(probe, clear[0])[1]
            assert "inside an obstacle" in info["reason"], info
        kind = rng.choice(["good", "good", "any", "off", "wall", "nan", "frame"])
        s, g = _free_points(blocked, origin, rng, 2) if kind == "any" else clear[rng.integers(len(clear), size=2)]
        sf = gf = "map"
        expect = None
        if kind == "off":
            p = rng.uniform(ex_lo - 20, ex_hi + 20)
            while f.in_image(f.to_world([p]))[0]:
                p = rng.uniform(ex_lo - 20, ex_hi + 20)
            s, expect = p, "off the map"
        elif kind == "wall":
            r, c = walls[rng.integers(len(walls))]
            g, expect = f.to_map([[(c + 0.5) * RES, (r + 0.5) * RES]])[0], "inside an obstacle"
        elif kind == "nan":
            s, expect = np.array([rng.choice([np.nan, np.inf, -np.inf]), s[1]]), "not a finite position"
        elif kind == "frame":
            gf, expect = str(rng.choice(["odom", "base_link", "world"])), "in frame"
        path, info, _ = ros.make_plan(s, g, sf, gf)
        counts[kind, bool(len(path))] = counts.get((kind, bool(len(path))), 0) + 1
        assert info["success"] == (len(path) > 0)
        if expect is not None:
            assert len(path) == 0 and expect in info["reason"], (kind, info)
        elif len(path):
            chk = check_path(_problem(blocked, origin, s, g), f.to_world(path))
            assert chk.valid, (i, chk.reason)
        else:
            assert info["reason"], info
    assert counts.get(("good", True), 0) >= 0.95 * (counts.get(("good", True), 0) + counts.get(("good", False), 0))
    assert counts.get(("any", True), 0) > 0 and counts.get(("any", False), 0) > 0, counts
    assert ros.proc.poll() is None
    s, g = f.to_map([[9 * RES + 0.1, 9 * RES + 0.1], [39 * RES + 0.1, 39 * RES + 0.1]])
    path, info, _ = ros.make_plan(s, g)
    assert info["success"] and check_path(_problem(blocked, origin, s, g), f.to_world(path)).valid
    print(f"1000 requests in {time.monotonic() - t0:.1f} s: {counts}")
    assert ros.set_params(planner="ppnet_astar")[0].successful
