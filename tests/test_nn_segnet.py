"""SpaceSegNet: every encoder x decoder forwards, backpropagates and learns a tiny batch."""

from dataclasses import replace

import pytest
import torch

from ppnet.nn.encoders import EncoderConfig, build_encoder
from ppnet.nn.segnet import PRESETS, SegConfig, SpaceSegNet, get_preset

KINDS = ["nat", "dinat", "swin", "global", "conv", "vit"]


def tiny(kind: str, decoder: str) -> SegConfig:
    if kind == "vit":
        enc = EncoderConfig("vit", 32, (4,), (2,), 2.0, drop_path=0.0, patch=8)
    else:
        enc = EncoderConfig(kind, 16, (1, 2, 1, 1), (1, 2, 2, 4), 2.0, kernel=3, dilations=(2, 1, 1, 1),
                            window=4, drop_path=0.0)
    return SegConfig(enc, decoder, 16, aux_channels=16, image_size=64)


@pytest.mark.parametrize("decoder", ["uper", "pup"])
@pytest.mark.parametrize("kind", KINDS)
def test_forward_backward_learns(kind, decoder):
    torch.manual_seed(0)
    m = SpaceSegNet(tiny(kind, decoder))
    x = torch.rand(2, 3, 64, 64)
    y = (torch.rand(2, 64, 64) > 0.7).long()
    logits, loss = m(x, y)
    assert logits.shape == (2, 2, 64, 64)
    assert torch.isfinite(logits).all() and torch.isfinite(loss)
    opt = torch.optim.AdamW(m.parameters(), lr=3e-3)
    first = None
    for _ in range(8):
        _, loss = m(x, y)
        opt.zero_grad()
        loss.backward()
        assert all(torch.isfinite(p.grad).all() for p in m.parameters() if p.grad is not None)
        opt.step()
        first = first if first is not None else loss.item()
    m.eval()
    _, final = m(x, y)
    assert final.item() < first, (kind, decoder, first, final.item())


@pytest.mark.parametrize("kind", ["nat", "swin", "conv", "vit"])
def test_feature_info_matches_features(kind):
    cfg = tiny(kind, "uper").encoder
    enc = build_encoder(cfg, 64)
    feats = enc(torch.rand(1, 3, 64, 64))
    assert len(feats) == len(enc.feature_info) == 4
    for f, info in zip(feats, enc.feature_info):
        assert f.shape[1] == info["channels"]
        assert f.shape[-1] == 64 // info["reduction"]


def test_other_input_sizes():
    m = SpaceSegNet(PRESETS["nat-micro"]).eval()
    for n in (64, 96):
        assert m(torch.rand(1, 3, n, n))[0].shape == (1, 2, n, n)


def _params(name):
    return sum(p.numel() for p in SpaceSegNet(PRESETS[name]).parameters()) / 1e6


def test_paper_preset_is_91m_and_cpu_presets_small():
    assert abs(_params("paper") - 91.2) / 91.2 < 0.01  # Table II: NAT-UPerHead-64, 91.2 M
    for name in ("nat-mini", "conv-mini"):
        assert 1.0 < _params(name) < 3.5, name
    assert abs(_params("nat-mini") - _params("conv-mini")) / _params("nat-mini") < 0.1  # same size


@pytest.mark.slow
def test_preset_sizes_match_paper_tables():
    # counts are the paper's Table I/II within 2 % (Swin: 3.4 %, patch merging replaced)
    expect = {"nat-b-uper128": 93.4, "nat-b-uper256": 100.1, "nat-b-uper512": 123.2, "nat-b-pup512": 104.1,
              "dinat-b-pup512": 104.1, "vit-b-pup512": 98.2, "swin-b-pup512": 102.1}
    for name, m_params in expect.items():
        n = _params(name)
        assert abs(n - m_params) / m_params < (0.04 if name.startswith("swin") else 0.02), (name, n)


def test_unknown_preset_lists_valid_names():
    with pytest.raises(ValueError, match="nat-mini"):
        get_preset("nat-huge")


def test_config_roundtrip_and_unknown_keys():
    c = PRESETS["nat-mini"]
    assert SegConfig.from_dict(c.to_dict()) == c
    with pytest.raises(ValueError, match="bogus"):
        SegConfig.from_dict({**c.to_dict(), "bogus": 1})


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper", "swin-b-pup512", "dinat-b-pup512", "vit-b-pup512"])
def test_base_presets_forward_224(name):
    m = SpaceSegNet(PRESETS[name]).eval()
    with torch.no_grad():
        out, _ = m(torch.rand(1, 3, 224, 224))
    assert out.shape == (1, 2, 224, 224) and torch.isfinite(out).all()


