"""EDaGe-PP: every label valid, C2 paths, deterministic across workers, resumable, shardable, verifiable."""

import json
import math
import shutil

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.ndimage import label

from ppnet.data.dataset import GenerateJob, generate_dataset, merge_datasets, verify_dataset, _run_chunk, CHUNK
from ppnet.data.edage import EdageConfig, edage_sample as generate_sample, generate_pieces, tighten_path
from ppnet.render import tube_mask
from ppnet.geometry.validity import check_path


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


# ---------------------------------------------------------------- tighten_path against brute force

def _point_seg(p, a, b):
    """Distance from point p to segment ab (plain floats: a reference independent of ppnet.geometry)."""
    abx, aby, apx, apy = b[0] - a[0], b[1] - a[1], p[0] - a[0], p[1] - a[1]
    L2 = abx * abx + aby * aby
    t = 0.0 if L2 == 0 else min(max((apx * abx + apy * aby) / L2, 0.0), 1.0)
    return math.hypot(apx - t * abx, apy - t * aby)


def _cross(o, a, b):
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def _seg_quad(a, b, quad):
    """Distance from segment ab to a convex quadrilateral (0 when they meet)."""
    def inside(p):
        s = [_cross(quad[k], quad[(k + 1) % 4], p) for k in range(4)]
        return min(s) >= 0 or max(s) <= 0

    if inside(a) or inside(b):
        return 0.0
    d = math.inf
    for k in range(4):
        c, e = quad[k], quad[(k + 1) % 4]
        if _cross(a, b, c) * _cross(a, b, e) < 0 and _cross(c, e, a) * _cross(c, e, b) < 0:
            return 0.0  # proper crossing
        d = min(d, _point_seg(a, c, e), _point_seg(b, c, e), _point_seg(c, a, b), _point_seg(e, a, b))
    return d


def _chord_ok(a, b, circles, quads, c):
    """The DP's edge rule, written out: the chord keeps c (+ the 1e-6 margin) from everything."""
    return (all(_point_seg(o[:2], a, b) - o[2] >= c + 1e-6 for o in circles)
            and all(_seg_quad(a, b, q) >= c + 1e-6 for q in quads))


def _brute_force(V, circles, quads, c, own_edges):
    """Shortest chain V[0] -> V[-1] through any subset of V (in order): every subset enumerated."""
    V, circles, quads = V.tolist(), circles.tolist(), quads.tolist()
    n, best, best_chain = len(V), math.inf, None
    ok = {(i, j): (own_edges and j == i + 1) or _chord_ok(V[i], V[j], circles, quads, c)
          for i in range(n) for j in range(i + 1, n)}
    length = {e: math.dist(V[e[0]], V[e[1]]) for e in ok}
    for mask in range(2 ** max(n - 2, 0)):
        chain = [0] + [k + 1 for k in range(n - 2) if mask >> k & 1] + [n - 1]
        edges = list(zip(chain[:-1], chain[1:]))
        if all(ok[e] for e in edges):
            cost = sum(length[e] for e in edges)
            if cost < best:
                best, best_chain = cost, chain
    return best, best_chain


def _small_case(rng, c):
    """A random polyline (6-11 waypoints) and circles / squares kept only where they leave it
    c + margin free, as EDaGe-PP keeps its random obstacles: the polyline is valid."""
    k = int(rng.integers(6, 12))
    steps = rng.normal(0.0, 1.0, (k - 1, 2)) * 2.0 + np.array([2.0, 0.0])
    P = np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])
    circles = np.column_stack([rng.uniform(P.min(0) - 2, P.max(0) + 2, (12, 2)), rng.uniform(0.2, 1.5, 12)])
    circles = circles[[all(_point_seg(o[:2], P[i], P[i + 1]) - o[2] >= c + 1e-3 for i in range(k - 1))
                       for o in circles]]
    quads = np.zeros((0, 4, 2))
    if rng.random() < 0.5:
        ctr = rng.uniform(P.min(0), P.max(0), (4, 2))
        h = rng.uniform(0.2, 1.0, (4, 1, 1))
        quads = ctr[:, None, :] + h * np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=np.float64)
        quads = quads[[all(_seg_quad(P[i], P[i + 1], q) >= c + 1e-3 for i in range(k - 1)) for q in quads]]
    return P, circles, quads


