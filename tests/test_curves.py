"""Training runs' logs: the summary over resumed sessions, the curves figure, ``ppnet curves``."""

import json

import pytest

from ppnet.cli import main
from ppnet.nn.zoo import read_log, run_summary

HEADER = "iter,loss,lr,it_per_s,elapsed_s,val_iou,val_walk_success_gt\n"


def _run(tmp_path, rows):
    d = tmp_path / "run"
    d.mkdir()
    (d / "log.csv").write_text(HEADER + "".join(rows))
    return d


def test_summary_adds_the_sessions_of_a_resumed_run(tmp_path):
    run = _run(tmp_path, ["20,0.9,0.01,2.0,10.0,,\n", "40,0.8,0.02,2.0,20.0,0.5,\n",
                          "60,0.7,0.03,1.5,5.0,,\n", "80,0.6,0.04,1.5,12.5,0.6,\n"])
    s = run_summary(run)
    assert s["iters"] == 80 and s["sessions"] == 2
    assert s["wall_s"] == pytest.approx(32.5)  # 20 s in the first session, 12.5 in the resumed one
    assert s["it_per_s_last"] == 1.5
    assert s["last_val"] == {"val_iou": 0.6}
    assert read_log(run)[0]["val_iou"] is None


def test_summary_of_a_folder_without_a_log_is_one_clear_error(tmp_path):
    with pytest.raises(ValueError, match="no log.csv"):
        run_summary(tmp_path)


def test_curves_command_writes_the_figure_and_the_summaries(tmp_path, capsys):
    a = _run(tmp_path, [f"{20 * i},{1.0 / i},0.01,2.0,{10.0 * i},{0.1 * i if i % 2 == 0 else ''},\n"
                        for i in range(1, 9)])
    out = tmp_path / "c.png"
    assert main(["curves", f"seg={a}", "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    first = json.loads(capsys.readouterr().out.splitlines()[0])
    assert first["run"] == "seg" and first["iters"] == 160 and first["last_val"]["val_iou"] == pytest.approx(0.8)


def test_curves_command_on_a_folder_that_is_no_run_exits_2(tmp_path, capsys):
    assert main(["curves", str(tmp_path), "--out", str(tmp_path / "c.png")]) == 2
    assert "no log.csv" in capsys.readouterr().err
