"""Issue 23's speed paths: the straight-line check before the networks (taken only where the
exact checker passes the segment), the overlapped plan (the same path as the plain one), the
start / goal pixels without numpy, the worker protocol's queue (results in order)."""

import numpy as np
import pytest

from ppnet.geometry.validity import check_path
from ppnet.planners.ppnet.planner import STRAIGHT, AutoPPNetPlanner, PPNetPlanner
from ppnet.problem import Problem, problem_from_dict
from ppnet.render import pixel_rc, xy_to_rc

FREE = Problem("free", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, circles=np.array([[25.0, 10.0, 3.0]]))
BLOCKED = Problem("blocked", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, circles=np.array([[25.0, 25.5, 3.0]]))
# the segment passes 0.9 from a circle: closer than the clearance, so the line must be refused
GRAZED = Problem("grazed", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, circles=np.array([[25.0, 29.0, 3.1]]))


@pytest.fixture(scope="module")
def cascade():
    pl = AutoPPNetPlanner()
    yield pl
    pl.close()


def test_straight_line_is_taken_on_a_free_line_and_is_exactly_checked(cascade):
    r = cascade.plan(FREE)
    assert r.success and r.extras["solved_by"] == STRAIGHT and r.extras["models_tried"] == []
    assert r.path == [[5.0, 25.0], [45.0, 25.0]]
    chk = check_path(FREE, r.path)
    assert chk.valid and r.cost == pytest.approx(40.0) == pytest.approx(chk.cost)


@pytest.mark.parametrize("problem", [BLOCKED, GRAZED], ids=["blocked", "grazed"])
def test_straight_line_is_not_taken_when_the_segment_is_invalid(cascade, problem):
    assert not check_path(problem, [problem.start, problem.goal]).valid
    r = cascade.plan(problem)
    assert r.extras.get("solved_by") != STRAIGHT and r.extras["models_tried"]  # the networks ran
    assert r.success and len(r.path) > 2 and check_path(problem, r.path).valid


def test_straight_line_on_a_map_and_in_batches(cascade):
    grid = np.zeros((64, 64), bool)
    grid[20:44, 30:34] = True  # a wall across the line y = 25 (row = y / cell, as xy_to_rc)
    walled = Problem("walled", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, grid=grid)
    open_map = Problem("open", 50.0, (5.0, 5.0), (45.0, 5.0), 1.0, grid=grid)
    probs = [FREE, BLOCKED, walled, open_map]
    batch = cascade.plan_batch(probs, batch=4)
    single = [cascade.plan(p) for p in probs]
    assert [r.path for r in batch] == [r.path for r in single]
    assert [r.extras.get("solved_by") == STRAIGHT for r in batch] == [True, False, False, True]
    assert batch[0].success and batch[3].success and batch[3].path == [[5.0, 5.0], [45.0, 5.0]]
    assert all(check_path(p, r.path).valid for p, r in zip(probs, batch) if r.success)


def test_straight_line_can_be_switched_off():
    pl = PPNetPlanner(model="ppnet-c1-64", straight=False)
    r = pl.plan(FREE)
    assert r.extras["solved_by"] != STRAIGHT and r.extras["seg_ms"] > 0 and check_path(FREE, r.path).valid


def test_overlapped_plan_gives_the_plain_plans_path():
    plain = PPNetPlanner(model="ppnet-c1-64", straight=False)
    over = PPNetPlanner(model="ppnet-c1-64", straight=False, overlap=True)
    try:
        rng = np.random.default_rng(3)
        for k in range(6):
            circles = np.column_stack([rng.uniform(12, 38, 8), rng.uniform(12, 38, 8), rng.uniform(1, 3, 8)])
            p = Problem(k, 50.0, (3.0, 3.0 + 4 * k), (47.0, 47.0 - 4 * k), 1.0, circles=circles)
            a, (b, maps) = plain.plan(p), over.plan_with_maps(p)
            assert a.path == b.path and a.success == b.success and b.extras["overlap"] is True
            assert maps.prob is not None and maps.prob.shape == (64, 64)
            if a.success:
                assert check_path(p, b.path).valid
    finally:
        over.close()


def test_pixel_rc_is_xy_to_rc_of_one_point():
    rng = np.random.default_rng(0)
    for n in (37, 64, 96, 256):
        pts = rng.uniform(-1.0, 51.0, (2000, 2))
        pts[:100] = np.round(pts[:100] * n / 50.0) * 50.0 / n  # on pixel edges
        assert (np.array([pixel_rc(p, 50.0, n) for p in pts]) == xy_to_rc(pts, 50.0, n)).all()


