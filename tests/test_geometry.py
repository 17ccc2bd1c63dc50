"""Reference tests of the geometry layer's compiled parts: the one grid search against a plain
Dijkstra, the line-of-sight field against the exact checker, pull-taut against a plain numpy
version of its rule (and: never longer, never invalid)."""

import numpy as np
import pytest

from ppnet.geometry.fields import los_field_many, visible
from ppnet.geometry.paths import PULL_STEPS, pull_taut, shortcut
from ppnet.geometry.search import corridor_search, reference_search, search, seeded_search
from ppnet.geometry.validity import CircleChecker, GridChecker, path_length
from ppnet.problem import Problem


def _path_cost(flat, n1, pen, seeds, seed_costs, goals, goal_costs):
    """Cost of a flat-index cell path under the search's rules."""
    cost = dict(zip(seeds, seed_costs))[flat[0]] + dict(zip(goals, goal_costs))[flat[-1]]
    for u, v in zip(flat[:-1], flat[1:]):
        (r0, c0), (r1, c1) = divmod(int(u), n1), divmod(int(v), n1)
        cost += np.hypot(r1 - r0, c1 - c0) * pen[r1, c1]
    return cost


@pytest.mark.parametrize("conn", [8, 16])
def test_grid_search_matches_dijkstra(conn):
    rng = np.random.default_rng(0)
    for trial in range(40):
        n0, n1 = rng.integers(5, 14, 2)
        free = rng.random((n0, n1)) > 0.3
        pen = 1.0 + 3.0 * rng.random((n0, n1)) * (trial % 2)  # plain and weighted cost maps
        cells = np.flatnonzero(free)
        if len(cells) < 4:
            continue
        seeds = rng.choice(cells, 2, replace=False)
        goals = rng.choice(cells, 1 + trial % 3, replace=False)
        aim = divmod(int(goals[0]), n1)
        sc = rng.random(2)
        # exit costs at least each goal cell's heuristic distance to the aimed-at cell: then the
        # heuristic is admissible and the search exact (grid A*'s goal joins are close to this)
        dr, dc = np.abs(np.array([divmod(int(g), n1) for g in goals]) - aim).T
        h = np.hypot(dr, dc) if conn == 16 else np.maximum(dr, dc) + (np.sqrt(2) - 1) * np.minimum(dr, dc)
        gc = h + rng.random(len(goals))
        want = reference_search(free, seeds, sc, goals, gc, pen, conn)
        got = search(free, (seeds, sc), (goals, gc), aim, pen, conn, stats=(st := {}))
        if not np.isfinite(want):
            assert got is None
            continue
        assert got is not None and st["cost"] == pytest.approx(want, rel=1e-9)
        assert got[0] in seeds and got[-1] in goals and free.flat[got].all()
        assert _path_cost(got, n1, pen, list(seeds), sc, list(goals), gc) == pytest.approx(want, rel=1e-9)


def test_corridor_search_allows_its_end_cells_and_refuses_gaps():
    m = np.zeros((5, 9), bool)
    m[2, 1:8] = True
    rc = corridor_search(m, (2, 0), (2, 8))  # end cells outside the mask are allowed
    assert rc[:, 0].tolist() == [2] * 9 and rc[:, 1].tolist() == list(range(9))
    m[2, 4] = False
    assert corridor_search(m, (2, 0), (2, 8)) is None


def test_seeded_search_joins_points_through_visible_centres():
    free = np.ones((10, 10), bool)
    free[:8, 5] = False  # a wall with a gap at the bottom
    chk = CircleChecker(np.zeros((0, 3)), 10.0, 0.1)
    path = seeded_search(free, (1.0, 1.0), (9.0, 1.0), 10.0, 8, chk)
    assert path[0].tolist() == [1.0, 1.0] and path[-1].tolist() == [9.0, 1.0]
    assert path[:, 1].max() > 8.0  # goes round through the gap


def _random_map(rng, n=64):
    g = np.zeros((n, n), bool)
    for _ in range(6):
        r, c = rng.integers(0, n - 8, 2)
        h, w = rng.integers(2, 12, 2)
        g[r:r + h, c:c + w] = True
    return g


