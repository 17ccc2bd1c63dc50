"""The ROS 2 node's service round trip beside the same planner in-process, on the same problems.

    .venv/bin/python benchmarks/bench_ros2.py [--requests 100] [--planner ppnet_astar] [--out out/bench_ros2]
        [--figure docs/ros2_path.png] [--maps arena,rooms256,rooms1024]

Starts ``ppnet ros2`` as a subprocess (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, a domain of its
own), publishes each map on /map and calls /ppnet_planner/make_plan from a client node in this
process, one request at a time. Maps: the MovingAI arena (49 px at 0.2 m, clearance 0.3 m) and
rooms maps of the scaling suite at 256 and 1024 px (0.195 m per cell, clearance 1 m). Problems:
start and goal drawn uniformly among points at least the clearance from every wall (seeded),
the same list for both sides. Per map:

* round trip: request sent -> response received, in the client (median / p95);
* in-process: the same planner object kind (same options) calling ``plan(problem)`` on the same
  problems, on the same frozen grid (the checker and distance field built once, as in the node);
* node core: ``MapPlanner.plan`` in-process (checks, planning, exact re-check, map-frame path):
  round trip - node core = messages + middleware;
* first request after the map: the node's map preparation (on arrival) and its first round trip,
  beside the in-process first plan on a fresh frozen grid (checker and fields built then).

Also reads /proc/net/dev before and after: the bytes each interface carried while the node ran.
Writes DIR/bench_ros2.json and DIR/bench_ros2.md; prints the table.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np


def net_dev() -> dict[str, tuple[int, int]]:
    """{interface: (rx bytes, tx bytes)} from /proc/net/dev."""
    out = {}
    for line in Path("/proc/net/dev").read_text().splitlines()[2:]:
        name, _, rest = line.partition(":")
        f = rest.split()
        out[name.strip()] = (int(f[0]), int(f[8]))
    return out


def bench_maps(names):
    """[(name, blocked (H, W) image order, resolution m, origin (x, y, yaw), clearance m)]."""
    from ppnet.data.mapsuites import SCALING_PX, scaled_map
    from ppnet.maps import read_grid

    out = []
    for name in names:
        if name == "arena":
            arena = Path(__file__).resolve().parents[1] / "tests" / "data" / "movingai" / "arena.map"
            out.append((name, read_grid(arena), 0.2, (0.0, 0.0, 0.0), 0.3))
        elif name.startswith("rooms"):
            side = int(name[len("rooms"):])
            grid, _ = scaled_map("rooms", np.random.default_rng([7, side]), side, 1.0)
            out.append((name, grid, SCALING_PX, (-10.0, 5.0, 0.3), 1.0))
        else:
            raise ValueError(f"unknown map {name!r}: arena, rooms256, rooms1024")
    return out


def draw_points(pm, clearance, rng, k):
    """k pairs of map-frame points at least the clearance from every wall."""
    from ppnet.geometry.validity import make_checker

    f = pm.frame
    chk = make_checker(pm.problem("draw", (0.0, 0.0), (0.0, 0.0), clearance))
    pts = np.zeros((0, 2))
    while len(pts) < 2 * k:
        w = rng.uniform(0, [f.width * f.resolution, f.height * f.resolution], (4 * k, 2))
        pts = np.vstack([pts, w[chk.point_clearance(w) >= clearance + 1e-6]])
    m = f.to_map(pts[:2 * k])
    return list(zip(m[:k], m[k:2 * k]))


ECHO = """
import rclpy
from nav_msgs.srv import GetPlan
rclpy.init()
node = rclpy.create_node("bench_echo")
node.create_service(GetPlan, "/bench_echo", lambda req, resp: resp)
try:
    rclpy.spin(node)
except BaseException:
    pass
