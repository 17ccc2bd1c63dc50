"""Held-out evaluation of a PPNet model: path-space IoU, success and cost of both decoders.

Problems come from the EDaGe-PP generator at a seed disjoint from training (``EVAL_SEED``
by default, neither the training seed 0 nor the validation seed of ``ppnet.nn.data``).

Two success criteria. ``success``: the exact checker at the required clearance c (the planner
contract). ``image_success``: the same path judged at the resolution of the image the networks
saw, as an image-based check judges the paper's rule. The paper's rule walks pixel centres; a
walk confined to pixel centres cannot follow a curve more closely than half a pixel, and a judge
that marks a pixel free when its centre keeps c accepts a walk whose true clearance falls short
of c by up to half a pixel. So a path counts there when its exact clearance is at least
c - px / 2 (px = world side / image side; ``image_tolerance`` in the figures). The paper does not
state its own criterion; both are reported, never one for the other.
"""

from __future__ import annotations


from dataclasses import dataclass, replace

import numpy as np

from ppnet.geometry.validity import check_path, make_checker
from ppnet.planners.ppnet.planner import PPNetPlanner

EVAL_SEED = 777_000_001  # held-out test problems (training 0, validation 900001)
STAGES = ("seg_ms", "gen_ms", "extract_ms", "check_ms")


@dataclass(frozen=True)
class EvalConfig:
    """What :func:`evaluate` measures a model on, and with which runtime."""

    count: int = 200  # fresh EDaGe-PP problems
    seed: int = EVAL_SEED  # their seed (held out from training and validation)
    clearance: float = 1.0  # required clearance c, world units
    world_size: float = 50.0  # side S of the world
    backend: str = "torch"  # the planner's runtime ("torch", "onnx")
    threads: int | None = None  # intra-op threads of the runtime; None: its default
    decoders: tuple = ("greedy", "astar", "hybrid")  # every decoder measured (DECODERS); IoU is the first one's


# what model-eval can measure: the planner's decoders, and the paper's rule in its second reading
# (``paper_trail``: the walk also leaves out the neighbours of the pixels it has left)
DECODERS = {"paper": {"decoder": "paper"}, "paper_trail": {"decoder": "paper", "paper_trail": True},
            "greedy": {"decoder": "greedy"}, "astar": {"decoder": "astar"}, "hybrid": {"decoder": "hybrid"}}


def evaluate(model, cfg: EvalConfig = EvalConfig(), progress: bool = False) -> dict:
    """Figures for every decoder of ``cfg`` on ``cfg.count`` fresh problems; ``model`` is a
    folder or name. The networks run once per problem (the first decoder's planner); every
    decoder extracts from those maps, and its time is the networks' plus its own extraction and
    re-check."""
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample

    count, seed, clearance, world_size, backend = cfg.count, cfg.seed, cfg.clearance, cfg.world_size, cfg.backend
    decoders = cfg.decoders
    unknown = [d for d in decoders if d not in DECODERS]
    if unknown:
        raise ValueError(f"unknown decoder(s) {', '.join(unknown)}; valid: {', '.join(DECODERS)}")
    planners = {d: PPNetPlanner(model, backend=backend, threads=cfg.threads, **DECODERS[d]) for d in decoders}
    first = decoders[0]
    n = planners[first].size
    data_cfg = EdageConfig(clearance=clearance, image_size=n, world_size=world_size)
    tol = world_size / n / 2  # half a pixel of the networks' image
    inter = union = 0
    rows = {d: [] for d in planners}
    it = range(count)
    if progress:
        from tqdm import tqdm

        it = tqdm(it, desc="evaluate")
    for i in it:
        s = generate_sample(seed, i, data_cfg)
        ref = float(s.problem.extra.get("cost", np.nan))
        coarse = replace(s.problem, clearance=clearance - tol)
        coarse_chk = None  # the image-resolution judge, made once per problem when a path needs it
        r0, maps = planners[first].plan_with_maps(s.problem)
        for d, pl in planners.items():  # the first decoder's result as it came; the others from its maps
            r = r0 if d == first else pl.extract_from(s.problem, maps, r0.extras["seg_ms"], r0.extras["gen_ms"])
            image_ok = r.success
            if not image_ok and len(r.path) > 1:
                coarse_chk = coarse_chk or make_checker(coarse)
                image_ok = check_path(coarse, r.path, coarse_chk).valid
            rows[d].append((r.success, r.cost / ref if r.success else np.nan, r.time_ms,
                            r.extras.get("cost_raw", np.nan) / ref, r.reason,
                            [r.extras.get(k, np.nan) for k in STAGES], image_ok))
            if d == first:
                sp = maps.space
                inter += np.logical_and(sp, s.space).sum()
                union += np.logical_or(sp, s.space).sum()
    out = {"count": count, "seed": seed, "clearance": clearance, "model_size": n, "backend": backend,
           "iou": float(inter / max(union, 1)), "image_tolerance": tol}
    for d, rs in rows.items():
        ok = np.array([r[0] for r in rs])
        ratio = np.array([r[1] for r in rs])
        raw = np.array([r[3] for r in rs])
        t = np.array([r[2] for r in rs])
        reasons = {}
        for r in rs:
            if not r[0]:
                key = r[4].split(" is ")[0] if r[4].startswith("path invalid") else r[4]
                key = "path invalid" if key.startswith("path invalid") else key
                reasons[key] = reasons.get(key, 0) + 1
        out[d] = {"success": float(ok.mean()), "image_success": float(np.mean([r[6] for r in rs])),
                  "cost_ratio_mean": float(np.nanmean(ratio)) if ok.any() else None,
                  "cost_ratio_raw_mean": float(np.nanmean(raw[ok])) if ok.any() else None,
                  "time_ms_median": float(np.median(t)), "time_ms_p99": float(np.percentile(t, 99)),
                  "stage_ms_median": {k: float(np.nanmedian([r[5][j] for r in rs])) for j, k in enumerate(STAGES)},
                  "failures": reasons}
    return out
