"""Validity checkers: exact circle checks vs dense sampling; grid checker tolerance vs brute force."""

import os

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from ppnet.geometry.distance import point_segment_distance
from ppnet.geometry.validity import CircleChecker, GridChecker


def test_point_segment_distance_known():
    a = np.array([[0.0, 0.0]])
    b = np.array([[10.0, 0.0]])
    p = np.array([[5.0, 3.0], [-4.0, 3.0], [13.0, 4.0]])
    np.testing.assert_allclose(point_segment_distance(p, a, b)[0], [3.0, 5.0, 5.0])


coord = st.floats(0, 50, allow_nan=False)


def test_hypothesis_runs_are_reproducible():
    """tests/conftest.py's default profile: the same examples on every run (HYPOTHESIS_PROFILE=explore
    draws fresh ones)."""
    if os.environ.get("HYPOTHESIS_PROFILE", "ci") == "ci":
        assert settings.default.derandomize and settings.default.database is None


@given(st.lists(st.tuples(coord, coord, st.floats(0.1, 8)), min_size=1, max_size=8),
       st.tuples(coord, coord), st.tuples(coord, coord))
def test_segment_clearance_matches_dense_sampling(circles, a, b):
    ch = CircleChecker(np.array(circles), 50.0, 1.0)
    exact = ch.segment_clearance(np.array([a]), np.array([b]))[0]
    t = np.linspace(0, 1, 4001)[:, None]
    pts = np.array(a) * (1 - t) + np.array(b) * t
    dense = ch.point_clearance(pts).min()
    step = np.hypot(b[0] - a[0], b[1] - a[1]) / 4000
    assert exact <= dense + 1e-9
    assert dense - exact <= step / 2 + 1e-9


def test_check_path_reasons():
    ch = CircleChecker(np.array([[25.0, 25.0, 5.0]]), 50.0, 1.0)
    s, g = np.array([5.0, 25.0]), np.array([45.0, 25.0])
    assert not ch.check_path([s, g], s, g).valid
    ok = ch.check_path([s, [25.0, 18.5], g], s, g)
    assert ok.valid and 1.0 < ok.min_clearance <= 1.5
    assert "start" in ch.check_path([[6.0, 25.0], [25.0, 18.5], g], s, g).reason
    assert "leaves" in ch.check_path([s, [25.0, -1.0], g], s, g).reason
    assert "non-finite" in ch.check_path([s, [np.nan, 1.0], g], s, g).reason


def _brute_square_distance(grid, S, pts):
    n = grid.shape[0]
    px = S / n
    r, c = np.nonzero(grid)
    cx, cy = (c + 0.5) * px, (r + 0.5) * px
    dx = np.maximum(np.abs(pts[:, None, 0] - cx[None]) - px / 2, 0)
    dy = np.maximum(np.abs(pts[:, None, 1] - cy[None]) - px / 2, 0)
    return np.hypot(dx, dy).min(axis=1)


def test_grid_checker_tolerance_half_pixel():
    rng = np.random.default_rng(0)
    grid = rng.random((40, 40)) < 0.03
    grid[10:15, 20:30] = True
    S = 50.0
    ch = GridChecker(grid, S, 1.0)
    pts = rng.uniform(0, S, (3000, 2))
    est = ch.point_clearance(pts)
    true = _brute_square_distance(grid, S, pts)
    px = S / 40
    assert np.all(est >= true - 1e-9)  # the minimum over real squares is never below the truth
    assert np.max(est - true) <= 0.5 * px  # documented tolerance
    inside = grid[np.clip((pts[:, 1] / px).astype(int), 0, 39), np.clip((pts[:, 0] / px).astype(int), 0, 39)]
    assert np.all(est[inside] == 0)


def test_grid_checker_segments():
    grid = np.zeros((100, 100), dtype=bool)
    grid[40:60, 40:60] = True  # block [20, 30]^2 in a 50-world
    ch = GridChecker(grid, 50.0, 1.0)
    assert not ch.segments_valid([[5, 25]], [[45, 25]])[0]
    assert ch.segments_valid([[5, 18.5]], [[45, 18.5]])[0]
    assert not ch.segments_valid([[5, 19.5]], [[45, 19.5]])[0]


