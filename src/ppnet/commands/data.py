"""Data commands: ``generate``, ``merge``, ``verify``, ``show``."""

from __future__ import annotations

import sys
from pathlib import Path


def register(sub) -> None:
    from ppnet.data.families import OBSTACLES
    from ppnet.data.registry import METHODS
    from ppnet.distributed import add_executor_args

    p = sub.add_parser("generate", help="generate a dataset with EDaGe-PP (or a classical planner)",
                       description="Generate a training dataset. Multiprocess, resumable (re-run the same "
                                   "command after an interruption), shardable with --shard K/N.")
    p.add_argument("--out", required=True, type=Path, help="dataset folder")
    p.add_argument("--count", required=True, type=int, help="number of samples (of the whole dataset, all shards)")
    p.add_argument("--clearance", type=float, default=1.0, help="required clearance c (world units)")
    p.add_argument("--seed", type=int, default=0, help="dataset seed")
    p.add_argument("--workers", type=int, default=1, help="worker processes")
    p.add_argument("--image-size", type=int, default=224, help="N: images are N x N pixels")
    p.add_argument("--world-size", type=float, default=50.0, help="S: the world is [0, S]^2")
    p.add_argument("--shard", default=None, help="K/N: generate only the K-th (0-based) of N index ranges")
    p.add_argument("--method", default="edage", choices=METHODS,
                   help="edage (default: no planner; EDaGe-PP, or the map-kind generator for --obstacles "
                        "maps) or a classical planner labelling EDaGe-PP circle problems (the paper's Table III)")
    p.add_argument("--labels", choices=("tightened", "paper"), default="tightened",
                   help="tightened (default: the path pulled taut against the final obstacles) or paper (the "
                        "paper's continuous-curvature path itself)")
    p.add_argument("--no-tighten", action="store_true", help="the same as --labels paper")
    p.add_argument("--n-states", type=int, default=1, metavar="N_I",
                   help="Alg. 1's n_I: state spaces (placements, random obstacles) per generated path (default 1)")
    p.add_argument("--obstacles", default="circles", choices=OBSTACLES,
                   help="circles (the paper); mixed: circles + rectangles + walls (map problems); maps: "
                        "mazes, bug traps, rooms, rectangles, walls labelled by grid A* (not EDaGe-PP); cspace: "
                        "large maps of 4 cells per image pixel seen in their clearance view, labelled by grid A* "
                        "(the large-map model's data)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_executor_args(p)
    p.set_defaults(func=cmd_generate)

    p = sub.add_parser("map-suite", help="write held-out non-circle test maps (mazes, bug traps, rooms, ...)",
                       description="Map problems of the kinds users bring (not circle worlds), with start and "
                                   "goal reachable under the clearance: for measuring generalisation.")
    p.add_argument("--out", required=True, type=Path, help="folder for maps/ and problems.jsonl")
    p.add_argument("--per-kind", type=int, default=20, help="problems per kind")
    p.add_argument("--clearance", type=float, default=1.0, help="required clearance c")
    p.add_argument("--seed", type=int, default=0, help="seed")
    p.add_argument("--size", type=int, default=256, help="map side in pixels (the large kinds: 1024)")
    p.add_argument("--kinds", default=None,
                   help="comma-separated kinds (default: maze, bugtrap, rooms, rectangles, walls; more: narrow, "
                        "forest, large_rooms, large_maze, large_forest; 'all' for every kind)")
    p.set_defaults(func=cmd_map_suite)

    p = sub.add_parser("merge", help="join shard folders into one dataset")
    p.add_argument("--out", required=True, type=Path, help="merged dataset folder (new or empty)")
    p.add_argument("shards", nargs="+", type=Path, help="shard folders made by generate --shard")
    p.add_argument("--copy", action="store_true", help="copy files instead of hard-linking")
    p.set_defaults(func=cmd_merge)

    p = sub.add_parser("verify", help="re-check every sample of a dataset")
    p.add_argument("dir", type=Path, help="dataset folder")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_verify)

    p = sub.add_parser("show", help="draw samples of a dataset (or freshly generated ones) to a PNG")
    p.add_argument("--out", required=True, type=Path, help="figure file (.png)")
    p.add_argument("--dir", type=Path, default=None, help="dataset folder (default: generate fresh samples)")
    p.add_argument("--count", type=int, default=8, help="samples to draw")
    p.add_argument("--clearance", type=float, default=1.0, help="clearance for fresh samples")
    p.add_argument("--seed", type=int, default=0, help="seed for fresh samples")
    p.set_defaults(func=cmd_show)