def test_los_field_is_conservative():
    """A segment the field calls visible keeps the clearance by the exact grid checker."""
    rng = np.random.default_rng(1)
    seen = 0
    for _ in range(8):
        chk = GridChecker(_random_map(rng), 50.0, 1.0)
        A, B = rng.uniform(0, 50, (300, 2)), rng.uniform(0, 50, (300, 2))
        vis = los_field_many(chk.centre_clearance(chk.n), 50.0, 1.0, A, B)
        exact = chk.segments_valid(A, B)
        assert not (vis & ~exact).any()
        seen += vis.sum()
        assert vis.sum() >= 0.6 * exact.sum()  # and not uselessly so
    assert seen > 100


def _pull_taut_reference(path, checker, passes=4, tol=1e-3):
    """The rule of pull_taut in plain numpy (every candidate tested), as it was before it was
    compiled."""
    P = np.asarray(path, dtype=np.float64).copy()
    ts = np.asarray(PULL_STEPS)[:, None]
    k = 3 * len(PULL_STEPS)
    for _ in range(passes):
        gain, i = 0.0, 1
        while i < len(P) - 1:
            a, v, b = P[i - 1], P[i], P[i + 1]
            ab = b - a
            L2 = float(ab @ ab)
            t = 0.0 if L2 == 0 else min(max(float((v - a) @ ab) / L2, 0.0), 1.0)
            cand = np.concatenate([v + ts * (tgt - v) for tgt in (a + t * ab, a, b)])
            A = np.concatenate([np.broadcast_to(a, (k, 2)), cand, a[None]])
            B = np.concatenate([cand, np.broadcast_to(b, (k, 2)), b[None]])
            valid = visible(checker, A, B)
            old = np.hypot(*(v - a)) + np.hypot(*(b - v))
            if valid[-1]:
                P = np.delete(P, i, axis=0)
                gain += old - np.sqrt(L2)
                continue
            new = np.hypot(*(cand - a).T) + np.hypot(*(b - cand).T)
            good = valid[:k] & valid[k:2 * k] & (new < old - 1e-9)
            if good.any():
                j = int(np.argmin(np.where(good, new, np.inf)))
                P[i] = cand[j]
                gain += old - new[j]
            i += 1
        if gain <= tol * path_length(P):
            break
    return P


def _valid_grid_path(rng, chk, n_cells=64):
    """A valid cell path between two free points (A* on the safe cells), or None."""
    from ppnet.geometry.fields import move_margin

    px = chk.world_size / n_cells
    free = chk.centre_clearance(n_cells) >= chk.clearance + move_margin(px, 8, chk.clearance)
    for _ in range(20):
        s, g = rng.uniform(2, 48, (2, 2))
        if not chk.points_valid(np.array([s, g])).all():
            continue
        path = seeded_search(free, s, g, chk.world_size, 8, chk)
        if path is not None and chk.check_path(path).valid:
            return path
    return None


def test_pull_taut_matches_reference_never_longer_never_invalid():
    rng = np.random.default_rng(2)
    done = 0
    for trial in range(30):
        if trial % 2:
            circles = np.column_stack([rng.uniform(8, 42, (6, 2)), rng.uniform(2, 6, 6)])
            chk = CircleChecker(circles, 50.0, 1.0)
            grid = GridChecker(np.zeros((64, 64), bool), 50.0, 1.0)  # for the cell path only
            from ppnet.render import circles_grid

            grid = GridChecker(circles_grid(circles, 50.0, 256), 50.0, 1.0)
            path = _valid_grid_path(rng, grid)
            if path is None or not chk.check_path(path).valid:
                continue
        else:
            chk = GridChecker(_random_map(rng), 50.0, 1.0)
            path = _valid_grid_path(rng, chk)
            if path is None:
                continue
        for P in (path, shortcut(path, chk)):
            if len(P) < 3:
                continue
            got = pull_taut(P, chk)
            np.testing.assert_allclose(got, _pull_taut_reference(P, chk), atol=1e-12)
            assert path_length(got) <= path_length(P) + 1e-9
            assert chk.check_path(got).valid
            assert got[0].tolist() == P[0].tolist() and got[-1].tolist() == P[-1].tolist()
            done += 1
    assert done >= 10


def test_pull_taut_shortens_a_detour():
    chk = CircleChecker(np.array([[25.0, 25.0, 5.0]]), 50.0, 1.0)
    P = np.array([[5.0, 25.0], [5.0, 40.0], [25.0, 40.0], [45.0, 40.0], [45.0, 25.0]])
    assert chk.check_path(P).valid
    got = pull_taut(P, chk)
    assert chk.check_path(got).valid
    assert path_length(got) < path_length(P) - 10.0  # the corners come down towards the circle
    assert len(got) <= len(P)


