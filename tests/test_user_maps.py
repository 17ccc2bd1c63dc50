"""Users' own maps: ROS map_server YAML + image (frame, thresholds, CLI in the map frame), MovingAI
.map / .scen (problem sets, buckets in benchmark summaries), outputs (JSON, CSV, PNG), bad input."""

import heapq
import json
import math
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from ppnet.cli import main
from ppnet.geometry.validity import check_path
from ppnet.maps import MapError, MapFrame, RosMapYaml, load_map, load_ros_map, ros_free
from ppnet.problem import ProblemError, map_problem
from ppnet.scenario import DEFAULT_CLEARANCE, read_scenario

DATA = Path(__file__).resolve().parent / "data" / "movingai"


# ----------------------------------------------------------------------------- frame


def test_frame_round_trip_and_ros_conventions():
    rng = np.random.default_rng(0)
    for yaw in (0.0, 0.7, -2.5, math.pi / 2):
        f = MapFrame(0.05, (-3.2, 1.7), yaw, 120, 80)
        assert f.world_size == pytest.approx(120 * 0.05)
        pts = rng.uniform(-10, 10, size=(50, 2))
        assert np.allclose(f.to_map(f.to_world(pts)), pts, atol=1e-12)
        assert np.allclose(f.to_world(f.to_map(pts)), pts, atol=1e-12)
        # the origin is the image's lower-left corner: world (0, H res)
        assert np.allclose(f.to_world([f.origin]), [[0.0, 80 * 0.05]], atol=1e-12)
        # cell (row r, col c) has its centre at origin + R(yaw) ((c + 1/2) res, (H - 1 - r + 1/2) res)
        r, c = 10, 33
        u, v = (c + 0.5) * 0.05, (80 - 1 - r + 0.5) * 0.05
        want = np.array(f.origin) + [math.cos(yaw) * u - math.sin(yaw) * v, math.sin(yaw) * u + math.cos(yaw) * v]
        assert np.allclose(f.to_map([[(c + 0.5) * 0.05, (r + 0.5) * 0.05]])[0], want, atol=1e-12)
        # lengths are the same in both frames
        a, b = f.to_world(pts[:2])
        assert np.linalg.norm(a - b) == pytest.approx(np.linalg.norm(pts[0] - pts[1]))
    f = MapFrame(0.1, (0.0, 0.0), 0.0, 30, 20)
    assert f.in_image(f.to_world([[0.0, 0.0], [3.0, 2.0], [3.01, 1.0], [1.0, -0.01]])).tolist() == [True, True, False, False]
    assert MapFrame.from_dict(f.to_dict()) == f


# ----------------------------------------------------------------------------- pixels


def _gray(values) -> np.ndarray:
    v = np.asarray(values, dtype=np.uint8).reshape(1, -1)
    return np.repeat(v[..., None], 3, axis=2)


def test_thresholds_negate_and_modes_follow_map_server():
    vals = [0, 50, 100, 205, 250, 254, 255]  # p = (255 - v) / 255: 1, .80, .61, .196078, .02, .004, 0
    info = RosMapYaml("x.pgm", 0.05, occupied_thresh=0.65, free_thresh=0.196)
    # 205, map_saver's "unknown", sits just above free_thresh 0.196: unknown, so blocked
    assert ros_free(_gray(vals), info)[0].tolist() == [False, False, False, False, True, True, True]
    neg = RosMapYaml("x.pgm", 0.05, negate=True, occupied_thresh=0.65, free_thresh=0.196)  # p = v / 255
    assert ros_free(_gray(vals), neg)[0].tolist() == [True, False, False, False, False, False, False]
    loose = RosMapYaml("x.pgm", 0.05, occupied_thresh=0.9, free_thresh=0.7)
    assert ros_free(_gray(vals), loose)[0].tolist() == [False, False, True, True, True, True, True]
    # alpha: trinary averages it in with the colour; scale makes a pixel that is not opaque unknown
    rgba = np.array([[[255, 255, 255, 255], [255, 255, 255, 0], [255, 255, 255, 128]]], dtype=np.uint8)
    assert ros_free(rgba, RosMapYaml("x.png", 1.0))[0].tolist() == [True, False, True]  # p = 0, .25, .125
    assert ros_free(rgba, RosMapYaml("x.png", 1.0, mode="scale"))[0].tolist() == [True, False, False]
    # raw: the gray value is the occupancy in percent, > 100 unknown; negate ignored
    raw = RosMapYaml("x.pgm", 1.0, mode="raw", negate=True, occupied_thresh=0.65, free_thresh=0.25)
    assert ros_free(_gray([0, 24, 25, 100, 101, 255]), raw)[0].tolist() == [True, True, False, False, False, False]


