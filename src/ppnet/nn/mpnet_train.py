"""Training of MPNet (``ppnet train mpnet``): batch offline, two stages, one run folder.

1. **Enet** (``cae_iters``): the contractive autoencoder on the obstacle point clouds of the
   training problems (one cloud per problem, :func:`ppnet.nn.mpnet.obstacle_cloud`, seed 0 as
   the planner draws it).
2. **Pnet** (``pnet_iters``): Enet frozen; the latent of each problem is computed once, and Pnet
   learns (latent, state, goal) -> next state on consecutive waypoint pairs of the label paths,
   both directions (the reversed path with the start as goal). ``waypoints`` says which states:
   ``raw``, the label's own vertices (EDaGe-PP: the tightened polyline, about 6 vertices; OMPL:
   the planner's path), or ``lsc``, the label after lazy states contraction with the exact
   checker (the states MPNet's own planning keeps).

Batches are pure functions of (``seed``, stage, iteration), so a run killed at any moment and
started again with the same arguments resumes from ``ckpt.pt`` and ends with the same weights.
Every ``ckpt_every`` iterations: ``ckpt.pt`` (everything a resume needs) and ``mpnet.pt`` +
``mpnet.json`` (the model file the planner loads; :mod:`ppnet.nn.checkpoint`), written
atomically; in the Pnet stage after a validation pass (planning success on ``val_count``
held-out EDaGe-PP problems of ``val_seed``). ``log.csv``: one row per logged iteration.
"""

from __future__ import annotations

import csv
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from ppnet.io import atomic_write_bytes, atomic_write_text, git_commit
from ppnet.nn.checkpoint import save_model, torch_bytes
from ppnet.nn.mpnet import MPNet, MPNetConfig, cloud_input, obstacle_cloud, to_unit
from ppnet.nn.train import loss_value, truncate_log
from ppnet.nn.train_config import MPNET_VAL_SEED as VAL_SEED, WAYPOINTS, MPNetTrainConfig  # noqa: F401



# ----------------------------------------------------------------------------- data


@dataclass
class MPNetData:
    clouds: np.ndarray  # (P, 2 * points) float32, Enet inputs
    pair_problem: np.ndarray  # (M,) int64: problem of each pair
    pairs: np.ndarray  # (M, 3, 2) float32 unit xy: state, goal, next state
    clearance: float  # of the problems (the manifests agree)
    world_size: float
    manifests: list  # the datasets' manifests (generator, seed, count, labels)


def waypoint_pairs(path: np.ndarray, world_size: float) -> np.ndarray:
    """(2 (k - 1), 3, 2) unit xy (state, goal, next) of a k-vertex path, forwards and backwards."""
    out = []
    for W in (path, path[::-1]):
        u = to_unit(W, world_size)
        k = len(u)
        out.append(np.stack([u[:-1], np.repeat(u[-1:], k - 1, axis=0), u[1:]], axis=1))
    return np.concatenate(out)


def load_mpnet_data(folders: str, points: int, waypoints: str = "raw", progress: bool = False) -> MPNetData:
    """The clouds and waypoint pairs of every labelled problem in ``folders`` (comma-separated)."""
    from ppnet.data.dataset import read_manifest, read_records
    from ppnet.geometry.paths import shortcut_exact
    from ppnet.geometry.validity import make_checker
    from ppnet.problem import problem_from_dict

    roots = [Path(f.strip()) for f in str(folders).split(",") if f.strip()]
    if not roots:
        raise ValueError("MPNet training needs --data DATASET_FOLDER (ppnet generate)")
    clouds, pp, pairs, manifests, cs, ws = [], [], [], [], set(), set()
    for root in roots:
        manifests.append(read_manifest(root))
        recs = read_records(root)
        it = recs
        if progress:
            from tqdm import tqdm

            it = tqdm(recs, desc=f"mpnet data {root.name}", unit="problem", leave=False)
        for rec in it:
            prob = problem_from_dict(rec, base_dir=root)
            label = np.asarray(prob.extra.get("path", []), dtype=np.float64).reshape(-1, 2)
            if len(label) < 2:
                continue
            if waypoints == "lsc":
                label = shortcut_exact(label, make_checker(prob))
            cs.add(float(prob.clearance))
            ws.add(float(prob.world_size))
            pp.append(np.full(2 * (len(label) - 1), len(clouds), dtype=np.int64))
            pairs.append(waypoint_pairs(label, prob.world_size))
            clouds.append(cloud_input(obstacle_cloud(prob, points, 0), prob.world_size))
    if not clouds:
        raise ValueError(f"no labelled problems in {folders}")
    if len(cs) != 1 or len(ws) != 1:
        raise ValueError(f"MPNet trains on one clearance and world size; {folders} hold clearances {sorted(cs)}, "
                         f"world sizes {sorted(ws)}")
    return MPNetData(np.stack(clouds).astype(np.float32), np.concatenate(pp), np.concatenate(pairs).astype(np.float32),
                     cs.pop(), ws.pop(), manifests)