def test_plan_problem_fixture_is_valid():  # the shapes the other tests rely on
    p = Problem("t", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, circles=np.array([[25.0, 25.0, 5.0]]))
    assert p.kind == "circles"
    q = Problem("m", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, grid=np.zeros((8, 8), bool))
    assert q.kind == "map"


def test_problem_tensor_is_the_problem_image_over_255():
    from ppnet.render import circles_grid, problem_image, problem_tensor

    rng = np.random.default_rng(3)
    for n in (64, 96, 127):
        circles = np.column_stack([rng.uniform(0, 50, (9, 2)), rng.uniform(0.2, 6, 9)])
        grid = circles_grid(circles, 50.0, n)
        s, g = rng.uniform(0, 50, (2, 2))
        img = problem_image(grid, s, g, 50.0)
        np.testing.assert_array_equal(problem_tensor(grid, s, g, 50.0), img.transpose(2, 0, 1) / np.float32(255))


def test_circles_grid_matches_dense_centre_test():
    from ppnet.render import circles_grid

    rng = np.random.default_rng(4)
    for n in (32, 100):
        circles = np.column_stack([rng.uniform(-3, 53, (12, 2)), rng.uniform(0.1, 8, 12)])
        ctr = (np.arange(n) + 0.5) * (50.0 / n)
        X, Y = np.meshgrid(ctr, ctr)
        dense = ((X[None] - circles[:, 0, None, None]) ** 2 + (Y[None] - circles[:, 1, None, None]) ** 2
                 <= circles[:, 2, None, None] ** 2).any(0)
        np.testing.assert_array_equal(circles_grid(circles, 50.0, n), dense)


def test_compiled_shortcut_matches_the_checker_rule():
    """The compiled circle-world shortcut keeps the same vertices as the rule written with the
    checker's vectorised segment test."""
    from ppnet.render import circles_grid

    rng = np.random.default_rng(5)
    done = 0
    for _ in range(20):
        circles = np.column_stack([rng.uniform(8, 42, (8, 2)), rng.uniform(1, 5, 8)])
        chk = CircleChecker(circles, 50.0, 1.0)
        path = _valid_grid_path(rng, GridChecker(circles_grid(circles, 50.0, 256), 50.0, 1.0))
        if path is None:
            continue
        out, i = [0], 0
        while i < len(path) - 1:
            ok = np.nonzero(chk.segments_valid(np.broadcast_to(path[i], path[i + 1:].shape), path[i + 1:]))[0]
            i = i + 1 + int(ok[-1]) if len(ok) else i + 1
            out.append(i)
        np.testing.assert_array_equal(shortcut(path, chk), path[out])
        done += 1
    assert done >= 5


def test_compiled_sight_test_is_the_checkers_for_every_segment():
    """_segment_ok on a circle world (first violating circle ends it, far circles skipped by their
    bounding box) answers as CircleChecker.segments_valid (the minimum over every circle), also for
    segments that pass a circle at the clearance itself, leave the world or have zero length."""
    from ppnet.geometry.paths import _segment_ok, circle_obstacles

    rng = np.random.default_rng(8)
    for trial in range(40):
        circles = np.column_stack([rng.uniform(0, 50, (12, 2)), rng.uniform(0.3, 5, 12)])
        c = float(rng.uniform(0.2, 3.0))
        chk = CircleChecker(circles, 50.0, c)
        obs = circle_obstacles(circles, c, 50.0)
        a = rng.uniform(-2, 52, (300, 2))
        b = a + rng.normal(0, 8, (300, 2))
        b[:10] = a[:10]  # zero length
        k = rng.integers(0, len(circles), 50)  # segments ending exactly at the clearance of a circle
        ang = rng.uniform(0, 2 * np.pi, 50)
        b[10:60] = circles[k, :2] + (circles[k, 2] + c)[:, None] * np.column_stack([np.cos(ang), np.sin(ang)])
        want = chk.segments_valid(a, b)
        got = np.array([_segment_ok(a[i, 0], a[i, 1], b[i, 0], b[i, 1], obs) for i in range(len(a))])
        np.testing.assert_array_equal(got, want)
    empty = circle_obstacles(np.zeros((0, 3)), 1.0, 50.0)
    assert _segment_ok(1.0, 1.0, 40.0, 30.0, empty) and not _segment_ok(1.0, 1.0, 60.0, 30.0, empty)


