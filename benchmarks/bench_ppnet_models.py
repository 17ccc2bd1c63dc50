"""Parameters, FLOPs and batch-1 CPU forward time of every SpaceSegNet / WaypointGenNet preset.

    python benchmarks/bench_ppnet_models.py [--threads 1] [--presets nat-mini conv-mini] [--skip-base] [--onnx]

Base (~100 M) presets are timed at 224 px and take seconds each on a CPU.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

from ppnet.nn.checkpoint import build_model, count_flops, input_channels
from ppnet.nn.gennet import PRESETS as GEN
from ppnet.nn.segnet import PRESETS as SEG


def call_ms(fn, reps: int, warm: int) -> float:
    """Mean wall time of ``fn()`` in ms over ``reps`` calls, after ``warm`` untimed ones."""
    for _ in range(warm):
        fn()
    t = time.perf_counter()
    for _ in range(reps):
        fn()
    return (time.perf_counter() - t) / reps * 1e3


def forward_ms(model, reps: int) -> float:
    n = model.cfg.image_size
    x = torch.rand(1, input_channels(model), n, n)
    with torch.inference_mode():
        return call_ms(lambda: model(x), reps, 2)


def onnx_ms(model, reps: int) -> float:
    """Batch-1 onnxruntime time (1 thread), through the planner's own export and session."""
    import tempfile
    from pathlib import Path

    from ppnet.nn.checkpoint import save_model
    from ppnet.nn.runtime import OnnxNet

    with tempfile.TemporaryDirectory() as tmp:
        f = Path(tmp) / "m.pt"
        save_model(f, model, {})
        from ppnet.nn.export import export_onnx

        export_onnx(f, check=False)  # m.onnx beside m.pt: OnnxNet uses it, the user cache stays untouched
        net = OnnxNet(f, 1)
        n = model.cfg.image_size
        x = np.random.default_rng(0).random((1, input_channels(model), n, n), dtype=np.float32)
        return call_ms(lambda: net(x), reps, 3)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--presets", nargs="*", default=None)
    ap.add_argument("--skip-base", action="store_true", help="skip the ~100 M parameter presets")
    ap.add_argument("--onnx", action="store_true", help="also time onnxruntime (1 thread, batch 1)")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    rows = [("seg", k, v) for k, v in SEG.items()] + [("gen", k, v) for k, v in GEN.items()]
    print(f"{'kind':4s} {'preset':16s} {'size':>4s} {'params M':>9s} {'GMACs':>7s} {'fwd ms':>8s}"
          + (f" {'onnx ms':>8s}" if args.onnx else ""))
    for kind, name, cfg in rows:
        if args.presets and name not in args.presets:
            continue
        if args.skip_base and ("-b-" in name or name == "paper"):
            continue
        m = build_model(kind, cfg.to_dict()).eval()
        p = sum(t.numel() for t in m.parameters()) / 1e6
        macs = count_flops(m, cfg.image_size) / 2e9
        ms = forward_ms(m, 3 if p > 20 else 20)
        ort = f" {onnx_ms(m, 50):8.2f}" if args.onnx else ""
        print(f"{kind:4s} {name:16s} {cfg.image_size:4d} {p:9.2f} {macs:7.2f} {ms:8.2f}{ort}")


if __name__ == "__main__":
    main()
