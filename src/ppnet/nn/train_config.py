"""The training settings of every network, torch-free so that the CLI can build its flags at once.

:class:`TrainConfig` (SpaceSegNet, WaypointGenNet: :mod:`ppnet.nn.train`) and :class:`MPNetTrainConfig`
(the MPNet baseline: :mod:`ppnet.nn.mpnet_train`) are the one home of their settings; ``ppnet train``
makes one flag per field, with the field's comment as help.
"""

from __future__ import annotations

from dataclasses import dataclass

from ppnet.config import DictConfig

ONLINE = "online"  # TrainConfig.data: generate the training problems in the loader workers
VAL_SEED = 900_001  # default seed of validation problems; training uses 0 by default
TASKS = ("seg", "gen")
WAYPOINTS = ("raw", "lsc")  # MPNetTrainConfig.waypoints
MPNET_VAL_SEED = 900_002  # held-out problems of MPNet's validation (EDaGe-PP; disjoint from training seeds)


@dataclass
class TrainConfig(DictConfig):
    task: str = "seg"  # seg (SpaceSegNet) | gen (WaypointGenNet)
    preset: str = "nat-mini"  # model preset (ppnet.nn.segnet / gennet PRESETS)
    image_size: int = 0  # model resolution: the preset's image_size replaced by this (0 = the preset's)
    data: str = ONLINE  # "online" (generated in loader workers), a dataset folder, or folders "a,b"
    init: str = ""  # warm start: a model.pt (or run folder) of the same preset, at any resolution (warm_state)
    out: str = "runs/seg"  # run folder: ckpt.pt, model.pt, model.json, log.csv, config.json
    iters: int = 80_000  # total iterations (paper: 80k for SpaceSegNet)
    batch: int = 8  # samples per iteration and rank (paper: 8)
    optimizer: str = ""  # sgd | adamw; "" = sgd for seg (paper), adamw for gen (reference)
    lr: float = 0.0  # peak LR; 0 = 0.08 for sgd (paper), 1e-3 for adamw
    momentum: float = 0.9  # SGD momentum (paper)
    weight_decay: float = -1.0  # -1 = 0 for sgd (paper), 0.01 for adamw
    warmup: int = -1  # linear warm-up iterations; -1 = min(1500, iters // 10)
    power: float = 1.0  # poly decay exponent: lr * (1 - t / iters) ** power
    min_lr: float = 1e-4  # floor of the poly decay (times lr / 0.08 for other peaks)
    grad_clip: float = 0.0  # clip gradient norm to this (0 = off)
    seed: int = 0  # model initialisation and dropout / drop-path RNG
    data_seed: int = 0  # generator seed of the training problems (online data)
    clearance: float = 1.0  # clearance of the generated problems
    world_size: float = 50.0  # world side of the generated problems
    sigma_px: float = 0.0  # gen target sigma in pixels (0 = max(1, clearance_px / 2))
    ckpt_every: int = 500  # iterations between checkpoints (+ validation)
    log_every: int = 20  # iterations between log rows
    val_count: int = 64  # held-out problems per validation
    val_seed: int = VAL_SEED  # seed of the held-out problems (disjoint from data_seed)
    val_obstacles: str = "circles"  # obstacle families of the held-out problems, e.g. "mixed,maps"
    seg_model: str = ""  # gen only: SpaceSegNet model.pt whose predictions feed part of each batch
    pred_frac: float = 0.5  # gen only: fraction of each batch whose input is the predicted space
    teacher: str = ""  # distillation (beyond the paper): a model.pt of the same task and resolution whose
    #                    outputs on each batch are soft targets (seg: its class probabilities, gen: its map M)
    distill: float = 0.5  # with --teacher: loss = (1 - distill) x label loss + distill x teacher loss
    workers: int = 1  # DataLoader worker processes (0 = generate in the main process)
    threads: int = 0  # torch intra-op threads (0 = torch's default)
    device: str = "auto"  # auto | cpu | cuda | cuda:K
    amp: bool = True  # bf16 autocast on CUDA
    max_minutes: float = 0.0  # stop with a checkpoint after this wall time (0 = no limit); resumable
    progress: bool = True  # tqdm progress bar

    def __post_init__(self):
        if self.task not in TASKS:
            raise ValueError(f"unknown task {self.task!r}; valid: {', '.join(TASKS)}")
        if not self.optimizer:
            self.optimizer = "sgd" if self.task == "seg" else "adamw"
        if self.optimizer not in ("sgd", "adamw"):
            raise ValueError(f"unknown optimizer {self.optimizer!r}; valid: sgd, adamw")
        if self.lr <= 0:
            self.lr = 0.08 if self.optimizer == "sgd" else 1e-3
        if self.weight_decay < 0:
            self.weight_decay = 0.0 if self.optimizer == "sgd" else 0.01
        if self.warmup < 0:
            self.warmup = min(1500, self.iters // 10)
        if self.image_size < 0:
            raise ValueError(f"image_size must be 0 (the preset's) or positive, got {self.image_size=}")
        if not 0.0 <= self.distill <= 1.0:
            raise ValueError(f"distill must be in [0, 1], got {self.distill=}")
        if self.iters <= 0 or self.batch <= 0 or self.ckpt_every <= 0:
            raise ValueError(f"iters, batch and ckpt_every must be positive, got {self.iters=}, {self.batch=}, "
                             f"{self.ckpt_every=}")


@dataclass
class MPNetTrainConfig(DictConfig):
    data: str = ""  # dataset folder(s), comma-separated (ppnet generate; any --method)
    out: str = "runs/mpnet"  # run folder: ckpt.pt, mpnet.pt, mpnet.json, log.csv, config.json
    waypoints: str = "raw"  # raw: the label's vertices; lsc: the label after lazy states contraction
    points: int = 700  # obstacle points per cloud (Enet input: 2 x points)
    latent: int = 28  # Enet latent size
    enc_widths: str = "256,128"  # Enet hidden layers
    pnet_widths: str = "512,512,384,256,128,64"  # Pnet hidden layers
    dropout: float = 0.5  # Pnet dropout (kept on at planning time)
    contractive: float = 1e-3  # contractive weight of Enet's loss
    encoder: str = ""  # a finished MPNet run (or its mpnet.pt) whose Enet is reused: no Enet stage
    cae_iters: int = 3000  # Enet iterations (0 with --encoder)
    cae_batch: int = 64  # clouds per Enet iteration
    pnet_iters: int = 20000  # Pnet iterations
    pnet_batch: int = 256  # waypoint pairs per Pnet iteration
    lr: float = 1e-3  # peak Adam LR of both stages (linear decay to lr / 10)
    seed: int = 0  # initialisation, batches, dropout
    ckpt_every: int = 1000  # iterations between checkpoints (Pnet stage: + validation)
    log_every: int = 100  # iterations between log rows
    val_count: int = 100  # held-out problems planned at each Pnet checkpoint
    val_seed: int = MPNET_VAL_SEED  # seed of those problems
    threads: int = 0  # torch intra-op threads (0 = torch's default)
    max_minutes: float = 0.0  # stop with a checkpoint after this wall time (0 = no limit); resumable
    progress: bool = True  # tqdm progress bar

    def __post_init__(self):
        if self.encoder:
            self.cae_iters = 0
        if self.waypoints not in WAYPOINTS:
            raise ValueError(f"unknown waypoints {self.waypoints!r}; valid: {', '.join(WAYPOINTS)}")
        if min(self.cae_iters, self.pnet_iters) < 0 or min(self.cae_batch, self.pnet_batch, self.ckpt_every) <= 0:
            raise ValueError(f"bad iteration / batch settings: {self.cae_iters=}, {self.pnet_iters=}, "
                             f"{self.cae_batch=}, {self.pnet_batch=}, {self.ckpt_every=}")

    def model_config(self):
        from ppnet.nn.mpnet import MPNetConfig

        def widths(s):
            return tuple(int(w) for w in str(s).split(",") if w.strip())

        return MPNetConfig(self.points, self.latent, widths(self.enc_widths), widths(self.pnet_widths),
                           self.dropout, self.contractive)
