"""The CLI's exit codes: no command -> 1 with the help; an argparse error -> 2 with its usage;
bad input -> 2 with one line and no traceback; ``verify`` of a corrupted dataset -> 1 with the
defect and a summary line."""

import json
import shutil
import subprocess
import sys

import pytest

from ppnet.cli import COMMAND_MODULES, main


def test_no_command_prints_the_help_and_exits_1(capsys):
    assert main([]) == 1
    out = capsys.readouterr().out
    assert out.startswith("usage: ppnet")
    for command in ("generate", "verify", "plan", "bench", "train", "demo", "report"):
        assert command in out
    assert len(COMMAND_MODULES) >= 5


@pytest.mark.parametrize("argv, message", [
    (["no-such-command"], "invalid choice: 'no-such-command'"),
    (["plan", "--start", "1", "x"], "argument --start: invalid float value: 'x'"),
    (["generate", "--count", "3"], "the following arguments are required: --out"),
    (["verify"], "the following arguments are required: dir"),
    (["plan", "--no-such-flag"], "unrecognized arguments: --no-such-flag"),
])
def test_argparse_errors_exit_2_with_the_usage(capsys, argv, message):
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: ppnet") and message in err.splitlines()[-1]


@pytest.mark.parametrize("argv, message", [
    (["plan", "--map", "MISSING.png", "--start", "1", "1", "--goal", "2", "2", "--clearance", "1"],
     "ppnet plan: error: problem 'MISSING': field 'map': map file not found"),
    (["plan", "--map", "BAD.png", "--start", "1", "1", "--goal", "2", "2", "--clearance", "1"],
     "ppnet plan: error: problem 'BAD': field 'map': cannot read map image"),
    (["plan", "--problems", "NEG.jsonl", "--out", "r.jsonl"],
     "ppnet plan: error: problem 1: field 'world_size': must be > 0, got -5.0"),
    (["plan", "--planner", "nope", "--problems", "OK.jsonl", "--out", "r.jsonl"], "ppnet plan: error: unknown planner 'nope'"),
    (["plan", "--planner", "astar", "--option", "foo=1", "--problems", "OK.jsonl", "--out", "r.jsonl"],
     "ppnet plan: error: planner 'astar' does not take option(s) ['foo']"),
    (["verify", "NOWHERE"], "ppnet verify: error: NOWHERE has no manifest.json (not a ppnet dataset)"),
    (["generate", "--out", "g", "--count", "0"], "ppnet generate: error: --count must be >= 1, got 0"),
    (["demo", "--count", "-1", "--out", "d"], "ppnet demo: error: --count must be >= 0, got -1"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "BAD.png").write_text("not a png")
    (tmp_path / "NEG.jsonl").write_text(json.dumps({"id": 1, "world_size": -5, "start": [1, 1], "goal": [2, 2],
                                                    "clearance": 1, "circles": []}) + "\n")
    (tmp_path / "OK.jsonl").write_text(json.dumps({"id": 1, "world_size": 50, "start": [1, 1], "goal": [2, 2],
                                                   "clearance": 1, "circles": []}) + "\n")
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and len(err.strip().splitlines()) == 1, err


def test_a_fresh_process_prints_no_traceback(tmp_path):
    """The installed entry point, as a user runs it: bad input is one line on stderr, exit 2."""
    res = subprocess.run([sys.executable, "-m", "ppnet.cli", "plan", "--map", str(tmp_path / "missing.png"),
                          "--start", "1", "1", "--goal", "2", "2", "--clearance", "1"],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and res.stdout == ""
    assert "Traceback" not in res.stderr and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert res.stderr.startswith("ppnet plan: error: problem 'missing': field 'map': map file not found")


@pytest.fixture(scope="module")
def small_dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("cli") / "ds"
    assert main(["generate", "--out", str(root), "--count", "3", "--image-size", "64", "--quiet"]) == 0
    return root


def _copy(src, tmp_path):
    dst = tmp_path / "ds"
    shutil.copytree(src, dst)
    return dst, [json.loads(x) for x in (dst / "problems.jsonl").read_text().splitlines()]


def test_verify_of_a_good_dataset_exits_0(small_dataset, capsys):
    assert main(["verify", str(small_dataset), "--quiet"]) == 0
    assert capsys.readouterr().out.strip() == f"{small_dataset}: 3 samples, all valid"


def test_verify_of_a_swapped_mask_exits_1_with_the_defect(small_dataset, tmp_path, capsys):
    root, recs = _copy(small_dataset, tmp_path)
    shutil.copy(root / recs[0]["files"]["space"], root / recs[1]["files"]["space"])  # sample 1 gets 0's mask
    assert main(["verify", str(root), "--quiet"]) == 1
    assert capsys.readouterr().err.splitlines() == ["problem 1: space mask does not match the tube of the path",
                                                    f"{root}: 1 defects in 3 samples"]


def test_verify_of_a_changed_record_and_a_truncated_image_exits_1(small_dataset, tmp_path, capsys):
    root, recs = _copy(small_dataset, tmp_path)
    recs[2]["cost"] += 1.0
    (root / "problems.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs))
    f = root / recs[0]["files"]["waypoints"]
    f.write_bytes(f.read_bytes()[:40])
    assert main(["verify", str(root), "--quiet"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 3 and err[-1] == f"{root}: 2 defects in 3 samples"
    assert err[0].startswith(f"problem 0: cannot read waypoints image {root / recs[0]['files']['waypoints']}")
    assert err[1].startswith(f"problem 2: cost {recs[2]['cost']} != path length")