def _write_ros(folder: Path, img: np.ndarray, name="floor", image_name=None, **fields) -> Path:
    image_name = image_name or f"{name}.pgm"
    Image.fromarray(img).save(folder / image_name)
    lines = [f"image: {image_name}", f"resolution: {fields.pop('resolution', 0.1)}"]
    lines += [f"{k}: {json.dumps(v)}" for k, v in fields.items()]
    (folder / f"{name}.yaml").write_text("\n".join(lines) + "\n")
    return folder / f"{name}.yaml"


def _door_image() -> np.ndarray:
    """60 rows x 100 columns at 0.1 m: a wall at columns 48-51 with a 1 m door (rows 25-34),
    an unknown (205) patch at the top left."""
    img = np.full((60, 100), 254, np.uint8)
    img[:, 48:52] = 0
    img[25:35, 48:52] = 254
    img[0:5, 0:10] = 205
    return img


def test_load_ros_map_pgm_and_png(tmp_path):
    y = _write_ros(tmp_path, _door_image(), origin=[-2.0, -1.0, 0.0], negate=0, occupied_thresh=0.65,
                   free_thresh=0.196)
    grid, frame = load_ros_map(y)
    assert grid.shape == (100, 100) and grid[60:].all()  # padded at the bottom, blocked
    assert frame == MapFrame(0.1, (-2.0, -1.0), 0.0, 100, 60) and frame.world_size == pytest.approx(10.0)
    assert grid[0:5, 0:10].all() and not grid[5, 0] and grid[10, 50] and not grid[30, 50]
    assert np.array_equal(load_map(y), grid)  # a YAML is a map file like any other (world units)
    rgba = np.zeros((20, 30, 4), np.uint8)
    rgba[..., :3] = 255
    rgba[..., 3] = 255
    rgba[5:8, 10:20, :3] = 0
    y2 = _write_ros(tmp_path, rgba, name="rgba", image_name="rgba.png", mode="scale")
    g2, f2 = load_ros_map(y2)
    assert g2.shape == (30, 30) and g2[5:8, 10:20].all() and not g2[:5].any() and g2[20:].all()
    assert (f2.width, f2.height) == (30, 20)


# ----------------------------------------------------------------------------- CLI, map frame


def test_cli_plans_a_ros_map_in_metres_and_writes_json_csv_png(tmp_path, capsys):
    y = _write_ros(tmp_path, _door_image(), origin=[-2.0, -1.0, 0.0])
    out, csv, png = tmp_path / "r.json", tmp_path / "r.csv", tmp_path / "r.png"
    rc = main(["plan", "--map", str(y), "--start", "-1", "2", "--goal", "7", "2.5", "--clearance", "0.3",
               "--planner", "astar", "--out", str(out), "--csv", str(csv), "--png", str(png)])
    assert rc == 0
    printed = json.loads(capsys.readouterr().out)
    rec = json.loads(out.read_text())
    assert rec == printed and rec["success"] and rec["frame"] == "map" and rec["units"] == "m"
    assert rec["path"][0] == pytest.approx([-1.0, 2.0]) and rec["path"][-1] == pytest.approx([7.0, 2.5])
    assert rec["start"] == pytest.approx([-1.0, 2.0]) and rec["clearance"] == 0.3 and rec["no_path"] is False
    # the path goes through the door: map y in [1.5, 2.5] at the wall (map x 2.8 .. 3.2), 0.3 from its jambs
    p = map_problem(y, [-1, 2], [7, 2.5], 0.3)
    assert check_path(p, rec["path_world"]).valid
    assert np.allclose(p.frame.to_map(rec["path_world"]), rec["path"])
    rows = csv.read_text().splitlines()
    assert rows[0] == "x,y" and [[float(v) for v in r.split(",")] for r in rows[1:]] == rec["path"]
    assert rec["cost"] == pytest.approx(sum(math.dist(a, b) for a, b in zip(rec["path"], rec["path"][1:])))
    assert png.stat().st_size > 0


