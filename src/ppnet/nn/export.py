"""ONNX export of both networks (torch's dynamo exporter), checked against eager torch.

``export_onnx(model.pt)`` writes ``model.onnx`` beside it: input ``x`` with a dynamic batch and a
dynamic side (any multiple of :data:`SIDE_STEP`: one file serves every view of a model) where the
model's graph allows it, else its own fixed side (or ``size``); output the logits only (seg:
(B, 2, N, N), gen: (B, N, N)).
"""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path

import numpy as np
import torch

from ppnet.nn.checkpoint import input_channels, load_model
from ppnet.nn.onnx_spec import MAX_SIDE, SIDE_STEP


class _LogitsOnly(torch.nn.Module):
    def __init__(self, net):
        super().__init__()
        self.net = net

    def forward(self, x):
        return self.net(x)[0]


def example_input(model, batch: int = 1, size: int | None = None) -> torch.Tensor:
    n = size or model.cfg.image_size
    c = input_channels(model)
    g = torch.Generator().manual_seed(0)
    return (torch.rand(batch, c, n, n, generator=g) > 0.5).float() if c == 1 else torch.rand(batch, c, n, n, generator=g)


def export_onnx(model_path: str | Path, out: str | Path | None = None, check: bool = True,
                opset: int | None = None, size: int | None = None) -> dict:
    """Export a model file to ONNX; returns {"path", "dynamic", "max_abs_diff", "torch_ms", "onnx_ms"}.
    ``size``: a fixed input side of the graph. Default: one graph for any multiple of SIDE_STEP,
    kept only when it exports and matches eager torch at other sides too (:data:`SIDE_CHECK_TOL`);
    a model whose graph depends on its side (neighbourhood-attention masks, pyramid pooling) gets
    a graph of its own side instead (``"dynamic": False``; the runtime exports one per side it
    meets)."""
    model_path = Path(model_path)
    out = Path(out) if out else model_path.with_suffix(".onnx")
    model, _ = load_model(model_path)
    wrap = _LogitsOnly(model).eval()
    dynamic = size is None and _export(wrap, model, out, None, opset) and _same_at_other_sides(wrap, model, out)
    if not dynamic:
        _export(wrap, model, out, size or model.cfg.image_size, opset, must=True)
    res = {"path": str(out), "dynamic": bool(dynamic)}
    if check:
        import onnxruntime as ort

        x = example_input(model, 2, size)
        so = ort.SessionOptions()
        so.intra_op_num_threads = torch.get_num_threads()
        sess = ort.InferenceSession(str(out), so, providers=["CPUExecutionProvider"])
        with torch.no_grad():
            ref = wrap(x).numpy()
        got = sess.run(None, {"x": x.numpy()})[0]
        res["max_abs_diff"] = float(np.abs(ref - got).max())
        x1 = x[:1]
        res["torch_ms"] = _time(lambda: wrap(x1))
        res["onnx_ms"] = _time(lambda: sess.run(None, {"x": x1.numpy()}))
    return res


SIDE_CHECK_TOL = 1e-4  # a dynamic-side graph must match eager torch to this at every checked side


def _export(wrap, model, out: Path, size: int | None, opset: int | None, must: bool = False) -> bool:
    """Write the graph (``size`` None: a dynamic side); False when a dynamic export fails."""
    x = example_input(model, 2, size)
    kw = {"opset_version": opset} if opset else {}
    dims = {0: torch.export.Dim("batch", min=1, max=1024)}
    if size is None:
        side = torch.export.Dim("side", min=1, max=MAX_SIDE // SIDE_STEP)
        dims.update({2: SIDE_STEP * side, 3: SIDE_STEP * side})
    try:
        with contextlib.redirect_stdout(sys.stderr):  # its progress lines must not mix into a command's output
            prog = torch.onnx.export(wrap, (x,), dynamo=True, dynamic_shapes={"x": dims}, input_names=["x"],
                                     output_names=["logits"], **kw)
    except Exception:
        if must:
            raise
        return False
    prog.save(str(out))
    return True


def _same_at_other_sides(wrap, model, out: Path) -> bool:
    """The dynamic graph at out against eager torch at the model's side and two others."""
    import onnxruntime as ort

    n = model.cfg.image_size
    sess = ort.InferenceSession(str(out), providers=["CPUExecutionProvider"])
    for side in sorted({n, n + 2 * SIDE_STEP, max(2 * SIDE_STEP, n - 2 * SIDE_STEP)}):
        x = example_input(model, 1, side)
        with torch.no_grad():
            ref = wrap(x).numpy()
        try:
            got = sess.run(None, {"x": x.numpy()})[0]
        except Exception:
            return False
        if got.shape != ref.shape or not np.allclose(got, ref, atol=SIDE_CHECK_TOL):
            return False
    return True


def _time(fn, reps: int = 20) -> float:
    with torch.no_grad():
        for _ in range(3):
            fn()
        t = time.perf_counter()
        for _ in range(reps):
            fn()
    return (time.perf_counter() - t) / reps * 1e3
