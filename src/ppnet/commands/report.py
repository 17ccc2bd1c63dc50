"""``ppnet report``: every table and figure of the paper, measured, beside the paper's numbers."""

from __future__ import annotations

from pathlib import Path


def register(sub) -> None:
    from ppnet.bench.experiments.names import CLI_SCALES, PART_NAMES
    from ppnet.distributed import add_executor_args

    p = sub.add_parser("report", help="reproduce the paper's tables and figures (results.md beside the paper's)",
                       description="Runs the paper's experiments at a scale and writes DIR/results.md (each table "
                                   "with a paper column beside the measured one, the command, seeds, machine, load "
                                   "and wall time of each part) and its figures in DIR/results_figures. Resumable: "
                                   "finished parts are skipped, unfinished ones continue from their finished "
                                   "datasets, training checkpoints and benchmark folders. Scales: smoke (about 10 "
                                   "minutes on 2 cores), cpu (a few hours there), paper (the paper's sizes, for a "
                                   "GPU machine).")
    p.add_argument("--out", type=Path, default=None, help="report folder (required unless --plan)")
    p.add_argument("--scale", choices=CLI_SCALES, default="smoke", help="experiment sizes (default smoke)")
    p.add_argument("--parts", default=None, help=f"comma-separated parts (default all, in order): {', '.join(PART_NAMES)}")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--plan", action="store_true",
                   help="print every run of the scale with its size and an estimated time on a GPU node; run nothing")
    add_executor_args(p)
    p.set_defaults(func=cmd_report)


def cmd_report(args) -> int:
    from ppnet.bench.experiments.reproduce import SCALES, parse_parts

    parts = parse_parts(args.parts)
    if args.plan:
        from ppnet.bench.experiments.plan import format_plan, report_plan

        print(format_plan(SCALES[args.scale], report_plan(SCALES[args.scale], parts)))
        return 0
    if args.out is None:
        raise ValueError("--out DIR is required (or --plan)")
    from ppnet.distributed import with_executor

    return with_executor(args, _report)


def _report(args, executor) -> int:
    from ppnet.bench.experiments.reproduce import SCALES, parse_parts, run_report

    path = run_report(args.out, SCALES[args.scale], parse_parts(args.parts), progress=not args.quiet,
                      executor=executor)
    print(path)
    return 0
