"""Masked-SDPA attention patterns vs slow loop-based references (and NATTEN where it runs)."""

import math

import numpy as np
import pytest
import torch

from ppnet.nn.attention import Attention2d, Pattern, attention_mask, neighborhood_1d, window_1d

torch.manual_seed(0)


def _heads(mod, x):
    B, H, W, C = x.shape
    nh = mod.num_heads
    q, k, v = mod.qkv(x).reshape(B, H, W, 3, nh, C // nh).unbind(3)  # each (B, H, W, nh, hs)
    return q, k, v


def _lattice_window(n, k, d, i):
    """Keys of query i along one axis, written from NATTEN's definition, one index at a time."""
    lattice = list(range(i % d, n, d))
    pos = lattice.index(i)
    start = max(0, pos - k // 2)
    start = min(start, len(lattice) - k)
    return lattice[start:start + k]


def loop_neighborhood(mod, x, k, d):
    q, kk, v = _heads(mod, x)
    B, H, W, nh, hs = q.shape
    out = torch.zeros_like(q)
    for i in range(H):
        for j in range(W):
            rows, cols = _lattice_window(H, k, d, i), _lattice_window(W, k, d, j)
            keys = kk[:, rows][:, :, cols].reshape(B, -1, nh, hs)  # (B, k*k, nh, hs)
            vals = v[:, rows][:, :, cols].reshape(B, -1, nh, hs)
            s = torch.einsum("bhd,bkhd->bhk", q[:, i, j], keys) / math.sqrt(hs)
            out[:, i, j] = torch.einsum("bhk,bkhd->bhd", s.softmax(-1), vals)
    return mod.proj(out.reshape(B, H, W, nh * hs))


def loop_swin(mod, x, w, s):
    """Swin: cyclic roll by -s, w x w windows, region mask from the three slices, roll back."""
    q, kk, v = _heads(mod, x)
    B, H, W, nh, hs = q.shape
    region = torch.zeros(H, W, dtype=torch.long)
    if s:
        cnt = 0
        for hsl in (slice(0, -w), slice(-w, -s), slice(-s, None)):
            for wsl in (slice(0, -w), slice(-w, -s), slice(-s, None)):
                region[hsl, wsl] = cnt
                cnt += 1
    q, kk, v = (torch.roll(t, (-s, -s), (1, 2)) for t in (q, kk, v))
    out = torch.zeros_like(q)
    for wi in range(0, H, w):
        for wj in range(0, W, w):
            qs = q[:, wi:wi + w, wj:wj + w].reshape(B, -1, nh, hs)
            ks = kk[:, wi:wi + w, wj:wj + w].reshape(B, -1, nh, hs)
            vs = v[:, wi:wi + w, wj:wj + w].reshape(B, -1, nh, hs)
            reg = region[wi:wi + w, wj:wj + w].reshape(-1)
            sc = torch.einsum("bqhd,bkhd->bhqk", qs, ks) / math.sqrt(hs)
            sc = sc.masked_fill(reg[:, None] != reg[None, :], float("-inf"))
            o = torch.einsum("bhqk,bkhd->bqhd", sc.softmax(-1), vs)
            out[:, wi:wi + w, wj:wj + w] = o.reshape(B, w, w, nh, hs)
    out = torch.roll(out, (s, s), (1, 2))
    return mod.proj(out.reshape(B, H, W, nh * hs))


def loop_global(mod, x):
    q, kk, v = _heads(mod, x)
    B, H, W, nh, hs = q.shape
    q, kk, v = (t.reshape(B, H * W, nh, hs) for t in (q, kk, v))
    sc = torch.einsum("bqhd,bkhd->bhqk", q, kk) / math.sqrt(hs)
    o = torch.einsum("bhqk,bkhd->bqhd", sc.softmax(-1), v)
    return mod.proj(o.reshape(B, H, W, nh * hs))


@pytest.mark.parametrize("H,W,k,d", [(9, 11, 7, 1), (12, 12, 3, 1), (14, 13, 3, 2), (16, 16, 5, 3), (7, 7, 7, 1)])
def test_neighborhood_matches_loop(H, W, k, d):
    pattern = "dilated" if d > 1 else "neighborhood"
    mod = Attention2d(16, 2, Pattern(pattern, kernel=k, dilation=d), backend="sdpa").double()
    x = torch.randn(2, H, W, 16, dtype=torch.float64)
    assert torch.allclose(mod(x), loop_neighborhood(mod, x, k, d), atol=1e-10)


@pytest.mark.parametrize("n,w,s", [(8, 4, 0), (8, 4, 2), (14, 7, 3), (12, 4, 1)])
def test_swin_matches_loop(n, w, s):
    mod = Attention2d(16, 4, Pattern("window", window=w, shift=s), backend="sdpa").double()
    x = torch.randn(2, n, n, 16, dtype=torch.float64)
    assert torch.allclose(mod(x), loop_swin(mod, x, w, s), atol=1e-10)


def test_global_matches_loop():
    mod = Attention2d(24, 3, "global").double()
    x = torch.randn(1, 5, 6, 24, dtype=torch.float64)
    assert torch.allclose(mod(x), loop_global(mod, x), atol=1e-10)


def test_every_query_sees_exactly_k_squared_keys_at_borders():
    m = attention_mask("neighborhood", 10, 10, kernel=7)
    assert m.shape == (100, 100)
    assert torch.all(m.sum(1) == 49)
    # corner query (0, 0): window clamped to rows/cols 0..6
    corner = m[0].reshape(10, 10)
    assert corner[:7, :7].all() and not corner[7:].any() and not corner[:, 7:].any()


def test_1d_masks_known_values():
    # n=10, k=3, d=2: index 0 -> lattice 0,2,4,.. clamped -> {0,2,4}; index 9 -> {5,7,9}
    m = neighborhood_1d(10, 3, 2)
    assert np.flatnonzero(m[0]).tolist() == [0, 2, 4]
    assert np.flatnonzero(m[9]).tolist() == [5, 7, 9]
    assert np.flatnonzero(m[4]).tolist() == [2, 4, 6]
    w = window_1d(8, 4, 2)  # rolled by -2: windows {2,3,4,5} and {6,7 | 0,1} split by region
    assert np.flatnonzero(w[2]).tolist() == [2, 3, 4, 5]
    assert np.flatnonzero(w[6]).tolist() == [6, 7]
    assert np.flatnonzero(w[0]).tolist() == [0, 1]


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="dim=10, num_heads=3"):
        Attention2d(10, 3)
    with pytest.raises(ValueError, match="valid"):
        Attention2d(16, 2, "sparse")
    with pytest.raises(ValueError, match="too large"):
        neighborhood_1d(5, 7, 1)


def test_backward_runs_through_mask():
    mod = Attention2d(16, 2, Pattern("neighborhood", kernel=3))
    x = torch.randn(2, 8, 8, 16, requires_grad=True)
    mod(x).sum().backward()
    assert x.grad is not None and torch.isfinite(x.grad).all() and x.grad.abs().sum() > 0


@pytest.mark.gpu
@pytest.mark.parametrize("d", [1, 2])
def test_natten_agrees_with_sdpa(d):
    pytest.importorskip("natten")
    if not torch.cuda.is_available():
        pytest.skip("needs CUDA")
    pattern = "dilated" if d > 1 else "neighborhood"
    mod = Attention2d(64, 2, Pattern(pattern, kernel=7, dilation=d)).cuda()
    x = torch.randn(2, 20, 18, 64, device="cuda")
    mod.backend = "natten"
    a = mod(x)
    mod.backend = "sdpa"
    b = mod(x)
    assert torch.allclose(a, b, atol=1e-4), (a - b).abs().max()


def test_a_pattern_by_name_is_that_pattern_with_its_default_sizes():
    """``Attention2d(dim, heads, "window")`` is ``Pattern("window")``: same sizes, same output."""
    a = Attention2d(16, 2, "window").double()
    b = Attention2d(16, 2, Pattern("window", kernel=7, dilation=1, window=7, shift=0)).double()
    b.load_state_dict(a.state_dict())
    assert (a.kernel, a.dilation, a.window, a.shift) == (b.kernel, b.dilation, b.window, b.shift) == (7, 1, 7, 0)
    x = torch.randn(1, 9, 9, 16, dtype=torch.float64)
    assert torch.equal(a(x), b(x))
    with pytest.raises(ValueError, match="valid"):
        Attention2d(16, 2, Pattern("sparse"))
