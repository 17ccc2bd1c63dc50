"""Inference runtimes for the shipped networks, interleaved on one input (batch 1, 1 thread):
onnxruntime on the exported graph (ppnet's default), onnxruntime on the same weights with each
2 x 2 stride-2 transposed convolution rewritten as a 1 x 1 convolution + PixelShuffle (the same
function), and OpenVINO on the exported graph (when ``openvino`` is installed; not a ppnet
dependency).

    .venv/bin/python benchmarks/bench_runtimes.py [--model ppnet-c1] [--reps 600] [--out out/runtimes.json]

Prints the median milliseconds of each network per runtime and the largest output difference
from onnxruntime's; the figures in the README's frontier section come from this script.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch


class _PixelShuffleUp(torch.nn.Module):
    """ConvTranspose2d(cin, cout, 2, stride=2) as Conv2d(cin, 4 cout, 1) + PixelShuffle(2)."""

    def __init__(self, up):
        super().__init__()
        cin, cout = up.in_channels, up.out_channels
        self.conv = torch.nn.Conv2d(cin, 4 * cout, 1, bias=up.bias is not None)
        with torch.no_grad():  # W (cin, cout, 2, 2) -> (cout, 2, 2, cin): output channel 4 o + 2 a + b
            self.conv.weight.copy_(up.weight.permute(1, 2, 3, 0).reshape(4 * cout, cin, 1, 1))
            if up.bias is not None:
                self.conv.bias.copy_(up.bias.repeat_interleave(4))
        self.shuffle = torch.nn.PixelShuffle(2)

    def forward(self, x):
        return self.shuffle(self.conv(x))


def _shuffle_form(model):
    for name, child in list(model.named_children()):
        if isinstance(child, torch.nn.ConvTranspose2d) and child.kernel_size == (2, 2) and child.stride == (2, 2):
            setattr(model, name, _PixelShuffleUp(child))
        else:
            _shuffle_form(child)
    return model


def _export(model, x, path):
    from ppnet.nn.export import _LogitsOnly as _Logits

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        torch.onnx.export(_Logits(model).eval(), (torch.from_numpy(x),), dynamo=True, input_names=["x"]).save(path)


def main() -> None:
    import onnxruntime as ort

    from ppnet.nn.checkpoint import load_model
    from ppnet.nn.runtime import onnx_file
    from ppnet.nn.zoo import resolve_model

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="ppnet-c1")
    ap.add_argument("--reps", type=int, default=600)
    ap.add_argument("--out", default="")
    args = ap.parse_args()
    torch.set_num_threads(1)
    folder = resolve_model(args.model)
    so = ort.SessionOptions()
    so.intra_op_num_threads = so.inter_op_num_threads = 1
    rows = []
    tmp = tempfile.mkdtemp()
    for name in ("seg", "gen"):
        pt = folder / f"{name}.pt"
        model, _ = load_model(pt)
        model = model.float().eval()
        n = model.cfg.image_size
        rng = np.random.default_rng(0)
        x = rng.random((1, 3 if name == "seg" else 1, n, n)).astype(np.float32)
        if name == "gen":
            x = (x > 0.5).astype(np.float32)
        runs = {"onnxruntime": ort.InferenceSession(str(onnx_file(pt)), so, providers=["CPUExecutionProvider"])}
        shuffled = os.path.join(tmp, f"{name}-shuffle.onnx")
        _export(_shuffle_form(model), x, shuffled)
        runs["onnxruntime, pixel-shuffle form"] = ort.InferenceSession(shuffled, so, providers=["CPUExecutionProvider"])
        calls = {k: (lambda s=s: s.run(None, {"x": x})[0]) for k, s in runs.items()}
        try:
            import openvino as ov

            core = ov.Core()
            m = core.read_model(str(onnx_file(pt)))
            m.reshape(list(x.shape))
            req = core.compile_model(m, "CPU", {"INFERENCE_NUM_THREADS": 1, "PERFORMANCE_HINT": "LATENCY",
                                                "NUM_STREAMS": 1}).create_infer_request()
            calls[f"openvino {ov.__version__.split('-')[0]}"] = lambda: req.infer({0: x})[0]
        except ImportError:
            print("openvino not installed: skipped", file=sys.stderr)
        ref = calls["onnxruntime"]()
        times = {k: [] for k in calls}
        for _ in range(20):
            for f in calls.values():
                f()
        for _ in range(args.reps):
            for k, f in calls.items():
                t = time.perf_counter()
                f()
                times[k].append(time.perf_counter() - t)
        for k, f in calls.items():
            row = {"net": name, "runtime": k, "median_ms": float(np.median(times[k]) * 1e3),
                   "max_abs_diff": float(np.abs(np.asarray(f()) - ref).max())}
            rows.append(row)
            print(f"{args.model} {name} {k}: {row['median_ms']:.3f} ms (max diff {row['max_abs_diff']:.2g})", flush=True)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(json.dumps({"model": args.model, "rows": rows, "load": os.getloadavg()}, indent=2))


if __name__ == "__main__":
    main()
