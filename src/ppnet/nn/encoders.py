"""Encoders of SpaceSegNet, each describing its feature pyramid in ``feature_info``.

``feature_info`` is a list of ``{"channels": C, "reduction": r}``, one per returned stage;
``forward(x)`` returns the matching list of channels-first (B, C, H/r, W/r) maps. Decoders read
``feature_info`` and nothing else, so any encoder pairs with any decoder.

- :class:`HierarchicalEncoder`: ConvTokenizer (stride 4) -> four stages of pre-norm blocks with
  a Downsampler between them and a LayerNorm on each stage's output. The token mixer of a
  block is attention with one of the patterns of ``ppnet.nn.attention`` (NAT, DiNAT, Swin) or
  a depthwise 7x7 conv ("conv", a ConvNeXt-like encoder of the same shape for comparison).
- :class:`ViTEncoder`: patch-16 isotropic ViT; returns four evenly spaced layers, all at 1/16.
- :class:`DSConvEncoder`: a full-resolution stem, then stages of depthwise-separable convs at
  1/2, 1/4, ... (the encoder half of a U-Net; the real-time presets, with the ``unet`` decoder).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn as nn

from ppnet.nn.attention import Attention2d, Pattern
from ppnet.nn.layers import ConvBNReLU, ConvTokenizer, DropPath, Downsampler, DSConv, Mlp, PatchEmbed

MIXERS = ("nat", "dinat", "swin", "global", "conv")
KINDS = MIXERS + ("vit", "dsconv")


@dataclass
class EncoderConfig:
    kind: str = "nat"  # token mixer: nat | dinat | swin | global | conv; "vit" (isotropic); "dsconv" (U-Net half)
    embed_dim: int = 128  # channels of stage 1 (doubled by every Downsampler); ViT width
    depths: tuple = (3, 4, 18, 5)  # blocks per stage; ViT: (depth,)
    num_heads: tuple = (4, 8, 16, 32)  # attention heads per stage; ViT: (heads,)
    mlp_ratio: float = 2.0  # MLP hidden = mlp_ratio * channels
    kernel: int = 7  # neighbourhood size (nat, dinat) and conv mixer kernel
    dilations: tuple = (8, 4, 2, 1)  # dinat: dilation of the odd blocks per stage (even ones use 1)
    window: int = 7  # swin window size (shift = window // 2 on odd blocks)
    drop_path: float = 0.5  # stochastic depth, rising linearly to this over all blocks
    patch: int = 16  # vit patch size
    in_chans: int = 3  # RGB problem image
    attn_backend: str = "auto"  # auto | sdpa | natten (see ppnet.nn.attention)
    widths: tuple = ()  # dsconv: channels per stage (embed_dim and heads unused)
    stem_stride: int = 2  # dsconv: stride of the 3x3 stem (stage s at 1/(stem_stride * 2^s))

    def __post_init__(self):
        self.depths, self.num_heads, self.dilations = tuple(self.depths), tuple(self.num_heads), tuple(self.dilations)
        self.widths = tuple(self.widths)
        if self.kind not in KINDS:
            raise ValueError(f"unknown encoder kind {self.kind!r}; valid: {', '.join(KINDS)}")
        if self.kind == "dsconv":
            if len(self.widths) < 2 or len(self.widths) != len(self.depths) or min(self.depths) < 1:
                raise ValueError(f"dsconv needs >= 2 stages, one depth >= 1 per width, got {self.widths=}, "
                                 f"{self.depths=}")
        elif self.kind != "vit" and not (len(self.depths) == len(self.num_heads) == 4):
            raise ValueError(f"hierarchical encoders need 4 stages, got {self.depths=}, {self.num_heads=}")


class ConvMixer(nn.Module):
    """Depthwise k x k conv token mixer on channels-last input (the conv encoder's 'attention')."""

    def __init__(self, dim: int, kernel: int):
        super().__init__()
        self.dw = nn.Conv2d(dim, dim, kernel, padding=kernel // 2, groups=dim)
        self.pw = nn.Linear(dim, dim)

    def forward(self, x):
        return self.pw(self.dw(x.permute(0, 3, 1, 2)).permute(0, 2, 3, 1))


class Block(nn.Module):
    """Pre-norm residual block: x + mix(LN(x)), then x + MLP(LN(x)); (B, H, W, C) in and out."""

    def __init__(self, dim: int, mixer: nn.Module, mlp_ratio: float, drop_path: float):
        super().__init__()
        self.norm1 = nn.LayerNorm(dim)
        self.mixer = mixer
        self.norm2 = nn.LayerNorm(dim)
        self.mlp = Mlp(dim, int(dim * mlp_ratio))
        self.drop_path = DropPath(drop_path)

    def forward(self, x):
        x = x + self.drop_path(self.mixer(self.norm1(x)))
        return x + self.drop_path(self.mlp(self.norm2(x)))


def make_mixer(cfg: EncoderConfig, dim: int, heads: int, stage: int, index: int) -> nn.Module:
    if cfg.kind == "conv":
        return ConvMixer(dim, cfg.kernel)
    if cfg.kind == "nat":
        return Attention2d(dim, heads, Pattern("neighborhood", kernel=cfg.kernel), backend=cfg.attn_backend)
    if cfg.kind == "dinat":  # DiNAT alternates plain and dilated neighbourhoods
        d = cfg.dilations[stage] if index % 2 else 1
        return Attention2d(dim, heads, Pattern("dilated" if d > 1 else "neighborhood", kernel=cfg.kernel, dilation=d),
                           backend=cfg.attn_backend)
    if cfg.kind == "swin":  # Swin alternates plain and shifted windows
        return Attention2d(dim, heads, Pattern("window", window=cfg.window, shift=cfg.window // 2 if index % 2 else 0),
                           backend=cfg.attn_backend)
    return Attention2d(dim, heads, "global", backend=cfg.attn_backend)


class HierarchicalEncoder(nn.Module):
    """Four stages at 1/4, 1/8, 1/16, 1/32; channels C, 2C, 4C, 8C."""

    def __init__(self, cfg: EncoderConfig):
        super().__init__()
        self.cfg = cfg
        dims = [cfg.embed_dim * 2 ** i for i in range(4)]
        for d, h in zip(dims, cfg.num_heads):
            if cfg.kind != "conv" and d % h:
                raise ValueError(f"stage channels must be divisible by heads, got {dims=}, {cfg.num_heads=}")
        dpr = torch.linspace(0, cfg.drop_path, sum(cfg.depths)).tolist()  # per-block drop path
        self.tokenizer = ConvTokenizer(cfg.in_chans, dims[0])
        self.downsamplers = nn.ModuleList([Downsampler(dims[i], dims[i + 1]) for i in range(3)])
        self.stages, self.norms = nn.ModuleList(), nn.ModuleList()
        k = 0
        for s, (depth, dim, heads) in enumerate(zip(cfg.depths, dims, cfg.num_heads)):
            blocks = [Block(dim, make_mixer(cfg, dim, heads, s, i), cfg.mlp_ratio, dpr[k + i]) for i in range(depth)]
            self.stages.append(nn.Sequential(*blocks))
            self.norms.append(nn.LayerNorm(dim))
            k += depth
        self.feature_info = [{"channels": d, "reduction": 4 * 2 ** i} for i, d in enumerate(dims)]

    def forward(self, x):
        feats = []
        x = self.tokenizer(x)  # (B, H/4, W/4, C)
        for s, (stage, norm) in enumerate(zip(self.stages, self.norms)):
            if s:
                x = self.downsamplers[s - 1](x)  # (B, H/2, W/2, 2C)
            x = stage(x)
            feats.append(norm(x).permute(0, 3, 1, 2).contiguous())  # (B, C_s, H/r_s, W/r_s)
        return feats


class ViTEncoder(nn.Module):
    """Isotropic ViT with learned position embeddings (interpolated to other input sizes)."""

    def __init__(self, cfg: EncoderConfig, image_size: int):
        super().__init__()
        self.cfg = cfg
        depth, heads, dim = cfg.depths[0], cfg.num_heads[0], cfg.embed_dim
        if depth < 4:
            raise ValueError(f"vit needs at least 4 blocks to return 4 features, got {cfg.depths=}")
        self.patch = PatchEmbed(cfg.in_chans, dim, cfg.patch)
        g = image_size // cfg.patch
        self.pos = nn.Parameter(torch.zeros(1, g, g, dim))
        nn.init.trunc_normal_(self.pos, std=0.02)
        dpr = torch.linspace(0, cfg.drop_path, depth).tolist()
        self.blocks = nn.ModuleList([Block(dim, Attention2d(dim, heads, "global"), cfg.mlp_ratio, dpr[i])
                                     for i in range(depth)])
        self.out_index = [depth * (i + 1) // 4 - 1 for i in range(4)]  # e.g. 2, 5, 8, 11 of 12
        self.norms = nn.ModuleList([nn.LayerNorm(dim) for _ in range(4)])
        self.feature_info = [{"channels": dim, "reduction": cfg.patch} for _ in range(4)]

    def forward(self, x):
        x = self.patch(x)  # (B, h, w, C)
        pos = self.pos
        if pos.shape[1:3] != x.shape[1:3]:
            pos = nn.functional.interpolate(pos.permute(0, 3, 1, 2), size=x.shape[1:3], mode="bilinear",
                                            align_corners=False).permute(0, 2, 3, 1)
        x = x + pos
        feats, j = [], 0
        for i, blk in enumerate(self.blocks):
            x = blk(x)
            if i in self.out_index:
                feats.append(self.norms[j](x).permute(0, 3, 1, 2).contiguous())  # (B, C, h, w)
                j += 1
        return feats


class DSConvEncoder(nn.Module):
    """Stage 0: a 3x3 conv stem of stride ``stem_stride`` (+ depthwise-separable blocks); stage
    s > 0: a stride-2 depthwise-separable block then ``depths[s] - 1`` more. Channels-first.
    Nothing runs at full resolution with the default stride 2 (on this CPU a full-resolution
    layer of 16 channels costs about as much as a whole 1/4-resolution stage)."""

    def __init__(self, cfg: EncoderConfig):
        super().__init__()
        self.cfg = cfg
        w = cfg.widths
        stages = []
        for s, (depth, width) in enumerate(zip(cfg.depths, w)):
            first = (ConvBNReLU(cfg.in_chans, width, 3, stride=cfg.stem_stride) if s == 0
                     else DSConv(w[s - 1], width, stride=2))
            stages.append(nn.Sequential(first, *[DSConv(width, width) for _ in range(depth - 1)]))
        self.stages = nn.ModuleList(stages)
        self.feature_info = [{"channels": c, "reduction": cfg.stem_stride * 2 ** s} for s, c in enumerate(w)]

    def forward(self, x):
        feats = []
        for stage in self.stages:
            x = stage(x)  # (B, C_s, H/2^s, W/2^s)
            feats.append(x)
        return feats


def build_encoder(cfg: EncoderConfig, image_size: int) -> nn.Module:
    if cfg.kind == "vit":
        return ViTEncoder(cfg, image_size)
    return DSConvEncoder(cfg) if cfg.kind == "dsconv" else HierarchicalEncoder(cfg)
