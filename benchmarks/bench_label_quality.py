"""Label quality: label cost / exact optimum (median, p90, max) of EDaGe-PP labels.

    .venv/bin/python benchmarks/bench_label_quality.py --fresh 400 [--seed 0] [--no-tighten]
    .venv/bin/python benchmarks/bench_label_quality.py --dataset DIR
    .venv/bin/python benchmarks/bench_label_quality.py --anchors   # the reference generator's labels

The optimum is the exact tangent-graph shortest path with clearance
(:mod:`ppnet.planners.optimum`); for --anchors the stored ``label_cost`` is compared with
the stored ``optimal_cost`` and with our recomputation.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from ppnet.planners.optimum import optimum
from ppnet.problem import problem_from_dict, read_problems

ANCHORS = "/work/shared/anchors/official_problems.jsonl"


def report(name: str, ratios: list[float]) -> dict:
    r = np.asarray(ratios)
    out = {"source": name, "n": int(len(r)), "median": float(np.median(r)), "p90": float(np.percentile(r, 90)),
           "max": float(r.max()), "share_over_1.05": float(np.mean(r > 1.05)), "share_over_1.13": float(np.mean(r > 1.13))}
    print(json.dumps(out))
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--fresh", type=int, help="generate N EDaGe-PP samples in memory")
    g.add_argument("--dataset", type=Path, help="an EDaGe-PP dataset folder")
    g.add_argument("--anchors", action="store_true", help="the anchor problems' label_cost")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--clearance", type=float, default=1.0)
    ap.add_argument("--no-tighten", action="store_true", help="fresh samples with the paper's untightened labels")
    a = ap.parse_args()
    if a.anchors:
        ps = read_problems(ANCHORS)
        ratios, dev = [], []
        for p in ps:
            opt = optimum(p, with_path=False).cost
            dev.append(abs(opt - p.extra["optimal_cost"]) / p.extra["optimal_cost"])
            ratios.append(p.extra["label_cost"] / opt)
        print(json.dumps({"optimum_vs_stored_max_rel_err": float(max(dev))}))
        report("anchors (reference generator)", ratios)
        return 0
    if a.dataset:
        recs = [json.loads(line) for line in (a.dataset / "problems.jsonl").read_text().splitlines() if line.strip()]
        ratios = []
        for rec in recs:
            if "circles" not in rec:
                continue  # map problems: no exact optimum
            p = problem_from_dict(rec, base_dir=a.dataset)
            ratios.append(float(rec["cost"]) / optimum(p, with_path=False).cost)
        report(str(a.dataset), ratios)
        return 0
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample

    cfg = EdageConfig(clearance=a.clearance, tighten=not a.no_tighten)
    ratios = []
    t = time.perf_counter()
    for i in range(a.fresh):
        s = generate_sample(a.seed, i, cfg)
        ratios.append(s.problem.extra["cost"] / optimum(s.problem, with_path=False).cost)
    report(f"fresh EDaGe-PP seed {a.seed} tighten={cfg.tighten} ({time.perf_counter() - t:.1f} s)", ratios)
    return 0


if __name__ == "__main__":
    sys.exit(main())