def test_problem_record_keeps_every_circle_float():
    circles = np.array([[1.0, 2.5, 0.1], [49.9, 0.0, 3.0]])
    p = Problem(7, 50.0, (10.0, 10.0), (40.0, 40.0), 1.0, circles=circles)
    d = p.to_dict()
    assert d["circles"] == [[1.0, 2.5, 0.1], [49.9, 0.0, 3.0]]
    assert all(type(v) is float for row in d["circles"] for v in row)
    assert np.array_equal(problem_from_dict(d).circles, circles)


def test_worker_queue_returns_results_in_order_without_waiting_on_buffered_answers():
    """Answers that arrive together in one read of the pipe are all seen at once: none waits for
    a timeout (each worker has IN_FLIGHT problems queued)."""
    import time

    from ppnet.bench.workers import IN_FLIGHT, run_isolated

    probs = [Problem(f"p{k}", 10.0, (1.0, 1.0), (9.0, 9.0 - k / 100), 0.5, np.zeros((0, 3))) for k in range(60)]
    run_isolated("astar", probs[:2], workers=1, timeout_s=60.0)  # imports warm in the page cache
    t = time.perf_counter()
    res = run_isolated("astar", probs, workers=2, timeout_s=4.0)
    assert IN_FLIGHT > 1 and time.perf_counter() - t < 60
    assert [r["id"] for r in res] == [p.id for p in probs]
    assert all(r["success"] for r in res), [r["reason"] for r in res if not r["success"]]
    assert [r["path"][-1] for r in res] == [list(p.goal) for p in probs]


def test_worker_channel_reads_every_answer_of_one_burst():
    """Two answers written at once reach this side in one read of the pipe: the second is
    returned from the buffer, not waited for until the timeout."""
    import selectors
    import subprocess
    import sys
    import time

    from ppnet.bench.workers import _Worker

    w = object.__new__(_Worker)  # the channel alone, on a child that writes two lines in one go, then waits
    code = "import sys, time; sys.stdout.write('{\"i\": 0}\\n{\"i\": 1}\\n'); sys.stdout.flush(); time.sleep(30)"
    w.proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    w.sel = selectors.DefaultSelector()
    w.sel.register(w.proc.stdout, selectors.EVENT_READ)
    w.buf = b""
    try:
        t = time.perf_counter()
        assert w.read(10.0) == {"i": 0}
        assert w.read(10.0) == {"i": 1}
        assert time.perf_counter() - t < 5.0
        assert w.read(0.2) is None  # nothing more: a timeout
    finally:
        w.proc.kill()
        w.proc.wait()
        w.sel.close()


def test_scaling_growth_rates_are_log_log_slopes():
    from ppnet.bench.scaling import POOLED, growth_rates, scaling_markdown

    table = {"quad": {str(s): {POOLED: {"time_ms_median": 1e-3 * s * s}} for s in (256, 512, 1024)},
             "mixed": {"256": {POOLED: {"time_ms_median": 1.0}}, "512": {POOLED: {"time_ms_median": 2.0}},
                       "1024": {POOLED: {"time_ms_median": 16.0}}},
             "once": {"256": {POOLED: {"time_ms_median": 3.0}}, "512": {POOLED: {"time_ms_median": None}}}}
    g = growth_rates(table)
    assert g["quad"]["slope"] == pytest.approx(2.0) and g["quad"]["slope_last"] == pytest.approx(2.0)
    assert g["mixed"]["slope_last"] == pytest.approx(3.0) and 1.0 < g["mixed"]["slope"] < 3.0
    assert "once" not in g
    assert "side^2.00" in scaling_markdown({"meta": {"kinds": [], "sides": [], "clearance": 1, "per_kind": 1,
                                                     "seed": 0, "time_limit": 1, "world_units_per_px": 1},
                                            "planners": {"quad": table["quad"]}})


def test_batches_hold_no_checker_of_a_large_map():
    grid = np.zeros((64, 64), bool)
    open_map = Problem("open", 50.0, (5.0, 5.0), (45.0, 5.0), 1.0, grid=grid)
    cascade = AutoPPNetPlanner(batch_checker_cells=63 * 63)  # this map counts as large
    r = cascade.plan_batch([open_map, FREE], batch=2)
    assert r[0].extras.get("solved_by") != STRAIGHT and r[0].extras["models_tried"]  # the networks planned it
    assert r[0].success and check_path(open_map, r[0].path).valid
    assert r[1].extras["solved_by"] == STRAIGHT  # circle worlds keep the check


