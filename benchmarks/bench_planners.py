"""Classical planners on the anchor problems: success, cost ratio vs the exact optimum, time.

    .venv/bin/python benchmarks/bench_planners.py [--problems /work/shared/anchors/official_problems.jsonl]
        [--planners astar,bitstar,informed_rrtstar,rrtstar,aorrtc,abitstar,aitstar,eitstar,bitstar_ompl17]
        [--limit 100] [--target-ratio 1.05] [--time-limit 1] [--workers 1] [--out out/bench_planners]

The same as ``ppnet bench`` with the anchors' defaults: each OMPL planner runs until its
cost is <= 1.05 x the exact optimum (or the time limit); 'to target' is the anchor figure
(time to 1.05 x optimum, median / p90). Sequential (--workers 1) for timings.
"""

from __future__ import annotations

import argparse
import sys

from ppnet.cli import main as ppnet

ANCHORS = "/work/shared/anchors/official_problems.jsonl"
DEFAULT = "astar,bitstar,informed_rrtstar,rrtstar,aorrtc,abitstar,aitstar,eitstar,bitstar_ompl17"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", default=ANCHORS)
    ap.add_argument("--planners", default=DEFAULT)
    ap.add_argument("--limit", type=int, default=None)
    ap.add_argument("--target-ratio", type=float, default=1.05)
    ap.add_argument("--time-limit", type=float, default=1.0)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--out", default="out/bench_planners")
    a = ap.parse_args()
    argv = ["bench", "--problems", a.problems, "--planners", a.planners, "--out", a.out,
            "--target-ratio", str(a.target_ratio), "--time-limit", str(a.time_limit), "--workers", str(a.workers)]
    if a.limit:
        argv += ["--limit", str(a.limit)]
    return ppnet(argv)


if __name__ == "__main__":
    sys.exit(main())
