"""WaypointGenNet and the data pipeline."""

import numpy as np
import pytest
import torch

from ppnet.nn.data import DataConfig, OnlineSamples, ResumableSampler, graded_target
from ppnet.nn.gennet import PRESETS, GenConfig, WaypointGenNet, get_preset


def test_gennet_shapes_and_learns():
    torch.manual_seed(0)
    m = WaypointGenNet(PRESETS["gen-micro"])
    x = (torch.rand(2, 1, 64, 64) > 0.5).float()
    y = torch.rand(2, 64, 64)
    logits, loss = m(x, y)
    assert logits.shape == (2, 64, 64) and torch.isfinite(loss)
    opt = torch.optim.AdamW(m.parameters(), lr=3e-3)
    first = loss.item()
    for _ in range(10):
        _, loss = m(x, y)
        opt.zero_grad()
        loss.backward()
        opt.step()
    m.eval()
    assert m(x, y)[1].item() < first
    assert m(torch.rand(1, 1, 96, 96))[0].shape == (1, 96, 96)  # other sizes: pos-embedding interpolated


def test_gennet_config_checks():
    with pytest.raises(ValueError, match="num_heads"):
        GenConfig(widths=(8, 16, 20), num_heads=3)
    with pytest.raises(ValueError, match="gen-mini"):
        get_preset("nope")
    assert GenConfig.from_dict(PRESETS["paper"].to_dict()) == PRESETS["paper"]


def test_graded_target_peaks_on_path():
    wp = np.zeros((20, 20), bool)
    wp[10, 2:18] = True
    t = graded_target(wp, 2.0)
    assert np.all(t[10, 2:18] == 1.0)
    assert t[12, 10] == pytest.approx(np.exp(-4 / 8))
    assert np.all(np.diff(t[10:, 10]) < 0)  # strictly falls off the path


def test_online_samples_are_pure_and_consistent():
    cfg = DataConfig(image_size=64)
    ds = OnlineSamples(cfg)
    a, b = ds[3], ds[3]
    assert torch.equal(a["image"], b["image"]) and torch.equal(a["target"], b["target"])
    assert a["image"].shape == (3, 64, 64) and a["space"].dtype == torch.int64
    assert a["space"].sum() > 0
    # the reference path lies inside the path space: target peak pixels are space pixels
    assert bool((a["space"][a["target"] == 1.0] == 1).all())


def test_sampler_positions_resume_and_shard():
    full = list(ResumableSampler(10, 4, 0, 5, finite=False))
    assert full == list(range(20))
    assert list(ResumableSampler(10, 4, 2, 5, finite=False)) == full[8:]
    r0 = list(ResumableSampler(10, 2, 0, 2, rank=0, world=2, finite=False))
    r1 = list(ResumableSampler(10, 2, 0, 2, rank=1, world=2, finite=False))
    assert sorted(r0 + r1) == list(range(8)) and not set(r0) & set(r1)
    fin = list(ResumableSampler(10, 5, 0, 4, seed=1))  # two epochs of a 10-sample dataset
    assert sorted(fin[:10]) == list(range(10)) and sorted(fin[10:]) == list(range(10))
    assert list(ResumableSampler(10, 5, 3, 4, seed=1)) == fin[15:]
