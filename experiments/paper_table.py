"""The paper's rule table of docs/paper_model.md, from the ``ppnet model-eval --json`` files.

    .venv/bin/python experiments/paper_table.py docs/results/paper_model/eval_*_1000.json

One row per (model, decoder): verified success (the exact checker at c), success at the image's
resolution (clearance >= c - half a pixel), mean cost / the label's cost, median time and the
failures; the paper's Table IV row beside them.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from ppnet.bench.paper import TABLE4

NAMES = {"paper": "the paper's rule, literal (a visited pixel is not entered again)",
         "paper_trail": "the paper's rule, trail excluded (`paper_trail`)",
         "greedy": "the walk on safe cells (`greedy`)",
         "hybrid": "ppnet's extraction (`hybrid`, the default)",
         "astar": "corridor search (`astar`)"}


def main(files: list[str]) -> None:
    print("| model | c | decoder | exactly verified | at the image's resolution | cost / label | median ms | failures |")
    print("|---|---|---|---|---|---|---|---|")
    for f in files:
        d = json.loads(Path(f).read_text())
        model = Path(f).stem.replace("eval_", "").rsplit("_", 1)[0]
        for dec, name in NAMES.items():
            if dec not in d:
                continue
            r = d[dec]
            cr = "–" if r["cost_ratio_mean"] is None else f"{r['cost_ratio_mean']:.3f}"
            fails = ", ".join(f"{v} {k}" for k, v in sorted(r["failures"].items())) or "none"
            print(f"| `{model}` ({d['model_size']} px) | {d['clearance']:g} | {name} | {100 * r['success']:.1f} % | "
                  f"{100 * r['image_success']:.1f} % | {cr} | {r['time_ms_median']:.1f} | {fails} |")
    t, _, cost, cost_sd, succ = TABLE4["PPNet"]
    print(f"| the paper (Table IV; RTX 3060) | 1 | its rule | {succ:.2f} % (criterion not stated) | | "
          f"cost {cost} ± {cost_sd} | {1e3 * t:.1f} | |")


if __name__ == "__main__":
    main(sys.argv[1:])
