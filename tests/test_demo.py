"""``ppnet demo`` end to end (the README's main job): one fresh problem per shipped model and the
hand-made wall map, a figure each, a line each saying the cost; and its fallback without weights."""

import re

import pytest

from ppnet.cli import main
from ppnet.nn.zoo import shipped_cards


def _png(path) -> bool:
    return path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 5000


@pytest.mark.skipif(not shipped_cards(), reason="no shipped weights in this checkout")
def test_demo_plans_every_shipped_model_and_writes_its_figures(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--count", "1", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    models = sorted(n for n, c in shipped_cards().items() if c.get("default", True) is not False)
    assert len(lines) == 2 * len(models)  # a fresh problem and the hand-made map per model
    pattern = re.compile(r"^(\S+)\s+(\S+)\s+(cost (\d+\.\d+)|FAILED \(.+\))\s+(\d+\.\d) ms .* -> (\S+)$")
    solved = 0
    for line in lines:
        m = pattern.match(line)
        assert m, line
        name, pid, _, cost, _, fig = m.groups()
        assert name in models and pid in ("0", "hand-made-walls")
        assert fig == str(out / f"{name}_{pid}.png") and _png(out / f"{name}_{pid}.png")
        if cost is not None:
            solved += 1
            assert 30.0 < float(cost) < 45.0  # measured: 33.2 to 33.4 (problem 0), 37.9 to 38.9 (the walls)
    assert sorted(p.name for p in out.iterdir()) == sorted(f"{n}_{i}.png" for n in models for i in ("0", "hand-made-walls"))
    # measured: every model solves both (10 of 10 with the five shipped models); a margin of one
    assert solved >= len(lines) - 1, lines


def test_demo_without_weights_draws_samples(tmp_path, capsys, monkeypatch):
    import ppnet.nn.zoo as zoo

    monkeypatch.setattr(zoo, "shipped_cards", dict)
    out = tmp_path / "demo"
    assert main(["demo", "--count", "2", "--out", str(out)]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("no trained model is shipped")
    samples = [x for x in lines if " sample " in x]
    assert len(samples) == 4 and all(x.endswith("valid") and "INVALID" not in x for x in samples), samples
    assert _png(out / "edage_c1.png") and _png(out / "edage_c3.png")