def cmd_generate(args) -> int:
    from ppnet.distributed import with_executor

    return with_executor(args, _generate)


def _generate(args, executor) -> int:
    from ppnet.data.dataset import GenerateJob, generate_dataset, parse_shard
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generator_for

    if args.count < 1:
        raise ValueError(f"--count must be >= 1, got {args.count}")
    if args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if generator_for(args.method, args.obstacles).sample is None:  # planner-labelled: one whole dataset
        from ppnet.bench.labels import label_solver, remote_label_solver
        from ppnet.data.planned import PlannerJob, generate_planner_dataset

        job = PlannerJob(out=args.out, count=args.count, seed=args.seed, method=args.method,
                         cfg=EdageConfig(clearance=args.clearance, image_size=args.image_size,
                                         world_size=args.world_size))
        summary = generate_planner_dataset(job, label_solver if executor is None else remote_label_solver(executor),
                                           workers=args.workers)
        print(summary)
        return 0
    cfg = EdageConfig(clearance=args.clearance, world_size=args.world_size,
                      image_size=args.image_size, tighten=not (args.no_tighten or args.labels == "paper"),
                      n_states=args.n_states, obstacles=args.obstacles)
    job = GenerateJob(out=args.out, cfg=cfg, seed=args.seed, count=args.count, shard=parse_shard(args.shard))
    import time

    t0 = time.perf_counter()
    summary = generate_dataset(job, workers=args.workers, progress=not args.quiet, executor=executor)
    dt = time.perf_counter() - t0
    print(f"{summary['out']}: {summary['generated']} generated, {summary['skipped']} already there, {dt:.1f} s")
    return 0


def cmd_map_suite(args) -> int:
    from ppnet.data.mapmakers import KINDS
    from ppnet.data.mapsuites import SUITE_KINDS, map_suite

    if args.per_kind < 1 or not args.clearance > 0:
        raise ValueError(f"--per-kind must be >= 1 and --clearance > 0, got {args.per_kind}, {args.clearance}")
    kinds = KINDS if args.kinds is None else SUITE_KINDS if args.kinds == "all" else tuple(
        k.strip() for k in args.kinds.split(",") if k.strip())
    recs = map_suite(args.out, args.per_kind, args.clearance, args.seed, args.size, kinds=kinds)
    print(f"{args.out}: {len(recs)} reachable map problems in problems.jsonl")
    return 0


def cmd_merge(args) -> int:
    from ppnet.data.dataset import merge_datasets

    s = merge_datasets(args.out, args.shards, link=not args.copy)
    print(f"{s['out']}: merged {s['shards']} shards, {s['count']} samples")
    return 0


def cmd_verify(args) -> int:
    from ppnet.data.dataset import verify_dataset

    n, errs = verify_dataset(args.dir, progress=not args.quiet)
    for e in errs:
        print(e, file=sys.stderr)
    if errs:
        print(f"{args.dir}: {len(errs)} defects in {n} samples", file=sys.stderr)
        return 1
    print(f"{args.dir}: {n} samples, all valid")
    return 0


def cmd_show(args) -> int:
    from ppnet.figures import samples_figure

    if args.dir is None:
        from ppnet.data.edage import EdageConfig
        from ppnet.data.registry import generate_sample

        cfg = EdageConfig(clearance=args.clearance)
        samples = [generate_sample(args.seed, i, cfg) for i in range(args.count)]
        title = f"EDaGe-PP samples, seed {args.seed}, clearance {args.clearance:g}"
    else:
        samples = _load_samples(args.dir, args.count)
        title = f"{args.dir} (first {len(samples)})"
    samples_figure(samples, args.out, title)
    print(f"wrote {args.out}")
    return 0


def _load_samples(root: Path, count: int):
    import numpy as np

    from ppnet.data.dataset import read_records
    from ppnet.data.sample import Sample, load_sample_arrays
    from ppnet.problem import problem_from_dict

    out = []
    for rec in read_records(root)[:count]:
        img, space, wp = load_sample_arrays(root, rec)
        p = problem_from_dict(rec, base_dir=root)
        out.append(Sample(rec["id"], p, img, space, wp, np.asarray(rec["path"])))
    return out
