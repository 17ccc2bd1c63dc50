"""Compare two benchmark runs row by row: the same successes and the same paths?

    python benchmarks/compare_rows.py A B [--tol 1e-9] [--timing]

A and B are ``ppnet bench --out`` folders (every ``<planner>.jsonl`` they share is compared) or
two result ``.jsonl`` files. One line per compared file: rows, successes in A / B, problems
whose success differs, whose vertex count differs, the largest absolute vertex difference and
the largest cost difference over the problems both solved, then ``same`` or ``DIFFERENT``
(a vertex difference above ``--tol``). ``--timing``: also the median ``time_ms`` of each file
and, for PPNet's rows, the medians of its stages (``seg_ms``, ``gen_ms``, ``extract_ms``, ``check_ms``; read them against grid A* of the same run).
Exit code 0 when every compared file is the same, else 1.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path


def read_rows(path: Path) -> dict:
    rows = {}
    for line in path.read_text().splitlines():
        if line.strip():
            r = json.loads(line)
            rows[str(r["id"])] = r
    return rows


def compare(a: Path, b: Path, tol: float) -> tuple[bool, str]:
    A, B = read_rows(a), read_rows(b)
    ids = sorted(set(A) & set(B))
    succ = [i for i in ids if bool(A[i]["success"]) != bool(B[i]["success"])]
    verts, dmax, cmax = [], 0.0, 0.0
    for i in ids:
        ra, rb = A[i], B[i]
        if not (ra["success"] and rb["success"]):
            continue
        pa, pb = ra["path"], rb["path"]
        if len(pa) != len(pb):
            verts.append(i)
            continue
        for (xa, ya), (xb, yb) in zip(pa, pb):
            dmax = max(dmax, abs(xa - xb), abs(ya - yb))
        cmax = max(cmax, abs(float(ra["cost"]) - float(rb["cost"])))
    same = not succ and not verts and dmax <= tol and set(A) == set(B)
    only = len(set(A) ^ set(B))
    line = (f"{a} vs {b}: {len(ids)} rows{f' ({only} in one file only)' if only else ''}, successes {sum(A[i]['success'] for i in ids)} / "
            f"{sum(B[i]['success'] for i in ids)}, success differs on {len(succ)} {succ[:5]}, vertex count "
            f"differs on {len(verts)} {verts[:5]}, max |vertex diff| {dmax:.3g}, max |cost diff| {cmax:.3g}: "
            f"{'same' if same else 'DIFFERENT'}")
    return same, line


def timing(path: Path) -> str:
    rows = list(read_rows(path).values())
    t = statistics.median(r["time_ms"] for r in rows)
    more = ""
    for k in ("seg_ms", "gen_ms", "extract_ms", "check_ms"):  # PPNet's stages (a straight line has none)
        v = [r[k] for r in rows if k in r]
        if v:
            more += f", {k} median {statistics.median(v):.3f} (mean {statistics.fmean(v):.3f}, {len(v)} rows)"
    return f"{path}: time_ms median {t:.3f}" + more


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--tol", type=float, default=1e-9, help="largest vertex difference counted as the same")
    ap.add_argument("--timing", action="store_true", help="also the median times of each file")
    args = ap.parse_args(argv)
    if args.a.is_dir():
        pairs = [(f, args.b / f.name) for f in sorted(args.a.glob("*.jsonl")) if (args.b / f.name).exists()]
    else:
        pairs = [(args.a, args.b)]
    if not pairs:
        print(f"nothing to compare in {args.a} and {args.b}", file=sys.stderr)
        return 2
    ok = True
    for a, b in pairs:
        same, line = compare(a, b, args.tol)
        ok &= same
        print(line)
        if args.timing:
            print("  " + timing(a))
            print("  " + timing(b))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
