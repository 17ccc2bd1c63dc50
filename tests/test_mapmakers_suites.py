"""Held-out map suite: reachable, loadable map problems of every kind."""

import numpy as np

from ppnet.data.mapmakers import KINDS, hand_made_walls

from ppnet.data.mapsuites import map_suite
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
    from ppnet.data.dataset import GenerateJob, generate_dataset, read_manifest, verify_dataset
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.data.maptraining import TRAIN_KINDS, training_map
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
    assert read_manifest(root)["generator"] == "map-kind-astar/1"  # grid-A*-labelled: not EDaGe-PP


def test_suite_extra_kinds_narrow_doorways_and_large_maps(tmp_path):
    from ppnet.data.mapmakers import narrow
    from ppnet.data.mapsuites import LARGE_SIZE, LARGE_WORLD, SUITE_KINDS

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


def _doorways(g: np.ndarray, px: float) -> list[list[float]]:
    """Widths (world units) of the free runs inside each full wall line of a rooms map (the
    lines are the rows / columns more than a quarter blocked; the middle one of each wall)."""
    out = []
    for grid in (g, g.T):  # horizontal walls are rows; vertical walls rows of the transpose
        full = np.flatnonzero(grid.sum(axis=1) > 0.25 * grid.shape[1])
        assert len(full), "no wall line"
        for group in np.split(full, np.flatnonzero(np.diff(full) > 1) + 1):
            line = ~grid[group[len(group) // 2]]
            edges = np.flatnonzero(np.diff(np.concatenate([[0], line.astype(int), [0]])))
            out.append([float(w) * px for w in edges[1::2] - edges[::2]])
    return out


def test_scaled_maps_are_seeded_at_the_suite_scale_with_wide_enough_doorways():
    from ppnet.data.mapsuites import SCALING_DOOR, SCALING_KINDS, SCALING_PX, scaled_map

    for kind in SCALING_KINDS:
        for side in (128, 320, 512):
            g, S = scaled_map(kind, np.random.default_rng([4, side]), side, 1.0)
            again, _ = scaled_map(kind, np.random.default_rng([4, side]), side, 1.0)
            assert g.shape == (side, side) and g.dtype == bool and 0.01 < g.mean() < 0.3, (kind, side)
            assert S == side * 50 / 256 == side * SCALING_PX
            assert np.array_equal(g, again)  # same seed, same bytes
    for c in (1.0, 3.0):
        for side in (128, 512):
            g, S = scaled_map("rooms", np.random.default_rng(side), side, c)
            walls = _doorways(g, S / side)
            k = len(walls) // 2 + 1  # rooms per side: k - 1 walls each way
            assert k >= max(2, round(side / 256 * 2)), (side, k)
            for widths in walls:  # one doorway per wall between two rooms: k runs per wall line
                assert len(widths) == k, (c, side, widths)
                assert all(2 * c + SCALING_DOOR[0] <= w <= 2 * c + SCALING_DOOR[1] + S / side for w in widths), widths


def test_scaling_suite_is_reachable_far_apart_and_reloads(tmp_path):
    from ppnet.data.mapsuites import SCALING_KINDS, scaling_suite

    probs = scaling_suite(tmp_path, sides=(128,), per_kind=1, clearance=1.0, seed=2, progress=False)
    again = read_problems(tmp_path / "problems.jsonl")
    assert [p.id for p in probs] == [p.id for p in again] == [f"{k}_128_000" for k in SCALING_KINDS]
    for p, q in zip(probs, again):
        assert np.array_equal(p.grid, q.grid) and p.start == q.start and p.goal == q.goal
        assert q.family == p.id.split("_")[0] and q.extra["side"] == 128 and q.world_size == 25.0
        assert np.hypot(*np.subtract(q.goal, q.start)) >= 0.4 * q.world_size
        assert AStarPlanner().plan(q).success
    same = scaling_suite(None, sides=(128,), per_kind=1, clearance=1.0, seed=2, progress=False)
    assert all(np.array_equal(p.grid, q.grid) and p.start == q.start for p, q in zip(probs, same))


def test_draw_ends_keeps_its_clearance_distance_and_rng_order():
    """Both ends are clear by the clearance and far enough apart; the rng is drawn as documented:
    the points, then the hint's chance only below 1, then the goal only when it is random."""
    from ppnet.data.mapmakers import EndsRule, draw_ends
    from ppnet.geometry.validity import GridChecker

    grid = np.zeros((64, 64), dtype=bool)
    grid[20:44, 30:34] = True
    S, c = 50.0, 1.0
    for rule, draws in ((EndsRule(), 0), (EndsRule(hint_p=0.5), 1), (EndsRule(far=0.35, random_goal=True), 1),
                        (EndsRule(points=300, hint_p=0.8, random_goal=True), 2)):
        rng = np.random.default_rng(3)
        s, g = draw_ends(rng, grid, S, c, rule, hint=(0.1, 0.1))
        assert GridChecker(grid, S, c).points_valid(np.array([s, g])).all()
        assert np.hypot(*(g - s)) >= rule.far * S
        ref = np.random.default_rng(3)
        ref.uniform(0, S, (rule.points, 2))
        for _ in range(draws):  # the hint's chance (a float), the goal (a small integer): one 64-bit draw each
            ref.random()
        assert rng.random() == ref.random(), rule  # the same stream position afterwards
    full = np.ones((64, 64), dtype=bool)
    assert draw_ends(np.random.default_rng(0), full, S, c) is None  # no free point: None, not an IndexError
