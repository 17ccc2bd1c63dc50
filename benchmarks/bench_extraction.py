"""Extraction choices on the shipped models' own maps (docs/networks.md#extraction).

    .venv/bin/python benchmarks/bench_extraction.py [--model ppnet-c3] [--problems data/test_c3/problems.jsonl]
        [--count 200]

The networks run once per problem; then, on the same maps, (1) the hybrid decoder (greedy,
then corridor A*; no bridge) without and with safe cells: verified success, repairs,
extraction time, cost / label, and the same with pull_taut switched off (replaced by the
``ExtractConfig(taut=False)``); (2) greedy walks that reach the goal for Gaussian blurs of M
of 0, 0.7, 1, 1.5, 2 px (on safe cells). Timings: this machine, one thread.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.ndimage import gaussian_filter

from ppnet.geometry.fields import safe_cells
from ppnet.planners.ppnet.extract import ExtractConfig, extract_path, greedy_walk, start_goal_rc
from ppnet.planners.ppnet.planner import PPNetPlanner
from ppnet.problem import read_problems
from ppnet.geometry.validity import check_path, make_checker


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="ppnet-c3")
    ap.add_argument("--problems", default="data/test_c3/problems.jsonl")
    ap.add_argument("--count", type=int, default=200)
    args = ap.parse_args()
    probs = read_problems(args.problems)[: args.count]
    pl = PPNetPlanner(args.model, threads=1)
    items = []
    for p in probs:
        maps, _, _ = pl.maps([p])
        items.append((p, maps[0].corridor, maps[0].prob))
    n = len(items)
    print(f"{args.model} on {n} problems of {args.problems}")
    for safe, pull in ((False, True), (True, True), (True, False)):
        cfg = ExtractConfig(decoder="hybrid", safe=safe, taut=pull)
        ts, ok, rep, ratio = [], 0, 0, []
        for p, co, pr in items:
            t = time.perf_counter()
            path, figs = extract_path(p, co, pr, cfg)
            ts.append(time.perf_counter() - t)
            chk = check_path(p, path) if path is not None else None
            ok += bool(chk and chk.valid)
            rep += bool(figs.get("repaired"))
            if chk and chk.valid and "cost" in p.extra:
                ratio.append(chk.cost / p.extra["cost"])
        print(f"  safe cells {'on ' if safe else 'off'}, pull_taut {'on ' if pull else 'off'}: success {ok}/{n}, repaired {rep}, extraction median "
              f"{1e3 * np.median(ts):.2f} ms, p90 {1e3 * np.percentile(ts, 90):.2f} ms, "
              f"cost / label {np.mean(ratio) if ratio else float('nan'):.4f}")
    for sigma in (0.0, 0.7, 1.0, 1.5, 2.0):
        arrived = 0
        for p, _, pr in items:
            m = pr.shape[0]
            s, g = start_goal_rc(p, m)
            free = safe_cells(p, m, make_checker(p))
            free[tuple(s)] = free[tuple(g)] = True
            walk = gaussian_filter(pr.astype(np.float64), sigma, mode="nearest") if sigma else pr
            arrived += greedy_walk(np.where(free, walk, -np.inf), s, g) is not None
        print(f"  greedy walk on M blurred by {sigma:g} px: {arrived}/{n} arrive")


if __name__ == "__main__":
    main()
