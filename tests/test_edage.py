"""EDaGe-PP: every label valid, C2 paths, deterministic across workers, resumable, shardable, verifiable."""

import json
import shutil

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.ndimage import label

from ppnet.data.dataset import GenerateJob, generate_dataset, merge_datasets, verify_dataset, _run_chunk, CHUNK
from ppnet.data.edage import EdageConfig, edage_sample as generate_sample, generate_pieces, tighten_path
from ppnet.render import tube_mask
from ppnet.validity import check_path


@given(seed=st.integers(0, 2**31 - 1), index=st.integers(0, 10**6), c=st.sampled_from([1.0, 3.0, 0.5]))
def test_every_label_is_valid(seed, index, c):
    s = generate_sample(seed, index, EdageConfig(clearance=c, image_size=96))
    chk = check_path(s.problem, s.path)
    assert chk.valid, chk.reason
    assert abs(chk.cost - s.problem.extra["cost"]) < 1e-9
    # the space mask is exactly the tube, and no obstacle pixel lies in it
    assert np.array_equal(s.space, tube_mask(s.path, c, 50.0, 96))
    assert not np.any((s.image.sum(axis=2) == 0) & s.space)
    _, n = label(s.waypoints, structure=np.ones((3, 3)))
    assert n == 1


@given(seed=st.integers(0, 2**31 - 1), index=st.integers(0, 10**6))
def test_untightened_paths_are_valid_too(seed, index):
    s = generate_sample(seed, index, EdageConfig(tighten=False, image_size=64))
    assert check_path(s.problem, s.path).valid


def test_path_has_continuous_tangent_and_curvature():
    cfg = EdageConfig()
    for seed in range(20):
        pieces = generate_pieces(np.random.default_rng(seed), cfg)
        for p, q in zip(pieces[:-1], pieces[1:]):
            L = p.L
            d1 = p.k0 * L + 3 * p.w3 * L**2 + 4 * p.w4 * L**3
            d2 = p.k0 + 6 * p.w3 * L + 12 * p.w4 * L**2
            end_xy = p.points(2)[-1]
            np.testing.assert_allclose(end_xy, q.origin, atol=1e-12)  # continuous position
            assert abs(p.heading + np.arctan(d1) - q.heading) < 1e-12  # continuous tangent
            assert abs(d2 / (1 + d1 * d1) ** 1.5 - q.k0) < 1e-12  # continuous curvature


def test_tightening_never_lengthens():
    for i in range(30):
        loose = generate_sample(3, i, EdageConfig(tighten=False, image_size=64))
        P = np.asarray(loose.path)
        T = tighten_path(P, loose.problem.circles, 1.0)
        assert loose.problem.extra["cost"] >= np.sum(np.hypot(*np.diff(T, axis=0).T)) - 1e-9


def test_same_seed_same_bytes_and_different_seeds_differ():
    a = generate_sample(11, 5, EdageConfig(image_size=64))
    b = generate_sample(11, 5, EdageConfig(image_size=64))
    c = generate_sample(12, 5, EdageConfig(image_size=64))
    assert np.array_equal(a.image, b.image) and a.problem.to_dict() == b.problem.to_dict()
    assert not np.array_equal(a.image, c.image)


