"""``ppnet train seg|gen|mpnet``, ``ppnet export``, ``ppnet model-info``, ``ppnet model-eval``, ``ppnet pack-model``.

``train`` flags are generated from :class:`ppnet.nn.train.TrainConfig` (seg, gen) and
:class:`ppnet.nn.mpnet_train.MPNetTrainConfig` (mpnet), one per field, with the field's comment as
help: the dataclass stays the one home of every setting.
"""

from __future__ import annotations

import argparse
import inspect
import json
import re
from dataclasses import MISSING, fields
from pathlib import Path


def _field_comments(cls) -> dict[str, str]:
    src = inspect.getsource(cls)
    return {m.group(1): m.group(2).strip() for m in re.finditer(r"^\s+(\w+): [^=]+=[^#\n]*#(.*)$", src, re.M)}


def _dataclass_flags(p, cls, skip=()) -> None:
    """One flag per field of ``cls``, its comment as help."""
    helps = _field_comments(cls)
    for f in fields(cls):
        if f.name in skip:
            continue
        flag = "--" + f.name.replace("_", "-")
        default = f.default if f.default is not MISSING else f.default_factory()
        if isinstance(default, bool):
            p.add_argument(flag, action=argparse.BooleanOptionalAction, default=None, help=helps.get(f.name))
        else:
            p.add_argument(flag, type=type(default), default=None, metavar=f.name.upper(),
                           help=f"{helps.get(f.name, '')} (default {default!r})")


def register(sub) -> None:
    from ppnet.nn.train_config import MPNetTrainConfig, TrainConfig

    p = sub.add_parser("train", help="train SpaceSegNet (seg), WaypointGenNet (gen) or the MPNet baseline (mpnet)",
                       description="Train or resume (same --out, same settings) a network.")
    tasks = p.add_subparsers(dest="task", required=True, metavar="{seg,gen,mpnet}")
    for task, cls, about in (
            ("seg", TrainConfig, "SpaceSegNet. Defaults follow the paper: SGD momentum 0.9, poly LR with warm-up, "
                                 "lr 0.08, batch 8."),
            ("gen", TrainConfig, "WaypointGenNet (AdamW by default)."),
            ("mpnet", MPNetTrainConfig, "MPNet (Table IV baseline): Enet (contractive autoencoder of obstacle "
                                        "point clouds), then Pnet on the labels' waypoint pairs.")):
        t = tasks.add_parser(task, help=about.split(".")[0], description=about)
        _dataclass_flags(t, cls, skip=("task",))
        t.set_defaults(func=cmd_train)

    p = sub.add_parser("export", help="export model files to ONNX (checked against eager torch)")
    p.add_argument("model", type=Path, help="a model folder (seg.pt, gen.pt) or one model .pt file")
    p.add_argument("--onnx", action="store_true", required=True, help="write NAME.onnx beside each NAME.pt")
    p.set_defaults(func=cmd_export)

    p = sub.add_parser("model-info", help="parameters and FLOPs of a preset or model file")
    p.add_argument("what", help="a SpaceSegNet / WaypointGenNet preset name, or a model .pt file")
    p.add_argument("--kind", choices=["seg", "gen"], default="seg", help="preset family (default seg)")
    p.add_argument("--size", type=int, default=0, help="input side for FLOPs (default: the model's)")
    p.set_defaults(func=cmd_info)

    p = sub.add_parser("model-eval", help="held-out IoU, success, cost and time of a model, both decoders")
    p.add_argument("model", help="model folder or shipped name")
    p.add_argument("--count", type=int, default=200)
    p.add_argument("--seed", type=int, default=None, help="problem seed (default: the held-out EVAL_SEED)")
    p.add_argument("--clearance", type=float, default=1.0)
    p.add_argument("--backend", choices=["torch", "onnx"], default="torch")
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--decoders", nargs="+", default=["greedy", "astar", "hybrid"],
                   choices=["paper", "paper_trail", "greedy", "astar", "hybrid"],
                   help="decoders to evaluate (default greedy astar hybrid; paper: the paper's rule alone; "
                        "paper_trail: the same rule, the walk also leaving out its trail's neighbours)")
    p.add_argument("--json", type=Path, default=None, help="also write the figures here")
    p.set_defaults(func=cmd_eval)

    p = sub.add_parser("pack-model", help="assemble a model folder: seg.pt + gen.pt from two runs, or an MPNet",
                       description="PPNet: --seg RUN --gen RUN; MPNet: --mpnet RUN (Enet's decoder left out).")
    p.add_argument("--seg", type=Path, help="SpaceSegNet model.pt (or its run folder)")
    p.add_argument("--gen", type=Path, help="WaypointGenNet model.pt (or its run folder)")
    p.add_argument("--mpnet", type=Path, help="an MPNet run (ppnet train mpnet) or its mpnet.pt")
    p.add_argument("--out", type=Path, required=True)
    p.add_argument("--half", action="store_true", help="store weights as float16 (half the size, for shipping)")
    p.set_defaults(func=cmd_pack)


