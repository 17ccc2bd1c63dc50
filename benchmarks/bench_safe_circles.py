"""The safe-cell stages first or not (`ExtractConfig.safe_circles`, docs/networks.md#extraction), plan
by plan in turns in one process (the same moments of load for both), one thread:

* circle worlds (the 1,000 held-out problems per clearance): the shipped cascade with
  ``safe_circles`` false (the default) and true: verified success, extraction mean and p90
  (``extract_ms``), median time, the mean cost ratio default / true, and, for ``true``, how many
  problems the safe-cell stages did not answer (a later, unrestricted stage or the bridge did);
* maps (``--maps``: the 256 px suite and the outside-style families): ``safe`` true (the default,
  which maps keep) against false: the same figures.

    .venv/bin/python benchmarks/bench_safe_circles.py [--count 1000] [--maps data/maps_c1/problems.jsonl ...]
"""

from __future__ import annotations

import argparse

import numpy as np


def in_turns(problems, a, b):
    """Results of planners ``a`` and ``b`` on every problem, the first to plan alternating."""
    ra, rb = [], []
    for k, p in enumerate(problems):
        if k % 2:
            ra.append(a.plan(p))
            rb.append(b.plan(p))
        else:
            rb.append(b.plan(p))
            ra.append(a.plan(p))
    return ra, rb


def figures(rows) -> str:
    ex = np.array([r.extras.get("extract_ms", 0.0) for r in rows])
    t = np.array([r.time_ms for r in rows])
    return (f"{sum(r.success for r in rows)}/{len(rows)} verified, extraction mean {ex.mean():.3f} / p90 "
            f"{np.percentile(ex, 90):.3f} ms, median time {np.median(t):.3f} ms")


def compare(label: str, problems, default, other, other_name: str) -> None:
    rd, ro = in_turns(problems, default, other)
    both = [(d.cost, o.cost) for d, o in zip(rd, ro) if d.success and o.success]
    ratio = float(np.mean([d / o for d, o in both])) if both else float("nan")
    print(f"{label}: default: {figures(rd)}")
    print(f"{label}: {other_name}: {figures(ro)}")
    print(f"{label}: mean cost default / {other_name} {ratio:.7f} over {len(both)} problems both solved")
    if other_name == "safe_circles=true":
        later = sum(1 for r in ro if r.success and not r.extras.get("safe", True))
        bridged = sum(1 for r in ro if r.success and str(r.extras.get("solved_by", "")).startswith("bridge"))
        print(f"{label}: {other_name}: the safe-cell walk and corridor search answered no valid path on "
              f"{later + bridged} of {len(ro)} ({(later + bridged) / len(ro):.0%}): {later} by an unrestricted "
              f"stage, {bridged} by the bridge")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=1000)
    ap.add_argument("--maps", nargs="*", default=[])
    args = ap.parse_args()

    from ppnet.planners import make_planner_local
    from ppnet.problem import read_problems

    for c in (1, 3):
        probs = read_problems(f"data/test_c{c}/problems.jsonl")[:args.count]
        default = make_planner_local("ppnet", threads=1)
        other = make_planner_local("ppnet", threads=1, safe_circles=True)
        default.plan(probs[0])
        other.plan(probs[0])
        compare(f"circle worlds c = {c}", probs, default, other, "safe_circles=true")
    for path in args.maps:
        probs = read_problems(path)
        default = make_planner_local("ppnet", threads=1)
        other = make_planner_local("ppnet", threads=1, safe=False)
        default.plan(probs[0])
        other.plan(probs[0])
        compare(path, probs, default, other, "safe=false")


if __name__ == "__main__":
    main()
