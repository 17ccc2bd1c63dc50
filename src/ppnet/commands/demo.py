"""``ppnet demo``: the main job out of the box."""

from __future__ import annotations

from pathlib import Path


def register(sub) -> None:
    p = sub.add_parser("demo", help="plan a few fresh problems with the shipped model and draw them",
                       description="The main job. Until trained weights ship it generates a handful of "
                                   "EDaGe-PP samples (clearance 1 and 3), verifies them and draws a figure.")
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder for figures")
    p.add_argument("--count", type=int, default=4, help="problems per clearance")
    p.add_argument("--seed", type=int, default=2026, help="seed of the fresh problems")
    p.set_defaults(func=cmd_demo)


def cmd_demo(args) -> int:
    from ppnet.edage import EdageConfig, generate_sample
    from ppnet.figures import samples_figure
    from ppnet.validity import check_path

    args.out.mkdir(parents=True, exist_ok=True)
    for c in (1.0, 3.0):
        cfg = EdageConfig(clearance=c)
        samples = [generate_sample(args.seed, i, cfg) for i in range(args.count)]
        for s in samples:
            chk = check_path(s.problem, s.path)
            print(f"clearance {c:g}  sample {s.index}: {len(s.problem.circles)} circles, reference path "
                  f"cost {chk.cost:.2f}, {'valid' if chk.valid else 'INVALID: ' + chk.reason}, "
                  f"min clearance {chk.min_clearance:.3f}")
        fig = args.out / f"edage_c{c:g}.png"
        samples_figure(samples, fig, f"EDaGe-PP samples, clearance {c:g}, seed {args.seed}")
        print(f"wrote {fig}")
    return 0