def test_the_worker_module_starts_light():
    """``python -m ppnet.bench.workers`` (what every isolated worker runs, in both interpreters)
    imports neither torch nor the bench's driver: the ompl 1.7.0 venv has no torch."""
    import subprocess
    import sys

    probe = ("import sys; import ppnet.bench.workers; "
             "print(sorted(m for m in ('torch', 'ray', 'ppnet.bench.run', 'ppnet.bench.remote') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_forked_workers_give_the_in_process_results_in_order():
    from ppnet.bench.forked import RUN
    from ppnet.bench.run import run_planner
    from ppnet.bench.settings import RunConfig, forks
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample

    probs = [generate_sample(4242, i, EdageConfig(clearance=1.0, image_size=64)).problem for i in range(RUN + 5)]
    probs.insert(3, BLOCKED)
    one = run_planner("astar", probs, RunConfig(workers=1), progress=False)
    two = run_planner("astar", probs, RunConfig(workers=2), progress=False)
    assert forks("astar", RunConfig(workers=2)) and not forks("astar", RunConfig(workers=1))
    assert [r.id for r in two] == [p.id for p in probs] == [r.id for r in one]
    assert [(r.success, r.path) for r in two] == [(r.success, r.path) for r in one]
    assert all(r.success for r in two)


def test_forked_workers_parse_a_problem_file_themselves(tmp_path, capsys):
    """``ppnet plan --problems F --workers 2``: the forked workers parse the records they plan
    (ProblemFile): the same rows as the parsed list; a bad record in the middle of the file is one
    error line naming its line, the run stops, and no results file is written."""
    import json

    from ppnet.bench.forked import RUN
    from ppnet.bench.run import run_planner
    from ppnet.bench.settings import RunConfig
    from ppnet.cli import main
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.problem import ProblemFile, write_problems

    probs = [generate_sample(4343, i, EdageConfig(clearance=1.0, image_size=64)).problem for i in range(2 * RUN + 3)]
    f = tmp_path / "p.jsonl"
    write_problems(f, probs)
    lazy = run_planner("astar", ProblemFile(f), RunConfig(workers=2), progress=False)
    listed = run_planner("astar", probs, RunConfig(workers=2), progress=False)
    assert [(r.id, r.success, r.path) for r in lazy] == [(r.id, r.success, r.path) for r in listed]
    lines = f.read_text().splitlines()
    rec = json.loads(lines[RUN + 1])
    rec["start"] = [rec["start"][0], "x"]
    lines[RUN + 1] = json.dumps(rec)
    bad = tmp_path / "bad.jsonl"
    bad.write_text("\n".join(lines) + "\n")
    out = tmp_path / "r.jsonl"
    capsys.readouterr()
    assert main(["plan", "--problems", str(bad), "--planner", "astar", "--workers", "2", "--out", str(out)]) != 0
    err = capsys.readouterr().err  # the progress bar is cleared (carriage returns): one line stays
    last = err.rsplit("\r", 1)[-1]
    assert err.count("\n") == 1 and "'start'" in last and repr(rec["id"]) in last, err
    assert not out.exists()


def test_ppnet_batches_in_forked_workers_match_one_process():
    """``ppnet plan --planner ppnet --batch B --workers 2`` forks (onnxruntime): each worker plans
    runs of B problems through plan_batch; the paths are those of one process at the same batch."""
    from ppnet.bench.run import run_planner
    from ppnet.bench.settings import RunConfig, forks
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample

    probs = [generate_sample(4444, i, EdageConfig(clearance=1.0, image_size=64)).problem for i in range(40)]
    assert forks("ppnet", RunConfig(workers=2, batch=16))
    one = run_planner("ppnet", probs, RunConfig(workers=1, batch=16), progress=False)
    two = run_planner("ppnet", probs, RunConfig(workers=2, batch=16), progress=False)
    assert [r.id for r in two] == [p.id for p in probs]
    assert [(r.success, r.path) for r in two] == [(r.success, r.path) for r in one]
    assert sum(r.success for r in two) >= 38 and all(r.extras.get("batch") for r in two if r.success
                                                     and r.extras.get("solved_by") != STRAIGHT)


def test_isolation_and_timeouts_and_ompl_keep_the_per_problem_protocol():
    from ppnet.bench.settings import RunConfig, forks

    assert not forks("astar", RunConfig(workers=2, isolate=True))
    assert not forks("astar", RunConfig(workers=2, timeout_s=5.0))  # a time-out is enforced per problem
    assert not forks("rrtstar", RunConfig(workers=2))  # OMPL: a native crash must cost one problem
    assert forks("ppnet", RunConfig(workers=2))  # learned, on onnxruntime: forked workers, their own models
    assert not forks("ppnet", RunConfig(workers=2, options={"backend": "torch"}))  # torch: its own spawned pool