def _tree_bytes(root):
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def test_workers_resume_and_shards_give_identical_datasets(tmp_path):
    cfg = EdageConfig(image_size=64)
    count = CHUNK * 2 + 17
    one = GenerateJob(tmp_path / "one", cfg, seed=5, count=count)
    generate_dataset(one, workers=1, progress=False)
    two = GenerateJob(tmp_path / "two", cfg, seed=5, count=count)
    generate_dataset(two, workers=2, progress=False)
    ref = _tree_bytes(tmp_path / "one")
    assert ref == _tree_bytes(tmp_path / "two")
    assert len(ref) == 3 * count + 2

    # interrupted run: one chunk finished, another half-written (its record never landed)
    res = GenerateJob(tmp_path / "res", cfg, seed=5, count=count)
    (tmp_path / "res").mkdir()
    (tmp_path / "res" / "manifest.json").write_text(json.dumps(res.manifest(), indent=2, sort_keys=True) + "\n")
    _run_chunk((str(tmp_path / "res"), cfg.to_dict(), 5, CHUNK, 2 * CHUNK))
    f = tmp_path / "res" / "samples" / "0000" / "0000003_space.png"
    f.parent.mkdir(parents=True, exist_ok=True)
    f.write_bytes(b"garbage")
    summary = generate_dataset(res, workers=1, progress=False)
    assert summary["skipped"] == CHUNK
    assert _tree_bytes(tmp_path / "res") == ref

    # shards + merge
    shards = []
    for k in range(3):
        job = GenerateJob(tmp_path / f"s{k}", cfg, seed=5, count=count, shard=(k, 3))
        generate_dataset(job, progress=False)
        shards.append(tmp_path / f"s{k}")
    merge_datasets(tmp_path / "merged", shards[::-1])
    assert _tree_bytes(tmp_path / "merged") == ref
    with pytest.raises(ValueError, match="tile|missing"):
        merge_datasets(tmp_path / "m2", shards[:2])

    # a different request into the same folder is refused
    with pytest.raises(ValueError, match="different dataset"):
        generate_dataset(GenerateJob(tmp_path / "one", cfg, seed=6, count=count), progress=False)


def test_verify_finds_defects(tmp_path):
    cfg = EdageConfig(image_size=64)
    root = tmp_path / "ds"
    generate_dataset(GenerateJob(root, cfg, seed=1, count=6), progress=False)
    n, errs = verify_dataset(root, progress=False)
    assert n == 6 and errs == []
    recs = [json.loads(x) for x in (root / "problems.jsonl").read_text().splitlines()]
    recs[2]["path"][1] = [recs[2]["circles"][0][0], recs[2]["circles"][0][1]] if recs[2]["circles"] else [-1, -1]
    recs[4]["start"] = [recs[4]["start"][0] + 0.5, recs[4]["start"][1]]
    (root / "problems.jsonl").write_text("".join(json.dumps(r) + "\n" for r in recs))
    shutil.copy(root / recs[0]["files"]["space"], root / recs[1]["files"]["space"])
    n, errs = verify_dataset(root, progress=False)
    text = "\n".join(errs)
    assert "problem 2" in text and "problem 4" in text and "problem 1: space mask" in text


def test_cli_generate_verify_show(tmp_path, capsys):
    from ppnet.cli import main

    out = tmp_path / "d"
    assert main(["generate", "--out", str(out), "--count", "4", "--image-size", "64", "--quiet",
                 "--clearance", "3"]) == 0
    assert main(["verify", str(out), "--quiet"]) == 0
    assert main(["show", "--dir", str(out), "--out", str(tmp_path / "f.png"), "--count", "4"]) == 0
    assert (tmp_path / "f.png").stat().st_size > 1000
    man = json.loads((out / "manifest.json").read_text())
    assert man["seed"] == 0 and man["count"] == 4 and man["config"]["clearance"] == 3.0
    assert man["generator"].startswith("edage-pp")


@given(seed=st.integers(0, 2**31 - 1), index=st.integers(0, 10**6), c=st.sampled_from([1.0, 3.0]))
def test_mixed_obstacle_labels_are_valid_on_the_raster(seed, index, c):
    s = generate_sample(seed, index, EdageConfig(clearance=c, obstacles="mixed", image_size=128))
    assert s.problem.circles is None and s.problem.grid.shape == (128, 128)
    chk = check_path(s.problem, s.path)  # GridChecker on the sample's own obstacle raster
    assert chk.valid, chk.reason
    assert not np.any(s.problem.grid & s.space)


def test_mixed_dataset_verifies(tmp_path):
    root = tmp_path / "m"
    generate_dataset(GenerateJob(root, EdageConfig(obstacles="mixed", image_size=64), seed=2, count=5),
                     progress=False)
    rec = json.loads((root / "problems.jsonl").read_text().splitlines()[0])
    assert rec["map"] == rec["files"]["map"]
    assert verify_dataset(root, progress=False) == (5, [])
