"""Scaling benchmark: median time and verified success vs map side.

    PYTHONPATH=src .venv/bin/python benchmarks/bench_scaling.py [--sides 128,256,512,1024,2048]
        [--kinds rooms,maze,forest] [--per-kind 20] [--clearance 1] [--seed 0]
        [--planners ppnet,astar,bitstar] [--time-limit 1] [--variant LABEL=PLANNER:K=V,...]
        [--out out/scaling] [--before DIR] [--quiet]

Maps of each side at 50/256 world units per pixel (the 256 px map suite's scale: a side-N map
covers N * 50/256 units): rooms with doorways 2c + 0.1..0.6 wide, mazes, forests, the same
structure per pixel at every side (``ppnet.data.mapsuites.scaled_map``); start and goal >= 0.4 of
the side apart, reachable by grid A* on the map's own grid. Each planner runs through
``ppnet.bench.run.run_planner`` (every success re-checked exactly), one after the other, one
problem at a time; BIT* with a fixed budget (--time-limit). Writes OUT/scaling.json,
OUT/scaling.png, OUT/<planner>.jsonl, OUT/problems.jsonl + OUT/maps/ (repeat a run with
``ppnet bench --problems OUT/problems.jsonl``) and prints a markdown table. ``--before DIR``: an
earlier run's DIR/scaling.json (the same sides) is drawn beside this one in OUT/scaling.png and
its rows printed in the table, each planner as "NAME (before)", growth rates included
(OUT/scaling.json stays this run's own).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from ppnet.bench.settings import RunConfig, parse_variants, resolve_planner
from ppnet.bench.scaling import run_scaling, scaling_figure, scaling_markdown
from ppnet.data.mapsuites import SCALING_KINDS, scaling_suite


def with_before(doc: dict, path: Path) -> dict:
    """``doc`` with the planners of the earlier run at ``path`` added first, as "NAME (before)"."""
    try:
        before = json.loads(path.read_text())["planners"]
    except (OSError, ValueError, KeyError) as e:
        raise ValueError(f"--before: cannot read {path}: {e}") from None
    return {**doc, "planners": {**{f"{k} (before)": v for k, v in before.items()}, **doc["planners"]}}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sides", default="128,256,512,1024,2048", help="map sides in px, comma-separated")
    ap.add_argument("--kinds", default=",".join(SCALING_KINDS), help="map kinds, comma-separated")
    ap.add_argument("--per-kind", type=int, default=20, help="problems per (side, kind) (default 20)")
    ap.add_argument("--clearance", type=float, default=1.0, help="clearance c, world units (default 1)")
    ap.add_argument("--seed", type=int, default=0, help="problem seed (OMPL's seed too; default 0)")
    ap.add_argument("--planners", default="ppnet,astar,bitstar", help="planners or --variant labels")
    ap.add_argument("--time-limit", type=float, default=1.0, help="BIT*'s fixed budget per problem, s (default 1)")
    ap.add_argument("--variant", action="append", default=[], metavar="LABEL=PLANNER:KEY=VALUE[,KEY=VALUE]",
                    help="a planner run under LABEL with fixed options (e.g. ppnet_auto=ppnet:view=auto)")
    ap.add_argument("--out", default="out/scaling", help="output folder (default out/scaling)")
    ap.add_argument("--before", default=None, metavar="DIR",
                    help="an earlier run's folder: its planners drawn and tabled beside these as 'NAME (before)'")
    ap.add_argument("--quiet", action="store_true", help="no progress bars")
    a = ap.parse_args()
    try:
        sides = [int(s) for s in a.sides.split(",") if s]
        kinds = [k for k in a.kinds.split(",") if k]
        planners = [p for p in a.planners.split(",") if p]
        cfg = RunConfig(time_limit=a.time_limit, seed=a.seed, variants=parse_variants(a.variant))
        for name in planners:
            resolve_planner(name, cfg)  # a bad name or option fails before the maps are made
        t0 = time.perf_counter()
        problems = scaling_suite(a.out, sides, kinds, a.per_kind, a.clearance, a.seed, progress=not a.quiet)
        made_s = time.perf_counter() - t0
        doc = run_scaling(problems, planners, cfg, a.out, {"sides": sides, "kinds": kinds, "per_kind": a.per_kind,
                                                           "clearance": a.clearance, "seed": a.seed,
                                                           "problems_s": round(made_s, 1)}, progress=not a.quiet)
    except ValueError as e:
        print(f"bench_scaling: {e}", file=sys.stderr)
        return 2
    if a.before:
        doc = with_before(doc, Path(a.before) / "scaling.json")
        scaling_figure(doc, Path(a.out) / "scaling.png")
    print(scaling_markdown(doc))
    print(f"problems {made_s:.0f} s, planners {doc['meta']['run_s']:.0f} s; wrote {a.out}/scaling.json, "
          f"{a.out}/scaling.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
