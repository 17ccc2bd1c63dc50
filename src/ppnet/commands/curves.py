"""``ppnet curves RUN [RUN ...] --out PNG``: training curves of ``ppnet train`` runs, and what
their logs say (iterations, wall time over every resumed session, the last validation)."""

from __future__ import annotations

import json
from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("curves", help="training curves (loss, validation) of ppnet train runs, as a PNG",
                       description="Each RUN is a run folder with log.csv (ppnet train seg|gen|mpnet); "
                                   "LABEL=RUN names its curve.")
    p.add_argument("runs", nargs="+", metavar="RUN", help="run folder, or LABEL=FOLDER")
    p.add_argument("--out", type=Path, required=True, help="PNG to write")
    p.add_argument("--title", default="training")
    p.set_defaults(func=cmd_curves)


def cmd_curves(args) -> int:
    from ppnet.figures import training_figure
    from ppnet.nn.zoo import run_summary

    runs = {}
    for item in args.runs:
        label, sep, folder = item.partition("=")
        runs[label if sep else Path(item).name] = Path(folder if sep else item)
    training_figure(runs, args.out, title=args.title)
    for label, run in runs.items():
        print(json.dumps({"run": label, **run_summary(run)}))
    print(f"wrote {args.out}")
    return 0
