"""nn.study in miniature: rows with their fields, cached rows on a second call, identical seeds
give identical rows (timings aside), settings that differ from a cached row raise."""

import json

import numpy as np
import pytest
import torch

from ppnet.bench.experiments import study
from ppnet.bench.experiments.study import TIMING_FIELDS, PPNetStudy, SegStudy, ppnet_study, seg_study, train_step_seconds

SEG_FIELDS = {"preset", "encoder", "decoder", "params", "gmacs", "iters", "batch", "image_size", "train_s", "iou",
              "corridor_success", "eval_count", "final_loss", "status", "space_frac", "gt_space_frac"}
PPNET_FIELDS = {"label", "dataset", "samples", "seg_iters", "gen_iters", "train_s", "success", "cost_mean", "cost_std",
                "ratio_mean", "iou", "eval_count", "status", "space_frac", "greedy_success"}


def _no_timing(rows):
    return [{k: v for k, v in r.items() if k not in TIMING_FIELDS} for r in rows]


def _no_training(monkeypatch):
    def refuse(*a, **k):
        raise AssertionError("a cached study trained again")

    monkeypatch.setattr("ppnet.nn.train.train", refuse)


def test_seg_study_rows_cache_and_determinism(tmp_path, monkeypatch):
    torch.set_num_threads(1)
    kw = dict(iters=2, batch=2, image_size=64, eval_count=3, eval_seed=11, workers=0)
    rows = seg_study(["nat-micro", "conv-micro"], tmp_path / "a", SegStudy(**kw))
    assert [r["preset"] for r in rows] == ["nat-micro", "conv-micro"]
    for r in rows:
        assert SEG_FIELDS <= set(r), SEG_FIELDS - set(r)
        assert r["status"] == "ok" and r["iters"] == 2 and r["image_size"] == 64 and r["eval_count"] == 3
        assert 0.0 <= r["iou"] <= 1.0 and r["corridor_success"] in (0.0, 1 / 3, 2 / 3, 1.0)
        assert r["params"] > 0 and r["gmacs"] > 0 and np.isfinite(r["final_loss"])
    assert rows[0]["encoder"] == "nat" and rows[1]["encoder"] == "conv" and rows[0]["decoder"] == "uper-16"
    assert rows[0]["gmacs"] > rows[1]["gmacs"]  # same shape; NAT's attention matmuls are counted
    cached = json.loads((tmp_path / "a" / "nat-micro" / "study.json").read_text())
    assert cached["row"] == rows[0]

    with monkeypatch.context() as m:  # a second call: the cached rows, no training
        _no_training(m)
        assert seg_study(["nat-micro", "conv-micro"], tmp_path / "a", SegStudy(**kw)) == rows
        with pytest.raises(ValueError, match="iters"):
            seg_study(["nat-micro"], tmp_path / "a", SegStudy(**{**kw, "iters": 3}))

    again = seg_study(["nat-micro"], tmp_path / "b", SegStudy(**kw))
    assert _no_timing(again) == _no_timing(rows[:1])


def test_seg_study_resumes_a_killed_run(tmp_path):
    """A run killed after its first checkpoint ends as the uninterrupted one."""
    from ppnet.nn.train import TrainConfig, train

    kw = dict(iters=2, batch=2, image_size=64, eval_count=2, eval_seed=11, workers=0)
    train(TrainConfig(task="seg", preset="nat-micro", image_size=64, out=str(tmp_path / "k" / "nat-micro"), iters=2,
                      batch=2, ckpt_every=1, log_every=1, val_count=0, workers=0, progress=False), stop_after=1)
    row = seg_study(["nat-micro"], tmp_path / "k", SegStudy(**kw))[0]
    assert row["resumed_from"] == 1
    ref = seg_study(["nat-micro"], tmp_path / "r", SegStudy(**kw))[0]
    assert ref["resumed_from"] == 0
    skip = set(TIMING_FIELDS) | {"resumed_from"}
    assert {k: v for k, v in row.items() if k not in skip} == {k: v for k, v in ref.items() if k not in skip}


def _tiny_dataset(root, seed, count=4):
    from ppnet.data.dataset import GenerateJob, generate_dataset
    from ppnet.data.edage import EdageConfig

    generate_dataset(GenerateJob(root, EdageConfig(image_size=64), seed=seed, count=count), progress=False)
    return root


def _planner_dataset(root, count=3):
    """A planner-labelled dataset the way ``ppnet generate --method`` writes one, with grid A*
    standing in (in-process) for OMPL's RRT*."""
    from ppnet.data.edage import EdageConfig
    from ppnet.data.planned import PlannerJob, generate_planner_dataset
    from ppnet.planners.astar import AStarPlanner

    def solve(method, problems, options, workers, timeout_s):
        out = []
        for p in problems:
            r = AStarPlanner().plan(p)
            out.append({"success": r.success, "threshold_reached": r.success, "path": r.path, "time_ms": r.time_ms,
                        "threshold_ms": r.time_ms})
        return out

    generate_planner_dataset(PlannerJob(root, count, seed=4, cfg=EdageConfig(image_size=64), method="rrtstar"), solve,
                             progress=False)
    return root


