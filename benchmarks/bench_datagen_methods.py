"""EDaGe-PP vs planner-labelled data generation on the same problems (the paper's Table III).

    .venv/bin/python benchmarks/bench_datagen_methods.py [--count 50] [--methods rrtstar,informed_rrtstar,bitstar,abitstar]
        [--workers 1] [--seed 0] [--time-limit 5]

Both write complete datasets (same format) into a temporary folder. EDaGe-PP's time is its
whole generation (problem + label + files). A planner method's time is solving (until cost
<= 1.05 x the EDaGe-PP label) + formatting; drawing its problems is not charged to it, which
favours the planners. Prints one JSON line per method and the time ratios.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=50)
    ap.add_argument("--methods", default="rrtstar,informed_rrtstar,bitstar,abitstar")
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--time-limit", type=float, default=5.0)
    a = ap.parse_args()
    from ppnet.data.dataset import GenerateJob, generate_dataset
    from ppnet.data.edage import EdageConfig
    from ppnet.bench.labels import label_solver
    from ppnet.data.planned import PlannerJob, generate_planner_dataset

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        generate_dataset(GenerateJob(out=Path(tmp) / "edage", cfg=EdageConfig(), seed=a.seed, count=a.count),
                         workers=a.workers, progress=False)
        edage_s = time.perf_counter() - t
        print(json.dumps({"method": "edage", "count": a.count, "total_s": edage_s,
                          "per_sample_ms": 1e3 * edage_s / a.count}))
        for m in [m.strip() for m in a.methods.split(",") if m.strip()]:
            job = PlannerJob(Path(tmp) / m, a.count, seed=a.seed, method=m, time_limit=a.time_limit)
            s = generate_planner_dataset(job, label_solver, workers=a.workers, progress=False)
            tm = s["timing"]
            row = {"method": m, "generated": s["generated"], "attempts": s["attempts"], "failures": s["failures"],
                   "solve_s": tm["solve_s"], "format_s": tm["format_s"], "planner_method_s": tm["planner_method_s"],
                   "ratio_vs_edage": tm["planner_method_s"] / edage_s,
                   "ratio_with_problem_time": (tm["planner_method_s"] + tm["problem_s"]) / edage_s}
            rows.append(row)
            print(json.dumps(row))
    print("\nmethod              time / EDaGe-PP time (solve + format; + problem drawing)")
    for r in rows:
        print(f"{r['method']:18s}  {r['ratio_vs_edage']:6.2f}x   {r['ratio_with_problem_time']:6.2f}x"
              f"   ({r['failures']} unsolved of {r['attempts']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
