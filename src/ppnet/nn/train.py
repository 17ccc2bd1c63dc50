"""Training of SpaceSegNet (``task="seg"``) and WaypointGenNet (``task="gen"``).

One loop for both: SGD (momentum 0.9, weight decay 0) or AdamW, poly LR decay after a linear
warm-up, batches from :mod:`ppnet.nn.data`. Every ``ckpt_every`` iterations the run folder gets,
atomically: ``ckpt.pt`` (model, optimiser, iteration, RNG state, configs: everything a resume
needs) and ``model.pt`` + ``model.json`` (weights + config + meta, the file a planner loads),
after a validation pass on held-out problems (path-space IoU and planner success). A run
killed at any moment and started again with the same arguments continues from the last
checkpoint and ends with the same weights as an uninterrupted run. ``log.csv`` has one row
per logged iteration. CUDA runs use bf16 autocast; ``torchrun --nproc_per_node K`` runs DDP.
"""

from __future__ import annotations

import csv
import json
import math
import os
import random
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
import torch.nn.functional as F

from ppnet.io import atomic_write_bytes, atomic_write_text, git_commit
from ppnet.nn.train_config import ONLINE, TASKS, VAL_SEED, TrainConfig  # noqa: F401 (re-exported)
from ppnet.nn.checkpoint import load_model, model_kind, save_model, torch_bytes
from ppnet.nn.data import DataConfig, ResumableSampler, make_dataset, validation_samples




def lr_at(cfg: TrainConfig, it: int) -> float:
    """Poly decay with linear warm-up (mmseg's schedule), as a pure function of the iteration."""
    floor = cfg.min_lr * cfg.lr / 0.08
    lr = (cfg.lr - floor) * (1 - it / cfg.iters) ** cfg.power + floor
    if it < cfg.warmup:
        lr *= 1e-6 + (1 - 1e-6) * it / cfg.warmup
    return lr


def build(cfg: TrainConfig):
    """(model, its resolution): the preset, at ``cfg.image_size`` when that is set."""
    if cfg.task == "seg":
        from ppnet.nn.segnet import SpaceSegNet as Net, get_preset
    else:
        from ppnet.nn.gennet import WaypointGenNet as Net, get_preset
    mcfg = get_preset(cfg.preset)
    if cfg.image_size:
        mcfg = replace(mcfg, image_size=cfg.image_size)
    return Net(mcfg), mcfg.image_size


def load_teacher(cfg: TrainConfig, model, device):
    """The distillation teacher (frozen, eval mode): a model of the same task at the student's resolution
    (both see the same batch)."""
    teacher, _ = load_model(cfg.teacher, map_location=device)
    if model_kind(teacher) != cfg.task:
        raise ValueError(f"--teacher {cfg.teacher} is a {model_kind(teacher)} model, not {cfg.task}")
    if teacher.cfg.image_size != model.cfg.image_size:
        raise ValueError(f"--teacher {cfg.teacher} runs at {teacher.cfg.image_size} px, the student at "
                         f"{model.cfg.image_size} px; distillation needs the same resolution")
    teacher.float().eval().requires_grad_(False)
    return teacher


def pick_device(name: str) -> torch.device:
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(name)


# ----------------------------------------------------------------------------- validation


