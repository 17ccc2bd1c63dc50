"""The small per-problem kernels of PPNet's extraction on circle worlds, each beside the form it
replaced, on the same inputs in one process (the best of 5 passes; one thread):

* ``CircleChecker.check_path``: the segment clearances in one compiled pass against the
  generic ``_Checker`` path (``segment_clearance``, then numpy's min and argmin);
* ``densify``: compiled against its numpy form (``tests/test_geometry.py``'s reference);
* ``blur``: the Gaussian kernel made once per sigma against made on every call;

and how often PPNet calls each per problem (the shipped cascade's ``plan`` on the same
problems), so that the saving per problem is the two times' difference times that count. A
second table times the shortcut and the pull-taut on the paths PPNet gave them (their sight test
ends at the first circle in the way since 17 December); for their times before a change, run this
script with ``PYTHONPATH`` pointing at the older tree's ``src``.

    .venv/bin/python benchmarks/bench_kernels.py [--problems data/test_c1/problems.jsonl] [--count 300]
    PYTHONPATH=/path/to/older/checkout/src .venv/bin/python benchmarks/bench_kernels.py
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))


def best_ms(f, items, passes: int = 5) -> float:
    """The fastest of ``passes`` passes of ``f`` over ``items``, in ms an item."""
    best = float("inf")
    for _ in range(passes):
        t = time.perf_counter()
        for x in items:
            f(x)
        best = min(best, time.perf_counter() - t)
    return 1e3 * best / len(items)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", default="data/test_c1/problems.jsonl")
    ap.add_argument("--count", type=int, default=300)
    args = ap.parse_args()

    from test_geometry import _densify_reference

    import ppnet.geometry.paths as paths_mod
    import ppnet.geometry.validity as validity
    import ppnet.planners.ppnet.extract as extract
    from ppnet.planners import make_planner_local
    from ppnet.problem import read_problems
    from ppnet.render import densify

    problems = read_problems(args.problems)[:args.count]
    planner = make_planner_local("ppnet", threads=1)
    planner.plan(problems[0])
    calls: Counter = Counter()
    seen: dict = {"paths": [], "repair": [], "blur": [], "shortcut": [], "pull_taut": []}

    def counted(mod, name, key):
        f = getattr(mod, name)

        def g(*a, **k):
            calls[key] += 1
            if key in seen:
                seen[key].append(a)
            return f(*a, **k)
        setattr(mod, name, g)
        return f

    check = validity._Checker.check_path

    def check_counted(self, path, start=None, goal=None):
        calls["check_path"] += 1
        seen["paths"].append((self, np.array(path, dtype=np.float64)))
        return check(self, path, start, goal)

    validity._Checker.check_path = check_counted
    restore = [(paths_mod, "repair", counted(paths_mod, "repair", "repair")),
               (extract, "blur", counted(extract, "blur", "blur")),
               (paths_mod, "shortcut", counted(paths_mod, "shortcut", "shortcut")),
               (paths_mod, "pull_taut", counted(paths_mod, "pull_taut", "pull_taut"))]
    for p in problems:
        planner.plan(p)
    validity._Checker.check_path = check
    for mod, name, f in restore:
        setattr(mod, name, f)
    n = len(problems)

    circle = [(c, P) for c, P in seen["paths"] if isinstance(c, validity.CircleChecker) and len(P) >= 2]
    one_pass = best_ms(lambda cp: cp[0].check_path(cp[1]), circle)
    kernel = validity.CircleChecker._path_clearance
    validity.CircleChecker._path_clearance = validity._Checker._path_clearance
    generic = best_ms(lambda cp: cp[0].check_path(cp[1]), circle)
    validity.CircleChecker._path_clearance = kernel

    # repair densifies its input path at its step
    dens = [(np.asarray(a[0], dtype=np.float64), a[2]) for a in seen["repair"]]
    d_new = best_ms(lambda ps: densify(*ps), dens) if dens else float("nan")
    d_old = best_ms(lambda ps: _densify_reference(*ps), dens) if dens else float("nan")

    imgs = [(np.asarray(a[0]), float(a[1])) for a in seen["blur"]]
    b_new = best_ms(lambda ims: extract.blur(*ims), imgs)

    def blur_rebuilt(img, sigma):
        extract._gauss_kernel.cache_clear()
        return extract.blur(img, sigma)
    b_old = best_ms(lambda ims: blur_rebuilt(*ims), imgs)

    rows = [("check_path (circle worlds)", generic, one_pass, calls["check_path"] / n),
            ("densify (in repair)", d_old, d_new, calls["repair"] / n),
            ("blur", b_old, b_new, calls["blur"] / n)]
    print(f"{n} problems of {args.problems}; ms a call, the best of 5 passes over the calls PPNet made on them")
    print("| kernel | before | after | calls a problem | saved a problem (ms) |")
    print("|---|---|---|---|---|")
    total = 0.0
    for name, old, new, per in rows:
        saved = (old - new) * per
        total += saved
        print(f"| {name} | {old:.4f} | {new:.4f} | {per:.2f} | {saved:.4f} |")
    print(f"\nsaved in all: {total:.3f} ms a problem")
    print(f"\n| simplification ({paths_mod.__file__}) | ms a call | calls a problem | ms a problem |")
    print("|---|---|---|---|")
    for key in ("shortcut", "pull_taut"):
        args_ = [tuple(a) for a in seen[key]]
        f = getattr(paths_mod, key)
        ms = best_ms(lambda a: f(*a), args_, passes=7)
        print(f"| {key} | {ms:.4f} | {len(args_) / n:.2f} | {ms * len(args_) / n:.4f} |")


if __name__ == "__main__":
    main()
