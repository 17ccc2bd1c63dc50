"""The walk of one problem through a planner: the files a reader follows, how often a call climbs
back up a layer, how often the walk goes back and forth between layers, and how often it returns
to a file already left.

Every module of ``src/ppnet`` gets a rank from the import graph (0: imports nothing of ppnet;
else 1 + the highest rank it imports). One ``planner.plan(problem)`` runs under a profiler
(after a warm-up plan of the same problem, so that lazy imports and compiled kernels are not
counted); the walk is the sequence of files that hold the running ppnet frame, call by call and
return by return. A *climb back up* is a call into a higher-ranked file (upper-layer code run
from a lower layer); a *back and forth* is a return into a higher-ranked file that the walk
later leaves downward again (extraction -> checker -> extraction -> checker); a *return to a
file already left* is a step into a file the walk had visited before.

    .venv/bin/python benchmarks/walk_climbs.py                       # default planner, one problem
    .venv/bin/python benchmarks/walk_climbs.py --planner ppnet --problems P.jsonl --index 3
"""

from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "src"
PKG = "ppnet"


def module_files() -> dict[str, Path]:
    out = {}
    for f in sorted((ROOT / PKG).rglob("*.py")):
        parts = list(f.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = f
    return out


def imports_of(name: str, f: Path, known: set[str]) -> set[str]:
    base = name.split(".") if f.name == "__init__.py" else name.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(f.read_text())):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            mod = (".".join(base[:len(base) - node.level + 1] + ([node.module] if node.module else []))
                   if node.level else (node.module or ""))
            found.add(mod)
            found.update(f"{mod}.{a.name}" for a in node.names)
    res = set()
    for m in found:
        while m and m not in known:
            m = m.rpartition(".")[0]
        if m and m != name and m != PKG:
            res.add(m)
    return res


def ranks() -> dict[str, int]:
    """Module -> rank in the import graph (the graph has no cycles: layers.py checks it)."""
    files = module_files()
    graph = {m: imports_of(m, f, set(files)) for m, f in files.items()}
    memo: dict[str, int] = {}

    def rank(m: str, seen=()) -> int:
        if m not in memo:
            if m in seen:
                raise SystemExit(f"import cycle through {m}: run shared/tools/layers.py")
            memo[m] = 1 + max((rank(d, seen + (m,)) for d in graph[m]), default=-1)
        return memo[m]

    return {str(files[m]): rank(m) for m in files}


LAYERS = (("geometry",), ("problem", "render", "maps", "io", "data", "scenario"), ("nn",), ("planners", "api"),
          ("bench", "figures", "serve", "ros2", "distributed"), ("commands", "cli"))  # STYLE.md rule 11, bottom up


def layer_of(path: str) -> int:
    """The layer (STYLE.md rule 11) of a file of src/ppnet: its first folder or module name."""
    top = Path(path).relative_to(ROOT / PKG).parts[0].removesuffix(".py")
    for k, names in enumerate(LAYERS):
        if top in names:
            return k
    return len(LAYERS)  # anything else: above them all (it would show as a climb)


