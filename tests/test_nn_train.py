"""Training loop: the schedule, self-describing checkpoints, and resume == uninterrupted."""

import json
from dataclasses import replace

import pytest
import torch

from ppnet.nn.checkpoint import load_model
from ppnet.nn.train import TrainConfig, lr_at, train


def tiny(out, task="seg", **kw):
    preset = "nat-micro" if task == "seg" else "gen-micro"
    base = dict(task=task, preset=preset, out=str(out), iters=6, batch=2, ckpt_every=3, log_every=1,
                val_count=2, workers=0, progress=False)
    return TrainConfig(**{**base, **kw})


def test_schedule_warmup_then_poly():
    cfg = TrainConfig(iters=1000, warmup=100, lr=0.08, min_lr=0.0)
    assert lr_at(cfg, 0) < 1e-6
    assert lr_at(cfg, 50) == pytest.approx(0.08 * 0.95 * 0.5, rel=1e-3)
    assert lr_at(cfg, 500) == pytest.approx(0.04)
    assert lr_at(cfg, 1000) == 0.0
    assert TrainConfig(task="gen").optimizer == "adamw" and TrainConfig(task="gen").lr == 1e-3
    assert TrainConfig().optimizer == "sgd" and TrainConfig().lr == 0.08 and TrainConfig().batch == 8


def test_bad_settings_raise():
    with pytest.raises(ValueError, match="task"):
        TrainConfig(task="detect")
    with pytest.raises(ValueError, match="bogus"):
        TrainConfig.from_dict({"bogus": 1})


def _weights(path):
    m, meta = load_model(path)
    return m.state_dict(), meta


@pytest.mark.parametrize("task", ["seg", "gen"])
def test_resume_equals_uninterrupted(tmp_path, task):
    torch.set_num_threads(1)
    train(tiny(tmp_path / "a", task))
    train(tiny(tmp_path / "b", task), stop_after=3)  # "killed" right after the checkpoint at 3
    assert json.loads((tmp_path / "b" / "model.json").read_text())["meta"]["iter"] == 3
    train(tiny(tmp_path / "b", task))  # same command again: resumes at 3
    a, meta_a = _weights(tmp_path / "a" / "model.pt")
    b, meta_b = _weights(tmp_path / "b" / "model.pt")
    assert meta_a["iter"] == meta_b["iter"] == 6
    for k in a:
        assert torch.equal(a[k], b[k]), k
    log_a = (tmp_path / "a" / "log.csv").read_text().splitlines()
    log_b = (tmp_path / "b" / "log.csv").read_text().splitlines()
    assert [r.split(",")[:3] for r in log_a] == [r.split(",")[:3] for r in log_b]  # iter, loss, lr


def test_resume_refuses_other_settings(tmp_path):
    train(tiny(tmp_path / "a"), stop_after=3)
    with pytest.raises(ValueError, match="batch"):
        train(TrainConfig(**{**tiny(tmp_path / "a").to_dict(), "batch": 4}))


def test_model_file_describes_itself(tmp_path):
    train(tiny(tmp_path / "a"), stop_after=3)
    info = json.loads((tmp_path / "a" / "model.json").read_text())
    assert info["kind"] == "seg" and info["config"]["image_size"] == 64
    assert info["meta"]["train_config"]["preset"] == "nat-micro"
    assert "val_iou" in info["meta"]["val"] and info["params"] > 0
    m, _ = load_model(tmp_path / "a" / "model.pt")
    assert m(torch.rand(1, 3, 64, 64))[0].shape == (1, 2, 64, 64)


def test_image_size_replaces_the_presets(tmp_path):
    train(tiny(tmp_path / "a", image_size=96, iters=1, ckpt_every=1, val_count=1))
    info = json.loads((tmp_path / "a" / "model.json").read_text())
    assert info["config"]["image_size"] == 96 and info["meta"]["data"]["image_size"] == 96
    with pytest.raises(ValueError, match="image_size"):  # resume refuses another size
        train(tiny(tmp_path / "a", image_size=64, iters=1, ckpt_every=1, val_count=1))


