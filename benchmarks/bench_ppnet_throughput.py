"""Batched PPNet throughput: problems/s with the networks run B problems at a time, in one
process or spread over W worker processes (one inference thread each).

    .venv/bin/python benchmarks/bench_ppnet_throughput.py [--model FOLDER_OR_NAME] [--problems data/test_c1/problems.jsonl]
        [--count 400] [--batch 1 16 64] [--workers 1 2] [--backend auto]

Without ``--model``: the shipped cascade of the problems' clearance, as planner ``ppnet`` runs
it (``ppnet.planners.ppnet.planner.AutoPPNetPlanner``: the first model in the worker processes, the next
one here on what it did not solve; both loaded before the timed calls). Every result is
re-checked exactly (the planner contract); prints verified successes and problems/s per
(workers, batch). Worker processes are started and warmed up once per worker
count before the timed calls (their start-up time is printed separately).
"""

from __future__ import annotations

import argparse
import time

from ppnet.planners.ppnet.planner import AutoPPNetPlanner, PPNetPlanner
from ppnet.problem import read_problems


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="", help="a model folder or shipped name (default: the shipped cascade)")
    ap.add_argument("--problems", default="data/test_c1/problems.jsonl")
    ap.add_argument("--count", type=int, default=400)
    ap.add_argument("--batch", type=int, nargs="+", default=[1, 16, 64])
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--backend", default="auto")
    args = ap.parse_args()
    probs = read_problems(args.problems)[: args.count]
    for p in probs:
        p.extra = {}
    if args.model:
        pl, label = PPNetPlanner(model=args.model, backend=args.backend, threads=1), args.model
    else:
        pl = AutoPPNetPlanner(backend=args.backend, threads=1)
        names = pl.model_names(probs[0].clearance, probs[0].world_size)
        for name in names:
            pl.planner(name)  # loaded and warm before the timed calls
        label = " then ".join(names)
    for w in args.workers:
        if w > 1:
            t = time.perf_counter()
            pl.plan_batch(probs[: 2 * w], batch=1, workers=w)  # start and warm the workers
            print(f"{w} workers started and warm in {time.perf_counter() - t:.1f} s")
        for b in args.batch:
            t = time.perf_counter()
            res = pl.plan_batch(probs, batch=b, workers=w)
            dt = time.perf_counter() - t
            ok = sum(r.success for r in res)
            print(f"{label} {pl.for_problem(probs[0]).backend} workers {w} batch {b}: {len(probs) / dt:.1f} problems/s, "
                  f"{ok}/{len(probs)} verified successes", flush=True)
    pl.close()


if __name__ == "__main__":
    main()
