"""SpaceSegNet: problem image -> 2-class mask of the path's space (paper Section IV-A).

Encoder (``ppnet.nn.encoders``) -> decoder (``ppnet.nn.decoders``) at 1/4 (UPerHead) or full
resolution (PUP) -> bilinear resize to the input; an auxiliary FCN head on stage 3 adds
``aux_weight`` x its cross-entropy during training. Input: (B, 3, H, W) float RGB in [0, 1]
(``ppnet.render.problem_image`` / 255); output logits (B, 2, H, W), class 1 = path space.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace

import torch
import torch.nn as nn
import torch.nn.functional as F

from ppnet.nn.decoders import FCNHead, build_decoder
from ppnet.nn.encoders import EncoderConfig, build_encoder
from ppnet.nn.layers import resize


@dataclass
class SegConfig:
    encoder: EncoderConfig = field(default_factory=EncoderConfig)  # backbone (default NAT-Base)
    decoder: str = "uper"  # uper | pup | unet
    decoder_channels: int = 64  # UPerHead / PUP width (paper's choice: UPerHead-64)
    aux_stage: int = 2  # stage index of the auxiliary FCN head (stage 3); -1 disables it
    aux_channels: int = 256  # FCN head width
    aux_weight: float = 0.4  # loss weight of the auxiliary head
    num_classes: int = 2  # background, path space
    dice_weight: float = 0.0  # extra soft-Dice loss on class 1 (0 = paper's plain cross-entropy)
    image_size: int = 224  # training / inference resolution (inputs are resampled to it)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "SegConfig":
        d = dict(d)
        enc = EncoderConfig(**d.pop("encoder", {}))
        unknown = set(d) - set(cls.__dataclass_fields__)
        if unknown:
            raise ValueError(f"unknown SegConfig keys: {sorted(unknown)}")
        return cls(encoder=enc, **d)


def dice_loss(logits, targets):
    """1 - soft Dice of class 1 over the batch."""
    p = logits.softmax(1)[:, 1]  # (B, H, W)
    t = (targets == 1).float()
    inter = (p * t).sum()
    return 1.0 - (2 * inter + 1.0) / (p.sum() + t.sum() + 1.0)


class SpaceSegNet(nn.Module):
    def __init__(self, cfg: SegConfig):
        super().__init__()
        self.cfg = cfg
        self.encoder = build_encoder(cfg.encoder, cfg.image_size)
        info = self.encoder.feature_info
        self.decoder = build_decoder(cfg.decoder, info, cfg.decoder_channels, cfg.num_classes)
        self.aux = FCNHead(info, cfg.aux_stage, cfg.aux_channels, cfg.num_classes) if cfg.aux_stage >= 0 else None

    def forward(self, x, targets=None):
        """x: (B, 3, H, W) in [0, 1]; targets: (B, H, W) long in {0, 1}. Returns (logits, loss)."""
        assert x.ndim == 4 and x.shape[1] == 3, f"expected (B, 3, H, W), got {tuple(x.shape)}"
        size = x.shape[-2:]
        feats = self.encoder((x - 0.5) / 0.5)  # list of (B, C_s, H/r_s, W/r_s)
        logits = resize(self.decoder(feats), size)  # (B, 2, H, W)
        if targets is None:
            return logits, None
        loss = F.cross_entropy(logits, targets)
        if self.cfg.dice_weight:
            loss = loss + self.cfg.dice_weight * dice_loss(logits, targets)
        if self.aux is not None and self.training:
            loss = loss + self.cfg.aux_weight * F.cross_entropy(resize(self.aux(feats), size), targets)
        return logits, loss

    @torch.no_grad()
    def predict(self, x):
        """(B, 3, H, W) -> (B, H, W) float probability of the path space."""
        return self(x)[0].softmax(1)[:, 1]


# ----------------------------------------------------------------------------- presets

_NAT_B = EncoderConfig("nat", 128, (3, 4, 18, 5), (4, 8, 16, 32), 2.0, drop_path=0.5)
_DINAT_B = replace(_NAT_B, kind="dinat")
_SWIN_B = EncoderConfig("swin", 128, (2, 2, 18, 2), (4, 8, 16, 32), 4.0, window=7, drop_path=0.3)
_VIT_B = EncoderConfig("vit", 768, (12,), (12,), 4.0, drop_path=0.1, patch=16)
# small CPU encoders: identical shape, only the token mixer differs
_NAT_MINI = EncoderConfig("nat", 32, (2, 2, 6, 2), (2, 4, 8, 16), 2.0, drop_path=0.1)
_CONV_MINI = replace(_NAT_MINI, kind="conv", mlp_ratio=3.0)  # wider MLP: same size as nat-mini
# Table I at CPU scale: the nat-mini shape with DiNAT's and Swin's attention (same parameters:
# the pattern has none), and a ViT of about the same size. Swin's window 8 (64 keys per query,
# NAT's 7 x 7 has 49) divides the stage sides at 64 and 128 px (16, 8 / 32, 16, 8; smaller maps
# are one window); at 96 px stage 2 (12) ends with a window of 4. ViT: patch 8, so 128 px gives
# 16 x 16 tokens (the paper's ViT-B/16 sees 14 x 14 at 224) and 64 px 8 x 8.
_DINAT_MINI = replace(_NAT_MINI, kind="dinat")
_SWIN_MINI = replace(_NAT_MINI, kind="swin", window=8)
_VIT_MINI = EncoderConfig("vit", 128, (12,), (4,), 4.0, drop_path=0.1, patch=8)
_NAT_MICRO = EncoderConfig("nat", 16, (1, 1, 2, 1), (1, 2, 4, 8), 2.0, drop_path=0.0)
_CONV_MICRO = replace(_NAT_MICRO, kind="conv")

# real-time CPU encoders (depthwise-separable U-Net halves, stages at 1/2 .. 1/32; widths are
# multiples of 16, the AVX-512 block of onnxruntime's NCHWc convolutions)
_DS_RT = EncoderConfig("dsconv", depths=(1, 2, 2, 2, 2), widths=(16, 48, 96, 192, 256), drop_path=0.0)
_DS_RT_S = EncoderConfig("dsconv", depths=(1, 1, 2, 2, 1), widths=(16, 32, 64, 128, 160), drop_path=0.0)
_DS_XS = EncoderConfig("dsconv", depths=(1, 1, 2, 2, 1), widths=(16, 32, 64, 96, 128), drop_path=0.0)
# the same stages with a 32-wide decoder (one onnxruntime profile of ds-rt at 64 px put over a quarter of
# its kernel time in the decoder's four transposed convs); shipped in ppnet-cC-tiny: 0.27 against ds-rt's
# 0.61 ms at 64 px (batch 1, 1 thread, benchmarks/bench_runtimes.py, docs/speed_runs/2026-12-17c/rt_*.json)
_DS_TINY = EncoderConfig("dsconv", depths=(1, 1, 2, 2, 2), widths=(16, 32, 64, 128, 192), drop_path=0.0)

_PAPER = SegConfig(_NAT_B, "uper", 64, aux_channels=256)
_NAT_MINI_UPER = SegConfig(_NAT_MINI, "uper", 64, aux_channels=64, dice_weight=1.0, image_size=128)
PRESETS: dict[str, SegConfig] = {
    # Table II (decoders on NAT-Base); "paper" is the paper's choice, NAT-UPerHead-64 (~91 M)
    "paper": _PAPER,
    "nat-b-uper64": _PAPER,
    "nat-b-uper128": replace(_PAPER, decoder_channels=128),
    "nat-b-uper256": replace(_PAPER, decoder_channels=256),
    "nat-b-uper512": replace(_PAPER, decoder_channels=512),
    # Table I (encoders with PUP-512 + FCN aux head)
    "nat-b-pup512": replace(_PAPER, decoder="pup", decoder_channels=512),
    "dinat-b-pup512": SegConfig(_DINAT_B, "pup", 512),
    "swin-b-pup512": SegConfig(_SWIN_B, "pup", 512),
    "vit-b-pup512": SegConfig(_VIT_B, "pup", 512, aux_stage=2),
    # CPU presets (~3 M params at 128 px): NAT and a conv encoder of the same shape
    "nat-mini": _NAT_MINI_UPER,
    "conv-mini": SegConfig(_CONV_MINI, "uper", 64, aux_channels=64, dice_weight=1.0, image_size=128),
    # Table I at CPU scale: four encoders with PUP-64 + FCN-64 aux, ~2.7 M each at 128 px
    "vit-mini-pup": SegConfig(_VIT_MINI, "pup", 64, aux_stage=2, aux_channels=64, dice_weight=1.0, image_size=128),
    "swin-mini-pup": SegConfig(_SWIN_MINI, "pup", 64, aux_channels=64, dice_weight=1.0, image_size=128),
    "nat-mini-pup": SegConfig(_NAT_MINI, "pup", 64, aux_channels=64, dice_weight=1.0, image_size=128),
    "dinat-mini-pup": SegConfig(_DINAT_MINI, "pup", 64, aux_channels=64, dice_weight=1.0, image_size=128),
    # Table II at CPU scale: decoders on the nat-mini encoder (uper64 is nat-mini itself)
    "nat-mini-uper64": _NAT_MINI_UPER,
    "nat-mini-uper128": replace(_NAT_MINI_UPER, decoder_channels=128),
    "nat-mini-uper256": replace(_NAT_MINI_UPER, decoder_channels=256),
    "nat-mini-uper512": replace(_NAT_MINI_UPER, decoder_channels=512),
    "nat-mini-pup512": replace(_NAT_MINI_UPER, decoder="pup", decoder_channels=512),
    # the same with the decoders scaled as the encoder is (nat-mini is 1/4 of NAT-Base's width):
    # the paper's UPerHead-64..512 and PUP-512 become 16..128 and PUP-128 (what `ppnet report
    # --scale cpu` trains: the 512-wide heads take ~5 s per iteration on a 2-core CPU)
    "nat-mini-uper16": replace(_NAT_MINI_UPER, decoder_channels=16),
    "nat-mini-uper32": replace(_NAT_MINI_UPER, decoder_channels=32),
    "nat-mini-pup128": replace(_NAT_MINI_UPER, decoder="pup", decoder_channels=128),
    # real-time presets: depthwise-separable U-Net, 96 px (fully convolutional: runs at any size)
    "ds-rt": SegConfig(_DS_RT, "unet", 256, aux_stage=-1, dice_weight=1.0, image_size=96),
    "ds-rt-s": SegConfig(_DS_RT_S, "unet", 160, aux_stage=-1, dice_weight=1.0, image_size=96),
    "ds-xs": SegConfig(_DS_XS, "unet", 128, aux_stage=-1, dice_weight=1.0, image_size=96),  # distilled from ds-rt
    "ds-tiny": SegConfig(_DS_TINY, "unet", 32, aux_stage=-1, dice_weight=1.0, image_size=64),  # distilled from ds-rt
    # test-sized
    "nat-micro": SegConfig(_NAT_MICRO, "uper", 16, aux_channels=16, dice_weight=1.0, image_size=64),
    "conv-micro": SegConfig(_CONV_MICRO, "uper", 16, aux_channels=16, dice_weight=1.0, image_size=64),
}


def get_preset(name: str) -> SegConfig:
    if name not in PRESETS:
        raise ValueError(f"unknown SpaceSegNet preset {name!r}; valid: {', '.join(PRESETS)}")
    return PRESETS[name]
