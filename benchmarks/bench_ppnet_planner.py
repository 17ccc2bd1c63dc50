"""Held-out success, cost ratio and end-to-end time of a PPNet model, both decoders, both backends.

    python benchmarks/bench_ppnet_planner.py MODEL_DIR [--count 200] [--threads 1] [--onnx]

A thin wrapper over ``ppnet.bench.evaluate.evaluate`` (the same as ``ppnet model-eval``).
"""

from __future__ import annotations

import argparse
import json

from ppnet.bench.evaluate import EVAL_SEED, EvalConfig, evaluate


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--seed", type=int, default=EVAL_SEED)
    ap.add_argument("--clearance", type=float, default=1.0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--onnx", action="store_true", help="also run the onnxruntime backend")
    args = ap.parse_args()
    for backend in ("torch", "onnx") if args.onnx else ("torch",):
        figs = evaluate(args.model, EvalConfig(count=args.count, seed=args.seed, clearance=args.clearance,
                                               backend=backend, threads=args.threads))
        print(json.dumps(figs))
        for d in ("greedy", "astar", "hybrid"):
            f = figs[d]
            print(f"{backend:5s} {d:6s} IoU {figs['iou']:.3f}  success {f['success']:.3f}  cost/ref "
                  f"{f['cost_ratio_mean']}  median {f['time_ms_median']:.2f} ms  p99 {f['time_ms_p99']:.2f} ms  "
                  f"failures {f['failures']}")


if __name__ == "__main__":
    main()