def test_yaw_turns_the_map_frame_only(tmp_path, capsys):
    """The same image under yaw pi/2 and the start / goal turned with it: the same world problem."""
    img = _door_image()
    costs = []
    for yaw, start, goal in ((0.0, (1.0, 3.0), (9.0, 3.5)), (math.pi / 2, (-3.0, 1.0), (-3.5, 9.0))):
        y = _write_ros(tmp_path, img, name=f"yaw{yaw:.2f}", origin=[0.0, 0.0, yaw])
        p = map_problem(y, start, goal, 0.3)
        assert np.allclose(p.start, (1.0, 3.0)) and np.allclose(p.goal, (9.0, 2.5))
        assert main(["plan", "--map", str(y), "--start", *map(str, start), "--goal", *map(str, goal),
                     "--clearance", "0.3", "--planner", "astar"]) == 0
        rec = json.loads(capsys.readouterr().out)
        assert rec["path"][0] == pytest.approx(list(start)) and rec["path"][-1] == pytest.approx(list(goal))
        costs.append(rec["cost"])
    assert costs[0] == pytest.approx(costs[1])


def test_default_planner_is_ppnet_with_the_fallback(tmp_path, capsys):
    y = _write_ros(tmp_path, _door_image(), origin=[-2.0, -1.0, 0.0])
    rc = main(["plan", "--map", str(y), "--start", "-1", "2", "--goal", "7", "2.5", "--clearance", "0.3"])
    rec = json.loads(capsys.readouterr().out)
    assert rc == 0 and rec["planner"] == "ppnet_astar" and rec["success"]
    assert isinstance(rec["fallback_used"], bool) and rec["no_path"] is False and rec["solved_by"]


