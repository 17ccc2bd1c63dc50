"""Equal-budget studies of the learned planner: the paper's Tables I and II
(SpaceSegNet encoders and decoders) and the learning half of its Table III (PPNet trained on
datasets labelled by different methods).

Every network is a resumable :func:`ppnet.nn.train.train` run in its own folder; every study
row is cached in ``study.json`` beside it (with the settings that made it), so a study killed
at any point and run again with the same arguments resumes the unfinished run and returns the
finished rows without work. Evaluation is on ``eval_count`` held-out EDaGe-PP problems of
``eval_seed`` rendered at the model's side, the same problems for every row:

- :func:`seg_study`: path-space IoU (pooled over the problems, as :func:`ppnet.bench.evaluate.evaluate`
  computes it) and *corridor success*: the fraction of problems where the corridor search in
  the predicted path space (``PPNetPlanner`` with ``decoder="astar"`` and no WaypointGenNet:
  :func:`ppnet.planners.ppnet.extract.extract_path` in the mask P(space) > 0.3, with its repair and
  shortcut) returns a path that the exact checker accepts.
- :func:`ppnet_study`: SpaceSegNet, then WaypointGenNet (fed the trained SpaceSegNet's prediction
  on half of each batch), the way the shipped models were trained (``optimizer="adamw"``:
  ``ppnet/weights/ppnet-c1/model_card.json``, seg lr 2e-3, gen lr 1e-3) or with the paper's SGD
  (``optimizer="sgd"``: lr 0.08, momentum 0.9, poly decay, warm-up), packed into one model folder
  and planned with ``PPNetPlanner``'s default decoder and each of ``decoders`` (``paper``: the
  paper's rule): verified success, success at the image's resolution (:func:`image_success`),
  path cost, cost over the EDaGe-PP reference label, IoU.

:func:`train_step_seconds` times training iterations, to size a study's budget.
A run whose loss turns NaN stops (``FloatingPointError``); its row says so in ``status``
(the paper's DiNAT "can not converge") and has no figures.
"""

from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from ppnet.io import atomic_write_text

STUDY_FILE = "study.json"
TIMING_FIELDS = ("train_s", "seg_train_s", "gen_train_s", "s_per_iter", "eval_s")  # vary run to run


# ----------------------------------------------------------------------------- shared pieces


def _cached(run: Path, settings: dict) -> dict | None:
    """The cached row of ``run`` when its settings are ``settings``; another study's row raises."""
    p = run / STUDY_FILE
    if not p.exists():
        return None
    d = json.loads(p.read_text())
    if d.get("settings") != settings:
        diff = sorted(k for k in set(settings) | set(d.get("settings", {}))
                      if settings.get(k) != d.get("settings", {}).get(k))
        raise ValueError(f"{run} holds a study row made with other settings ({', '.join(diff)}); "
                         f"use another out folder or the same settings")
    return d["row"]


def _store(run: Path, settings: dict, row: dict) -> dict:
    atomic_write_text(run / STUDY_FILE, json.dumps({"settings": settings, "row": row}, indent=2) + "\n")
    return row


def _done_iter(run: Path) -> int:
    """Iteration of the run's last checkpoint (0 when it has none)."""
    p = run / "model.json"
    return int(json.loads(p.read_text())["meta"]["iter"]) if p.exists() else 0


NPROC_ENV = "PPNET_TRAIN_NPROC"  # > 1: each training run is launched by torchrun on that many processes (GPUs)


def torchrun_command(cfg, nproc: int) -> list[str]:
    """The ``torchrun`` command line that trains ``cfg`` with DDP on ``nproc`` processes."""
    return [sys.executable, "-m", "torch.distributed.run", "--standalone", f"--nproc_per_node={nproc}",
            "-m", "ppnet.cli", "train", cfg.task, *cfg.cli_flags()]


