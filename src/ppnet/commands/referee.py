"""Referee commands: ``plan`` (one problem or a problem file) and ``bench`` (planners side by side).

Thin: parse, build a :class:`ppnet.bench.settings.RunConfig`, call the library (:mod:`ppnet.bench`,
:mod:`ppnet.problem`).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ppnet.distributed import add_executor_args, with_executor
from ppnet.planners import DEFAULT_PLANNER
from ppnet.scenario import DEFAULT_CLEARANCE


def _run_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--time-limit", type=float, default=1.0,
                   help="seconds per problem for planners with a budget (OMPL; default 1)")
    p.add_argument("--workers", type=int, default=1, help="parallel worker processes over problems (default 1)")
    p.add_argument("--timeout", type=float, default=None,
                   help="hard per-problem limit in seconds; a hung or crashed worker gives a failure "
                        "(default 2 x time limit + 30)")
    p.add_argument("--isolate", action="store_true", default=None,
                   help="plan every problem in an isolated worker call (a crash or hang costs one problem), even "
                        "for planners of this environment that --workers otherwise forks (docs/benchmarks.md)")
    p.add_argument("--seed", type=int, default=0, help="OMPL seed (default 0)")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="planner option (VALUE parsed as JSON when it can be), repeatable")
    p.add_argument("--model", default=None,
                   help="ppnet: model folder or shipped name (default: shipped model of the nearest clearance)")
    p.add_argument("--variant", action="append", default=[], metavar="LABEL=PLANNER:KEY=VALUE[,KEY=VALUE]",
                   help="a planner run under LABEL with fixed options (e.g. mpnet_rrt=mpnet:model=runs/mp_rrt); "
                        "name LABEL in --planners; repeatable")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_executor_args(p)


def register(sub) -> None:
    p = sub.add_parser("plan", help="solve one problem, or every problem of a file, with one planner",
                       description="Solve problems with a planner. A file: --problems P.jsonl (or --scen S.scen) "
                                   "--out R.jsonl. One problem: --problem FILE, or --map/--start/--goal/--clearance "
                                   "(prints the result as JSON; --out R.json, --csv R.csv, --png R.png write it). "
                                   "Exit code: 0 solved, 1 not solved, 2 bad input.")
    p.add_argument("--list-planners", action="store_true", help="print the planners that can run here and exit")
    p.add_argument("--verbose", action="store_true",
                   help="with --list-planners: each planner's options too (name, type, default, doc; set one "
                        "with --option KEY=VALUE)")
    p.add_argument("--planner", default=None,
                   help=f"planner name (see --list-planners; default {DEFAULT_PLANNER}: PPNet, then grid A* with "
                        f"its no-path proof)")
    p.add_argument("--problems", type=Path, help="problems.jsonl to solve")
    p.add_argument("--scen", type=Path, help="MovingAI .scen to solve: one problem per query, one cell = one world "
                                             "unit, at --clearance cells (default 0.5)")
    p.add_argument("--out", type=Path, help="results .jsonl (with --problems / --scen); one problem: its result "
                                            "as JSON (the path in the map frame for a ROS map)")
    p.add_argument("--csv", type=Path, help="one problem: the path as x,y rows (the map frame for a ROS map)")
    p.add_argument("--problem", type=Path, help="one problem: a .json record or a .jsonl with one line")
    p.add_argument("--map", type=Path, help="one problem on a map: image (PNG ...), MovingAI .map, or ROS map_server "
                                            ".yaml (then start, goal, clearance and the path are metres in the "
                                            "map frame)")
    p.add_argument("--start", type=float, nargs=2, metavar=("X", "Y"), help="start xy (world units; metres in "
                                                                            "the map frame for a .yaml map)")
    p.add_argument("--goal", type=float, nargs=2, metavar=("X", "Y"), help="goal xy (as --start)")
    p.add_argument("--clearance", type=float, help="clearance c (as --start; cells with --scen)")
    p.add_argument("--world-size", type=float, default=None,
                   help="S: an image or .map covers [0, S]^2 (default 50; not for .yaml maps, which set their own)")
    p.add_argument("--png", type=Path, help="one problem: draw map, path, start and goal to this PNG")
    p.add_argument("--target-ratio", type=float, default=None,
                   help="OMPL: stop once cost <= RATIO x optimum (e.g. 1.05); default: use the whole budget")
    p.add_argument("--batch", type=int, default=1,
                   help="with --problems: B problems per plan_batch call for planners that have one (ppnet); "
                        "with --workers W, PPNet spreads the batches over W processes of its own; default 1: "
                        "one by one")
    _run_args(p)
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("bench", help="benchmark planners on a problem file",
                       description="Run planners on every problem; write DIR/<planner>.jsonl, summary.json, "
                                   "summary.md and time_vs_ratio.png.")
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--problems", type=Path, help="problems.jsonl")
    src.add_argument("--scen", type=Path, help="MovingAI .scen: one problem per query (one cell = one world unit; "
                                               "summaries by bucket, with the octile ratio)")
    p.add_argument("--clearance", type=float, default=None,
                   help=f"with --scen: clearance in cells (default {DEFAULT_CLEARANCE})")
    p.add_argument("--planners", required=True, help="comma-separated planner names")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.add_argument("--target-ratio", type=float, default=None,
                   help="OMPL: run until cost <= RATIO x optimum (or the time limit), record the time")
    p.add_argument("--targets", type=Path, default=None,
                   help="results .jsonl of another planner (e.g. ppnet): --target-ratio is then relative to "
                        "its cost per problem (the paper's Table V); problems it did not solve are left out")
    p.add_argument("--limit", type=int, default=None, help="only the first N problems")
    _run_args(p)
    p.set_defaults(func=cmd_bench)


def _config(args, executor=None):
    from ppnet.bench.settings import RunConfig, parse_options, parse_variants
    from ppnet.planners import PPNET_PLANNERS

    options_for = {k: {"model": args.model} for k in PPNET_PLANNERS} if args.model is not None else {}
    return RunConfig(time_limit=args.time_limit, until=args.target_ratio, seed=args.seed, workers=args.workers,
                     timeout_s=args.timeout, batch=getattr(args, "batch", 1),
                     reference="target_cost" if getattr(args, "targets", None) is not None else "optimal_cost",
                     options=parse_options(args.option), options_for=options_for,
                     variants=parse_variants(args.variant), executor=executor, isolate=args.isolate)


def _single_problem(args):
    from ppnet.problem import map_problem, read_problem

    if args.problem is not None:
        if any(v is not None for v in (args.map, args.start, args.goal, args.clearance)):
            raise ValueError("give either --problem or --map/--start/--goal/--clearance, not both")
        return read_problem(args.problem)
    missing = [n for n, v in (("--map", args.map), ("--start", args.start), ("--goal", args.goal),
                              ("--clearance", args.clearance)) if v is None]
    if missing:
        raise ValueError(f"one problem needs --problem FILE or --map --start --goal --clearance (missing {', '.join(missing)})")
    return map_problem(args.map, args.start, args.goal, args.clearance, args.world_size)


def _scen_clearance(args) -> float:
    return DEFAULT_CLEARANCE if args.clearance is None else args.clearance


def cmd_plan(args) -> int:
    return with_executor(args, _plan)


def _plan(args, executor) -> int:
    from ppnet.bench.interpreters import available_planners
    from ppnet.bench.run import run_planner

    if args.list_planners:
        from ppnet.planners.registry import planner_knobs

        for name, doc in available_planners().items():
            print(f"{name:18s} {doc}{'  [default]' if name == DEFAULT_PLANNER else ''}")
            if args.verbose:
                for k in planner_knobs(name):
                    print(f"    {k.name:20s} {k.type:16s} default {_shown(k.default):14s} {k.doc}")
                if not planner_knobs(name):
                    print("    (no options)")
        return 0
    planner = args.planner or DEFAULT_PLANNER
    cfg = _config(args, executor)
    if args.problems is not None or args.scen is not None:
        from ppnet.bench.rows import write_rows
        from ppnet.problem import ProblemFile
        from ppnet.scenario import read_scenario

        flag = "--problems" if args.scen is None else "--scen"
        if args.problems is not None and args.scen is not None:
            raise ValueError("give either --problems or --scen, not both")
        if args.out is None:
            raise ValueError(f"{flag} needs --out R.jsonl")
        if args.png is not None or args.csv is not None:
            raise ValueError("--png and --csv are for one problem; use --problem or --map")
        problems = (ProblemFile(args.problems) if args.scen is None  # parsed where it is planned (run_planner)
                    else read_scenario(args.scen, _scen_clearance(args)))
        rows = run_planner(planner, problems, cfg, progress=not args.quiet)
        write_rows(args.out, rows, ratios=False)
        print(f"{args.out}: {sum(r.success for r in rows)}/{len(rows)} solved by {planner}")
        return 0
    from ppnet.bench.export import result_record, write_csv, write_json

    problem = _single_problem(args)
    if args.png is not None:
        from ppnet.bench.report import plan_and_draw

        row = plan_and_draw(planner, problem, cfg, args.png)
    else:
        [row] = run_planner(planner, [problem], cfg, progress=False)
    record = result_record(problem, row)
    if args.out is not None:
        write_json(args.out, record)
    if args.csv is not None:
        write_csv(args.csv, record)
    json.dump(record, sys.stdout)
    sys.stdout.write("\n")
    return 0 if row.success else 1


def _shown(value) -> str:
    """A knob's default as ``--option`` would take it (JSON: true, null, [[0.1, 2]])."""
    try:
        return json.dumps(value)
    except TypeError:
        return str(value)


def cmd_bench(args) -> int:
    return with_executor(args, _bench)


def _bench(args, executor) -> int:
    from ppnet.bench.report import run_bench
    from ppnet.bench.problems import bench_problems

    names = [n.strip() for n in args.planners.split(",") if n.strip()]
    if not names:
        raise ValueError(f"--planners needs at least one name, got {args.planners!r}")
    cfg = _config(args, executor)
    if args.clearance is not None and args.scen is None:
        raise ValueError("--clearance is for --scen (a problems file holds its own clearances)")
    problems, meta = bench_problems(args.problems if args.scen is None else args.scen, args.limit, args.targets,
                                    None if args.scen is None else _scen_clearance(args))
    if args.targets is not None:
        print(f"targets from {args.targets}: {len(problems)} problems, {meta['left_out_without_target']} left out "
              f"(unsolved there)", file=sys.stderr)
    run_bench(problems, names, cfg, args.out, meta=meta, progress=not args.quiet)
    print((args.out / "summary.md").read_text(), end="")
    return 0