TABLE1_MINI = ["vit-mini-pup", "swin-mini-pup", "nat-mini-pup", "dinat-mini-pup"]
TABLE2_MINI = ["nat-mini-uper64", "nat-mini-uper128", "nat-mini-uper256", "nat-mini-uper512", "nat-mini-pup512"]
HEAVY_MINI = {"nat-mini-uper256", "nat-mini-uper512", "nat-mini-pup512"}  # 1-4 s a pass at 96-128 px


@pytest.mark.parametrize("name", TABLE1_MINI + TABLE2_MINI)
def test_study_presets_train_at_64(name):
    torch.manual_seed(0)
    m = SpaceSegNet(PRESETS[name])
    x = torch.rand(2, 3, 64, 64)
    y = (torch.rand(2, 64, 64) > 0.7).long()
    logits, loss = m(x, y)
    assert logits.shape == (2, 2, 64, 64)
    assert torch.isfinite(logits).all() and torch.isfinite(loss)
    loss.backward()
    unused = {k for k, p in m.named_parameters() if p.grad is None}
    # PUP reads the last stage and the FCN aux head stage 3: the first two stage norms get no gradient
    assert unused <= ({f"encoder.norms.{i}.{w}" for i in (0, 1) for w in ("weight", "bias")}
                      if PRESETS[name].decoder == "pup" else set()), unused
    assert all(torch.isfinite(p.grad).all() for p in m.parameters() if p.grad is not None), name


@pytest.mark.parametrize("size", [96, 128])
@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in HEAVY_MINI else n
                                  for n in TABLE1_MINI + TABLE2_MINI])
def test_study_presets_run_at_96_and_128(name, size):
    """The study's image sides: ViT's patch 8 and Swin's window 8 work at each (a window of 8 on
    a 12-token side at 96 px is 8 + 4)."""
    m = SpaceSegNet(replace(PRESETS[name], image_size=size)).eval()
    with torch.no_grad():
        out, _ = m(torch.rand(1, 3, size, size))
    assert out.shape == (1, 2, size, size) and torch.isfinite(out).all()


def test_study_presets_equal_budget():
    """Table I minis within 3 % of one another (the paper's equal-parameter comparison);
    Table II: the decoders on one encoder, uper64 being nat-mini itself."""
    sizes = {n: _params(n) for n in TABLE1_MINI}
    assert all(1.0 < v < 3.0 for v in sizes.values()), sizes
    assert max(sizes.values()) / min(sizes.values()) < 1.03, sizes
    assert PRESETS["nat-mini-uper64"] == PRESETS["nat-mini"]
    assert all(PRESETS[n].encoder == PRESETS["nat-mini-pup"].encoder for n in TABLE2_MINI)
    assert [PRESETS[n].decoder_channels for n in TABLE2_MINI] == [64, 128, 256, 512, 512]
    assert PRESETS["nat-mini-pup512"].decoder == "pup" and PRESETS["nat-mini-pup"].decoder_channels == 64


def test_gmacs_count_the_attention_matmuls():
    """count_flops adds Q K^T and A V at each pattern's keys per query; torch's counter alone
    sees none of it (NAT and conv presets of one shape used to print the same GMACs)."""
    from ppnet.nn.checkpoint import count_flops

    nat, conv = SpaceSegNet(PRESETS["nat-mini"]).eval(), SpaceSegNet(PRESETS["conv-mini"]).eval()
    assert count_flops(nat, 128) > count_flops(conv, 128)

    def net(kind):
        enc = EncoderConfig(kind, 16, (1, 1, 1, 1), (1, 2, 2, 4), 2.0, kernel=3, window=4, drop_path=0.0)
        return SpaceSegNet(SegConfig(enc, "uper", 16, aux_channels=16, image_size=64)).eval()

    # by hand at 64 px: stage sides 16, 8, 4, 2 (1/4 .. 1/32), channels 16, 32, 64, 128, one block
    # each; MACs of the two matmuls = 2 x tokens x keys x channels
    sides, chans = (16, 8, 4, 2), (16, 32, 64, 128)
    hand = {"nat": sum(2 * s * s * min(3, s) ** 2 * c for s, c in zip(sides, chans)),  # 3 x 3 neighbourhood
            "swin": sum(2 * s * s * min(4, s) ** 2 * c for s, c in zip(sides, chans)),  # 4 x 4 windows
            "global": sum(2 * s * s * (s * s) * c for s, c in zip(sides, chans))}  # every token
    assert hand["nat"] == 133_120
    for kind, macs in hand.items():
        m = net(kind)
        assert count_flops(m, 64) - count_flops(m, 64, attention=False) == 2 * macs, kind
    # same linear layers: the difference between two patterns is the attention alone
    assert count_flops(net("global"), 64) - count_flops(net("nat"), 64) == 2 * (hand["global"] - hand["nat"])