@torch.no_grad()
def validate(task: str, model, seg_model, samples, device, batch: int = 16, extract=None) -> dict:
    """Held-out figures. seg: IoU (pooled and mean) + corridor-A* success on the predicted space;
    gen: greedy-walk success on ground-truth spaces (and on predicted ones when a seg model is given).
    ``extract``: the planner's path extraction, ``(problem, space, prob, decoder) -> (path, stats)``
    (``ppnet.planners.ppnet.extract.extract_path``, passed in from above); None: no success figures."""
    from ppnet.nn.data import to_item
    from ppnet.geometry.validity import check_path

    was_training = model.training
    model.eval()
    inter = union = 0
    ious, ok_astar, ok_gt, ok_pred = [], 0, 0, 0

    def solve(problem, space, prob, decoder):
        if extract is None:
            return 0
        path, _ = extract(problem, space, prob, decoder)
        return path is not None and check_path(problem, path).valid

    for a in range(0, len(samples), batch):
        chunk = samples[a:a + batch]
        items = [to_item(s.image, s.space, s.waypoints, 1.0, i) for i, s in enumerate(chunk)]
        img = torch.stack([it["image"] for it in items]).to(device)
        gt = np.stack([s.space for s in chunk])
        if task == "seg":
            pred = (model(img)[0].argmax(1).cpu().numpy() == 1)
        elif seg_model is not None:
            pred = (seg_model(img)[0].argmax(1).cpu().numpy() == 1)
        else:
            pred = None
        if pred is not None:
            for p, g in zip(pred, gt):
                i_, u_ = np.logical_and(p, g).sum(), np.logical_or(p, g).sum()
                inter, union = inter + i_, union + u_
                ious.append(i_ / u_ if u_ else 1.0)
        if task == "seg":
            for k, s in enumerate(chunk):
                ok_astar += solve(s.problem, pred[k], None, "astar")
        if task == "gen":
            m_gt = model(torch.from_numpy(gt[:, None].astype(np.float32)).to(device))[0].sigmoid().cpu().numpy()
            m_pr = None
            if pred is not None:
                m_pr = model(torch.from_numpy(pred[:, None].astype(np.float32)).to(device))[0].sigmoid().cpu().numpy()
            for k, s in enumerate(chunk):
                ok_gt += solve(s.problem, gt[k], m_gt[k], "greedy")
                if m_pr is not None:
                    ok_pred += solve(s.problem, pred[k], m_pr[k], "greedy")
    model.train(was_training)
    n = len(samples)
    out = {}
    if ious:
        out["val_iou"] = float(inter / max(union, 1))
        out["val_miou"] = float(np.mean(ious))
    if extract is None:
        pass
    elif task == "seg":
        out["val_astar_success"] = ok_astar / n
    else:
        out["val_walk_success_gt"] = ok_gt / n
        if seg_model is not None:
            out["val_walk_success_pred"] = ok_pred / n
    return out


# ----------------------------------------------------------------------------- the loop


def _atomic_torch_save(path: Path, obj) -> None:
    atomic_write_bytes(path, torch_bytes(obj))


def loss_value(loss, it: int, ema: float | None, hint: str) -> tuple[float, float]:
    """(this iteration's loss, its running average); a NaN or infinite loss stops the run."""
    lv = float(loss.detach())
    if not math.isfinite(lv):
        raise FloatingPointError(f"loss is {lv} at iteration {it}; {hint}")
    return lv, lv if ema is None else 0.95 * ema + 0.05 * lv


def truncate_log(path: Path, upto: int) -> None:
    if not path.exists():
        return
    rows = list(csv.reader(path.read_text().splitlines()))
    if not rows:
        return
    keep = [rows[0]] + [r for r in rows[1:] if r and int(r[0]) <= upto]
    atomic_write_text(path, "".join(",".join(r) + "\n" for r in keep))


def warm_state(init_model, model, name: str = "--init", preset: str = "") -> dict:
    """The state dict that warm-starts ``model`` from ``init_model``: the same preset, at the
    same resolution or another one (``--init`` of a 96 px model into a 64 px run). The
    convolutions carry over as they are; a learned position embedding ``pos`` of shape
    (1, g, g, w) is resized bilinearly to the new grid, as the model itself does at other input
    sides. Anything else that differs is refused in one line."""
    a = {k: v for k, v in init_model.cfg.to_dict().items() if k != "image_size"}
    b = {k: v for k, v in model.cfg.to_dict().items() if k != "image_size"}
    if a != b:
        raise ValueError(f"--init {name} is not a {preset or 'model of this'} model")
    state, want = init_model.state_dict(), model.state_dict()
    out = {}
    for k, v in want.items():
        w = state[k]
        if w.shape != v.shape:
            if not (k.split(".")[-1] == "pos" and w.ndim == 4 and w.shape[0] == 1 and w.shape[3] == v.shape[3]):
                raise ValueError(f"--init {name}: {k} has shape {tuple(w.shape)}, the run needs {tuple(v.shape)}")
            w = F.interpolate(w.permute(0, 3, 1, 2).float(), size=tuple(v.shape[1:3]), mode="bilinear",
                              align_corners=False).permute(0, 2, 3, 1)  # (1, g', g', w)
        out[k] = w.to(v.dtype)
    return out