def cmd_train(args) -> int:
    if args.task == "mpnet":
        from ppnet.nn.mpnet_train import MPNetTrainConfig, train_mpnet

        d = {f.name: getattr(args, f.name) for f in fields(MPNetTrainConfig) if getattr(args, f.name, None) is not None}
        cfg = MPNetTrainConfig.from_dict(d)
        from ppnet.planners.mpnet import MPNetPlanner

        figs = train_mpnet(cfg, planner_from_model=MPNetPlanner.from_model)
        print(json.dumps({"out": cfg.out, **figs}))
        return 0
    from ppnet.nn.train import train

    cfg = _train_config(args)
    from ppnet.planners.ppnet.extract import extract_path

    figs = train(cfg, extract=extract_path)
    print(json.dumps({"out": cfg.out, **figs}))
    return 0


def _train_config(args):
    from ppnet.nn.train import TrainConfig

    d = {f.name: getattr(args, f.name) for f in fields(TrainConfig) if getattr(args, f.name, None) is not None}
    d["task"] = args.task
    if "out" not in d:
        d["out"] = f"runs/{args.task}"
    if "preset" not in d and args.task == "gen":
        d["preset"] = "gen-mini"
    return TrainConfig.from_dict(d)


def cmd_export(args) -> int:
    from ppnet.nn.export import export_onnx

    files = sorted(args.model.glob("*.pt")) if args.model.is_dir() else [args.model]
    files = [f for f in files if f.name != "ckpt.pt"]
    if not files:
        raise ValueError(f"no model .pt files in {args.model}")
    for f in files:
        r = export_onnx(f)
        print(f"{r['path']}: max |onnx - torch| = {r['max_abs_diff']:.2e}, batch-1 torch {r['torch_ms']:.2f} ms, "
              f"onnxruntime {r['onnx_ms']:.2f} ms")
    return 0


def cmd_info(args) -> int:
    from ppnet.nn.checkpoint import build_model, count_flops, load_model

    if args.what.endswith(".pt") or Path(args.what).is_file():
        model, meta = load_model(args.what)
        name = args.what
    else:
        if args.kind == "seg":
            from ppnet.nn.segnet import get_preset
        else:
            from ppnet.nn.gennet import get_preset
        cfg = get_preset(args.what)
        model = build_model(args.kind, cfg.to_dict())
        name = f"{args.kind} preset {args.what}"
    model.eval()
    size = args.size or model.cfg.image_size
    n = sum(p.numel() for p in model.parameters())
    fl = count_flops(model, size)
    print(f"{name}: {n / 1e6:.2f} M parameters, {fl / 1e9:.2f} GFLOPs ({fl / 2e9:.2f} GMACs) at {size} x {size} "
          f"(attention matmuls at each pattern's keys per query: k^2 NAT, window^2 Swin, all tokens ViT)")
    return 0


def cmd_eval(args) -> int:
    from ppnet.bench.evaluate import EVAL_SEED, EvalConfig, evaluate

    seed = EVAL_SEED if args.seed is None else args.seed
    cfg = EvalConfig(count=args.count, seed=seed, clearance=args.clearance, backend=args.backend,
                     threads=args.threads, decoders=tuple(args.decoders))
    figs = evaluate(args.model, cfg, progress=True)
    text = json.dumps(figs, indent=2)
    print(text)
    if args.json:
        args.json.write_text(text + "\n")
    return 0


def _model_file(p: Path) -> Path:
    return p / "model.pt" if p.is_dir() else p


def cmd_pack(args) -> int:
    from ppnet.nn.zoo import pack_model, pack_mpnet

    if args.mpnet is not None:
        if args.seg is not None or args.gen is not None:
            raise ValueError("give --mpnet, or --seg and --gen, not both")
        card = pack_mpnet(args.mpnet, args.out, half=args.half)
        print(f"wrote {args.out}: mpnet.pt ({card['mpnet']['params']} parameters), card.json")
        return 0
    if args.seg is None or args.gen is None:
        raise ValueError("pack-model needs --seg and --gen (PPNet) or --mpnet")
    pack_model(_model_file(args.seg), _model_file(args.gen), args.out, half=args.half)
    print(f"wrote {args.out}: seg.pt, gen.pt, card.json")
    return 0