def test_ppnet_study_rows_cache_and_determinism(tmp_path, monkeypatch):
    torch.set_num_threads(1)
    ds = {"edage": _tiny_dataset(tmp_path / "d_edage", 3), "rrtstar": _planner_dataset(tmp_path / "d_rrt")}
    kw = dict(seg_preset="conv-micro", gen_preset="gen-micro", seg_iters=2, gen_iters=2, batch=2, eval_count=3,
              eval_seed=13, workers=0)
    rows = ppnet_study(ds, tmp_path / "a", PPNetStudy(**kw))
    assert [r["label"] for r in rows] == ["edage", "rrtstar"]
    assert [r["method"] for r in rows] == ["edage", "rrtstar"] and [r["samples"] for r in rows] == [4, 3]
    for r in rows:
        assert PPNET_FIELDS <= set(r), PPNET_FIELDS - set(r)
        assert r["status"] == "ok" and r["image_size"] == 64 and r["decoder"] == "hybrid"
        assert 0.0 <= r["success"] <= 1.0 and 0.0 <= r["iou"] <= 1.0
        if r["success"]:
            assert r["cost_mean"] > 0 and r["cost_std"] >= 0 and r["ratio_mean"] > 0.5
        model = tmp_path / "a" / r["label"] / "model"
        card = json.loads((model / "card.json").read_text())
        assert card["seg"]["preset"] == "conv-micro" and card["gen"]["preset"] == "gen-micro"
    gen_cfg = json.loads((tmp_path / "a" / "edage" / "gen" / "config.json").read_text())["train"]
    assert gen_cfg["seg_model"].endswith("seg/model.pt") and gen_cfg["pred_frac"] == 0.5  # the shipped recipe
    assert gen_cfg["image_size"] == 64 and gen_cfg["optimizer"] == "adamw"

    with monkeypatch.context() as m:
        _no_training(m)
        assert ppnet_study(ds, tmp_path / "a", PPNetStudy(**kw)) == rows

    again = ppnet_study({"edage": ds["edage"]}, tmp_path / "b", PPNetStudy(**kw))
    assert _no_timing(again) == _no_timing(rows[:1])


def test_ppnet_study_refuses_mixed_sizes(tmp_path):
    from ppnet.data.dataset import GenerateJob, generate_dataset
    from ppnet.data.edage import EdageConfig

    a = _tiny_dataset(tmp_path / "a", 1, count=1)
    b = tmp_path / "b"
    generate_dataset(GenerateJob(b, EdageConfig(image_size=96), seed=1, count=1), progress=False)
    with pytest.raises(ValueError, match="image size"):
        ppnet_study({"a": a, "b": b}, tmp_path / "out", PPNetStudy(seg_preset="conv-micro", gen_preset="gen-micro",
                                                                    seg_iters=1, gen_iters=1, batch=1, eval_count=1,
                                                                    eval_seed=1))


def test_train_step_seconds(tmp_path):
    from ppnet.nn.train import TrainConfig

    r = train_step_seconds(TrainConfig(preset="nat-micro", image_size=64, batch=2, threads=1), steps=1)
    assert r["image_size"] == 64 and r["s_per_iter"] > 0 and r["load_s_per_batch"] > 0
    g = train_step_seconds(TrainConfig(task="gen", preset="gen-micro", image_size=64, batch=2, threads=1,
                                       seg_model="conv-micro"), steps=1)
    assert g["task"] == "gen" and g["s_per_iter"] > 0
    assert study.STUDY_FILE == "study.json"


def test_seg_study_records_a_diverged_run(tmp_path, monkeypatch):
    """A NaN loss (the paper's DiNAT 'can not converge') is a row with a status and no figures,
    cached like any other."""
    kw = dict(iters=3, batch=2, image_size=64, eval_count=1, eval_seed=11, workers=0, lr=1e12)
    row = seg_study(["nat-micro"], tmp_path, SegStudy(**kw))[0]
    assert row["status"].startswith("diverged") and row["iou"] is None and row["corridor_success"] is None
    with monkeypatch.context() as m:
        _no_training(m)
        assert seg_study(["nat-micro"], tmp_path, SegStudy(**kw)) == [row]


def test_torchrun_command_parses_back_to_the_same_settings():
    from ppnet.cli import build_parser
    from ppnet.commands.nets import _train_config
    from ppnet.bench.experiments.study import torchrun_command
    from ppnet.nn.train import TrainConfig

    cfg = TrainConfig(task="gen", preset="gen-rt", data="a,b", out="runs/x", iters=7, lr=2e-3, image_size=96,
                      seed=3)
    cmd = torchrun_command(cfg, 4)
    assert cmd[1:5] == ["-m", "torch.distributed.run", "--standalone", "--nproc_per_node=4"]
    args = build_parser().parse_args(cmd[cmd.index("ppnet.cli") + 1:])
    assert _train_config(args) == cfg
