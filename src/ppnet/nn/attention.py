"""Attention over a 2D token grid: one module, four patterns, one place for fast kernels.

The four encoders of the paper's Table I differ only in *which* tokens a query may attend to:

- ``global``: every token (ViT).
- ``window``: non-overlapping w x w windows, optionally shifted by s with Swin's region mask
  (tokens that wrapped around the border do not attend to each other).
- ``neighborhood``: the k x k neighbourhood of NAT with NATTEN's clamped borders: near an edge
  the window slides inwards so that every query sees exactly k x k keys.
- ``dilated``: the same with dilation d (DiNAT): keys on the query's residue lattice
  (i mod d), the window clamped within that lattice.

All four are a boolean mask for ``F.scaled_dot_product_attention``; every pattern is separable
(mask2d[(i, j), (i', j')] = row[i, i'] & col[j, j']), so only the two 1D masks are computed.
The mask backend trains on CPU; where NATTEN is installed and the tensors are on CUDA, the
neighbourhood patterns use ``natten.functional.na2d`` instead (``backend="auto"``). That is the
only import of a third-party attention kernel in ppnet.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

PATTERNS = ("global", "window", "neighborhood", "dilated")


# ----------------------------------------------------------------------------- 1D masks


def neighborhood_1d(n: int, kernel: int, dilation: int = 1) -> np.ndarray:
    """(n, n) bool: key j is in query i's clamped (dilated) neighbourhood, NATTEN semantics."""
    if kernel * dilation > n:
        raise ValueError(f"neighbourhood too large: {kernel=} x {dilation=} for a length of {n}")
    i = np.arange(n)
    r = i % dilation  # residue lattice of each index
    g = i // dilation  # position within the lattice
    size = (n - r + dilation - 1) // dilation  # lattice length for each residue
    start = np.minimum(np.maximum(g - kernel // 2, 0), size - kernel)  # slide inwards at borders
    gj, rj = g[None, :], r[None, :]
    return (rj == r[:, None]) & (gj >= start[:, None]) & (gj < start[:, None] + kernel)


def window_1d(n: int, window: int, shift: int = 0) -> np.ndarray:
    """(n, n) bool: same (shifted) window and same Swin region; shift 0 = plain windows."""
    i = np.arange(n)
    p = (i - shift) % n  # position after Swin's cyclic roll by -shift
    win = p // window
    if shift:
        region = (p >= n - window).astype(np.int64) + (p >= n - shift)  # Swin's three slices
    else:
        region = np.zeros_like(p)
    return (win[:, None] == win[None, :]) & (region[:, None] == region[None, :])


@functools.lru_cache(maxsize=64)
def _mask_np(pattern: str, H: int, W: int, kernel: int, dilation: int, window: int, shift: int):
    """The mask as a numpy array (cached: a cached torch tensor could be a tracer's fake)."""
    if pattern == "global":
        return None
    if pattern == "window":
        wh, ww = min(window, H), min(window, W)
        sh = shift if H > window else 0  # Swin: no shift when the map fits one window
        sw = shift if W > window else 0
        mh, mw = window_1d(H, wh, sh), window_1d(W, ww, sw)
    elif pattern in ("neighborhood", "dilated"):
        d = dilation if pattern == "dilated" else 1
        dh, dw = fit_dilation(H, kernel, d), fit_dilation(W, kernel, d)
        mh = neighborhood_1d(H, min(kernel, H), dh)
        mw = neighborhood_1d(W, min(kernel, W), dw)
    else:
        raise ValueError(f"unknown attention pattern {pattern!r}; valid: {', '.join(PATTERNS)}")
    m = (mh[:, None, :, None] & mw[None, :, None, :]).reshape(H * W, H * W)  # (HW, HW)
    m.flags.writeable = False
    return m


def fit_dilation(n: int, kernel: int, dilation: int) -> int:
    """Largest dilation <= ``dilation`` with kernel * dilation <= n (DiNAT's rule on small maps)."""
    return max(1, min(dilation, n // max(kernel, 1)))


_DEVICE_MASKS: dict = {}  # (args, device) -> mask on that device, filled outside tracing only


def attention_mask(pattern: str, H: int, W: int, kernel: int = 7, dilation: int = 1,
                   window: int = 7, shift: int = 0, device=None) -> torch.Tensor | None:
    """(H*W, H*W) bool mask (True = may attend) for ``pattern`` on an H x W grid; None = global."""
    args = (pattern, H, W, kernel, dilation, window, shift)
    m = _mask_np(*args)
    if m is None:
        return None
    device = torch.device(device or "cpu")
    tracing = torch.compiler.is_compiling() or torch.compiler.is_exporting()
    if device.type == "cpu" or tracing:
        import warnings

        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # read-only array: torch never writes to a mask
            return torch.from_numpy(m).to(device)
    key = args + (str(device),)
    if key not in _DEVICE_MASKS:
        _DEVICE_MASKS[key] = torch.from_numpy(m.copy()).to(device)
    return _DEVICE_MASKS[key]


def keys_per_query(pattern: str, H: int, W: int, kernel: int = 7, window: int = 7) -> int:
    """Keys each query attends to on an H x W grid, as a kernel that skips masked pairs computes
    them (NATTEN, Swin's windows): k x k for the (dilated) neighbourhood, window x window for
    Swin (masked pairs of shifted windows included, as Swin computes them), H x W for global.
    The masked-SDPA backend computes all H x W pairs; this is the count of the method itself."""
    if pattern == "global":
        return H * W
    if pattern == "window":
        return min(window, H) * min(window, W)
    if pattern in ("neighborhood", "dilated"):
        return min(kernel, H) * min(kernel, W)
    raise ValueError(f"unknown attention pattern {pattern!r}; valid: {', '.join(PATTERNS)}")


# ----------------------------------------------------------------------------- fast kernel


def _natten_na2d():
    try:
        from natten.functional import na2d  # optional, CUDA only
    except Exception:  # not installed, or built without a usable backend
        return None
    return na2d


# ----------------------------------------------------------------------------- the module


@dataclass(frozen=True)
class Pattern:
    """Which tokens a query may attend to: one of :data:`PATTERNS` and its sizes."""

    name: str = "neighborhood"  # one of PATTERNS
    kernel: int = 7  # neighborhood / dilated: side k of the k x k neighbourhood
    dilation: int = 1  # dilated: d (DiNAT), fitted to small maps (fit_dilation)
    window: int = 7  # window: side w of Swin's windows
    shift: int = 0  # window: Swin's shift s (0: plain windows)


class Attention2d(nn.Module):
    """Multi-head self-attention over (B, H, W, C) with a :class:`Pattern` (or the name of one,
    with its default sizes).

    ``backend``: "auto" (NATTEN for neighbourhood patterns on CUDA when installed, else masked
    SDPA), "sdpa" (always the mask), "natten" (require it).
    """

    def __init__(self, dim: int, num_heads: int, pattern: Pattern | str = Pattern(), qkv_bias: bool = True,
                 attn_drop: float = 0.0, proj_drop: float = 0.0, backend: str = "auto"):
        super().__init__()
        pattern = Pattern(pattern) if isinstance(pattern, str) else pattern
        if dim % num_heads:
            raise ValueError(f"dim must be divisible by num_heads, got {dim=}, {num_heads=}")
        if pattern.name not in PATTERNS:
            raise ValueError(f"unknown attention pattern {pattern.name!r}; valid: {', '.join(PATTERNS)}")
        if backend not in ("auto", "sdpa", "natten"):
            raise ValueError(f"unknown attention backend {backend!r}; valid: auto, sdpa, natten")
        self.dim, self.num_heads, self.pattern = dim, num_heads, pattern.name
        self.kernel, self.dilation = pattern.kernel, pattern.dilation
        self.window, self.shift = pattern.window, pattern.shift
        self.backend = backend
        self.attn_drop = attn_drop
        self.qkv = nn.Linear(dim, 3 * dim, bias=qkv_bias)
        self.proj = nn.Linear(dim, dim)
        self.proj_drop = nn.Dropout(proj_drop)

    def _use_natten(self, x) -> bool:
        if self.pattern not in ("neighborhood", "dilated") or self.backend == "sdpa":
            return False
        if self.backend == "natten":
            if _natten_na2d() is None:
                raise RuntimeError("backend='natten' but natten.functional.na2d is not importable")
            return True
        return x.is_cuda and _natten_na2d() is not None and not torch.onnx.is_in_onnx_export()

    def forward(self, x):
        B, H, W, C = x.shape
        nh, hs = self.num_heads, C // self.num_heads
        qkv = self.qkv(x).reshape(B, H, W, 3, nh, hs)  # (B, H, W, 3, nh, hs)
        drop = self.attn_drop if self.training else 0.0
        if self._use_natten(x):
            d = self.dilation if self.pattern == "dilated" else 1
            k = (min(self.kernel, H), min(self.kernel, W))
            dil = (fit_dilation(H, k[0], d), fit_dilation(W, k[1], d))
            q, kk, v = qkv.unbind(3)  # each (B, H, W, nh, hs)
            y = _natten_na2d()(q, kk, v, kernel_size=k, dilation=dil)  # (B, H, W, nh, hs)
            y = y.reshape(B, H, W, C)
        else:
            q, kk, v = qkv.reshape(B, H * W, 3, nh, hs).permute(2, 0, 3, 1, 4)  # each (B, nh, HW, hs)
            mask = attention_mask(self.pattern, H, W, self.kernel, self.dilation, self.window,
                                  self.shift, device=x.device)
            y = F.scaled_dot_product_attention(q, kk, v, attn_mask=mask, dropout_p=drop)  # (B, nh, HW, hs)
            y = y.transpose(1, 2).reshape(B, H, W, C)
        return self.proj_drop(self.proj(y))

    def attention_macs(self, B: int, H: int, W: int) -> int:
        """Multiply-accumulates of the two attention matmuls (Q K^T and A V) on a (B, H, W, C)
        input: 2 x B x H W x keys x C (every head: keys x head size per query, twice)."""
        return 2 * B * H * W * keys_per_query(self.pattern, H, W, self.kernel, self.window) * self.dim

    def extra_repr(self) -> str:
        return (f"dim={self.dim}, heads={self.num_heads}, pattern={self.pattern}, kernel={self.kernel}, "
                f"dilation={self.dilation}, window={self.window}, shift={self.shift}")
