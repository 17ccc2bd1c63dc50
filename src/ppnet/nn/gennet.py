"""WaypointGenNet: path-space mask -> waypoint probability map (paper Section IV-B).

A transformer autoencoder: 3x3 conv stem (1 -> ``stem`` channels), three stride-2 convs to 1/8,
``depth`` pre-norm global-attention blocks on the 1/8 token grid, three transposed convs back to
full resolution (with U-Net skips from the matching encoder level, ``skips=True``), a 1x1 conv
to one logit per pixel. ``sigmoid(logit)`` is the map M that the extraction rule walks on.

The target is *graded* (``ppnet.nn.data.graded_target``: a Gaussian of the distance to the
reference path, 1 on the path): a walk that follows arg-max neighbours needs a map that peaks
on the path centre; on a flat binary corridor it hugs the edge.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
import torch.nn as nn
import torch.nn.functional as F

from ppnet.nn.attention import Attention2d
from ppnet.nn.encoders import Block
from ppnet.nn.layers import DSConv, resize


@dataclass
class GenConfig:
    in_chans: int = 1  # the path-space mask (ground truth or SpaceSegNet probability)
    stem: int = 24  # channels of the full-resolution stem
    widths: tuple = (48, 96, 192)  # channels after each stride-2 conv (1/2, 1/4, 1/8)
    depth: int = 3  # transformer blocks at 1/8
    num_heads: int = 3  # heads of each block
    mlp_ratio: float = 4.0  # MLP hidden = mlp_ratio * widths[-1]
    skips: bool = True  # add the encoder feature of the same level after each transposed conv
    loss: str = "mse"  # mse (paper) | bce, on the graded target
    image_size: int = 224  # resolution of the position embedding (interpolated for others)
    block: str = "conv"  # stride-2 convs: conv (3x3, paper-like) | dsconv (depthwise-separable, real-time)
    stem_stride: int = 1  # 1: stem at full resolution (paper-like); 2: the net runs at 1/2 .. 1/16 and
    #                       its logits are resized bilinearly to the input (real-time presets)

    def __post_init__(self):
        self.widths = tuple(self.widths)
        if len(self.widths) != 3 or self.widths[-1] % self.num_heads:
            raise ValueError(f"need 3 widths with the last divisible by heads, got {self.widths=}, {self.num_heads=}")
        if self.loss not in ("mse", "bce"):
            raise ValueError(f"unknown loss {self.loss!r}; valid: mse, bce")
        if self.block not in ("conv", "dsconv"):
            raise ValueError(f"unknown block {self.block!r}; valid: conv, dsconv")
        if self.stem_stride not in (1, 2):
            raise ValueError(f"stem_stride must be 1 or 2, got {self.stem_stride=}")
        if self.image_size % (8 * self.stem_stride):
            raise ValueError(f"image_size must be a multiple of {8 * self.stem_stride}, got {self.image_size=}")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "GenConfig":
        unknown = set(d) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown GenConfig keys: {sorted(unknown)}")
        return cls(**d)


def _conv(cin, cout, stride=1):
    return nn.Sequential(nn.Conv2d(cin, cout, 3, stride=stride, padding=1), nn.BatchNorm2d(cout), nn.GELU())


def _up(cin, cout):
    return nn.Sequential(nn.ConvTranspose2d(cin, cout, 2, stride=2), nn.BatchNorm2d(cout), nn.GELU())


class WaypointGenNet(nn.Module):
    def __init__(self, cfg: GenConfig):
        super().__init__()
        self.cfg = cfg
        w0, (w1, w2, w3) = cfg.stem, cfg.widths
        self.stem = _conv(cfg.in_chans, w0, cfg.stem_stride)
        down = _conv if cfg.block == "conv" else DSConv
        self.down = nn.ModuleList([down(w0, w1, 2), down(w1, w2, 2), down(w2, w3, 2)])
        g = cfg.image_size // (8 * cfg.stem_stride)
        self.pos = nn.Parameter(torch.zeros(1, g, g, w3))
        nn.init.trunc_normal_(self.pos, std=0.02)
        self.blocks = nn.Sequential(*[Block(w3, Attention2d(w3, cfg.num_heads, "global"), cfg.mlp_ratio, 0.0)
                                      for _ in range(cfg.depth)])
        self.norm = nn.LayerNorm(w3)
        self.up = nn.ModuleList([_up(w3, w2), _up(w2, w1), _up(w1, w0)])
        self.head = nn.Conv2d(w0, 1, 1)

    def forward(self, x, targets=None):
        """x: (B, 1, H, W) space in [0, 1], H, W multiples of 8; targets: (B, H, W) graded map.

        Returns (logits (B, H, W), loss); ``logits.sigmoid()`` is the probability map M.
        """
        r = 8 * self.cfg.stem_stride
        assert x.ndim == 4 and x.shape[-1] % r == 0 and x.shape[-2] % r == 0, f"got {tuple(x.shape)}, need /{r}"
        s0 = self.stem(x * 2 - 1)  # (B, w0, H, W)
        skips = [s0]
        h = s0
        for d in self.down:
            h = d(h)
            skips.append(h)  # (B, w1, H/2, W/2), (B, w2, H/4, W/4), (B, w3, H/8, W/8)
        t = h.permute(0, 2, 3, 1)  # (B, H/8, W/8, w3)
        pos = self.pos
        # exported graphs take any side: the embedding is always resized there (at its own size the
        # bilinear resize is the identity, so the values are the eager model's)
        if pos.shape[1:3] != t.shape[1:3] or torch.compiler.is_exporting():
            pos = F.interpolate(pos.permute(0, 3, 1, 2), size=t.shape[1:3], mode="bilinear",
                                align_corners=False).permute(0, 2, 3, 1)
        t = self.norm(self.blocks(t + pos))
        h = t.permute(0, 3, 1, 2)  # (B, w3, H/8, W/8)
        for i, u in enumerate(self.up):
            h = u(h)
            if self.cfg.skips:
                h = h + skips[2 - i]  # same level of the encoder
        logits = resize(self.head(h), x.shape[-2:])[:, 0]  # (B, H, W)
        if targets is None:
            return logits, None
        if self.cfg.loss == "mse":
            loss = F.mse_loss(logits.sigmoid(), targets)
        else:
            loss = F.binary_cross_entropy_with_logits(logits, targets)
        return logits, loss

    @torch.no_grad()
    def predict(self, x):
        return self(x)[0].sigmoid()  # (B, H, W)


PRESETS: dict[str, GenConfig] = {
    "paper": GenConfig(),  # the reference WaypointGenNet at 224 px
    "gen-mini": GenConfig(stem=16, widths=(32, 64, 96), image_size=128),  # CPU size at 128 px
    # real-time presets: depthwise-separable downsampling, one attention block at 1/8
    "gen-rt": GenConfig(stem=16, widths=(32, 64, 128), depth=1, num_heads=2, mlp_ratio=2.0, image_size=96,
                        block="dsconv", stem_stride=2),
    # half gen-rt's widths (0.05 M)
    "gen-tiny": GenConfig(stem=16, widths=(16, 32, 64), depth=1, num_heads=2, mlp_ratio=2.0, image_size=64,
                          block="dsconv", stem_stride=2),
    # the same without the attention block (0.02 M; shipped in ppnet-cC-tiny: 0.20 against gen-rt's 0.41 ms
    # at 64 px, batch 1, 1 thread, benchmarks/bench_runtimes.py, docs/speed_runs/2026-12-17c/rt_*.json)
    "gen-tiny0": GenConfig(stem=16, widths=(16, 32, 64), depth=0, num_heads=2, mlp_ratio=2.0, image_size=64,
                           block="dsconv", stem_stride=2),
    "gen-micro": GenConfig(stem=8, widths=(16, 16, 24), depth=1, image_size=64),  # tests
}


def get_preset(name: str) -> GenConfig:
    if name not in PRESETS:
        raise ValueError(f"unknown WaypointGenNet preset {name!r}; valid: {', '.join(PRESETS)}")
    return PRESETS[name]
