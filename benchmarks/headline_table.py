"""The README's headline table from benchmarks/headline.sh's summaries (no figure typed by hand).

    .venv/bin/python benchmarks/headline_table.py [--out out/headline]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

NAMES = {"ppnet": "PPNet (learned, no fallback)", "ppnet_astar": "PPNet, grid A* where it fails (default)",
         "astar": "grid A* (ppnet's, numba)", "astar_cpp": "grid A* (pyastar2d, C++)", "bitstar": "BIT* (OMPL)",
         "mpnet": "MPNet (learned baseline)", "optimum": "exact optimum (reference)"}


def rows(summary: dict) -> dict[str, dict]:
    return summary["planners"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("out/headline"))
    args = ap.parse_args()
    parts = {k: json.loads((args.out / k / "summary.json").read_text()) for k in ("circles", "maps")
             if (args.out / k / "summary.json").exists()}
    load = (args.out / "uptime_start.txt").read_text().split("load average:")[-1].split(",")[0].strip() \
        if (args.out / "uptime_start.txt").exists() else "?"
    label = {"circles": "circle worlds", "maps": "map suite"}
    print("| planner | " + " | ".join(f"{label[k]}: verified | cost / optimum | median ms | × grid A*"
                                     for k in parts) + " |")
    print("|---|" + "---|---|---|---|" * len(parts))
    names = [n for n in NAMES if any(n in rows(s) for s in parts.values())]
    for n in names:
        cells = []
        for s in parts.values():
            r = rows(s).get(n)
            if r is None:
                cells += ["–"] * 4
                continue
            a = rows(s)["astar"]["time_ms"]["median"]
            t = r["time_ms"]["median"]
            ratio = r["cost_ratio"]["mean"] if r["cost_ratio"].get("n") else None
            cells += [f"{r['successes']}/{r['problems']}", f"{ratio:.3f}" if ratio else "–", f"{t:.2f}", f"{t / a:.2f}"]
        print(f"| {NAMES[n]} | " + " | ".join(cells) + " |")
    print()
    print(f"One run of `bash benchmarks/headline.sh` (load {load} at its start; the table by "
          "`benchmarks/headline_table.py`): " + "; ".join(
              f"{k}: {s['meta']['problems']} problems ({s['meta']['problems_file']})" for k, s in parts.items())
          + ". BIT* runs until 1.05 × the optimum or 1 s on the circle worlds and its whole 1 s on the map suite "
            "(its cost there is what 1 s buys). Times are per problem, one process, the exact re-check included; read "
            "them as ratios to grid A* in the same run. MPNet plans circle worlds only.")


if __name__ == "__main__":
    main()