def _train(cfg) -> tuple[float, int, str]:
    """Train (or resume) ``cfg``: (wall seconds of this call, iteration it resumed from, status).
    With ``PPNET_TRAIN_NPROC`` > 1 in the environment (a multi-GPU machine) the run is launched
    by ``torchrun`` on that many processes (DDP, :mod:`ppnet.nn.train`) and this waits for it."""
    from ppnet.nn.train import train
    from ppnet.planners.ppnet.extract import extract_path

    start = _done_iter(Path(cfg.out))
    t = time.perf_counter()
    nproc = int(os.environ.get(NPROC_ENV, "1") or 1)
    try:
        if nproc > 1:
            done = subprocess.run(torchrun_command(cfg, nproc))
            if done.returncode != 0:
                raise RuntimeError(f"torchrun training of {cfg.out} exited with {done.returncode}")
        else:
            train(cfg, extract=extract_path)
        status = "ok"
    except FloatingPointError as e:  # the loss turned NaN: the run cannot go on
        status = f"diverged: {e}"
    return time.perf_counter() - t, start, status


def final_loss(run: Path) -> float | None:
    """Mean training loss of the logged iterations in the last tenth of the run (``log.csv``)."""
    p = run / "log.csv"
    if not p.exists():
        return None
    rows = [r for r in csv.DictReader(p.read_text().splitlines()) if r.get("loss")]
    if not rows:
        return None
    last = int(rows[-1]["iter"])
    tail = [float(r["loss"]) for r in rows if int(r["iter"]) > 0.9 * last] or [float(rows[-1]["loss"])]
    return float(np.mean(tail))


def heldout_samples(count: int, seed: int, clearance: float, image_size: int, world_size: float = 50.0,
                    obstacles: str = "circles") -> list:
    """The held-out EDaGe-PP samples (problem, path space, reference label) at ``image_size``."""
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample

    cfg = EdageConfig(clearance=clearance, image_size=image_size, world_size=world_size, obstacles=obstacles)
    return [generate_sample(seed, i, cfg) for i in range(count)]


def plan_heldout(planner, samples, progress: bool = False, desc: str = "evaluate") -> dict:
    """Plan every sample: pooled IoU of the arg-max path space (evaluate.py's figure), mean
    per-problem IoU, the mean fraction of the map predicted as path space (and the true one:
    a prediction covering most of the map lets the corridor search succeed without having
    learnt anything; IoU and this fraction tell), and per problem (success, cost, reference
    cost, reason)."""
    inter = union = 0
    ious, results, frac, gt_frac, plans = [], [], [], [], []
    it = samples
    if progress:
        from tqdm import tqdm

        it = tqdm(samples, desc=desc)
    for s in it:
        r, maps = planner.plan_with_maps(s.problem)
        i_, u_ = int(np.logical_and(maps.space, s.space).sum()), int(np.logical_or(maps.space, s.space).sum())
        inter, union = inter + i_, union + u_
        ious.append(i_ / u_ if u_ else 1.0)
        frac.append(float(maps.space.mean()))
        gt_frac.append(float(s.space.mean()))
        results.append((bool(r.success), float(r.cost), float(s.problem.extra.get("cost", np.nan)), r.reason))
        plans.append(r)
    return {"paths": plans, "iou": float(inter / max(union, 1)), "miou": float(np.mean(ious)) if ious else None,
            "space_frac": float(np.mean(frac)) if frac else None, "gt_space_frac": float(np.mean(gt_frac)) if frac else None,
            "results": results}


def image_success(problem, result, pixel: float) -> bool:
    """``result`` judged at the resolution of an image of ``pixel`` world units per pixel: exactly
    valid, or valid at clearance c - pixel / 2 (:mod:`ppnet.bench.evaluate`'s ``image_success``)."""
    from ppnet.geometry.validity import check_path

    if result.success:
        return True
    if len(result.path) < 2:
        return False
    return bool(check_path(replace(problem, clearance=problem.clearance - pixel / 2), result.path).valid)


