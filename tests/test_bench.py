"""Bench files, typed rows, summaries, worker isolation (crash / hang -> failure result),
batch planning, referee CLI errors."""

import json
import os
import time
from pathlib import Path

import numpy as np
import pytest

from ppnet.bench.report import run_bench
from ppnet.bench.rows import BenchRow, read_rows, write_rows
from ppnet.bench.run import run_planner
from ppnet.bench.settings import RunConfig
from ppnet.bench.workers import run_isolated
from ppnet.bench.stats import summarize
from ppnet.cli import main
from ppnet.planners.base import finish
from ppnet.problem import Problem, write_problems

HERE = Path(__file__).resolve().parent


class ScriptedPlanner:
    """A planner that crashes or hangs on request (used by the worker tests)."""

    name = "scripted"

    def plan(self, problem):
        t0 = time.perf_counter()
        if problem.id == "crash":
            os.abort()
        if problem.id == "hang":
            time.sleep(600)
        return finish(problem, [problem.start, problem.goal], t0)


class BatchPlanner:
    """Straight lines, with a plan_batch that records the batches it was given."""

    name = "batch"
    batches: list = []

    def plan(self, problem):
        return finish(problem, [problem.start, problem.goal], time.perf_counter(), {"batch": 0})

    def plan_batch(self, problems, batch):
        BatchPlanner.batches.append(len(problems))
        t0 = time.perf_counter()
        return [finish(p, [p.start, p.goal], t0, {"batch": len(problems)}) for p in problems]


def _free(pid):
    return Problem(pid, 10.0, (1.0, 1.0), (9.0, 9.0), 0.5, np.zeros((0, 3)))


