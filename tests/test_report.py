"""ppnet report: every part runs in miniature, writes its result and its section, and a second
run skips what is done."""

from __future__ import annotations

import json

import pytest

from ppnet.bench.experiments import reproduce
from ppnet.bench.experiments.reproduce import PARTS, SCALES, parse_parts, run_report, u_turn_problem
from ppnet.cli import main


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    lines = []
    run_report(out, SCALES["test"], progress=False, log=lines.append)
    return out, lines


def test_every_part_writes_its_result_and_section(report):
    out, _ = report
    text = (out / "results.md").read_text()
    assert "Not run" not in text
    for name, (_run, _render, title) in PARTS.items():
        res = json.loads((out / "parts" / name / "result.json").read_text())
        meta = res["meta"]
        assert meta["command"].endswith(f"--parts {name}") and meta["wall_s"] >= 0 and meta["seeds"]
        assert f"## {title}" in text
    for png in ("fig1_ppnet_vs_rrtstar.png", "fig4_clearance.png", "fig56_random.png", "fig56_u-turn.png",
                "table1_curves.png", "table2_curves.png", "table3_curves.png"):
        assert (out / "results_figures" / png).stat().st_size > 1000
        if "curves" in png:  # each table's training curves are referenced in its section
            assert f"results_figures/{png})" in text
    assert "paper: IoU" in text and "94.68 %" in text and "0.118 ± 1.088" in text  # quoted columns beside


def test_measured_rows_are_consistent(report):
    out, _ = report
    t4 = json.loads((out / "parts" / "table4" / "result.json").read_text())
    assert t4["planners"][0] == "ppnet" and len([n for n in t4["planners"] if n.startswith("mpnet_")]) == 5
    for n in t4["planners"]:
        sm = t4["summary"][n]
        assert sm["problems"] == SCALES["test"].test_count and 0 <= sm["successes"] <= sm["problems"]
    t5 = json.loads((out / "parts" / "table5" / "result.json").read_text())
    for pct in ("0", "2", "5"):
        for n in t5["planners"]:
            tg = t5["ratios"][pct][n]["target"]
            assert 0 <= tg["reached"] <= t5["ratios"][pct][n]["problems"]
    data = json.loads((out / "parts" / "data" / "result.json").read_text())
    assert {r["method"] for r in data["rows"]} == {"edage", *reproduce.METHODS}
    assert all(r["count"] == SCALES["test"].train_count for r in data["rows"])
    # the test scale labels as the cpu scale does: the paper's curves, the planners' paths without a cost target
    man = {r["method"]: json.loads((out / "data" / f"{r['method']}_c1" / "manifest.json").read_text())
           for r in data["rows"]}
    assert man["edage"]["config"]["tighten"] is False
    assert all(man[m]["labels"]["ratio"] == 0.0 for m in reproduce.METHODS)
    t3 = json.loads((out / "parts" / "table3" / "result.json").read_text())
    for r in t3["rows"]:  # the paper's rule, exactly and at the image's resolution, beside the default extraction
        assert r["status"] == "ok" and r["image_size"] == SCALES["test"].train_image
        for k in ("paper_success", "paper_image_success", "greedy_success", "success", "image_success"):
            assert 0.0 <= r[k] <= 1.0, k
        assert r["paper_image_success"] >= r["paper_success"]  # a looser judge of the same paths


def test_second_run_skips_finished_parts(report):
    out, _ = report
    before = {n: (out / "parts" / n / "result.json").read_bytes() for n in PARTS}
    lines = []
    run_report(out, SCALES["test"], progress=False, log=lines.append)
    assert all("skipped" in line for line in lines) and len(lines) == len(PARTS)
    assert before == {n: (out / "parts" / n / "result.json").read_bytes() for n in PARTS}


def test_a_folder_keeps_its_scale(report):
    out, _ = report
    with pytest.raises(ValueError, match="scale"):
        run_report(out, SCALES["smoke"], ["fig4"], progress=False)


def test_bad_part_is_one_line(tmp_path, capsys):
    with pytest.raises(ValueError, match="valid:"):
        parse_parts("table9")
    assert main(["report", "--out", str(tmp_path / "r"), "--parts", "table1,nope"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "nope" in err[0]


def test_u_turn_world_is_valid_and_needs_the_turn():
    from ppnet.planners import make_planner_local

    p = u_turn_problem()
    r = make_planner_local("optimum").plan(p)
    straight = abs(p.goal[1] - p.start[1])
    assert r.success and r.cost > 2.5 * straight  # out through the open side and back around


@pytest.mark.slow
def test_smoke_scale_from_the_command_line(tmp_path):
    """The README's command at the smoke scale (about 10 minutes here): every part written."""
    out = tmp_path / "smoke"
    assert main(["report", "--out", str(out), "--scale", "smoke", "--quiet"]) == 0
    text = (out / "results.md").read_text()
    assert "Not run" not in text
    assert all((out / "parts" / n / "result.json").exists() for n in PARTS)


def test_report_plan_lists_every_part_and_runs_nothing(tmp_path, capsys):
    from ppnet.bench.experiments.plan import report_plan
    from ppnet.bench.experiments.reproduce import PARTS, SCALES
    from ppnet.cli import main

    runs = report_plan(SCALES["smoke"], list(PARTS))
    assert {r.part for r in runs} == set(PARTS)
    assert all(r.hours >= 0 for r in runs) and any(r.bound for r in runs)
    assert main(["report", "--scale", "smoke", "--plan", "--parts", "table4,table5"]) == 0
    out = capsys.readouterr().out
    assert "ppnet report --scale smoke" in out and "table5" in out and "table1" not in out and "total: about" in out
    assert "this CPU h" in out and "this CPU: about" in out
    assert main(["report", "--scale", "smoke"]) == 2  # a run needs --out


def test_cpu_scale_is_the_informative_one():
    """Tables I and II at >= 128 px with one budget; Table III at the same side, the paper's labels,
    the planners' own paths and the paper's rule; its plan says whether it fits a 3-hour session."""
    from ppnet.bench.experiments.plan import CPU, format_plan, report_plan

    s = SCALES["cpu"]
    assert s.study_image >= 128 and s.table1_iters == s.study_iters and s.study_optimizer in ("", "sgd")
    assert s.train_image == s.study_image and s.edage_labels == "paper" and s.label_ratio == 0
    assert (s.seg_preset, s.gen_preset) == ("nat-mini", "gen-mini") and "paper" in s.ppnet_decoders
    runs = report_plan(s, ["table1", "table3"])
    trains = [r for r in runs if r.what.startswith("train SpaceSegNet")]
    assert len(trains) == len(s.table1) and all(r.cpu_hours > r.hours > 0 for r in trains)
    text = format_plan(s, runs)
    total = sum(r.cpu_hours for r in runs)
    assert ("does NOT fit" in text) == (total > CPU["session_h"])