def test_centre_bound_is_a_lower_bound_of_the_obstacle_distance():
    rng = np.random.default_rng(6)
    for _ in range(5):
        g = _random_map(rng, 48)
        chk = GridChecker(g, 50.0, 1.0)
        b = chk.centre_bound()
        ctr = (np.arange(48) + 0.5) * chk.px
        X, Y = np.meshgrid(ctr, ctr)
        # brute force: distance from every centre to every blocked square
        rr, cc = np.nonzero(g)
        dx = np.maximum(np.abs(X.ravel()[:, None] - (cc + 0.5) * chk.px) - chk.px / 2, 0)
        dy = np.maximum(np.abs(Y.ravel()[:, None] - (rr + 0.5) * chk.px) - chk.px / 2, 0)
        true = np.hypot(dx, dy).min(1).reshape(48, 48)
        assert (b <= true + 1e-9).all() and (b >= true - chk.px).all()


def _densify_reference(P, step):
    """densify's numpy form, as it was before compiling."""
    P = np.asarray(P, dtype=np.float64).reshape(-1, 2)
    d = np.hypot(*np.diff(P, axis=0).T)
    k = np.maximum(np.ceil(d / step).astype(np.int64), 1)
    seg = np.repeat(np.arange(len(d)), k)
    t = (np.arange(k.sum()) - np.repeat(np.cumsum(k) - k, k)) / np.repeat(k, k)
    out = P[:-1][seg] + t[:, None] * (P[1:] - P[:-1])[seg]
    return np.vstack([out, P[-1:]])


def test_compiled_densify_matches_the_numpy_form():
    from ppnet.render import densify

    rng = np.random.default_rng(3)
    for _ in range(50):
        P = rng.uniform(0, 50, size=(int(rng.integers(2, 30)), 2))
        P[rng.integers(0, len(P))] = P[0]  # a repeated vertex: a zero-length segment
        step = float(rng.uniform(0.1, 5.0))
        got = densify(P, step)
        assert np.array_equal(got, _densify_reference(P, step))  # bit for bit
        assert np.all(np.hypot(*np.diff(got, axis=0).T) <= step + 1e-12)
    one = np.array([[1.0, 2.0]])
    assert np.array_equal(densify(one, 1.0), one)


def _repair_reference(path, checker, step, margin=0.05, iters=20):
    """The numpy loop of repair (all offending vertices at once), as it was before compiling."""
    from ppnet.render import densify

    P = densify(np.asarray(path, dtype=np.float64), step).copy()
    c, h = checker.clearance + margin, 0.25 * step
    ex, ey = np.array([h, 0.0]), np.array([0.0, h])
    for _ in range(iters):
        d = checker.point_clearance(P)
        bad = d < c
        bad[0] = bad[-1] = False
        if not bad.any():
            break
        Q = P[bad]
        g = np.stack([checker.point_clearance(Q + ex) - checker.point_clearance(Q - ex),
                      checker.point_clearance(Q + ey) - checker.point_clearance(Q - ey)], 1)
        norm = np.linalg.norm(g, axis=1, keepdims=True)
        g = np.where(norm > 1e-12, g / np.maximum(norm, 1e-12), 0.0)
        P[bad] = np.clip(Q + g * (c - d[bad])[:, None], 0.0, checker.world_size)
    return P


def test_compiled_repair_matches_the_numpy_loop():
    from ppnet.geometry.paths import repair

    rng = np.random.default_rng(7)
    for trial in range(12):
        if trial % 2:
            chk = CircleChecker(np.column_stack([rng.uniform(10, 40, (6, 2)), rng.uniform(2, 5, 6)]), 50.0, 1.0)
        else:
            chk = GridChecker(_random_map(rng), 50.0, 1.0)
        path = np.vstack([[1.0, rng.uniform(5, 45)], rng.uniform(5, 45, (4, 2)), [49.0, rng.uniform(5, 45)]])
        np.testing.assert_allclose(repair(path, chk, 0.4), _repair_reference(path, chk, 0.4), atol=1e-12)


