"""One exported ONNX graph takes every side that is a multiple of SIDE_STEP, with the eager
model's outputs at each (both networks of the shipped presets: WaypointGenNet's position
embedding is resized inside the graph); a model whose graph depends on its side gets a graph of
its own side, and other sides one each; every shipped model carries dynamic graphs."""

from __future__ import annotations

from dataclasses import asdict

import numpy as np
import pytest

pytest.importorskip("onnxscript")
torch = pytest.importorskip("torch")

from ppnet.nn.checkpoint import build_model, save_model  # noqa: E402
from ppnet.nn.onnx_spec import SIDE_STEP  # noqa: E402


@pytest.mark.parametrize("kind, preset, dynamic", [("seg", "ds-rt", True), ("gen", "gen-micro", True),
                                                   ("seg", "conv-micro", False)])  # conv-micro: UPerHead's pyramid pooling
def test_one_graph_serves_every_side(tmp_path, monkeypatch, kind, preset, dynamic):
    from ppnet.nn.export import export_onnx
    from ppnet.nn.runtime import OnnxNet

    if kind == "seg":
        from ppnet.nn.segnet import get_preset
    else:
        from ppnet.nn.gennet import get_preset
    torch.manual_seed(0)
    monkeypatch.setenv("PPNET_CACHE", str(tmp_path / "cache"))
    model = build_model(kind, {**asdict(get_preset(preset)), "image_size": 64}).eval()
    save_model(tmp_path / f"{kind}.pt", model)
    assert export_onnx(tmp_path / f"{kind}.pt", check=False)["dynamic"] is dynamic
    net = OnnxNet(tmp_path / f"{kind}.pt", threads=1)
    assert net.dynamic is dynamic and len(net.sessions) == 1
    channels = 3 if kind == "seg" else 1
    sides = (64, 96, 128) if dynamic else (64, 96)  # a fixed-side graph: one more export shows it (20 s each)
    for side in sides:
        assert side % SIDE_STEP == 0
        x = np.random.default_rng(side).random((2, channels, side, side), dtype=np.float32)
        with torch.no_grad():
            ref = model(torch.from_numpy(x))[0].numpy()
        np.testing.assert_allclose(net(x), ref, atol=1e-4)
    assert len(net.sessions) == (1 if dynamic else len(sides))  # one graph, or one export per side


def test_every_shipped_model_carries_dynamic_graphs():
    import onnx

    from ppnet.nn.zoo import shipped_cards, weights_dir

    cards = shipped_cards()
    names = [n for n in cards if (weights_dir() / n / "gen.pt").exists()]
    assert names
    for name in names:
        for kind in ("seg", "gen"):
            graph = onnx.load(str(weights_dir() / name / f"{kind}.onnx"), load_external_data=False)
            dims = graph.graph.input[0].type.tensor_type.shape.dim
            if kind == "seg" and "architecture" in cards[name]:
                # the paper's NAT encoder exports at its own side only (its neighbourhood attention's
                # windows are traced as constants); the runtime exports other sides once, on demand
                assert dims[2].dim_value == dims[3].dim_value == cards[name]["image_size"], name
                continue
            assert dims[2].dim_param and dims[3].dim_param, (name, kind)  # a symbolic side