@pytest.mark.slow
def test_torchrun_ddp_two_cpu_ranks(tmp_path):
    """Two gloo ranks on CPU: the documented multi-GPU path, exercised without GPUs."""
    import subprocess
    import sys

    out = tmp_path / "ddp"
    cmd = [sys.executable, "-m", "torch.distributed.run", "--nproc_per_node", "2", "--master_port", "29533",
           "-m", "ppnet.cli", "train", "seg", "--preset", "nat-micro", "--out", str(out), "--iters", "4",
           "--batch", "2", "--ckpt-every", "2", "--val-count", "2", "--workers", "0", "--threads", "1",
           "--no-progress"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    info = json.loads((out / "model.json").read_text())
    assert info["meta"]["world"] == 2 and info["meta"]["iter"] == 4


def test_warm_start_and_two_dataset_folders(tmp_path):
    """--init starts a new run from a model's weights; --data "a,b" concatenates folders;
    validation splits over the --val-obstacles families."""
    from ppnet.data.dataset import GenerateJob, generate_dataset
    from ppnet.data.edage import EdageConfig
    from ppnet.nn.data import DataConfig, make_dataset, validation_samples

    roots = []
    for fam in ("circles", "maps"):
        root = tmp_path / fam
        generate_dataset(GenerateJob(root, EdageConfig(image_size=64, obstacles=fam), seed=3, count=4),
                         progress=False)
        roots.append(str(root))
    data = ",".join(roots)
    assert len(make_dataset(DataConfig(source=data, image_size=64))) == 8
    val = validation_samples(DataConfig(image_size=64, obstacles="circles,maps"), 3)
    assert [s.problem.kind for s in val] == ["circles", "circles", "map"]
    train(tiny(tmp_path / "a"), stop_after=3)
    base, _ = _weights(tmp_path / "a" / "model.pt")
    cfg = tiny(tmp_path / "b", data=data, init=str(tmp_path / "a" / "model.pt"), iters=1,
               val_obstacles="circles,maps", lr=1e-9)
    train(cfg)
    warm, meta = _weights(tmp_path / "b" / "model.pt")
    assert meta["train_config"]["init"].endswith("model.pt")
    params = {n for n, _ in load_model(tmp_path / "a" / "model.pt")[0].named_parameters()}
    for k in params:  # lr ~ 0: one step leaves the warm-started weights where they were (not BN stats)
        assert torch.allclose(base[k].float(), warm[k].float(), atol=1e-5), k
    with pytest.raises(ValueError, match="not a"):
        train(TrainConfig(task="gen", preset="gen-micro", out=str(tmp_path / "c"), iters=1, batch=2,
                          init=str(tmp_path / "a" / "model.pt"), val_count=1, workers=0, progress=False))


def test_warm_start_at_another_resolution(tmp_path):
    """--init of a model trained at one side into a run at another: the convolutions carry over
    unchanged and WaypointGenNet's position embedding is resized; another preset is refused."""
    import torch.nn.functional as F

    from ppnet.nn.gennet import WaypointGenNet
    from ppnet.nn.train import warm_state

    torch.set_num_threads(1)
    train(tiny(tmp_path / "g64", task="gen", iters=1))
    small, _ = load_model(tmp_path / "g64" / "model.pt")
    big_cfg = replace(small.cfg, image_size=96)
    target = WaypointGenNet(big_cfg)
    state = warm_state(small, target, "g64")
    target.load_state_dict(state)
    for k, v in small.state_dict().items():
        if k.split(".")[-1] == "pos":  # (1, g, g, w): 8 x 8 at 64 px, 12 x 12 at 96
            want = tuple(target.state_dict()[k].shape)
            assert tuple(v.shape) != want and tuple(state[k].shape) == want
            resized = F.interpolate(v.permute(0, 3, 1, 2), size=want[1:3], mode="bilinear",
                                    align_corners=False).permute(0, 2, 3, 1)
            assert torch.allclose(state[k], resized)
        else:
            assert torch.equal(state[k], v), k
    assert any(k.split(".")[-1] == "pos" for k in state)
    train(tiny(tmp_path / "g96", task="gen", iters=1, image_size=96, init=str(tmp_path / "g64" / "model.pt")))
    assert load_model(tmp_path / "g96" / "model.pt")[0].cfg.image_size == 96
    with pytest.raises(ValueError, match="not a"):
        warm_state(small, WaypointGenNet(replace(big_cfg, stem=16)), "g64", "gen-micro")


def test_distillation_from_a_teacher(tmp_path):
    """--teacher: the student learns from the teacher's outputs as well as the labels; a teacher
    of the other task or another resolution is refused in one line."""
    torch.set_num_threads(1)
    train(tiny(tmp_path / "t", iters=3))
    teacher = tmp_path / "t" / "model.pt"
    figs = train(tiny(tmp_path / "s", teacher=str(teacher), distill=0.7))
    assert "val_iou" in figs
    meta = json.loads((tmp_path / "s" / "model.json").read_text())["meta"]
    assert meta["train_config"]["teacher"] == str(teacher) and meta["train_config"]["distill"] == 0.7
    # the teacher term changes the loss: the same run without it logs another first loss
    train(tiny(tmp_path / "n"))
    first = [(tmp_path / d / "log.csv").read_text().splitlines()[1].split(",")[1] for d in ("s", "n")]
    assert first[0] != first[1]
    train(tiny(tmp_path / "g", "gen", iters=3))
    with pytest.raises(ValueError, match="is a gen model, not seg"):
        train(tiny(tmp_path / "x", teacher=str(tmp_path / "g" / "model.pt")))
    with pytest.raises(ValueError, match="distillation needs the same resolution"):
        train(tiny(tmp_path / "y", teacher=str(teacher), image_size=96))
    with pytest.raises(ValueError, match="distill"):
        TrainConfig(distill=1.5)
    with pytest.raises(ValueError, match="teacher"):  # a run keeps its teacher
        train(tiny(tmp_path / "s", teacher=""))
