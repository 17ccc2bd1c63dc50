"""Problem model: jsonl round trip and every bad-input case names the id and field."""

import json

import numpy as np
import pytest

from ppnet.cli import main
from ppnet.maps import save_map_png
from ppnet.problem import ProblemError, problem_from_dict, read_problems, write_problems

GOOD = {"id": "p1", "world_size": 50.0, "start": [5.0, 5.0], "goal": [45.0, 45.0],
        "clearance": 1.0, "circles": [[25.0, 25.0, 5.0]]}


def test_round_trip(tmp_path):
    rec = dict(GOOD, cost=12.5, path=[[5.0, 5.0], [45.0, 45.0]])
    p = problem_from_dict(rec)
    write_problems(tmp_path / "p.jsonl", [p, p])
    back = read_problems(tmp_path / "p.jsonl")
    assert len(back) == 2
    assert back[0].to_dict() == rec
    assert back[0].extra["cost"] == 12.5


@pytest.mark.parametrize("change, field", [
    ({"start": [5.0, float("nan")]}, "start"),
    ({"start": [5.0]}, "start"),
    ({"goal": [60.0, 5.0]}, "goal"),
    ({"goal": [25.0, 25.5]}, "goal"),  # inside the circle
    ({"start": [25.0, 19.5]}, "start"),  # 0.5 from the circle: closer than c
    ({"clearance": -1}, "clearance"),
    ({"clearance": "1"}, "clearance"),
    ({"world_size": float("inf")}, "world_size"),
    ({"circles": [[1, 2]]}, "circles[0]"),
    ({"circles": [[1, 2, -3]]}, "circles[0]"),
    ({"map": "x.png"}, "circles/map"),  # both circles and map
])
def test_bad_fields(change, field):
    with pytest.raises(ProblemError) as e:
        problem_from_dict(dict(GOOD, **change))
    assert e.value.field_name == field
    assert "'p1'" in str(e.value)


@pytest.mark.parametrize("circles, field", [
    ([[1, 2]], "circles[0]"), ([[1, 2, -3]], "circles[0]"), ([[1, 2, "3"]], "circles[0]"),
    ([[1, 2, None]], "circles[0]"), ([[1, 2, True]], "circles[0]"), ([[1, 2, 3], [1, 2]], "circles[1]"),
    ([[1, 2, 3], [4, 5, float("nan")]], "circles[1]"), ([[1, 2, [3]]], "circles[0]"), ([[1e308, 1e308, 1]], None),
])
def test_bad_circles_read_from_a_file(tmp_path, circles, field):
    """read_problems' fast path (numpy's dtype, no value looked at in Python when the line has no
    true / false) rejects what problem_from_dict rejects, naming the same entry; a sum that
    overflows only sends a good record the checked way."""
    f = tmp_path / "p.jsonl"
    f.write_text(json.dumps(dict(GOOD, circles=circles)) + "\n")
    if field is None:
        assert read_problems(f)[0].circles.tolist() == circles
        return
    with pytest.raises(ProblemError) as e:
        read_problems(f)
    assert e.value.field_name == field


def test_missing_field():
    d = dict(GOOD)
    del d["clearance"]
    with pytest.raises(ProblemError, match="clearance"):
        problem_from_dict(d)


def test_map_problems(tmp_path):
    grid = np.zeros((64, 64), dtype=bool)
    grid[20:40, 20:40] = True
    save_map_png(tmp_path / "maps" / "m.png", grid)
    rec = {k: v for k, v in GOOD.items() if k != "circles"}
    rec["map"] = "maps/m.png"
    (tmp_path / "p.jsonl").write_text(json.dumps(rec) + "\n")
    p = read_problems(tmp_path / "p.jsonl")[0]
    assert p.grid.shape == (64, 64) and p.grid[30, 30] and not p.grid[0, 0]
    bad = dict(rec, map="maps/missing.png")
    (tmp_path / "q.jsonl").write_text(json.dumps(bad) + "\n")
    with pytest.raises(ProblemError, match="not found"):
        read_problems(tmp_path / "q.jsonl")


def test_inline_grid_round_trip_and_bad_fields():
    from ppnet.problem import Problem

    grid = np.zeros((13, 13), dtype=bool)  # 169 cells: not a multiple of 8 bits
    grid[2:7, 5] = True
    p = Problem("g", 10.0, (1.0, 1.0), (9.0, 1.0), 0.4, None, "maps/g.png", grid, {"map_kind": "walls"})
    rec = p.to_dict(inline_grid=True)
    assert rec["map"] == "maps/g.png" and rec["grid_shape"] == [13, 13]
    q = problem_from_dict(json.loads(json.dumps(rec)))  # no file is read
    assert np.array_equal(q.grid, grid) and q.map_path == "maps/g.png" and q.family == "walls"
    assert q.to_dict() == p.to_dict() and "grid_bits" not in q.to_dict()
    for change, field in (({"grid_shape": [13]}, "grid_shape"), ({"grid_bits": "!!"}, "grid_bits"),
                          ({"grid_shape": [130, 13]}, "grid_bits"), ({"circles": []}, "circles/map")):
        with pytest.raises(ProblemError) as e:
            problem_from_dict(dict(rec, **change))
        assert e.value.field_name == field