@pytest.mark.parametrize("yaml_text, image, field", [
    ("image: floor.pgm\norigin: [0, 0, 0]\n", True, "'resolution': missing"),
    ("resolution: 0.1\n", True, "'image': missing"),
    ("image: nowhere.pgm\nresolution: 0.1\n", False, "'image': image file not found"),
    ("image: floor.pgm\nresolution: 0\n", True, "'resolution': must be > 0"),
    ("image: floor.pgm\nresolution: -0.05\n", True, "'resolution': must be > 0"),
    ("image: floor.pgm\nresolution: [0.1\n", True, "malformed YAML at line"),
    ("image: floor.pgm\nresolution: 0.1\norigin: [0, 0]\n", True, "'origin': expected [x, y, yaw]"),
    ("image: floor.pgm\nresolution: 0.1\nfree_thresh: 1.5\n", True, "'free_thresh': must be in [0, 1]"),
    ("image: floor.pgm\nresolution: 0.1\nmode: fancy\n", True, "'mode': expected one of"),
    ("image: floor.pgm\nresolution: 0.1\nresolutoin: 0.2\n", True, "unknown field(s) ['resolutoin']"),
])
def test_cli_bad_ros_yaml_is_one_line_naming_file_and_field(tmp_path, capsys, yaml_text, image, field):
    if image:
        Image.fromarray(_door_image()).save(tmp_path / "floor.pgm")
    y = tmp_path / "floor.yaml"
    y.write_text(yaml_text)
    rc = main(["plan", "--map", str(y), "--start", "1", "1", "--goal", "2", "2", "--clearance", "0.1",
               "--planner", "astar"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1
    assert f"map {y}" in err and field in err, err


@pytest.mark.parametrize("start, message", [
    (["9.5", "1"], "'start': [9.5, 1.0] (map frame, m) is outside the map"),
    (["-2.5", "1"], "'start': [-2.5, 1.0] (map frame, m) is outside the map"),
    (["2.7", "1"], "'start': [2.7, 1] (map frame, m) is 0.100 from an obstacle"),
])
def test_cli_start_off_the_map_or_too_close_is_one_line(tmp_path, capsys, start, message):
    y = _write_ros(tmp_path, _door_image(), origin=[-2.0, -1.0, 0.0])
    rc = main(["plan", "--map", str(y), "--start", *start, "--goal", "7", "2.5", "--clearance", "0.3",
               "--planner", "astar"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and message in err and "floor" in err, err
    with pytest.raises(ProblemError, match="world_size"):
        map_problem(y, [1, 1], [2, 2], 0.3, world_size=50.0)


def test_png_of_a_map_image_keeps_world_units(tmp_path, capsys):
    grid = np.zeros((32, 32), dtype=bool)
    grid[8:24, 14:18] = True
    Image.fromarray(np.where(grid, 0, 255).astype(np.uint8)).save(tmp_path / "m.png")
    rc = main(["plan", "--map", str(tmp_path / "m.png"), "--start", "5", "25", "--goal", "45", "25",
               "--clearance", "1", "--planner", "astar", "--png", str(tmp_path / "a.png"), "--csv",
               str(tmp_path / "a.csv")])
    rec = json.loads(capsys.readouterr().out)
    assert rc == 0 and rec["frame"] == "world" and "path_world" not in rec and rec["path"][0] == [5.0, 25.0]
    assert (tmp_path / "a.png").stat().st_size > 0 and len((tmp_path / "a.csv").read_text().splitlines()) >= 3


# ----------------------------------------------------------------------------- MovingAI


def test_movingai_passable_characters(tmp_path):
    (tmp_path / "c.map").write_text("type octile\nheight 2\nwidth 7\nmap\n.GSTWO@\n.......\n")
    g = load_map(tmp_path / "c.map")
    assert g[0].tolist() == [False, False, False, True, True, True, True]
    assert not g[1].any() and g[2:].all()


MAP = """type octile
height 7
width 8
map
........
........
..@@@@..
..@..@..
..@@@@..
........
........
"""  # an enclosed room (cells (3, 3), (4, 3)) inside a ring of 2-cell corridors


def _scen(tmp_path, lines, map_name="room.map", sub="maps") -> Path:
    (tmp_path / sub).mkdir(exist_ok=True)
    (tmp_path / sub / map_name).write_text(MAP)
    f = tmp_path / sub / "room.map.scen"
    f.write_text("version 1\n" + "".join("\t".join(str(v) for v in row) + "\n" for row in lines))
    return f


def test_scenario_queries_become_problems(tmp_path):
    f = _scen(tmp_path, [(0, "room.map", 8, 7, 0, 0, 7, 0, 7.0), (1, "dao/room.map", 8, 7, 0, 0, 7, 6, 9.48528137)])
    ps = read_scenario(f)
    assert [p.id for p in ps] == [0, 1]
    assert ps[0].world_size == 8.0 and ps[0].grid.shape == (8, 8) and ps[0].grid[7].all()  # padded row
    assert ps[1].start == (0.5, 0.5) and ps[1].goal == (7.5, 6.5) and ps[1].clearance == DEFAULT_CLEARANCE
    assert ps[1].extra == {"bucket": 1, "octile_optimum": 9.48528137, "scenario": "room.map.scen"}
    assert [p.family for p in ps] == ["bucket 0", "bucket 1"]
    assert read_scenario(f, clearance=0.25)[0].clearance == 0.25


@pytest.mark.parametrize("row, message", [
    ((0, "other.map", 8, 7, 0, 0, 7, 0, 7.0), "field 'map': map 'other.map' not found"),
    ((0, "room.map", 9, 7, 0, 0, 7, 0, 7.0), "the scenario says 9 x 7 cells"),
    ((0, "room.map", 8, 7, 2, 2, 7, 0, 7.0), "field 'start': cell (2, 2) is blocked"),
    ((0, "room.map", 8, 7, 0, 0, 8, 0, 7.0), "field 'goal': cell (8, 0) is outside the 8 x 7 map"),
    ((0, "room.map", 8, 7, 0, 0, "x", 0, 7.0), "not a number"),
    ((0, "room.map", 8, 7, 0, 0, 7), "expected 9 fields"),
])
def test_bad_scenario_lines_name_the_line_and_field(tmp_path, row, message):
    f = _scen(tmp_path, [(0, "room.map", 8, 7, 0, 0, 7, 0, 7.0), row])
    with pytest.raises(ProblemError) as e:
        read_scenario(f)
    assert "room.map.scen:3" in str(e.value) and message in str(e.value)


def test_a_clearance_too_large_for_a_query_is_an_error(tmp_path):
    f = _scen(tmp_path, [(0, "room.map", 8, 7, 1, 3, 7, 0, 7.0)])  # start beside a blocked cell: 0.5 away
    assert read_scenario(f, clearance=0.5)[0].start == (1.5, 3.5)
    with pytest.raises(ProblemError, match="room.map.scen:2.*'start'.*closer than the clearance"):
        read_scenario(f, clearance=0.6)
    with pytest.raises(ProblemError, match="clearance"):
        read_scenario(f, clearance=0.0)


def _octile_path(grid: np.ndarray, s, g):
    """Shortest 8-connected path without corner cutting (the MovingAI rule): (length, cells)."""
    h, w = grid.shape
    dist, pred, heap = {s: 0.0}, {}, [(0.0, s)]
    while heap:
        d, (x, y) = heapq.heappop(heap)
        if (x, y) == g:
            cells = [g]
            while cells[-1] != s:
                cells.append(pred[cells[-1]])
            return d, cells[::-1]
        if d > dist[(x, y)]:
            continue
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = x + dx, y + dy
                if (dx or dy) and 0 <= nx < w and 0 <= ny < h and not grid[ny, nx] \
                        and not grid[y, nx] and not grid[ny, x]:
                    nd = d + math.hypot(dx, dy)
                    if nd < dist.get((nx, ny), math.inf):
                        dist[(nx, ny)], pred[(nx, ny)] = nd, (x, y)
                        heapq.heappush(heap, (nd, (nx, ny)))
    return math.inf, None


def test_octile_paths_are_valid_at_the_default_clearance():
    """The reason for the default clearance 0.5: every octile path of a scenario (cell centres,
    no corner cutting) keeps 0.5 from the blocked cells, so every query is solvable and its octile
    length bounds the optimum with clearance from above."""
    ps = read_scenario(DATA / "arena.map.scen")
    raw = ps[0].grid[:49, :49]
    rng = np.random.default_rng(3)
    grids = [raw] + [rng.random((20, 20)) < 0.3 for _ in range(6)]
    checked = 0
    for grid in grids:
        free = np.argwhere(~grid)
        for _ in range(8):
            (sy, sx), (gy, gx) = free[rng.choice(len(free), 2, replace=False)]
            length, cells = _octile_path(grid, (int(sx), int(sy)), (int(gx), int(gy)))
            if cells is None:
                continue
            from ppnet.problem import Problem
            from ppnet.maps import pad_square

            n = max(grid.shape)
            p = Problem("o", float(n), (sx + 0.5, sy + 0.5), (gx + 0.5, gy + 0.5), DEFAULT_CLEARANCE,
                        grid=pad_square(grid))
            path = [(x + 0.5, y + 0.5) for x, y in cells] if len(cells) > 1 else [p.start, p.goal]
            chk = check_path(p, path)
            assert chk.valid, chk.reason
            assert chk.cost == pytest.approx(length)
            checked += 1
    assert checked > 30


def test_real_arena_scenario_reads_and_the_octile_bounds_the_optimum():
    ps = read_scenario(DATA / "arena.map.scen")
    assert len(ps) == 130 and sorted({p.extra["bucket"] for p in ps}) == list(range(13))
    assert ps[0].world_size == 49.0 and ps[0].start == (19.5, 26.5) and ps[0].extra["octile_optimum"] == 3.0
    from ppnet.planners.optimum import map_optimum

    for p in ps[::13]:
        opt = map_optimum(p)
        assert opt.cost <= p.extra["octile_optimum"] + 1e-9  # any-angle at c = 0.5 is never longer


def test_bench_scen_groups_by_bucket_and_keeps_the_octile_optimum(tmp_path, capsys):
    f = _scen(tmp_path, [(0, "room.map", 8, 7, 0, 0, 7, 0, 7.0), (0, "room.map", 8, 7, 0, 6, 7, 6, 7.0),
                         (1, "room.map", 8, 7, 0, 0, 7, 1, 7.41421356),
                         (2, "room.map", 8, 7, 0, 0, 3, 3, 4.24264069)])  # into the enclosed room: no path
    rc = main(["bench", "--scen", str(f), "--planners", "astar", "--out", str(tmp_path / "b"), "--quiet"])
    assert rc == 0
    s = json.loads((tmp_path / "b" / "summary.json").read_text())
    a = s["planners"]["astar"]
    assert {k: (v["successes"], v["problems"], v["no_path"]) for k, v in a["by_kind"].items()} == {
        "bucket 0": (2, 2, 0), "bucket 1": (1, 1, 0), "bucket 2": (0, 1, 1)}
    assert a["no_path"] == 1 and a["no_path_on_solvable"] == 0 and a["octile_ratio"]["n"] == 3
    assert a["failures"] == {"no path exists": 1}
    assert s["meta"]["scenario"] == str(f) and s["meta"]["clearance"] == DEFAULT_CLEARANCE
    rows = [json.loads(line) for line in (tmp_path / "b" / "astar.jsonl").read_text().splitlines()]
    assert [r["bucket"] for r in rows] == [0, 0, 1, 2] and rows[2]["octile_optimum"] == 7.41421356
    assert all(r["octile_ratio"] == pytest.approx(r["cost"] / r["octile_optimum"]) for r in rows[:3])
    assert rows[0]["octile_ratio"] == pytest.approx(1.0)  # a straight row of free cells: any-angle = octile
    assert math.hypot(7, 1) / 7.41421356 - 1e-9 <= rows[2]["octile_ratio"] < 1.0  # any angle beats 8 directions
    assert rows[3]["path"] == [] and rows[3]["reason"] == "no path exists" and rows[3]["octile_ratio"] is None
    md = (tmp_path / "b" / "summary.md").read_text()
    assert "| bucket 1 | astar | 1/1 | 0 |" in md and "| bucket 2 | astar | 0/1 | 1 |" in md
    assert "octile ratio mean" in md and "astar: 1 (0 on solvable)" in md
    assert main(["plan", "--scen", str(f), "--planner", "astar", "--out", str(tmp_path / "r.jsonl"), "--quiet"]) == 0
    assert len((tmp_path / "r.jsonl").read_text().splitlines()) == 4
    capsys.readouterr()
    assert main(["bench", "--problems", str(f), "--clearance", "0.3", "--planners", "astar", "--out",
                 str(tmp_path / "c")]) == 2
    assert "--clearance is for --scen" in capsys.readouterr().err