def _cost_figures(results) -> dict:
    ok = [r for r in results if r[0]]
    cost = np.array([r[1] for r in ok])
    ratio = np.array([r[1] / r[2] for r in ok if np.isfinite(r[2]) and r[2] > 0])
    fails: dict[str, int] = {}
    for r in results:
        if not r[0]:
            key = "path invalid" if r[3].startswith("path invalid") else r[3]
            fails[key] = fails.get(key, 0) + 1
    return {"success": len(ok) / len(results) if results else None,
            "cost_mean": float(cost.mean()) if len(cost) else None,
            "cost_std": float(cost.std()) if len(cost) else None,
            "ratio_mean": float(ratio.mean()) if len(ratio) else None, "failures": fails}


def _net_figures(model_file: Path, image_size: int) -> dict:
    from ppnet.nn.checkpoint import count_flops, load_model

    model, _ = load_model(model_file)
    return {"params": int(sum(p.numel() for p in model.parameters())),
            "gmacs": count_flops(model, image_size) / 2e9}


def _set_threads(threads: int) -> None:
    if threads:
        import torch

        torch.set_num_threads(threads)


# ----------------------------------------------------------------------------- Tables I and II


@dataclass(frozen=True)
class SegStudy:
    """The budget and held-out set that every row of a SpaceSegNet study (Tables I and II) shares."""

    iters: int  # training iterations of each preset
    batch: int  # samples per iteration
    image_size: int  # the models' resolution
    eval_count: int  # held-out problems of the evaluation
    eval_seed: int  # their seed
    clearance: float = 1.0  # of the training and held-out problems
    data: str = "online"  # "online" or dataset folders "a,b"
    data_seed: int = 0  # seed of the online training problems
    seed: int = 0  # model initialisation
    lr: float = 0.0  # 0: the optimiser's default (TrainConfig)
    threads: int = 1  # torch threads
    progress: bool = False  # progress bars
    optimizer: str = ""  # "": the paper's SGD (TrainConfig)
    workers: int = 1  # loader processes (0 = in this process; rows do not depend on it)
    val_count: int = 0  # validation problems at each checkpoint (log.csv's val_* columns: the curves)
    ckpt_every: int = 500  # iterations between checkpoints (and validations)


