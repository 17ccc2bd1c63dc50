"""EDaGe-PP generation speed: N samples at 224 px, c = 1, fully written to disk.

    .venv/bin/python benchmarks/bench_generate.py [--count 10000] [--workers 2]

Target: 10,000 samples in <= 60 s on the 2-core dev machine, stretch <= 33 s.
Prints samples/s and writes nothing outside a temporary folder.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=10000)
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--clearance", type=float, default=1.0)
    ap.add_argument("--image-size", type=int, default=224)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "ds"
        cmd = [sys.executable, "-m", "ppnet.cli", "generate", "--out", str(out), "--count", str(args.count),
               "--workers", str(args.workers), "--clearance", str(args.clearance),
               "--image-size", str(args.image_size), "--seed", "0", "--quiet"]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True)
        dt = time.perf_counter() - t0
        ru = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = ru.ru_utime + ru.ru_stime
        size = sum(f.stat().st_size for f in out.rglob("*") if f.is_file())
    load = os.getloadavg()[0]
    print(f"{args.count} samples, {args.workers} workers, {args.image_size} px, c={args.clearance:g}: "
          f"{dt:.1f} s wall ({args.count / dt:.0f} samples/s), {size / 1e6:.1f} MB on disk "
          f"(process start included)")
    print(f"CPU time of all processes: {cpu:.1f} s ({cpu / args.count * 1e3:.2f} ms/sample); on "
          f"{args.workers} otherwise idle cores that is >= {cpu / args.workers:.1f} s wall. "
          f"Load average during the run: {load:.2f} (other work on the machine slows the wall figure).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