"""


def echo_floor(client, k: int) -> dict:
    """Round trips of an empty GetPlan to a bare rclpy service in another process: the floor
    (rclpy + Fast DDS + two processes) on this machine, now."""
    from nav_msgs.srv import GetPlan

    proc = subprocess.Popen([sys.executable, "-c", ECHO])
    try:
        cli = client.node.create_client(GetPlan, "/bench_echo")
        assert cli.wait_for_service(timeout_sec=60)
        req, ms = GetPlan.Request(), []
        for _ in range(k + 5):
            t0 = time.perf_counter()
            client.call(cli, req)
            ms.append((time.perf_counter() - t0) * 1e3)
        return stats(ms[5:])
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(30)


def stats(ms) -> dict:
    a = np.asarray(ms, dtype=float)
    return {"median": float(np.median(a)), "p95": float(np.percentile(a, 95)), "n": int(len(a))}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--requests", type=int, default=100)
    ap.add_argument("--planner", default="ppnet_astar")
    ap.add_argument("--maps", default="arena,rooms256,rooms1024")
    ap.add_argument("--out", type=Path, default=Path("out/bench_ros2"))
    ap.add_argument("--figure", type=Path, default=None, help="draw the wide arena's path from the messages here")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()

    from ppnet.ros2.node import localhost_env

    os.environ.update(localhost_env(1 + os.getpid() % 100))
    from ppnet.geometry.validity import freeze_grid
    from ppnet.maps import pad_square
    from ppnet.ros2.client import PlanClient
    from ppnet.ros2.convert import GridMessage, path_poses
    from ppnet.ros2.planning import MapPlanner, NodeSettings, build_planner, prepare_map

    a.out.mkdir(parents=True, exist_ok=True)
    maps = bench_maps([m.strip() for m in a.maps.split(",") if m.strip()])
    uptime = Path("/proc/loadavg").read_text().split()[:3]
    net0 = net_dev()
    log = open(a.out / "node.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "ppnet.cli", "ros2", "--ros-args", "-p", f"planner:={a.planner}"],
                            stdout=log, stderr=subprocess.STDOUT)
    rows = []
    client = PlanClient("ppnet_bench_client", plans=False)
    try:
        client.wait_for_node()
        for name, blocked, res, origin, clearance in maps:
            gm = GridMessage.from_blocked(blocked, res, origin)
            pm = prepare_map(gm, 65, clearance)
            pairs = draw_points(pm, clearance, np.random.default_rng([a.seed, len(name)]), a.requests + 1)
            # in-process: a new planner on the same problems, a fresh frozen grid (first plan: models and checker cold)
            planner = build_planner(NodeSettings(planner=a.planner, clearance=clearance))
            grid = freeze_grid(pad_square(blocked))
            f = pm.frame
            probs = [pm.problem(i, *f.to_world([s, g]).tolist(), clearance) for i, (s, g) in enumerate(pairs)]
            for p in probs:
                p.grid = grid
            t0 = time.perf_counter()
            first = planner.plan(probs[0])
            inproc_first = (time.perf_counter() - t0) * 1e3
            core = MapPlanner(NodeSettings(planner=a.planner, clearance=clearance))
            core.set_map(gm)
            core.plan(*pairs[0])
            # the node
            assert client.set_params(clearance=clearance)[0].successful
            t0 = time.perf_counter()
            info = client.publish_map(gm)
            map_s = time.perf_counter() - t0
            assert info["accepted"], info
            prep_ms = float(info["prepare_ms"])
            client.make_plan(*pairs[0])
            node_first = client.last_call_s * 1e3
            # interleaved, problem by problem: node round trip, in-process plan, node core in-process
            rt, node_ok, node_total, node_cost, node_msg, verts = [], 0, [], [], [], []
            inproc, inproc_ok, inproc_cost, core_ms = [], 0, [], []
            for (s, g), p in zip(pairs[1:], probs[1:]):
                path, info, _ = client.make_plan(s, g)
                rt.append(client.last_call_s * 1e3)
                node_ok += info["success"]
                node_total.append(info["total_ms"])
                node_msg.append(info["message_ms"])
                verts.append(info["vertices"])
                node_cost.append(info["cost"] if info["success"] else float("inf"))
                t0 = time.perf_counter()
                r = planner.plan(p)
                inproc.append((time.perf_counter() - t0) * 1e3)
                inproc_ok += r.success
                inproc_cost.append(r.cost)
                t0 = time.perf_counter()
                core.plan(s, g)
                core_ms.append((time.perf_counter() - t0) * 1e3)
            same = float(np.mean([abs(x - y) <= 1e-6 * max(1.0, y) or x == y for x, y in zip(node_cost, inproc_cost)]))
            row = {"map": name, "side": int(max(blocked.shape)), "resolution": res, "clearance": clearance,
                   "planner": a.planner, "requests": len(rt), "solved_node": node_ok, "solved_inproc": inproc_ok,
                   "same_cost_fraction": same, "round_trip_ms": stats(rt), "inproc_ms": stats(inproc),
                   "node_core_ms": stats(core_ms), "node_total_ms_in_node": stats(node_total),
                   "path_message_ms_in_node": stats(node_msg), "vertices_median": float(np.median(verts)),
                   "overhead_median_ms": float(np.median(rt) - np.median(inproc)),
                   "ratio_median": float(np.median(rt) / np.median(inproc)),
                   "messages_middleware_median_ms": float(np.median(rt) - np.median(core_ms)),
                   "first": {"map_prepare_ms_in_node": prep_ms, "map_publish_to_ready_ms": map_s * 1e3,
                             "node_first_round_trip_ms": node_first, "inproc_first_plan_ms": inproc_first,
                             "inproc_first_success": bool(first.success)}}
            rows.append(row)
            print(json.dumps(row), flush=True)
        floor = echo_floor(client, a.requests)
        print(f"floor: empty GetPlan round trip to a bare rclpy service {floor}", flush=True)
        if a.figure is not None:
            figure(client, a.figure, a.planner)
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
        client.close()
        log.close()
    net1 = net_dev()
    net = {k: [net1[k][0] - net0[k][0], net1[k][1] - net0[k][1]] for k in net1 if k in net0}
    meta = {"echo_floor_ms": floor, "loadavg_start": uptime, "loadavg_end": Path("/proc/loadavg").read_text().split()[:3],
            "net_bytes_rx_tx": net, "cpu_count": os.cpu_count(), "requests": a.requests}
    (a.out / "bench_ros2.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1) + "\n")
    lines = ["| map | side px | planner | solved node / in-process | round trip median / p95 ms | in-process "
             "median / p95 ms | overhead median ms (ratio) | of which messages + middleware ms | first request: "
             "map prepare ms, node round trip ms, in-process ms |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['map']} | {r['side']} | {r['planner']} | {r['solved_node']} / {r['solved_inproc']} of "
                     f"{r['requests']} | {r['round_trip_ms']['median']:.2f} / {r['round_trip_ms']['p95']:.2f} | "
                     f"{r['inproc_ms']['median']:.2f} / {r['inproc_ms']['p95']:.2f} | "
                     f"{r['overhead_median_ms']:.2f} ({r['ratio_median']:.2f} x) | "
                     f"{r['messages_middleware_median_ms']:.2f} | {r['first']['map_prepare_ms_in_node']:.1f}, "
                     f"{r['first']['node_first_round_trip_ms']:.1f}, {r['first']['inproc_first_plan_ms']:.1f} |")
    lines.append("")
    lines.append(f"Floor (an empty GetPlan to a bare rclpy service, another process): median "
                 f"{floor['median']:.2f} ms, p95 {floor['p95']:.2f} ms.")
    lines.append(f"load average at start {' '.join(uptime)}, at end {' '.join(meta['loadavg_end'])}; "
                 f"{os.cpu_count()} CPUs; bytes (rx, tx) per interface while the node ran: {net}")
    (a.out / "bench_ros2.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


def figure(client, out: Path, planner: str) -> None:
    """The wide arena of the tests (a door to a second room, origin offset and yaw) with a path drawn
    from the node's Path message."""
    from ppnet.maps import read_grid
    from ppnet.ros2.convert import GridMessage, yaw_from_quaternion
    from ppnet.ros2.figure import draw_map_path

    arena = read_grid(Path(__file__).resolve().parents[1] / "tests" / "data" / "movingai" / "arena.map")
    wide = np.hstack([arena, arena[:, :21]])
    wide[15:35, 47:52] = False
    origin = (-3.2, 1.5, 0.7)
    gm = GridMessage.from_blocked(wide, 0.2, origin)
    assert client.set_params(clearance=0.3)[0].successful
    assert client.publish_map(gm)["accepted"]
    from ppnet.maps import MapFrame

    f = MapFrame(0.2, origin[:2], origin[2], wide.shape[1], wide.shape[0])
    s, g = f.to_map([[1.1, 8.9], [12.5, 1.1]])
    _, info, msg = client.make_plan(s, g)
    poses = np.array([[p.pose.position.x, p.pose.position.y,
                       yaw_from_quaternion(p.pose.orientation.x, p.pose.orientation.y, p.pose.orientation.z,
                                           p.pose.orientation.w)] for p in msg.poses])
    title = (f"ppnet_planner ({planner}) on /map: {gm.width} x {gm.height} cells of {gm.resolution} m, origin "
             f"({origin[0]}, {origin[1]}), yaw {origin[2]} rad; clearance 0.3 m\n"
             f"nav_msgs/Path from /ppnet_planner/make_plan: cost {info['cost']:.2f} m, {len(poses)} poses "
             f"(drawn from the messages, map frame)")
    out.parent.mkdir(parents=True, exist_ok=True)
    draw_map_path(out, gm, poses, title)
    print(f"wrote {out}: {info['reason'] or 'path'} cost {info['cost']}")


if __name__ == "__main__":
    sys.exit(main())