def walk(planner, problem, rank: dict[str, int]) -> dict:
    """Trace one ``planner.plan(problem)``. The walk is the sequence of files that hold the
    running ppnet frame, on every call and return between two files (consecutive repeats merged;
    with layer ranks, consecutive files of one layer are one step).

    - a climb back up: a *call* from a file into a file of a higher rank (code of an upper layer
      run from a lower one: a callback, or an object of an upper layer handed down);
    - a back and forth: a *return* into a higher-ranked file that the walk later leaves downward
      again (extraction -> checker -> extraction -> checker; the final unwinding is none);
    - a return to a file already left: a step into a file the walk had visited before."""
    seq: list[str] = []
    climbs: list[tuple[str, str]] = []
    by_file = len(set(rank.values())) > len(LAYERS) + 1  # ranks of the import graph, not layers

    def note(f: str) -> None:
        if not seq or (seq[-1] != f and (by_file or rank[seq[-1]] != rank[f])):
            seq.append(f)

    def caller_of(frame):
        back = frame.f_back
        while back is not None and back.f_code.co_filename not in rank:
            back = back.f_back  # through library frames (numpy, numba's dispatch) to ppnet's caller
        return back

    def prof(frame, event, arg):
        if event not in ("call", "return"):
            return
        f = frame.f_code.co_filename
        if f not in rank:
            return
        back = caller_of(frame)
        if event == "call":
            if back is not None and rank[f] > rank[back.f_code.co_filename]:
                climbs.append((back.f_code.co_filename, f))
            note(f)
        elif back is not None:  # back in the nearest ppnet caller
            note(back.f_code.co_filename)

    sys.setprofile(prof)
    try:
        res = planner.plan(problem)
    finally:
        sys.setprofile(None)
    # the last descent: after it the walk only climbs (the unwinding to the caller)
    last_down = max((i for i in range(1, len(seq)) if rank[seq[i]] < rank[seq[i - 1]]), default=0)
    back_forth = [(seq[i - 1], seq[i]) for i in range(1, last_down) if rank[seq[i]] > rank[seq[i - 1]]]
    order, returns = [], 0
    for f in seq:
        if f in order:
            returns += 1
        else:
            order.append(f)
    return {"result": res, "files": order, "steps": len(seq), "climbs": climbs, "back_forth": back_forth,
            "returns": returns}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--planner", default="", help="planner name (default: ppnet's default planner)")
    ap.add_argument("--problems", default="", help="problems.jsonl; default: EDaGe-PP problems of --seed at c = 1")
    ap.add_argument("--by", choices=("layer", "file"), default="layer",
                    help="climbs between layers (STYLE.md rule 11; consecutive files of one layer are one step) "
                         "or between files ranked by the import graph")
    ap.add_argument("--seed", type=int, default=2026, help="generator seed of the default problems")
    ap.add_argument("--index", type=int, default=-1,
                    help="problem index; -1 = the first that the straight segment does not solve")
    a = ap.parse_args()
    from ppnet.planners import DEFAULT_PLANNER, make_planner_local
    from ppnet.problem import read_problems

    name = a.planner or DEFAULT_PLANNER
    planner = make_planner_local(name)
    if a.problems:
        problems = read_problems(a.problems)
    else:
        from ppnet.data.edage import edage_sample

        problems = [edage_sample(a.seed, i).problem for i in range(20)]
    if a.index >= 0:
        problem = problems[a.index]
    else:
        problem = next(p for p in problems if planner.plan(p).extras.get("solved_by") != "straight line")
    planner.plan(problem)  # warm: lazy imports, numba's kernels
    rank = ranks()
    if a.by == "layer":
        rank = {f: layer_of(f) for f in rank}
    w = walk(planner, problem, rank)
    short = {f: str(Path(f).relative_to(ROOT)) for f in rank}
    print(f"planner {name}, problem {problem.id}: success {w['result'].success}, "
          f"solved_by {w['result'].extras.get('solved_by')}")
    print(f"files visited: {len(w['files'])}; steps between files: {w['steps']}; "
          f"climbs back up (calls into a higher {a.by}): {len(w['climbs'])}; "
          f"back and forths: {len(w['back_forth'])}; returns to a file already left: {w['returns']}")
    for f in w["files"]:
        print(f"  {a.by} {rank[f]:2d}  {short[f]}")
    for what in ("climbs", "back_forth"):
        seen = {}
        for a_, b in w[what]:
            seen[(a_, b)] = seen.get((a_, b), 0) + 1
        for (a_, b), k in seen.items():
            print(f"  {what.replace('_', ' and ')} x{k}: {short[a_]} ({a.by} {rank[a_]}) -> {short[b]} ({a.by} {rank[b]})")


if __name__ == "__main__":
    main()