def test_crash_and_hang_become_failures_and_no_result_is_lost(monkeypatch):
    monkeypatch.setenv("PYTHONPATH", str(HERE) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    probs = [_free("a"), _free("crash"), _free("b"), _free("hang"), _free("c")]
    t0 = time.perf_counter()
    res = run_isolated("test_bench:ScriptedPlanner", probs, workers=2, timeout_s=3.0)
    assert time.perf_counter() - t0 < 60
    assert [r["id"] for r in res] == ["a", "crash", "b", "hang", "c"]
    assert [r["success"] for r in res] == [True, False, True, False, True]
    assert "crashed" in res[1]["reason"] and "SIGABRT" in res[1]["reason"]
    assert res[3]["reason"].startswith("timeout")


def test_bench_writes_its_files(tmp_path):
    circles = np.array([[25.0, 25.0, 4.0]])
    probs = [Problem(i, 50.0, (5.0, 25.0 + i), (45.0, 25.0 - i), 1.0, circles) for i in range(3)]
    summary = run_bench(probs, ["astar", "optimum"], RunConfig(), tmp_path, progress=False)
    for f in ("astar.jsonl", "optimum.jsonl", "summary.json", "summary.md", "time_vs_ratio.png"):
        assert (tmp_path / f).stat().st_size > 0, f
    rows = [json.loads(line) for line in (tmp_path / "astar.jsonl").read_text().splitlines()]
    assert len(rows) == 3 and all(r["success"] and 1.0 <= r["cost_ratio"] < 1.03 for r in rows)
    s = summary["planners"]["optimum"]
    assert s["success_rate"] == 1.0 and s["cost_ratio"]["max"] == pytest.approx(1.0, abs=1e-4)
    assert "| astar | 3/3" in (tmp_path / "summary.md").read_text()


def test_summary_counts_unreached_targets_as_infinite():
    rows = [BenchRow.from_dict(d) for d in (
        {"id": 1, "success": True, "cost": 1.0, "cost_ratio": 1.0, "time_ms": 5.0, "threshold_reached": True,
         "threshold_ms": 4.0},
        {"id": 2, "success": False, "cost": None, "cost_ratio": None, "time_ms": 9.0, "threshold_reached": False,
         "threshold_ms": None, "reason": "no exact solution within the time limit"})]
    s = summarize(rows)
    assert s["success_rate"] == 0.5 and s["target"]["reached"] == 1
    assert s["target"]["time_ms_p90"] == float("inf")
    assert s["failures"] == {"no exact solution within the time limit": 1}


def test_row_round_trips_through_a_results_line(tmp_path):
    line = {"planner": "bitstar", "id": "p7", "success": True, "path": [[1.0, 2.0], [3.0, 4.0]], "cost": 2.83,
            "time_ms": 11.5, "reason": "", "status": "Exact solution", "threshold_ms": 9.0,
            "threshold_reached": True, "improvements": [[3.0, 3.1], [9.0, 2.83]], "optimal_cost": 2.8,
            "cost_ratio": 1.0107}
    row = BenchRow.from_dict(line)
    assert (row.id, row.planner, row.success, row.cost, row.cost_ratio) == ("p7", "bitstar", True, 2.83, 1.0107)
    assert row.extras == {"status": "Exact solution", "threshold_ms": 9.0, "threshold_reached": True,
                          "improvements": [[3.0, 3.1], [9.0, 2.83]]}
    write_rows(tmp_path / "r.jsonl", [row, row])
    text = (tmp_path / "r.jsonl").read_text()
    assert text.splitlines()[0] == json.dumps(line)  # same keys, same order: old files read the same
    assert read_rows(tmp_path / "r.jsonl") == [row, row]
    plan_line = {k: v for k, v in line.items() if k not in ("optimal_cost", "cost_ratio")}  # a ppnet plan row
    assert BenchRow.from_dict(plan_line).to_dict(ratios=False) == plan_line
    failed = BenchRow.from_dict({"id": 3, "success": False, "cost": None, "time_ms": float("nan"),
                                 "reason": "worker crashed (killed by SIGABRT)", "crashed": True})
    assert failed.path == [] and failed.extras == {"crashed": True} and failed.planner == ""


def test_summary_groups_by_problem_family_and_reported_stage():
    def row(pid, ok, stage=None):
        return BenchRow(pid, "p", ok, [], 1.0 if ok else None, 1.0, "" if ok else "no path found",
                        extras={} if stage is None else {"solved_by": stage})

    rows = [row("maze_000", True, "greedy"), row("maze_001", False), row("x", True, "fallback astar"),
            row("walls_0", True)]
    s = summarize(rows, ["maze", "maze", "rooms", None])
    assert {k: (v["successes"], v["problems"]) for k, v in s["by_kind"].items()} == {"maze": (1, 2), "rooms": (1, 1)}
    assert s["by_kind"]["maze"]["time_ms_median"] == 1.0 and s["by_kind"]["maze"]["no_path"] == 0
    assert s["solved_by"] == {"greedy": 1, "fallback astar": 1}
    plain = summarize(rows)  # ids are not read: no families named, no groups
    assert "by_kind" not in plain and plain["failures"] == {"no path found": 1}


def test_bench_groups_map_problems_by_their_family(tmp_path):
    grid = np.zeros((32, 32), dtype=bool)
    grid[8:24, 14:18] = True
    probs = [Problem(f"p{i}", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, None, None, grid,
                     {"map_kind": kind, "optimal_cost": 41.0}) for i, kind in enumerate(["walls", "rooms", "walls"])]
    summary = run_bench(probs, ["astar"], RunConfig(), tmp_path, progress=False)
    by = summary["planners"]["astar"]["by_kind"]
    assert {k: (v["successes"], v["problems"]) for k, v in by.items()} == {"walls": (2, 2), "rooms": (1, 1)}
    assert "Success by map kind: astar: walls 2/2, rooms 1/1" in (tmp_path / "summary.md").read_text()


def test_batch_planning_uses_plan_batch_and_rechecks():
    BatchPlanner.batches.clear()
    probs = [_free(f"b{i}") for i in range(5)] + [Problem("blocked", 10.0, (1.0, 5.0), (9.0, 5.0), 0.5,
                                                          np.array([[5.0, 5.0, 2.0]]))]
    rows = run_planner("test_bench:BatchPlanner", probs, RunConfig(batch=4), progress=False)
    assert BatchPlanner.batches == [4, 2]
    assert [r.extras["batch"] for r in rows] == [4, 4, 4, 4, 2, 2]
    assert [r.success for r in rows] == [True] * 5 + [False]  # the straight line through the disc
    assert rows[-1].reason.startswith("path invalid")
    one = run_planner("test_bench:BatchPlanner", probs, RunConfig(), progress=False)
    assert BatchPlanner.batches == [4, 2] and [r.extras["batch"] for r in one] == [0] * 6


def test_cli_plan_file_and_single_problem(tmp_path, capsys):
    p = tmp_path / "p.jsonl"
    write_problems(p, [Problem("x", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, np.array([[25.0, 25.0, 4.0]]))])
    out = tmp_path / "r.jsonl"
    assert main(["plan", "--problems", str(p), "--planner", "astar", "--out", str(out), "--quiet"]) == 0
    row = json.loads(out.read_text())
    assert row["success"] and row["planner"] == "astar" and "cost_ratio" not in row
    assert main(["plan", "--problems", str(p), "--planner", "test_bench:BatchPlanner", "--batch", "3",
                 "--out", str(out), "--quiet"]) == 0
    assert json.loads(out.read_text())["batch"] == 1  # the one problem went through plan_batch
    capsys.readouterr()
    assert main(["plan", "--problem", str(p), "--planner", "optimum", "--png", str(tmp_path / "a.png")]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["success"] and (tmp_path / "a.png").stat().st_size > 0


@pytest.mark.parametrize("argv, message", [
    (["plan", "--planner", "nope", "--problem", "P"], "unknown planner 'nope'"),
    (["plan", "--planner", "astar", "--start", "1", "1"], "missing --map, --goal, --clearance"),
    (["bench", "--problems", "P", "--planners", "astar", "--out", "D", "--time-limit", "0"], "time limit must be > 0"),
    (["plan", "--planner", "astar", "--option", "colour=3", "--problem", "P"], "does not take option"),
])
def test_cli_bad_input_is_one_line_and_nonzero(tmp_path, capsys, argv, message):
    p = tmp_path / "p.jsonl"
    write_problems(p, [Problem("x", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, np.zeros((0, 3)))])
    argv = [str(p) if a == "P" else str(tmp_path / "d") if a == "D" else a for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


@pytest.mark.ompl
def test_planner_dataset_has_the_edage_format_and_verifies(tmp_path):
    from ppnet.bench.interpreters import probe_ompl
    from ppnet.data.dataset import verify_dataset
    from ppnet.bench.labels import label_solver
    from ppnet.data.planned import PlannerJob, generate_planner_dataset
    import sys

    if "rrtstar" not in probe_ompl(sys.executable).get("planners", []):
        pytest.skip("ompl 2.0 not installed")
    s = generate_planner_dataset(PlannerJob(tmp_path / "ds", 2, seed=1, method="rrtstar", time_limit=2.0),
                                 label_solver, progress=False)
    assert s["generated"] == 2 and s["timing"]["solve_s"] > 0 and s["timing"]["format_s"] > 0
    n, errs = verify_dataset(tmp_path / "ds", progress=False)
    assert n == 2 and errs == []
    rec = json.loads((tmp_path / "ds" / "problems.jsonl").read_text().splitlines()[0])
    assert rec["cost"] <= 1.05 * rec["label_cost"] + 1e-9 and rec["method"] == "rrtstar"


def test_attach_targets_keeps_solved_problems_only(tmp_path):
    from ppnet.bench.problems import attach_targets

    probs = [_free("a"), _free("b"), _free("c")]
    res = tmp_path / "r.jsonl"
    res.write_text('{"id": "a", "success": true, "cost": 12.5}\n{"id": "b", "success": false, "cost": null}\n')
    kept, left = attach_targets(probs, res)
    assert [p.id for p in kept] == ["a"] and left == 2 and kept[0].extra["target_cost"] == 12.5
    with pytest.raises(ValueError, match="no successful result"):
        attach_targets([_free("z")], res)


def test_scaling_table_crossings_and_files(tmp_path):
    """The scaling benchmark's figures per (planner, side, kind) and pooled, the side where two
    planners' median times cross, and run_scaling's files (grid A* on three 64 px maps)."""
    from ppnet.bench.scaling import POOLED, crossings, run_scaling, scaling_markdown, scaling_table
    from ppnet.data.mapsuites import scaling_suite

    probs = [Problem(f"{k}_{s}", 10.0, (1, 1), (9, 9), 1.0, grid=np.zeros((s, s), bool),
                     extra={"map_kind": k, "side": s}) for s in (128, 256, 512) for k in ("rooms", "maze")]
    fast_small = {128: 10.0, 256: 40.0, 512: 160.0}  # grows with the area
    flat = {128: 40.0, 256: 40.0, 512: 40.0}
    rows = {"a": [BenchRow(p.id, "a", True, cost=2.0, time_ms=fast_small[p.extra["side"]]) for p in probs],
            "b": [BenchRow(p.id, "b", p.family == "rooms", cost=3.0 if p.family == "rooms" else None,
                           time_ms=flat[p.extra["side"]] * (1 if p.family == "rooms" else 3)) for p in probs]}
    t = scaling_table(probs, rows)
    assert list(t["a"]) == ["128", "256", "512"] and set(t["a"]["128"]) == {"rooms", "maze", POOLED}
    b = t["b"]["256"]
    assert b[POOLED]["problems"] == 2 and b[POOLED]["successes"] == 1 and b[POOLED]["success_rate"] == 0.5
    assert b[POOLED]["time_ms_median"] == 80.0 and b[POOLED]["time_ms_median_solved"] == 40.0
    assert b["maze"]["cost_median"] is None and b["rooms"]["cost_median"] == 3.0
    (c,) = crossings(t)  # a: 10, 40, 160 ms; b pooled: 80 ms flat -> equal at 256 * 2^(1/2)
    assert c["planners"] == ["a", "b"] and c["faster_above"] == "b" and abs(c["side"] - 256 * 2 ** 0.5) < 0.1
    assert c["between"] == [256, 512] and c["success"] == {"a": [1.0, 1.0], "b": [0.5, 0.5]}
    assert "cross near 362 px (b faster above; success at 256 -> 512 px: a 100 % -> 100 %, b 50 % -> 50 %)" in \
        scaling_markdown({"meta": {"kinds": ["rooms", "maze"], "sides": [128, 256, 512], "world_units_per_px": 1.0,
                                   "clearance": 1.0, "per_kind": 1, "seed": 0, "time_limit": 1.0},
                          "planners": t, "crossings": [c]})
    with pytest.raises(ValueError, match="rows for"):
        scaling_table(probs[:-1], rows)

    problems = scaling_suite(tmp_path, sides=(64,), per_kind=1, progress=False)
    doc = run_scaling(problems, ["astar"], RunConfig(), tmp_path,
                      {"sides": [64], "kinds": ["rooms", "maze", "forest"], "per_kind": 1, "clearance": 1.0,
                       "seed": 0}, progress=False)
    saved = json.loads((tmp_path / "scaling.json").read_text())
    assert saved["planners"]["astar"]["64"][POOLED]["successes"] == 3 == doc["planners"]["astar"]["64"][POOLED]["problems"]
    assert len(saved["meta"]["load_start"]) == 3 and saved["meta"]["world_units_per_px"] == 50 / 256
    assert (tmp_path / "scaling.png").stat().st_size > 0 and len(read_rows(tmp_path / "astar.jsonl")) == 3
    md = scaling_markdown(saved)
    assert "| 64 | 12.5 | astar | 3/3 (100 %) | 1/1 | 1/1 | 1/1 |" in md


def test_polish_is_one_step_for_any_planner_and_keeps_both_costs(tmp_path):
    """polish=true (a --variant's option here, --option for the optimum) shortcuts and pulls
    taut each success, re-checks it, never lengthens it; rows keep the planned cost and the
    polish time, the summary both ratios; planners without it are left alone."""
    from ppnet.geometry.validity import check_path

    circles = np.array([[25.0, 25.0, 4.0], [12.0, 31.0, 3.0]])
    probs = [Problem(i, 50.0, (5.0, 25.0 + i), (45.0, 25.0 - i), 1.0, circles) for i in range(3)]
    cfg = RunConfig(variants={"astar_raw": ("astar", {"shortcut": False, "polish": True})})
    summary = run_bench(probs, ["astar", "astar_raw"], cfg, tmp_path, progress=False)
    rows = read_rows(tmp_path / "astar_raw.jsonl")
    for p, r in zip(probs, rows):
        assert r.success and check_path(p, r.path).valid and r.cost == pytest.approx(check_path(p, r.path).cost)
        assert r.cost <= r.extras["cost_planned"] and r.extras["cost_polished"] == r.cost
        assert r.extras["polish_ms"] >= 0 and r.extras["cost_ratio_planned"] >= r.cost_ratio
    assert sum(r.cost < r.extras["cost_planned"] - 1e-6 for r in rows) >= 2  # A*'s raw grid path does shorten
    s = summary["planners"]
    assert "polish" not in s["astar"] and all("cost_planned" not in r.extras for r in read_rows(tmp_path / "astar.jsonl"))
    pol = s["astar_raw"]["polish"]
    assert pol["cost_ratio_planned"]["mean"] > pol["cost_ratio_polished"]["mean"] == s["astar_raw"]["cost_ratio"]["mean"]
    assert pol["shortened"] >= 2 and pol["kept_planned"] == 0 and pol["polish_ms"]["n"] == 3
    md = (tmp_path / "summary.md").read_text()
    assert "ratio as planned" in md and "| astar_raw | " in md.split("Polished")[1]
    rows = run_planner("optimum", probs[:1], RunConfig(options={"polish": True}), progress=False)  # takes no options
    assert rows[0].success and rows[0].cost <= rows[0].extras["cost_planned"] + 1e-9
    with pytest.raises(ValueError, match="polish must be true or false"):
        run_planner("astar", probs[:1], RunConfig(options={"polish": "yes"}), progress=False)


def test_polish_keeps_the_planned_path_when_the_polished_one_is_invalid(monkeypatch):
    import ppnet.geometry.paths as paths
    from ppnet.bench.polish import polish_row
    from ppnet.geometry.validity import check_path

    p = Problem("k", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, np.array([[25.0, 25.0, 4.0]]))
    planned = [[5.0, 25.0], [25.0, 35.0], [45.0, 25.0]]
    assert check_path(p, planned).valid
    row = BenchRow("k", "x", True, planned, check_path(p, planned).cost, 1.0)
    monkeypatch.setattr(paths, "simplify", lambda P, chk: P[[0, -1]])  # a "polish" straight through the disc
    out = polish_row(p, row)
    assert out.success and out.path == planned and out.cost == out.extras["cost_planned"]
    assert out.extras["polish_kept"].startswith("polished path invalid")


@pytest.mark.ompl
def test_polished_ompl_path_is_never_longer_and_stays_valid():
    import sys

    from ppnet.bench.interpreters import probe_ompl
    from ppnet.geometry.validity import check_path

    if "rrtstar" not in probe_ompl(sys.executable).get("planners", []):
        pytest.skip("ompl 2.0 not installed")
    probs = [Problem(i, 50.0, (5.0, 25.0 + i), (45.0, 25.0 - i), 1.0, np.array([[25.0, 25.0, 4.0]]))
             for i in range(2)]
    # until the first path within 3 x the optimum, 20 s at most: no short budget for a loaded machine to miss
    rows = run_planner("rrtstar", probs, RunConfig(time_limit=20.0, until=3.0, options={"polish": True}), progress=False)
    for p, r in zip(probs, rows):
        assert r.success and check_path(p, r.path).valid
        assert r.cost <= r.extras["cost_planned"] + 1e-9 and r.extras["polish_ms"] >= 0