def validation_problems(count: int, seed: int, clearance: float, world_size: float) -> list:
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample

    cfg = EdageConfig(clearance=clearance, world_size=world_size, image_size=64)
    return [generate_sample(seed, i, cfg).problem for i in range(count)]


def plan_success(model: MPNet, problems: list, planner_from_model, seed: int = 0) -> float:
    """Verified success of ``planner_from_model(model, seed=seed)`` (the MPNet planner, passed in
    from above: ``ppnet.planners.mpnet.MPNetPlanner.from_model``) on ``problems``."""
    planner = planner_from_model(model, seed=seed)
    return float(np.mean([planner.plan(p).success for p in problems])) if problems else float("nan")


# ----------------------------------------------------------------------------- the loop


def _lr(cfg: MPNetTrainConfig, t: int, total: int) -> float:
    return cfg.lr * (1.0 - 0.9 * t / max(total, 1))


def _batch_rng(seed: int, stage: int, it: int) -> np.random.Generator:
    return np.random.default_rng([seed, stage, it])


def train_mpnet(cfg: MPNetTrainConfig, stop_after: int | None = None, planner_from_model=None) -> dict:
    """Train (or resume) the run in ``cfg.out``; returns the last validation figures.
    ``stop_after``: leave after this many iterations of this call (tests simulate a kill).
    ``planner_from_model``: builds the planner of the validation's success figure (``ppnet train
    mpnet`` passes ``MPNetPlanner.from_model``); None: no success figure."""
    if cfg.threads:
        torch.set_num_threads(cfg.threads)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    torch.manual_seed(cfg.seed)
    model = MPNet(cfg.model_config())
    data = load_mpnet_data(cfg.data, cfg.points, cfg.waypoints, cfg.progress)
    opt_cae = torch.optim.Adam(list(model.encoder.parameters()) + list(model.decoder.parameters()), lr=cfg.lr)
    opt_pnet = torch.optim.Adam(model.pnet.parameters(), lr=cfg.lr)
    total = cfg.cae_iters + cfg.pnet_iters
    it, figs = 0, {}
    ck = out / "ckpt.pt"
    keys = ("data", "encoder", "waypoints", "points", "latent", "enc_widths", "pnet_widths", "dropout", "contractive",
            "cae_iters", "cae_batch", "pnet_iters", "pnet_batch", "lr", "seed")
    if ck.exists():
        state = torch.load(ck, map_location="cpu", weights_only=False)
        old = json.loads(state["train_config"])
        for k in keys:
            if old[k] != getattr(cfg, k):
                raise ValueError(f"{out} holds a run with {k}={old[k]!r}, not {getattr(cfg, k)!r}; "
                                 f"use another --out or the same settings to resume")
        model.load_state_dict(state["model"])
        opt_cae.load_state_dict(state["opt_cae"])
        opt_pnet.load_state_dict(state["opt_pnet"])
        it, figs = state["iter"], state.get("val", {})
        torch.set_rng_state(state["rng_torch"])
        truncate_log(out / "log.csv", it)
    elif cfg.encoder:
        _load_encoder(model, cfg.encoder)
    meta_data = [{k: m.get(k) for k in ("generator", "seed", "count", "labels")} for m in data.manifests]
    atomic_write_text(out / "config.json", json.dumps({"train": cfg.to_dict(), "model": model.cfg.to_dict(),
                                                       "data": meta_data, "pairs": int(len(data.pairs)),
                                                       "problems": int(len(data.clouds))}, indent=2) + "\n")
    if it >= total:
        return figs
    stop = total if stop_after is None else min(total, it + stop_after)
    val = validation_problems(cfg.val_count, cfg.val_seed, data.clearance, data.world_size)
    clouds = torch.from_numpy(data.clouds)
    pairs = torch.from_numpy(data.pairs)
    pp = torch.from_numpy(data.pair_problem)
    latents = None
    log_path = out / "log.csv"
    new_log = not log_path.exists()
    logf = open(log_path, "a", newline="")
    writer = csv.DictWriter(logf, fieldnames=["iter", "stage", "loss", "lr", "elapsed_s", "val_success"],
                            extrasaction="ignore", lineterminator="\n")
    if new_log:
        writer.writeheader()
    bar = None
    if cfg.progress:
        from tqdm import tqdm

        bar = tqdm(total=total, initial=it, desc="train mpnet", dynamic_ncols=True)
    t0 = time.time()

    def checkpoint(it: int) -> dict:
        nonlocal figs
        if it > cfg.cae_iters and planner_from_model is not None:
            figs = {"val_success": plan_success(model, val, planner_from_model)}
        meta = {"train_config": cfg.to_dict(), "data": meta_data, "iter": it, "val": figs, "val_seed": cfg.val_seed,
                "val_count": cfg.val_count, "clearance": data.clearance, "world_size": data.world_size,
                "commit": git_commit(), "elapsed_s": time.time() - t0}
        atomic_write_bytes(ck, torch_bytes({"model": model.state_dict(), "opt_cae": opt_cae.state_dict(),
                                            "opt_pnet": opt_pnet.state_dict(), "iter": it,
                                            "rng_torch": torch.get_rng_state(),
                                            "train_config": json.dumps(cfg.to_dict()), "val": figs}))
        save_model(out / "mpnet.pt", model, meta)
        return figs

    loss_ema = None
    while it < stop:
        stage = 0 if it < cfg.cae_iters else 1
        rng = _batch_rng(cfg.seed, stage, it)
        if stage == 0:
            lr = _lr(cfg, it, cfg.cae_iters)
            for g in opt_cae.param_groups:
                g["lr"] = lr
            idx = torch.from_numpy(rng.integers(0, len(clouds), cfg.cae_batch))
            model.train()
            _, loss = model.cae_forward(clouds[idx])
            opt_cae.zero_grad(set_to_none=True)
            loss.backward()
            opt_cae.step()
        else:
            if latents is None:
                model.eval()
                with torch.no_grad():
                    latents = torch.cat([model.encode(clouds[a:a + 512]) for a in range(0, len(clouds), 512)])
            lr = _lr(cfg, it - cfg.cae_iters, cfg.pnet_iters)
            for g in opt_pnet.param_groups:
                g["lr"] = lr
            idx = torch.from_numpy(rng.integers(0, len(pairs), cfg.pnet_batch))
            b = pairs[idx]  # (B, 3, 2): state, goal, next
            model.train()
            _, loss = model(latents[pp[idx]], b[:, 0], b[:, 1], b[:, 2])
            opt_pnet.zero_grad(set_to_none=True)
            loss.backward()
            opt_pnet.step()
        it += 1
        lv, loss_ema = loss_value(loss, it, loss_ema, "lower --lr")
        row = None
        if it % cfg.log_every == 0 or it % cfg.ckpt_every == 0 or it == stop or it == cfg.cae_iters:
            row = {"iter": it, "stage": "enet" if stage == 0 else "pnet", "loss": f"{lv:.6f}", "lr": f"{lr:.6g}",
                   "elapsed_s": f"{time.time() - t0:.1f}"}
        timeout = cfg.max_minutes and (time.time() - t0) > 60 * cfg.max_minutes
        if it % cfg.ckpt_every == 0 or it == stop or it == cfg.cae_iters or timeout:
            f = checkpoint(it)
            if "val_success" in f and stage == 1:
                row["val_success"] = f"{f['val_success']:.4f}"
        if row is not None:
            writer.writerow(row)
            logf.flush()
        if bar is not None:
            bar.set_postfix({"stage": "enet" if stage == 0 else "pnet", "loss": f"{loss_ema:.5f}",
                             **({"val": f"{figs['val_success']:.3f}"} if "val_success" in figs else {})}, refresh=False)
            bar.update(1)
        if stage == 0 and it == cfg.cae_iters:
            loss_ema = None
        if timeout:
            break
    if bar is not None:
        bar.close()
    logf.close()
    return figs


def _load_encoder(model: MPNet, source: str) -> None:
    """Enet (encoder + decoder) weights from another MPNet run; its cloud size and latent must match."""
    from ppnet.nn.checkpoint import load_model

    p = Path(source)
    other, meta = load_model(p / "mpnet.pt" if p.is_dir() else p)
    if not isinstance(other, MPNet):
        raise ValueError(f"--encoder {source}: not an MPNet model")
    for k in ("points", "latent", "enc_widths"):
        if getattr(other.cfg, k) != getattr(model.cfg, k):
            raise ValueError(f"--encoder {source}: its {k} is {getattr(other.cfg, k)!r}, this run's "
                             f"{getattr(model.cfg, k)!r}")
    model.encoder.load_state_dict(other.encoder.state_dict())
    model.decoder.load_state_dict(other.decoder.state_dict())
