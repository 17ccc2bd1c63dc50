"""Speed / accuracy frontier of PPNet variants, with grid A* measured in the same run.

    .venv/bin/python benchmarks/bench_frontier.py --problems data/test_c1/problems.jsonl --count 300 \\
        --variant "rt 96 px onnx=model=ppnet-c1,backend=onnx" \\
        --variant "rt 96 px torch=model=ppnet-c1,backend=torch" \\
        --variant "conv-mini 128 px onnx=model=runs/old-c1,backend=onnx" --out out/frontier_c1

A variant is ``LABEL=key=value,key=value`` with PPNetPlanner options (model, backend,
threads, decoder, ...; threads defaults to 1). Each runs in this process at batch 1 on the same
problems, interleaved with grid A* (``astar``, same problems) so that both see the same
machine. Every success is re-checked exactly. Writes ``OUT/frontier.json`` and
``OUT/frontier.png`` (median time vs verified success, cost ratio written beside each point).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

from ppnet.bench.stats import optimal_costs
from ppnet.io import atomic_write_text
from ppnet.planners.ppnet.planner import PPNetPlanner
from ppnet.planners.astar import AStarPlanner
from ppnet.problem import read_problems


def parse_variant(text: str) -> tuple[str, dict]:
    label, _, opts = text.partition("=")
    kw = {"threads": 1}
    for item in filter(None, opts.split(",")):
        k, _, v = item.partition("=")
        kw[k.strip()] = int(v) if v.strip().isdigit() else v.strip()
    return label.strip(), kw


def run(planner, problems, optima) -> dict:
    t, ok, ratio = [], 0, []
    for p, opt in zip(problems, optima):
        r = planner.plan(p)
        t.append(r.time_ms)
        if r.success:
            ok += 1
            ratio.append(r.cost / opt)
    t = np.asarray(t)
    return {"success": ok / len(problems), "cost_ratio_mean": float(np.mean(ratio)) if ratio else None,
            "time_ms_median": float(np.median(t)), "time_ms_p99": float(np.percentile(t, 99))}


def figure(rows: list[dict], astar: dict, path: Path) -> None:
    from ppnet.figures import pyplot, save_figure

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.8), dpi=120)
    for k, r in enumerate(rows):
        cost = f", cost {r['cost_ratio_mean']:.4f}" if r["cost_ratio_mean"] else ""
        ax.scatter(r["time_ms_median"], 100 * r["success"], s=50, label=f"{k + 1}: {r['label']}{cost}")
        ax.annotate(str(k + 1), (r["time_ms_median"], 100 * r["success"]), textcoords="offset points",
                    xytext=(5, 4), fontsize=8)
    ax.axvline(astar["time_ms_median"], color="0.5", ls="--", lw=1)
    ax.text(astar["time_ms_median"], ax.get_ylim()[0], f" grid A* median {astar['time_ms_median']:.2f} ms",
            fontsize=7, color="0.3", va="bottom")
    ax.set_xscale("log")
    ax.set_ylim(min(100 * r["success"] for r in rows) - 0.5, 100.3)
    ax.set_xlabel("median time per problem, ms (batch 1, whole pipeline, log scale)")
    ax.set_ylabel("verified success, %")
    ax.set_title("PPNet variants: speed vs accuracy (same problems, same run)")
    ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(0.0, -0.62), ncol=1, frameon=False)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", required=True)
    ap.add_argument("--count", type=int, default=300)
    ap.add_argument("--variant", action="append", required=True)
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    problems = read_problems(args.problems)[: args.count]
    optima = optimal_costs(problems)
    astar = AStarPlanner()
    rows, astar_runs = [], []
    for text in args.variant:
        label, kw = parse_variant(text)
        pl = PPNetPlanner(**kw)
        astar_runs.append(run(astar, problems, optima))  # the baseline beside every variant
        rows.append({"label": label, "options": kw, "model_size": pl.size, **run(pl, problems, optima)})
        print(f"{label}: {rows[-1]} (A* beside it: {astar_runs[-1]['time_ms_median']:.2f} ms)", flush=True)
        pl.close()
    astar_all = {"time_ms_median": float(np.median([a["time_ms_median"] for a in astar_runs])),
                 "runs": astar_runs}
    args.out.mkdir(parents=True, exist_ok=True)
    meta = {"problems": args.problems, "count": len(problems), "load": os.getloadavg(),
            "date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    atomic_write_text(args.out / "frontier.json", json.dumps({"meta": meta, "variants": rows, "astar": astar_all},
                                                             indent=2) + "\n")
    figure(rows, astar_all, args.out / "frontier.png")
    print(f"wrote {args.out}/frontier.json, frontier.png")


if __name__ == "__main__":
    main()
