"""Decoders of SpaceSegNet. Each takes the encoder's ``feature_info`` and returns logits at the
resolution of the finest feature (the segnet resizes them to the input).

- :class:`UPerHead`: pyramid pooling (1, 2, 3, 6) on the last stage + FPN over all stages,
  fused at the finest stride (UPerNet).
- :class:`PUPHead`: SETR's progressive upsampling from the last stage (conv + x2 upsampling).
- :class:`UNetHead`: U-Net decoder: upsample, concatenate the skip of the same level, 1x1 fuse,
  depthwise-separable block, down to the finest feature (the real-time presets).
- :class:`FCNHead`: the auxiliary head (one stage, conv -> classifier).
"""

from __future__ import annotations

import math

import torch
import torch.nn as nn

from ppnet.nn.layers import ConvBNReLU, DSConv, resize


class PPM(nn.Module):
    """Pyramid pooling: average-pool to s x s for each scale, 1x1 conv, upsample back."""

    def __init__(self, cin: int, channels: int, scales=(1, 2, 3, 6)):
        super().__init__()
        self.branches = nn.ModuleList([nn.Sequential(nn.AdaptiveAvgPool2d(s), ConvBNReLU(cin, channels, 1))
                                       for s in scales])

    def forward(self, x):
        return [resize(b(x), x.shape[-2:]) for b in self.branches]  # each (B, ch, h, w)


class UPerHead(nn.Module):
    def __init__(self, feature_info: list[dict], channels: int, num_classes: int,
                 pool_scales=(1, 2, 3, 6), dropout: float = 0.1):
        super().__init__()
        cins = [f["channels"] for f in feature_info]
        self.ppm = PPM(cins[-1], channels, pool_scales)
        self.bottleneck = ConvBNReLU(cins[-1] + len(pool_scales) * channels, channels, 3)
        self.lateral = nn.ModuleList([ConvBNReLU(c, channels, 1) for c in cins[:-1]])
        self.fpn = nn.ModuleList([ConvBNReLU(channels, channels, 3) for _ in cins[:-1]])
        self.fuse = ConvBNReLU(len(cins) * channels, channels, 3)
        self.drop = nn.Dropout2d(dropout)
        self.cls = nn.Conv2d(channels, num_classes, 1)

    def forward(self, feats):
        top = self.bottleneck(torch.cat([feats[-1]] + self.ppm(feats[-1]), 1))  # (B, ch, H/32, W/32)
        lat = [l(f) for l, f in zip(self.lateral, feats[:-1])] + [top]
        for i in range(len(lat) - 1, 0, -1):  # top-down pathway
            lat[i - 1] = lat[i - 1] + resize(lat[i], lat[i - 1].shape[-2:])
        outs = [fpn(l) for fpn, l in zip(self.fpn, lat[:-1])] + [top]
        size = outs[0].shape[-2:]
        x = self.fuse(torch.cat([resize(o, size) for o in outs], 1))  # (B, ch, H/4, W/4)
        return self.cls(self.drop(x))  # (B, K, H/4, W/4)


class PUPHead(nn.Module):
    """Progressive upsampling: ``num_up`` x (3x3 conv + x2); default log2(reduction of last stage)."""

    def __init__(self, feature_info: list[dict], channels: int, num_classes: int, num_up: int | None = None,
                 dropout: float = 0.1):
        super().__init__()
        red = feature_info[-1]["reduction"]
        self.num_up = num_up if num_up is not None else int(round(math.log2(red)))
        cin = feature_info[-1]["channels"]
        self.convs = nn.ModuleList([ConvBNReLU(cin if i == 0 else channels, channels, 3) for i in range(self.num_up)])
        self.drop = nn.Dropout2d(dropout)
        self.cls = nn.Conv2d(channels, num_classes, 1)

    def forward(self, feats):
        x = feats[-1]  # (B, C, H/r, W/r)
        for conv in self.convs:
            x = conv(x)
            x = nn.functional.interpolate(x, scale_factor=2, mode="bilinear", align_corners=False)
        return self.cls(self.drop(x))  # (B, K, H*2^n/r, W*2^n/r)


class UNetHead(nn.Module):
    """Top-down over all stages: a 2x2 stride-2 transposed conv to the next finer level, plus
    that level's skip (1x1-projected when wider than ``channels``), then a depthwise-separable
    block. Level i has min(C_i, ``channels``) channels; every stage must halve the previous."""

    def __init__(self, feature_info: list[dict], channels: int, num_classes: int, dropout: float = 0.0):
        super().__init__()
        cins = [f["channels"] for f in feature_info]
        reds = [f["reduction"] for f in feature_info]
        if any(b != 2 * a for a, b in zip(reds, reds[1:])):
            raise ValueError(f"unet needs stages at successive halvings, got reductions {reds}")
        outs = [min(c, channels) for c in cins]
        self.top = ConvBNReLU(cins[-1], outs[-1], 1) if outs[-1] != cins[-1] else nn.Identity()
        self.lateral = nn.ModuleList([ConvBNReLU(cins[i], outs[i], 1) if outs[i] != cins[i] else nn.Identity()
                                      for i in range(len(cins) - 1)])
        self.up = nn.ModuleList([nn.ConvTranspose2d(outs[i + 1], outs[i], 2, stride=2) for i in range(len(cins) - 1)])
        self.blocks = nn.ModuleList([DSConv(outs[i], outs[i]) for i in range(len(cins) - 1)])
        self.drop = nn.Dropout2d(dropout)
        self.cls = nn.Conv2d(outs[0], num_classes, 1)

    def forward(self, feats):
        x = self.top(feats[-1])  # (B, ch, H/r, W/r)
        for i in range(len(feats) - 2, -1, -1):
            x = self.blocks[i](self.up[i](x) + self.lateral[i](feats[i]))  # (B, ch_i, H/r_i, W/r_i)
        return self.cls(self.drop(x))  # (B, K, H/r_0, W/r_0)


class FCNHead(nn.Module):
    """Auxiliary head on one stage: 3x3 conv -> dropout -> classifier."""

    def __init__(self, feature_info: list[dict], stage: int, channels: int, num_classes: int, dropout: float = 0.1):
        super().__init__()
        self.stage = stage
        self.conv = ConvBNReLU(feature_info[stage]["channels"], channels, 3)
        self.drop = nn.Dropout2d(dropout)
        self.cls = nn.Conv2d(channels, num_classes, 1)

    def forward(self, feats):
        return self.cls(self.drop(self.conv(feats[self.stage])))  # (B, K, H/r, W/r)


DECODERS = {"uper": UPerHead, "pup": PUPHead, "unet": UNetHead}


def build_decoder(kind: str, feature_info, channels: int, num_classes: int) -> nn.Module:
    if kind not in DECODERS:
        raise ValueError(f"unknown decoder {kind!r}; valid: {', '.join(DECODERS)}")
    return DECODERS[kind](feature_info, channels, num_classes)