def seg_study(presets: list[str], out: Path, cfg: SegStudy) -> list[dict]:
    """Train each SpaceSegNet preset for the same budget into ``out/<preset>/`` and evaluate it
    on the same held-out problems; one row per preset (cached in ``out/<preset>/study.json``).

    Training follows :class:`~ppnet.nn.train.TrainConfig` (``optimizer`` "" and ``lr`` 0: the
    paper's SGD, lr 0.08, poly decay with warm-up min(1500, iters / 10)); ``data``: "online" or
    dataset folders; ``workers``: loader processes (0 = in this process; rows do not depend on it).
    Row: preset, encoder, decoder, params, gmacs (at ``image_size``), iters, batch, image_size,
    optimizer, lr, train_s (wall of the call that finished the run), resumed_from, s_per_iter,
    final_loss, iou, miou, space_frac, gt_space_frac (:func:`plan_heldout`), corridor_success,
    corridor_ratio_mean, failures, eval_count, eval_seed, clearance, eval_s, status.
    """
    from ppnet.planners.ppnet.planner import PPNetPlanner
    from ppnet.nn.segnet import get_preset
    from ppnet.nn.train import TrainConfig

    iters, batch, image_size, eval_count, eval_seed = cfg.iters, cfg.batch, cfg.image_size, cfg.eval_count, cfg.eval_seed
    clearance, data, data_seed, seed, lr = cfg.clearance, cfg.data, cfg.data_seed, cfg.seed, cfg.lr
    threads, progress, optimizer, workers = cfg.threads, cfg.progress, cfg.optimizer, cfg.workers
    for p in presets:
        get_preset(p)  # unknown names fail before any training
    out = Path(out)
    _set_threads(threads)
    samples = None
    rows = []
    for preset in presets:
        run = out / preset
        settings = {"task": "seg", "preset": preset, "iters": iters, "batch": batch, "image_size": image_size,
                    "data": str(data), "data_seed": data_seed, "seed": seed, "lr": lr, "optimizer": optimizer,
                    "clearance": clearance, "eval_count": eval_count, "eval_seed": eval_seed,
                    "val_count": cfg.val_count}
        row = _cached(run, settings)
        if row is not None:
            rows.append(row)
            continue
        tcfg = TrainConfig(task="seg", preset=preset, image_size=image_size, data=str(data), out=str(run),
                          iters=iters, batch=batch, optimizer=optimizer, lr=lr, seed=seed, data_seed=data_seed,
                          clearance=clearance, ckpt_every=min(cfg.ckpt_every, iters), log_every=max(1, iters // 50),
                          val_count=cfg.val_count, workers=workers, threads=threads, progress=progress)
        train_s, start, status = _train(tcfg)
        mcfg = get_preset(preset)
        row = {"preset": preset, "encoder": mcfg.encoder.kind, "decoder": f"{mcfg.decoder}-{mcfg.decoder_channels}",
               "iters": iters, "batch": batch, "image_size": image_size, "optimizer": tcfg.optimizer, "lr": tcfg.lr,
               "train_s": train_s, "resumed_from": start, "s_per_iter": train_s / max(iters - start, 1),
               "final_loss": final_loss(run), "eval_count": eval_count, "eval_seed": eval_seed,
               "clearance": clearance, "status": status}
        row.update(_net_figures(run / "model.pt", image_size) if (run / "model.pt").exists()
                   else {"params": None, "gmacs": None})
        if status == "ok":
            if samples is None:
                samples = heldout_samples(eval_count, eval_seed, clearance, image_size)
            t = time.perf_counter()
            pl = PPNetPlanner(seg=run / "model.pt", decoder="astar", backend="torch", threads=threads)
            ev = plan_heldout(pl, samples, progress, desc=f"evaluate {preset}")
            figs = _cost_figures(ev["results"])
            row.update(iou=ev["iou"], miou=ev["miou"], space_frac=ev["space_frac"], gt_space_frac=ev["gt_space_frac"],
                       corridor_success=figs["success"],
                       corridor_ratio_mean=figs["ratio_mean"], failures=figs["failures"],
                       eval_s=time.perf_counter() - t)
        else:
            row.update(iou=None, miou=None, space_frac=None, gt_space_frac=None, corridor_success=None,
                       corridor_ratio_mean=None, failures={}, eval_s=0.0)
        rows.append(_store(run, settings, row))
    return rows


# ----------------------------------------------------------------------------- Table III, learning half


def dataset_info(data: str | Path) -> dict:
    """Image size, clearance, world side, sample count and labelling method of a dataset folder
    (or of folders "a,b", which must agree on the first three), from the manifests."""
    from ppnet.data.dataset import read_manifest

    roots = [r.strip() for r in str(data).split(",") if r.strip()]
    mans = [read_manifest(r) for r in roots]
    keys = [(m["config"]["image_size"], m["config"]["clearance"], m["config"]["world_size"]) for m in mans]
    if len(set(keys)) != 1:
        raise ValueError(f"{data}: folders differ in (image size, clearance, world side): {keys}")
    methods = sorted({(m.get("labels") or {}).get("method", "edage") for m in mans})
    return {"image_size": int(keys[0][0]), "clearance": float(keys[0][1]), "world_size": float(keys[0][2]),
            "samples": int(sum(m["index_range"][1] - m["index_range"][0] for m in mans)),
            "method": ",".join(methods), "generators": [m["generator"] for m in mans],
            "seeds": [m["seed"] for m in mans]}


SHIPPED_SEG_LR = 2e-3  # ppnet-c1's SpaceSegNet: AdamW, lr 2e-3 (model_card.json "training")
SHIPPED_WARMUP = 200  # both stages' warm-up there (of 8000 / 4000 iterations); at most a tenth here
SHIPPED_PRED_FRAC = 0.5  # gen inputs: the trained SpaceSegNet's prediction for half of each batch


@dataclass(frozen=True)
class PPNetStudy:
    """The budget and held-out set that every row of a PPNet study (Table III's learning half) shares."""

    seg_preset: str  # SpaceSegNet preset of every row
    gen_preset: str  # WaypointGenNet preset of every row
    seg_iters: int  # SpaceSegNet iterations
    gen_iters: int  # WaypointGenNet iterations
    batch: int  # samples per iteration
    eval_count: int  # held-out problems
    eval_seed: int  # their seed
    clearance: float = 1.0  # of the datasets and held-out problems
    seed: int = 0  # model initialisation
    threads: int = 1  # torch threads
    progress: bool = False  # progress bars
    workers: int = 1  # loader processes
    eval_obstacles: str = "circles"  # obstacle family of the held-out problems
    optimizer: str = "adamw"  # "adamw": the shipped models' (seg lr 2e-3, gen 1e-3, warm-up 200); "sgd": the
    #                           paper's (lr 0.08, momentum 0.9, poly decay, warm-up min(1500, iters / 10)), both nets
    decoders: tuple = ("greedy",)  # judged besides the default extraction ("paper": the paper's rule exactly)
    val_count: int = 0  # validation problems at each checkpoint (the curves)


def ppnet_study(datasets: dict[str, str | Path], out: Path, cfg: PPNetStudy) -> list[dict]:
    """For each label -> dataset folder: SpaceSegNet (``out/<label>/seg``), then WaypointGenNet
    on the trained SpaceSegNet's predictions (``out/<label>/gen``), the same budget for every
    label, packed into ``out/<label>/model``; then the PPNet planner (default decoder, torch)
    on the same held-out problems. The datasets must share one image size (read from their
    manifests; the models run at it) and have ``clearance``.

    Row: label, dataset, method, samples, seg_preset, gen_preset, seg_iters, gen_iters, batch,
    image_size, train_s (= seg_train_s + gen_train_s, the calls that finished the runs),
    success (verified), cost_mean, cost_std (over successes), ratio_mean (cost / EDaGe-PP
    reference label), iou, miou, space_frac, gt_space_frac, failures, decoder, eval_count, eval_seed,
    clearance, eval_s, status; image_success (the default extraction's paths judged at the image's
    resolution: exact clearance >= c - half a pixel, :mod:`ppnet.bench.evaluate`); for each decoder
    D of ``decoders`` (``paper``: the paper's rule; ``greedy``: its walk on safe cells): D_success
    (exact), D_image_success, D_ratio_mean.
    """
    from ppnet.planners.ppnet.planner import PPNetPlanner
    from ppnet.nn.train import TrainConfig
    from ppnet.nn.zoo import pack_model

    seg_preset, gen_preset, seg_iters, gen_iters, batch = (cfg.seg_preset, cfg.gen_preset, cfg.seg_iters,
                                                           cfg.gen_iters, cfg.batch)
    eval_count, eval_seed, clearance, seed = cfg.eval_count, cfg.eval_seed, cfg.clearance, cfg.seed
    threads, progress, workers, eval_obstacles = cfg.threads, cfg.progress, cfg.workers, cfg.eval_obstacles
    if not datasets:
        raise ValueError("ppnet_study needs at least one label -> dataset folder")
    infos = {label: dataset_info(d) for label, d in datasets.items()}
    sizes = {label: i["image_size"] for label, i in infos.items()}
    if len(set(sizes.values())) != 1:
        raise ValueError(f"datasets differ in image size: {sizes}")
    for label, i in infos.items():
        if abs(i["clearance"] - clearance) > 1e-9:
            raise ValueError(f"dataset {label!r} has clearance {i['clearance']}, not {clearance}")
    worlds = {i["world_size"] for i in infos.values()}
    if len(worlds) != 1:
        raise ValueError(f"datasets differ in world side: {sorted(worlds)}")
    n, world = next(iter(sizes.values())), worlds.pop()
    out = Path(out)
    _set_threads(threads)
    samples = None
    rows = []
    for label, data in datasets.items():
        info = infos[label]
        run = out / label
        settings = {"dataset": str(data), "generators": info["generators"], "seeds": info["seeds"],
                    "samples": info["samples"], "seg_preset": seg_preset, "gen_preset": gen_preset,
                    "seg_iters": seg_iters, "gen_iters": gen_iters, "batch": batch, "seed": seed,
                    "clearance": clearance, "eval_count": eval_count, "eval_seed": eval_seed,
                    "eval_obstacles": eval_obstacles, "optimizer": cfg.optimizer, "decoders": list(cfg.decoders),
                    "val_count": cfg.val_count}
        row = _cached(run, settings)
        if row is not None:
            rows.append(row)
            continue
        if cfg.optimizer not in ("adamw", "sgd"):
            raise ValueError(f"PPNetStudy optimizer must be 'adamw' or 'sgd', got {cfg.optimizer!r}")
        shipped = cfg.optimizer == "adamw"
        common = dict(image_size=n, data=str(data), batch=batch, seed=seed, clearance=clearance, world_size=world,
                      val_count=cfg.val_count, workers=workers, threads=threads, progress=progress,
                      optimizer=cfg.optimizer)
        seg_cfg = TrainConfig(task="seg", preset=seg_preset, out=str(run / "seg"), iters=seg_iters,
                              lr=SHIPPED_SEG_LR if shipped else 0.0,
                              warmup=min(SHIPPED_WARMUP, seg_iters // 10) if shipped else -1,
                              ckpt_every=min(500, seg_iters), log_every=max(1, seg_iters // 50), **common)
        seg_s, _, status = _train(seg_cfg)
        gen_s = 0.0
        if status == "ok":
            gen_cfg = TrainConfig(task="gen", preset=gen_preset, out=str(run / "gen"), iters=gen_iters,
                                  warmup=min(SHIPPED_WARMUP, gen_iters // 10) if shipped else -1,
                                  seg_model=str(run / "seg" / "model.pt"),
                                  pred_frac=SHIPPED_PRED_FRAC, ckpt_every=min(500, gen_iters),
                                  log_every=max(1, gen_iters // 50), **common)
            gen_s, _, status = _train(gen_cfg)
            status = status if status == "ok" else f"gen {status}"
        else:
            status = f"seg {status}"
        row = {"label": label, "dataset": str(data), "method": info["method"], "samples": info["samples"],
               "seg_preset": seg_preset, "gen_preset": gen_preset, "seg_iters": seg_iters, "gen_iters": gen_iters,
               "batch": batch, "image_size": n, "train_s": seg_s + gen_s, "seg_train_s": seg_s, "gen_train_s": gen_s,
               "seg_final_loss": final_loss(run / "seg"), "gen_final_loss": final_loss(run / "gen"),
               "eval_count": eval_count, "eval_seed": eval_seed, "clearance": clearance, "status": status}
        if status == "ok":
            pack_model(run / "seg" / "model.pt", run / "gen" / "model.pt", run / "model")
            if samples is None:
                samples = heldout_samples(eval_count, eval_seed, clearance, n, world, eval_obstacles)
            t = time.perf_counter()
            pl = PPNetPlanner(model=run / "model", backend="torch", threads=threads)
            ev = plan_heldout(pl, samples, progress, desc=f"evaluate {label}")
            figs = _cost_figures(ev["results"])
            row.update(success=figs["success"], cost_mean=figs["cost_mean"], cost_std=figs["cost_std"],
                       ratio_mean=figs["ratio_mean"], iou=ev["iou"], miou=ev["miou"], space_frac=ev["space_frac"],
                       gt_space_frac=ev["gt_space_frac"], failures=figs["failures"], decoder=pl.extract.decoder,
                       image_success=float(np.mean([image_success(s.problem, p, world / n) for s, p in
                                                    zip(samples, ev["paths"])])))
            for d in cfg.decoders:
                dpl = PPNetPlanner(model=run / "model", backend="torch", threads=threads, decoder=d)
                res = [(s, dpl.plan(s.problem)) for s in samples]
                f = _cost_figures([(r.success, r.cost, float(s.problem.extra.get("cost", np.nan)), r.reason)
                                   for s, r in res])
                row.update({f"{d}_success": f["success"], f"{d}_ratio_mean": f["ratio_mean"],
                            f"{d}_image_success": float(np.mean([image_success(s.problem, r, world / n)
                                                                 for s, r in res]))})
            row["eval_s"] = time.perf_counter() - t
        else:
            row.update(success=None, cost_mean=None, cost_std=None, ratio_mean=None, iou=None, miou=None,
                       space_frac=None, gt_space_frac=None, failures={}, decoder=None, image_success=None, eval_s=0.0)
            row.update({f"{d}_{k}": None for d in cfg.decoders for k in ("success", "ratio_mean", "image_success")})
        rows.append(_store(run, settings, row))
    return rows


# ----------------------------------------------------------------------------- budget


def train_step_seconds(cfg, steps: int = 3, warmup: int = 1) -> dict:
    """Seconds per training iteration of ``cfg`` (a :class:`~ppnet.nn.train.TrainConfig`; its
    preset, image_size, batch, optimizer, data and seg_model count, nothing is written): the
    median of ``steps`` timed iterations (forward, backward, optimiser step; for gen with a
    ``seg_model``, its prediction on ``pred_frac`` of the batch) after ``warmup`` untimed ones,
    on one batch loaded once, plus the seconds that loading (generating) that batch took."""
    import torch

    from ppnet.nn.checkpoint import load_model
    from ppnet.nn.data import DataConfig, make_dataset
    from ppnet.nn.train import build, lr_at

    _set_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    model, size = build(cfg)
    model.train()
    dcfg = DataConfig(cfg.data, cfg.data_seed, cfg.clearance, cfg.world_size, size, cfg.sigma_px)
    ds = make_dataset(dcfg)
    t = time.perf_counter()
    items = [ds[i % len(ds)] for i in range(cfg.batch)]
    load_s = time.perf_counter() - t
    batch = {k: torch.stack([it[k] for it in items]) for k in ("image", "space", "target")}
    seg = None
    if cfg.task == "gen" and cfg.seg_model:
        seg = load_model(cfg.seg_model)[0] if Path(cfg.seg_model).exists() else None
        if seg is None:  # a preset name: an untrained net of that shape costs the same
            from ppnet.nn.segnet import SpaceSegNet, get_preset

            seg = SpaceSegNet(replace(get_preset(cfg.seg_model), image_size=size)).eval()
        seg.requires_grad_(False)
    if cfg.optimizer == "sgd":
        opt = torch.optim.SGD(model.parameters(), lr=lr_at(cfg, cfg.iters // 2), momentum=cfg.momentum)
    else:
        opt = torch.optim.AdamW(model.parameters(), lr=lr_at(cfg, cfg.iters // 2))
    times = []
    for k in range(warmup + steps):
        t = time.perf_counter()
        if cfg.task == "seg":
            _, loss = model(batch["image"], batch["space"])
        else:
            space = batch["space"].float()[:, None]
            if seg is not None:
                j = int(round(cfg.pred_frac * space.shape[0]))
                if j:
                    with torch.no_grad():
                        pred = (seg(batch["image"][:j])[0].argmax(1) == 1).float()[:, None]
                    space = torch.cat([pred, space[j:]])
            _, loss = model(space, batch["target"])
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        if k >= warmup:
            times.append(time.perf_counter() - t)
    return {"task": cfg.task, "preset": cfg.preset, "image_size": size, "batch": cfg.batch,
            "threads": torch.get_num_threads(), "s_per_iter": float(np.median(times)), "s_min": float(min(times)),
            "load_s_per_batch": load_s}
