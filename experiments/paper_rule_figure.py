"""The paper's extraction rule in its two readings on held-out problems (docs/paper_model.md).

    .venv/bin/python experiments/paper_rule_figure.py --model ppnet-paper-c1 --out docs/figures/paper_rule_readings.png

For the first held-out problems (seed 777000001, ``ppnet model-eval``'s) on which the literal
reading (a visited pixel is not entered again) fails and the second (``paper_trail``: the
neighbours of a pixel left behind are out too) gives an exactly valid path, draws
WaypointGenNet's map M with both walks over it, beside the problem.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ppnet.bench.evaluate import EVAL_SEED
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.planners.ppnet.extract import greedy_walk, start_goal_rc
    from ppnet.planners.ppnet.planner import PPNetPlanner

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", default="ppnet-paper-c1")
    ap.add_argument("--clearance", type=float, default=1.0)
    ap.add_argument("--count", type=int, default=3, help="problems drawn")
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    literal = PPNetPlanner(args.model, decoder="paper", threads=1)
    trail = PPNetPlanner(args.model, decoder="paper", paper_trail=True, threads=1)
    n = literal.size
    cfg = EdageConfig(clearance=args.clearance, image_size=n, world_size=50.0)
    picked = []
    for i in range(200):
        s = generate_sample(EVAL_SEED, i, cfg)
        r1, maps = literal.plan_with_maps(s.problem)
        r2 = trail.extract_from(s.problem, maps, r1.extras["seg_ms"], r1.extras["gen_ms"])
        if not r1.success and r2.success:
            picked.append((i, s, maps, r1))
        if len(picked) == args.count:
            break
    fig, axes = plt.subplots(1, len(picked), figsize=(4.2 * len(picked), 4.6), squeeze=False)
    for ax, (i, s, maps, r1) in zip(axes[0], picked):
        p = s.problem
        a, b = start_goal_rc(p, n)
        ax.imshow(p.occupancy(n), cmap="gray_r", vmin=0, vmax=2.5, origin="upper")  # obstacles light grey
        ax.imshow(np.ma.masked_less(maps.prob, 0.05), cmap="magma", vmin=0, vmax=1, origin="upper")
        w1 = greedy_walk(maps.prob, a, b, max_steps=4 * n, exclude_trail=False)
        w2 = greedy_walk(maps.prob, a, b, max_steps=4 * n, exclude_trail=True)
        why = r1.reason.split(":")[0] if r1.reason else "failed"
        if w1 is not None:
            ax.plot(w1[:, 1], w1[:, 0], "-", color="cyan", lw=1.0, label=f"literal reading: {why}")
        else:
            ax.plot([], [], "-", color="cyan", label=f"literal reading: {why}")
        ax.plot(w2[:, 1], w2[:, 0], "-", color="lime", lw=0.8, label="trail excluded: valid")
        ax.plot([a[1], b[1]], [a[0], b[0]], "o", color="red", ms=4, ls="none")
        ax.set_title(f"held-out problem {i} (c = {args.clearance:g}): M and the two walks", fontsize=8)
        ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.01), frameon=False)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=90, bbox_inches="tight")
    print(f"wrote {args.out} (problems {[i for i, *_ in picked]})")


if __name__ == "__main__":
    main()
