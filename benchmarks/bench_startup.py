"""Wall time of the CLI's first keystrokes: ``ppnet --help`` and ``ppnet plan`` of one problem with the
default planner (the arena map), median of ``--reps`` runs each, load stated.

    python benchmarks/bench_startup.py [--reps 7]
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import time
from pathlib import Path

ARENA = Path(__file__).resolve().parents[1] / "tests" / "data" / "movingai" / "arena.map"


def wall(cmd: list[str]) -> float:
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--reps", type=int, default=7)
    args = ap.parse_args()
    exe = shutil.which("ppnet") or "ppnet"
    plan = [exe, "plan", "--map", str(ARENA), "--start", "5", "5", "--goal", "40", "40", "--clearance", "1"]
    wall(plan)  # numba's on-disk cache, onnxruntime's first load
    load = os.getloadavg()[0]
    out = {"load_1min": round(load, 2),
           "help_s": statistics.median(wall([exe, "--help"]) for _ in range(args.reps)),
           "plan_s": statistics.median(wall(plan) for _ in range(args.reps))}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