@given(st.tuples(coord, coord), st.tuples(coord, coord), st.tuples(st.floats(5, 45), st.floats(5, 45)),
       st.floats(0.5, 10), st.floats(0.2, 10), st.floats(0, 3.2))
def test_segment_polygon_distance_matches_dense_sampling(a, b, ctr, w, h, ang):
    from ppnet.render import polygons_grid  # noqa: F401  (same polygon convention)
    from ppnet.geometry.distance import segment_polygon_distance

    u = np.array([np.cos(ang), np.sin(ang)])
    v = np.array([-u[1], u[0]])
    poly = np.array([np.array(ctr) + sx * w / 2 * u + sy * h / 2 * v
                     for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))])
    d = segment_polygon_distance(np.array([a]), np.array([b]), poly[None])[0, 0]
    t = np.linspace(0, 1, 2001)[:, None]
    pts = np.array(a) * (1 - t) + np.array(b) * t
    # dense: distance of each sample point to the polygon (0 inside)
    rel = pts[:, None, :] - poly[None]
    e = np.roll(poly, -1, axis=0) - poly
    side = e[None, :, 0] * rel[..., 1] - e[None, :, 1] * rel[..., 0]
    inside = np.all(side >= 0, axis=1) | np.all(side <= 0, axis=1)
    dd = point_segment_distance(pts, poly, np.roll(poly, -1, axis=0)).min(axis=0)
    dense = np.where(inside, 0.0, dd).min()
    step = np.hypot(b[0] - a[0], b[1] - a[1]) / 2000
    assert d <= dense + 1e-9 and dense - d <= step + 1e-9


def test_feature_transform_is_exact():
    """The compiled feature transform: scipy's distances, and each pixel's feature is a blocked
    pixel at exactly that distance (ties may go to another equally near pixel)."""
    from scipy.ndimage import distance_transform_edt

    from ppnet.geometry.validity import _edt

    rng = np.random.default_rng(0)
    for _ in range(200):
        n0, n1 = (int(v) for v in rng.integers(1, 40, size=2))
        g = rng.random((n0, n1)) < rng.choice([0.01, 0.1, 0.5, 0.9])
        g[rng.integers(n0), rng.integers(n1)] = True
        feat, d2 = _edt(g)
        np.testing.assert_allclose(np.sqrt(d2), distance_transform_edt(~g))
        r, c = np.indices(g.shape)
        assert g[feat[0], feat[1]].all()
        assert np.array_equal((feat[0] - r) ** 2 + (feat[1] - c) ** 2, d2)


def test_circle_check_path_in_one_pass_matches_the_segment_clearances():
    """CircleChecker.check_path's compiled pass gives segment_clearance's minimum, bit for bit,
    and names the first segment that has it."""
    rng = np.random.default_rng(11)
    for _ in range(200):
        circles = np.column_stack([rng.uniform(0, 20, (6, 2)), rng.uniform(0.2, 2.0, 6)])
        chk = CircleChecker(circles, 20.0, float(rng.uniform(0.1, 1.0)))
        P = rng.uniform(0, 20, size=(int(rng.integers(2, 8)), 2))
        d = chk.segment_clearance(P[:-1], P[1:])
        got = chk.check_path(P)
        assert got.valid == bool(d.min() >= chk.clearance - 1e-9)
        if got.valid:
            assert got.min_clearance == d.min()
        else:
            assert got.min_clearance == d.min() and got.reason.startswith(f"segment {int(np.argmin(d))} ")
    ro = np.array([[5.0, 5.0, 1.0]])
    ro.flags.writeable = False  # a frozen problem's circles
    assert CircleChecker(ro, 10.0, 0.5).check_path(np.array([[1.0, 1.0], [9.0, 1.0]])).valid
    assert CircleChecker(np.zeros((0, 3)), 10.0, 0.5).check_path(np.array([[1.0, 1.0], [9.0, 9.0]])).min_clearance == float("inf")
