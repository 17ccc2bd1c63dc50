"""Self-describing model files: weights + the JSON needed to rebuild the model.

A model file ``NAME.pt`` holds ``{"format", "kind", "config" (JSON string), "meta" (JSON string),
"state_dict"}``; ``NAME.json`` beside it holds the same minus the weights, for people and
tools. ``kind`` is "seg" (SpaceSegNet), "gen" (WaypointGenNet) or "mpnet" (the MPNet baseline,
:mod:`ppnet.nn.mpnet`). Both are written atomically.
"""

from __future__ import annotations

import io
import json
import os
from pathlib import Path

import torch

from ppnet.io import atomic_write_bytes, atomic_write_text

FORMAT = "ppnet-model-1"
KINDS = ("seg", "gen", "mpnet")


def model_kind(model) -> str:
    from ppnet.nn.gennet import WaypointGenNet
    from ppnet.nn.mpnet import MPNet
    from ppnet.nn.segnet import SpaceSegNet

    if isinstance(model, SpaceSegNet):
        return "seg"
    if isinstance(model, WaypointGenNet):
        return "gen"
    if isinstance(model, MPNet):
        return "mpnet"
    raise ValueError(f"not a ppnet network: {type(model).__name__}")


def input_channels(model) -> int:
    """3 (RGB problem image) for SpaceSegNet, the configured channels for WaypointGenNet."""
    return 3 if model_kind(model) == "seg" else model.cfg.in_chans


def count_flops(model, size: int, attention: bool = True) -> int:
    """FLOPs of one forward pass at ``size`` x ``size``, 2 per multiply-accumulate: torch's flop
    counter (convolutions, linear layers, matmuls) plus, with ``attention``, the attention
    matmuls Q K^T and A V of every :class:`~ppnet.nn.attention.Attention2d` at the keys per
    query of its pattern (:func:`~ppnet.nn.attention.keys_per_query`: k^2 for NAT / DiNAT,
    window^2 for Swin, all tokens for ViT / global). torch counts no masked SDPA on CPU;
    whatever it may count for an SDPA kernel is left out, so nothing is counted twice."""
    from torch.utils.flop_counter import FlopCounterMode

    from ppnet.nn.attention import Attention2d

    macs = []
    hooks = [m.register_forward_hook(lambda mod, inp, out: macs.append(mod.attention_macs(*inp[0].shape[:3])))
             for m in model.modules() if isinstance(m, Attention2d)]
    try:
        with FlopCounterMode(display=False) as fc, torch.no_grad():
            model(torch.zeros(1, input_channels(model), size, size))
    finally:
        for h in hooks:
            h.remove()
    counted = fc.get_flop_counts().get("Global", {})
    total = sum(v for op, v in counted.items() if "scaled_dot_product" not in str(op))
    return int(total + (2 * sum(macs) if attention else 0))


def build_model(kind: str, config: dict):
    if kind == "seg":
        from ppnet.nn.segnet import SegConfig, SpaceSegNet

        return SpaceSegNet(SegConfig.from_dict(config))
    if kind == "gen":
        from ppnet.nn.gennet import GenConfig, WaypointGenNet

        return WaypointGenNet(GenConfig.from_dict(config))
    if kind == "mpnet":
        from ppnet.nn.mpnet import MPNet, MPNetConfig

        return MPNet(MPNetConfig.from_dict(config))
    raise ValueError(f"unknown model kind {kind!r}; valid: {', '.join(KINDS)}")


def torch_bytes(obj) -> bytes:
    buf = io.BytesIO()
    torch.save(obj, buf)
    return buf.getvalue()


def save_model(path: str | os.PathLike, model, meta: dict | None = None, half: bool = False) -> None:
    """``half``: store floating tensors as float16 (half the size; loaded back as float32)."""
    path = Path(path)
    model = getattr(model, "module", model)  # unwrap DDP
    meta = {**(meta or {}), **({"stored_dtype": "float16"} if half else {})}
    head = {"format": FORMAT, "kind": model_kind(model), "config": json.dumps(model.cfg.to_dict()),
            "meta": json.dumps(meta)}
    sd = {k: v.detach().cpu() for k, v in model.state_dict().items()}
    if half:
        sd = {k: v.half() if v.is_floating_point() else v for k, v in sd.items()}
    atomic_write_bytes(path, torch_bytes({**head, "state_dict": sd}))
    atomic_write_text(path.with_suffix(".json"), json.dumps(
        {"format": FORMAT, "kind": head["kind"], "config": json.loads(head["config"]), "meta": meta or {},
         "params": sum(v.numel() for v in model.parameters())}, indent=2) + "\n")


def load_model(path: str | os.PathLike, map_location="cpu"):
    """(model in eval mode, meta dict) from a model file."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"no model file at {path}")
    d = torch.load(path, map_location=map_location, weights_only=True)
    if not isinstance(d, dict) or d.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} model file")
    model = build_model(d["kind"], json.loads(d["config"]))
    model.load_state_dict(d["state_dict"])  # copies cast float16 weights back to float32
    return model.eval(), json.loads(d["meta"])
