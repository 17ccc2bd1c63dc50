"""Batched PPNet throughput: problems/s with the networks run B problems at a time.

    .venv/bin/python benchmarks/bench_ppnet_throughput.py [--model ppnet-c1] [--problems data/test_c1/problems.jsonl]
        [--count 200] [--batch 1 16] [--backend torch]

Every result is re-checked exactly (the planner contract); prints success and problems/s.
"""

from __future__ import annotations

import argparse
import time

from ppnet.nn.planner import PPNetPlanner
from ppnet.problem import read_problems


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="ppnet-c1")
    ap.add_argument("--problems", default="data/test_c1/problems.jsonl")
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--batch", type=int, nargs="+", default=[1, 16])
    ap.add_argument("--backend", default="auto")
    args = ap.parse_args()
    probs = read_problems(args.problems)[: args.count]
    for p in probs:
        p.extra = {}
    pl = PPNetPlanner(model=args.model, backend=args.backend)
    for b in args.batch:
        t = time.perf_counter()
        res = pl.plan_batch(probs, batch=b) if b > 1 else [pl.plan(p) for p in probs]
        dt = time.perf_counter() - t
        ok = sum(r.success for r in res)
        print(f"{args.model} {args.backend} batch {b}: {len(probs) / dt:.1f} problems/s, "
              f"{ok}/{len(probs)} verified successes")


if __name__ == "__main__":
    main()