def test_non_square_and_movingai(tmp_path):
    from PIL import Image

    from ppnet.maps import MapError, load_map

    Image.new("L", (30, 20), 255).save(tmp_path / "r.png")  # 30 wide, 20 high: padded, blocked
    g = load_map(tmp_path / "r.png")
    assert g.shape == (30, 30) and not g[:20].any() and g[20:].all()
    (tmp_path / "tall.map").write_text("type octile\nheight 3\nwidth 2\nmap\n..\n.@\n..\n")
    assert load_map(tmp_path / "tall.map").tolist() == [[False, False, True], [False, True, True],
                                                        [False, False, True]]
    (tmp_path / "none.map").write_text("type octile\nheight 0\nwidth 0\nmap\n")
    with pytest.raises(MapError, match="empty"):
        load_map(tmp_path / "none.map")
    (tmp_path / "m.map").write_text("type octile\nheight 3\nwidth 3\nmap\n..@\n.T.\nG..\n")
    g = load_map(tmp_path / "m.map")
    assert g.tolist() == [[False, False, True], [False, True, False], [False, False, False]]
    (tmp_path / "bad.map").write_text("type octile\nmap\n...\n")
    with pytest.raises(MapError, match="height"):
        load_map(tmp_path / "bad.map")
    (tmp_path / "junk.png").write_bytes(b"not a png")
    with pytest.raises(MapError, match="cannot read"):
        load_map(tmp_path / "junk.png")


def test_malformed_json_line(tmp_path):
    f = tmp_path / "p.jsonl"
    f.write_text(json.dumps(GOOD) + "\n{not json\n")
    with pytest.raises(ProblemError, match=":2: malformed JSON"):
        read_problems(f)


def test_cli_bad_input_is_one_line(tmp_path, capsys):
    f = tmp_path / "p.jsonl"
    f.write_text("{oops\n")
    rc = main(["plan", "--planner", "astar", "--problems", str(f), "--out", str(tmp_path / "r.jsonl")])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and f"{f}:1: malformed JSON" in err
    assert not (tmp_path / "r.jsonl").exists()
    (tmp_path / "ds").mkdir()
    (tmp_path / "ds" / "x").write_text("")
    rc = main(["generate", "--out", str(tmp_path / "ds"), "--count", "3"])
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and "not empty" in err
    rc = main(["generate", "--out", str(tmp_path / "ds2"), "--count", "3", "--clearance", "nan"])
    assert rc == 2 and "clearance" in capsys.readouterr().err


def test_records_orjson_refuses_keep_the_standard_librarys_reading(tmp_path):
    """NaN literals and integers past 64 bits (which orjson refuses) are read by json.loads: the
    NaN is the field's error, not "malformed JSON"; a good file reads the same either way."""
    f = tmp_path / "p.jsonl"
    f.write_text(json.dumps(GOOD).replace('"start": [5.0, 5.0]', '"start": [NaN, 5.0]') + "\n")
    with pytest.raises(ProblemError) as e:
        read_problems(f)
    assert e.value.field_name == "start" and "finite" in str(e.value)
    f.write_text(json.dumps(dict(GOOD, id=2 ** 70, seed=-2 ** 64, meta={"n": [2 ** 65]})) + "\n")
    p = read_problems(f)[0]  # integers past 64 bits, which orjson would read as floats
    assert p.id == 2 ** 70 and p.extra["seed"] == -2 ** 64 and p.extra["meta"] == {"n": [2 ** 65]}
    assert type(p.id) is int and p.to_dict()["seed"] == -2 ** 64
    f.write_text(json.dumps(GOOD) + "\n")
    assert read_problems(f)[0].to_dict() == problem_from_dict(json.loads(json.dumps(GOOD))).to_dict()


def test_start_and_goal_clearance_checked_alike_for_every_circle_array():
    """validate_problem reads the clearance of start and goal by the checker's kernel directly
    for a plain float64 circle array, and through the checker otherwise (read-only, int,
    no circles): the same verdicts and messages."""
    from ppnet.problem import Problem, ProblemError, validate_problem

    def verdict(circles, start):
        try:
            validate_problem(Problem("q", 10.0, start, (9.0, 9.0), 1.0, circles=circles))
            return "ok"
        except ProblemError as e:
            return str(e)

    base = np.array([[5.0, 5.0, 1.0], [2.0, 8.0, 0.5]])
    ro = base.copy()
    ro.flags.writeable = False
    for start in [(1.0, 1.0), (5.0, 6.5), (5.0, 7.0 - 1e-12), (2.0, 6.4), (0.0, 1.0)]:
        got = {verdict(c, start) for c in (base, ro, np.asfortranarray(base), base.astype(np.float32))}
        assert len(got) == 1, (start, got)
    assert verdict(base, (5.0, 6.5)).endswith("closer than the clearance 1.0")
    assert verdict(np.zeros((0, 3)), (5.0, 5.0)) == "ok"