def train(cfg: TrainConfig, stop_after: int | None = None, extract=None) -> dict:
    """Train (or resume) the run in ``cfg.out``; returns the last validation figures.

    ``stop_after``: leave after this many iterations of *this* call (tests simulate a kill).
    ``extract``: the planner's path extraction for the validation's success figures (see
    :func:`validate`; ``ppnet train`` passes PPNet's).
    """
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank = int(os.environ.get("RANK", "0"))
    device = pick_device(cfg.device)
    if world > 1:
        import torch.distributed as dist

        local = int(os.environ.get("LOCAL_RANK", "0"))
        if device.type == "cuda":
            device = torch.device("cuda", local)
            torch.cuda.set_device(device)
        dist.init_process_group("nccl" if device.type == "cuda" else "gloo")
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    main = rank == 0

    torch.manual_seed(cfg.seed)
    random.seed(cfg.seed)
    np.random.seed(cfg.seed)
    model, size = build(cfg)
    model.to(device)
    dcfg = DataConfig(cfg.data, cfg.data_seed, cfg.clearance, cfg.world_size, size, cfg.sigma_px,
                      cfg.val_obstacles)
    if cfg.optimizer == "sgd":
        opt = torch.optim.SGD(model.parameters(), lr=cfg.lr, momentum=cfg.momentum, weight_decay=cfg.weight_decay)
    else:
        opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)

    seg_model = None
    if cfg.task == "gen" and cfg.seg_model:
        seg_model, _ = load_model(cfg.seg_model, map_location=device)
        seg_model.requires_grad_(False)

    teacher = load_teacher(cfg, model, device) if cfg.teacher else None

    start, best = 0, {}
    ck = out / "ckpt.pt"
    if ck.exists():
        state = torch.load(ck, map_location="cpu", weights_only=False)
        old = json.loads(state["train_config"])
        for k in ("task", "preset", "image_size", "data", "batch", "seed", "data_seed", "iters", "optimizer", "lr",
                  "teacher", "distill"):
            was = old.get(k, TrainConfig.__dataclass_fields__[k].default)  # runs from before a field existed
            if was != getattr(cfg, k):
                raise ValueError(f"{out} holds a run with {k}={was!r}, not {getattr(cfg, k)!r}; "
                                 f"use another --out or the same settings to resume")
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["optimizer"])
        start = state["iter"]
        torch.set_rng_state(state["rng_torch"])
        if device.type == "cuda" and state.get("rng_cuda") is not None:
            torch.cuda.set_rng_state(state["rng_cuda"], device)
        best = state.get("val", {})
        if main:
            truncate_log(out / "log.csv", start)
    elif cfg.init:
        init_model, _ = load_model(cfg.init, map_location="cpu")
        model.load_state_dict(warm_state(init_model, model, cfg.init, cfg.preset))
    if main:
        atomic_write_text(out / "config.json", json.dumps({"train": cfg.to_dict(), "model": model.cfg.to_dict(),
                                                           "data": dcfg.to_dict()}, indent=2) + "\n")
    if world > 1:
        from torch.nn.parallel import DistributedDataParallel as DDP

        model = DDP(model, device_ids=[device.index] if device.type == "cuda" else None)
    raw = getattr(model, "module", model)
    if start >= cfg.iters:
        return best

    ds = make_dataset(dcfg)
    finite = cfg.data != ONLINE
    stop = cfg.iters if stop_after is None else min(cfg.iters, start + stop_after)
    sampler = ResumableSampler(len(ds), cfg.batch, start, stop, cfg.data_seed, rank, world, finite)
    loader = torch.utils.data.DataLoader(
        ds, batch_size=cfg.batch, sampler=sampler, num_workers=cfg.workers,
        generator=torch.Generator().manual_seed(0),  # keep the global RNG untouched by the loader
        persistent_workers=False, prefetch_factor=4 if cfg.workers else None)
    val = validation_samples(dcfg, cfg.val_count, cfg.val_seed) if main else []
    log_path = out / "log.csv"
    new_log = main and not log_path.exists()
    logf = open(log_path, "a", newline="") if main else None
    cols = ["iter", "loss", "lr", "it_per_s", "elapsed_s", "val_iou", "val_miou", "val_astar_success",
            "val_walk_success_gt", "val_walk_success_pred"]
    writer = csv.DictWriter(logf, fieldnames=cols, extrasaction="ignore", lineterminator="\n") if main else None
    if new_log:
        writer.writeheader()
    bar = None
    if main and cfg.progress:
        from tqdm import tqdm

        bar = tqdm(total=cfg.iters, initial=start, desc=f"train {cfg.task} {cfg.preset}", dynamic_ncols=True)
    amp = device.type == "cuda" and cfg.amp
    t0 = time.time()
    it = start
    loss_ema = None
    model.train()

    def checkpoint(it: int) -> dict:
        nonlocal best
        figs = validate(cfg.task, raw, seg_model, val, device, extract=extract) if val else {}
        best = figs
        meta = {"train_config": cfg.to_dict(), "data": dcfg.to_dict(), "iter": it, "val": figs,
                "val_seed": cfg.val_seed, "val_count": cfg.val_count, "commit": git_commit(),
                "device": str(device), "world": world, "elapsed_s": time.time() - t0}
        _atomic_torch_save(ck, {"model": raw.state_dict(), "optimizer": opt.state_dict(), "iter": it,
                                "rng_torch": torch.get_rng_state(),
                                "rng_cuda": torch.cuda.get_rng_state(device) if device.type == "cuda" else None,
                                "train_config": json.dumps(cfg.to_dict()), "val": figs})
        save_model(out / "model.pt", raw, meta)
        return figs

    for batch in loader:
        for g in opt.param_groups:
            g["lr"] = lr_at(cfg, it)
        img = batch["image"].to(device, non_blocking=True)
        with torch.autocast(device.type, dtype=torch.bfloat16, enabled=amp):
            if cfg.task == "seg":
                logits, loss = model(img, batch["space"].to(device))
                if teacher is not None:
                    with torch.no_grad():
                        soft = teacher(img)[0].float().log_softmax(1)
                    kd = F.kl_div(logits.float().log_softmax(1), soft, log_target=True, reduction="none").sum(1).mean()
                    loss = (1 - cfg.distill) * loss + cfg.distill * kd
            else:
                space = batch["space"].to(device).float()[:, None]  # (B, 1, N, N)
                if seg_model is not None:
                    k = int(round(cfg.pred_frac * space.shape[0]))
                    if k:
                        with torch.no_grad():
                            pred = (seg_model(img[:k])[0].argmax(1) == 1).float()[:, None]
                        space = torch.cat([pred, space[k:]])
                logits, loss = model(space, batch["target"].to(device))
                if teacher is not None:
                    with torch.no_grad():
                        soft = teacher(space)[0].float().sigmoid()
                    kd = F.mse_loss(logits.float().sigmoid(), soft)  # the same scale as the label loss (MSE on M)
                    loss = (1 - cfg.distill) * loss + cfg.distill * kd
        opt.zero_grad(set_to_none=True)
        loss.backward()
        if cfg.grad_clip:
            torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
        opt.step()
        it += 1
        lv, loss_ema = loss_value(loss, it, loss_ema, "lower --lr or use --optimizer adamw")
        row = None
        if main and (it % cfg.log_every == 0 or it % cfg.ckpt_every == 0 or it == stop):
            el = time.time() - t0
            row = {"iter": it, "loss": f"{lv:.5f}", "lr": f"{lr_at(cfg, it - 1):.6g}",
                   "it_per_s": f"{(it - start) / max(el, 1e-9):.3f}", "elapsed_s": f"{el:.1f}"}
        timeout = cfg.max_minutes and (time.time() - t0) > 60 * cfg.max_minutes
        if main and (it % cfg.ckpt_every == 0 or it == stop or timeout):
            figs = checkpoint(it)
            row = row or {"iter": it, "loss": f"{lv:.5f}", "lr": f"{lr_at(cfg, it - 1):.6g}"}
            row.update({k: f"{v:.4f}" for k, v in figs.items()})
        if row is not None:
            writer.writerow(row)
            logf.flush()
        if bar is not None:
            post = {"loss": f"{loss_ema:.4f}"}
            for k, short in (("val_iou", "iou"), ("val_astar_success", "astar"), ("val_walk_success_gt", "walk")):
                if k in best:
                    post[short] = f"{best[k]:.3f}"
            bar.set_postfix(post, refresh=False)
            bar.update(1)
        if timeout:
            break
    if bar is not None:
        bar.close()
    if logf is not None:
        logf.close()
    if world > 1:
        import torch.distributed as dist

        dist.destroy_process_group()
    return best