def test_tighten_path_dp_equals_brute_force():
    rng = np.random.default_rng(20240611)
    c = 0.5
    blocked = fallback = 0
    for case in range(120):
        P, circles, quads = _small_case(rng, c)
        for stride in (1, 2, 3):
            T = tighten_path(P, circles, c, stride=stride, polys=quads)
            idx = np.unique(np.r_[np.arange(0, len(P), stride), len(P) - 1])
            best, chain = _brute_force(P[idx], circles, quads, c, own_edges=stride == 1)
            if chain is None:  # no chain through the sparse candidates: the DP reruns on all waypoints
                fallback += 1
                idx = np.arange(len(P))
                best, chain = _brute_force(P, circles, quads, c, own_edges=True)
            # the result is a chain of candidate waypoints, in order, from P[0] to P[-1]
            hits = [int(np.nonzero((P[idx] == t).all(axis=1))[0][0]) for t in T]
            assert hits[0] == 0 and hits[-1] == len(idx) - 1 and hits == sorted(set(hits)), (case, stride)
            # valid: every chord of the result is an edge of the reference rule (or one of P's own)
            for i, j in zip(hits[:-1], hits[1:]):
                assert (idx[j] == idx[i] + 1) or _chord_ok(P[idx[i]].tolist(), P[idx[j]].tolist(), circles.tolist(),
                                                           quads.tolist(), c), (case, stride)
            cost = float(np.sum(np.hypot(*np.diff(T, axis=0).T)))
            assert cost <= best + 1e-9, (case, stride, cost, best)  # no longer than the optimum
            assert cost <= float(np.sum(np.hypot(*np.diff(P, axis=0).T))) + 1e-9  # never longer than P
        blocked += not _chord_ok(P[0].tolist(), P[-1].tolist(), circles.tolist(), quads.tolist(), c)
    assert blocked >= 30  # the straight start-goal chord is blocked in many cases: real shortcut choices
    assert fallback >= 1  # and the stride-1 rerun is reached


def test_n_states_draws_several_state_spaces_per_path():
    """Alg. 1's n_I: samples of one group share the generated path (its smooth cost) and differ in
    placement and random obstacles; n_I = 1 is the one-path-per-sample generator, byte for byte."""
    cfg = EdageConfig(image_size=64, n_states=3)
    samples = [generate_sample(5, i, cfg) for i in range(6)]
    groups = [s.stats["path_group"] for s in samples]
    assert groups == [0, 0, 0, 1, 1, 1]
    smooth = [round(s.stats["smooth_cost"], 9) for s in samples]
    assert smooth[0] == smooth[1] == smooth[2] != smooth[3] == smooth[4] == smooth[5]
    assert len({s.image.tobytes() for s in samples}) == 6  # six different state spaces
    assert all(check_path(s.problem, s.path).valid for s in samples)
    one = EdageConfig(image_size=64)
    assert generate_sample(5, 4, one).image.tobytes() == generate_sample(5, 4, EdageConfig(image_size=64, n_states=1)).image.tobytes()
    with pytest.raises(ValueError, match="n_states"):
        EdageConfig(n_states=0)


def test_paper_labels_are_the_continuous_curvature_path_and_the_manifest_says_so(tmp_path):
    from ppnet.cli import main

    assert main(["generate", "--out", str(tmp_path / "p"), "--count", "4", "--image-size", "64", "--labels", "paper",
                 "--n-states", "2", "--quiet"]) == 0
    man = json.loads((tmp_path / "p" / "manifest.json").read_text())
    assert man["config"]["tighten"] is False and man["config"]["n_states"] == 2
    assert man["differs_from_paper"] == {} and man["not_stated_by_paper"] == {"n_states": 2}
    paper = generate_sample(0, 1, EdageConfig(image_size=64, tighten=False, n_states=2))
    assert paper.problem.extra["cost"] == pytest.approx(paper.stats["smooth_cost"])  # the label is the curve
    assert main(["generate", "--out", str(tmp_path / "t"), "--count", "2", "--image-size", "64", "--quiet"]) == 0
    man = json.loads((tmp_path / "t" / "manifest.json").read_text())
    assert man["differs_from_paper"] == {"tighten": {"here": True, "paper": False}}
