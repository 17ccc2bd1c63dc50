"""Held-out map suite: reachable, loadable map problems of every kind."""

import numpy as np

from ppnet.data.mapkind import KINDS, hand_made_walls, map_suite
from ppnet.planners.astar import AStarPlanner
from ppnet.problem import read_problems


def test_map_suite_is_reachable_and_reloads(tmp_path):
    recs = map_suite(tmp_path, per_kind=2, clearance=1.0, seed=3, n=128)
    probs = read_problems(tmp_path / "problems.jsonl")  # validates start/goal clearance
    assert len(probs) == len(recs) == 2 * len(KINDS)
    assert {p.id.split("_")[0] for p in probs} == set(KINDS)
    for p in probs:
        assert p.grid.shape == (128, 128) and p.grid.any()
        assert AStarPlanner().plan(p).success


def test_hand_made_map_matches_shipped_asset():
    from importlib.resources import files

    from ppnet.maps import load_map

    shipped = load_map(files("ppnet") / "assets" / "walls.png")
    assert np.array_equal(shipped, hand_made_walls(224))


def test_training_maps_are_valid_deterministic_and_verify(tmp_path):
    """obstacles="maps": A*-labelled training maps; labels re-check, same seed same bytes,
    ``verify`` passes, and the bug-trap start hint follows the rotation."""
    from ppnet.data.dataset import GenerateJob, generate_dataset, verify_dataset
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.data.mapkind import TRAIN_KINDS, training_map
    from ppnet.geometry.validity import check_path

    cfg = EdageConfig(clearance=1.0, image_size=64, obstacles="maps")
    kinds = set()
    for i in range(12):
        s = generate_sample(4, i, cfg)
        kinds.add(s.stats["kind"])
        assert s.problem.kind == "map" and check_path(s.problem, s.path).valid
        assert np.hypot(*(s.path[-1] - s.path[0])) >= 0.35 * 50 - 1e-9
        assert s.space[~s.problem.grid].sum() == s.space.sum()  # the tube is free
        again = generate_sample(4, i, cfg)
        assert np.array_equal(again.image, s.image) and np.array_equal(again.path, s.path)
    assert kinds <= set(TRAIN_KINDS) and len(kinds) >= 3
    for seed in range(20):  # the hint stays inside the (rotated) trap: blocked on 3 sides
        kind, grid, hint = training_map(np.random.default_rng(seed), 128, 1.0, 50.0)
        if kind == "bugtrap":
            r, c = int(hint[1] * 128), int(hint[0] * 128)
            sides = [grid[r, :c].any(), grid[r, c:].any(), grid[:r, c].any(), grid[r:, c].any()]
            assert sum(sides) >= 3, (seed, sides)
    root = tmp_path / "maps"
    generate_dataset(GenerateJob(root, cfg, seed=4, count=5), progress=False)
    n, errs = verify_dataset(root, progress=False)
    assert n == 5 and errs == []


def test_suite_extra_kinds_narrow_doorways_and_large_maps(tmp_path):
    from ppnet.data.mapkind import LARGE_SIZE, LARGE_WORLD, SUITE_KINDS, narrow

    assert SUITE_KINDS[:len(KINDS)] == KINDS  # the original kinds keep their seeds
    n, S, c = 256, 50.0, 1.0
    g = narrow(np.random.default_rng(3), n, c, S)
    # every gap in a full-length wall line is a doorway of 2c + 0.1 .. 0.6 units (pixel rounding aside)
    px = S / n
    rows = [r for r in range(n) if g[r].sum() > 0.5 * n]
    assert rows
    line = ~g[rows[0]]
    edges = np.flatnonzero(np.diff(np.concatenate([[0], line.astype(int), [0]])))
    widths = (edges[1::2] - edges[::2]) * px
    inner = [w for a, w in zip(edges[::2], widths) if a > 0 and a + w / px < n]
    assert inner and all(2 * c + 0.1 - 2 * px <= w <= 2 * c + 0.6 + 2 * px for w in inner)
    recs = map_suite(tmp_path, per_kind=1, clearance=1.0, seed=1, kinds=("narrow", "large_forest"))
    probs = {p.family: p for p in read_problems(tmp_path / "problems.jsonl")}
    assert len(recs) == 2 and probs["large_forest"].grid.shape == (LARGE_SIZE, LARGE_SIZE)
    assert probs["large_forest"].world_size == LARGE_WORLD and probs["narrow"].grid.shape == (256, 256)
