"""The README's top figure: PPNet on a map it never saw (a map-suite maze, 256 px, c = 1):
problem, predicted path space, waypoint probability map, the checked path.

    .venv/bin/python benchmarks/readme_figure.py [--out docs/figures/ppnet_maze.png] [--kind maze] [--seed 5] [--index 3]
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

from ppnet.data.mapsuites import map_suite
from ppnet.figures import ppnet_figure
from ppnet.planners.ppnet.planner import PPNetPlanner
from ppnet.problem import read_problems


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/figures/ppnet_maze.png"))
    ap.add_argument("--kind", default="maze")
    ap.add_argument("--seed", type=int, default=5)
    ap.add_argument("--index", type=int, default=3)
    ap.add_argument("--model", default="ppnet-c1")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        map_suite(d, per_kind=args.index + 1, clearance=1.0, seed=args.seed, kinds=(args.kind,))
        problem = read_problems(Path(d) / "problems.jsonl")[args.index]
        result, maps = PPNetPlanner(model=args.model).plan_with_maps(problem)
    assert result.success, result.reason
    args.out.parent.mkdir(parents=True, exist_ok=True)
    ppnet_figure(args.out, problem, result, maps,
                 f"PPNet ({args.model}) on a held-out {args.kind} map (256 px, clearance 1): the path is re-checked exactly")
    print(args.out, f"cost {result.cost:.2f}", f"{result.time_ms:.1f} ms")


if __name__ == "__main__":
    main()
