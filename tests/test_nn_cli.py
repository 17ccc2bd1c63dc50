"""ppnet train / model-info / export / pack-model through the CLI."""

import json

import pytest

from ppnet.cli import main


def test_model_info_prints_params_and_flops(capsys):
    assert main(["model-info", "nat-micro"]) == 0
    out = capsys.readouterr().out
    assert "M parameters" in out and "GFLOPs" in out and "64 x 64" in out


def test_model_info_bad_preset_is_one_line_error(capsys):
    assert main(["model-info", "nat-giant"]) == 2
    err = capsys.readouterr().err
    assert "nat-mini" in err and "Traceback" not in err


def test_train_cli_fills_config_and_resumes(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["train", "seg", "--preset", "nat-micro", "--out", str(out), "--iters", "2", "--batch", "2",
            "--ckpt-every", "2", "--val-count", "2", "--workers", "0", "--threads", "1", "--no-progress"]
    assert main(args) == 0
    cfg = json.loads((out / "config.json").read_text())["train"]
    assert cfg["iters"] == 2 and cfg["optimizer"] == "sgd" and cfg["lr"] == 0.08 and cfg["progress"] is False
    assert main(args) == 0  # finished run: nothing to do, still succeeds
    assert main(args[:-1] + ["--batch", "4"]) == 2  # other settings in the same folder: refused
    assert "batch" in capsys.readouterr().err


def test_pack_model_checks_kinds(tmp_path, capsys):
    from ppnet.nn.checkpoint import save_model
    from ppnet.nn.gennet import PRESETS as GEN, WaypointGenNet
    from ppnet.nn.segnet import PRESETS as SEG, SpaceSegNet

    save_model(tmp_path / "s.pt", SpaceSegNet(SEG["nat-micro"]))
    save_model(tmp_path / "g.pt", WaypointGenNet(GEN["gen-micro"]))
    assert main(["pack-model", "--seg", str(tmp_path / "s.pt"), "--gen", str(tmp_path / "g.pt"),
                 "--out", str(tmp_path / "m")]) == 0
    assert (tmp_path / "m" / "seg.pt").exists() and (tmp_path / "m" / "card.json").exists()
    assert main(["pack-model", "--seg", str(tmp_path / "g.pt"), "--gen", str(tmp_path / "s.pt"),
                 "--out", str(tmp_path / "x")]) == 2


def test_pack_model_half_is_smaller_and_close(tmp_path):
    import torch

    from ppnet.nn.checkpoint import load_model, save_model
    from ppnet.nn.gennet import PRESETS as GEN, WaypointGenNet
    from ppnet.nn.segnet import PRESETS as SEG, SpaceSegNet

    torch.manual_seed(0)
    seg = SpaceSegNet(SEG["nat-micro"]).eval()
    save_model(tmp_path / "s.pt", seg)
    save_model(tmp_path / "g.pt", WaypointGenNet(GEN["gen-micro"]))
    assert main(["pack-model", "--seg", str(tmp_path / "s.pt"), "--gen", str(tmp_path / "g.pt"),
                 "--out", str(tmp_path / "m"), "--half"]) == 0
    assert (tmp_path / "m" / "seg.pt").stat().st_size < 0.6 * (tmp_path / "s.pt").stat().st_size
    m, meta = load_model(tmp_path / "m" / "seg.pt")
    assert meta["stored_dtype"] == "float16" and next(m.parameters()).dtype == torch.float32
    x = torch.rand(1, 3, 64, 64)
    with torch.no_grad():
        assert torch.allclose(m(x)[0], seg(x)[0], atol=5e-2)


def test_model_eval_decoder_choices_are_the_evaluators():
    """``ppnet model-eval --decoders`` lists its choices by hand (importing the evaluator at
    argparse registration would import the planners: the fast CLI); they must be its DECODERS."""
    import argparse

    from ppnet.bench.evaluate import DECODERS
    from ppnet.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    eval_parser = sub.choices["model-eval"]
    [dec] = [a for a in eval_parser._actions if a.dest == "decoders"]
    assert sorted(dec.choices) == sorted(DECODERS)
    assert set(dec.default) <= set(DECODERS)