def test_feature_transform_is_shared_by_map_content():
    from ppnet.geometry.validity import feature_transform

    rng = np.random.default_rng(8)
    g = _random_map(rng, 40)
    a, b = GridChecker(g, 50.0, 1.0), GridChecker(g.copy(), 50.0, 2.0)  # same content, other clearance
    assert a._feat is b._feat
    g2 = g.copy()
    g2[0, 0] = not g2[0, 0]
    assert feature_transform(g2)[0] is not a._feat
    np.testing.assert_array_equal(a.point_clearance(np.array([[25.0, 25.0]])), b.point_clearance(np.array([[25.0, 25.0]])))


def test_training_renders_other_sizes_like_the_planner(tmp_path):
    """A dataset read at another model size is rendered as the planner renders problems."""
    from ppnet.data.dataset import GenerateJob, generate_dataset
    from ppnet.data.edage import EdageConfig
    from ppnet.nn.data import DataConfig, DirSamples
    from ppnet.problem import read_problems
    from ppnet.render import problem_image

    for obstacles in ("circles", "mixed"):
        out = tmp_path / obstacles
        generate_dataset(GenerateJob(out=out, cfg=EdageConfig(image_size=64, obstacles=obstacles), seed=3, count=2),
                         progress=False)
        ds = DirSamples(DataConfig(source=str(out), image_size=48))
        p = read_problems(out / "problems.jsonl", check=False)[1]
        item = ds[1]
        want = problem_image(p.occupancy(48), p.start, p.goal, p.world_size).transpose(2, 0, 1) / 255.0
        np.testing.assert_allclose(item["image"].numpy(), want, atol=1e-7)
        assert item["space"].shape == (48, 48) and item["space"].sum() > 0
        same = DirSamples(DataConfig(source=str(out), image_size=64))[1]  # own size: the PNGs as written
        assert same["image"].shape == (3, 64, 64)


def test_shortcut_of_a_long_path_looks_a_window_ahead():
    from ppnet.geometry.paths import SHORTCUT_WINDOW, shortcut_exact
    from ppnet.geometry.validity import CircleChecker

    chk = CircleChecker(np.array([[25.0, 40.0, 2.0]]), 50.0, 1.0)
    t = np.linspace(0.0, 1.0, 3 * SHORTCUT_WINDOW)
    P = np.stack([5 + 40 * t, 10 + 5 * np.sin(6 * t)], axis=1)  # 1536 vertices, all in sight of their neighbours
    out = shortcut_exact(P, chk)
    assert 2 <= len(out) <= 4 and np.array_equal(out[0], P[0]) and np.array_equal(out[-1], P[-1])
    assert chk.check_path(out).valid


def test_resample_grid_blocks_a_pixel_when_any_input_pixel_is():
    from ppnet.render import resample_grid

    rng = np.random.default_rng(5)
    for N, n in ((256, 96), (100, 96), (97, 32), (300, 128)):
        g = rng.random((N, N)) < 0.02
        edges = (np.arange(n) * N) // n
        ref = np.maximum.reduceat(np.maximum.reduceat(g.astype(np.uint8), edges, axis=0), edges, axis=1) > 0
        assert np.array_equal(resample_grid(g, n), ref)
    assert np.array_equal(resample_grid(g, 300), g) and resample_grid(g, 300) is not g


def test_clearance_view_keeps_a_narrow_doorway_and_a_closed_wall():
    from scipy.ndimage import label

    from ppnet.geometry.fields import clearance_view
    from ppnet.render import resample_grid

    S, c, m, n = 200.0, 1.0, 512, 64  # 0.39 units per map cell, 8 cells per view pixel
    px = S / m
    g = np.zeros((m, m), bool)
    g[:, 250:262] = True  # a wall 4.7 units thick
    door = int(np.ceil((2 * c + 0.3) / px))  # 2c + 0.3 units, rounded up to whole cells
    g[300:300 + door, 250:262] = False

    def joined(blocked):
        lab, _ = label(~blocked, structure=np.ones((3, 3)))
        return lab[32, 5] != 0 and lab[32, 5] == lab[32, 58]

    assert not joined(resample_grid(g, n))  # pooled, the doorway is gone
    view = clearance_view(g, S, c, n)
    assert joined(view)  # the clearance view keeps it
    g[300:300 + door, 250:262] = True
    assert not joined(clearance_view(g, S, c, n))  # and a wall without one stays closed
    assert not clearance_view(np.zeros((m, m), bool), S, c, n).any()
    assert clearance_view(np.ones((m, m), bool), S, c, n).all()
