"""Extraction on synthetic probability maps with known answers."""

import numpy as np
import pytest

from ppnet.geometry.paths import shortcut
from ppnet.planners.ppnet.extract import corridor_astar, greedy_walk, rc_path_to_xy
from ppnet.problem import Problem
from ppnet.geometry.validity import make_checker


def ridge(n, cells, sigma=1.0):
    """Graded map: Gaussian of the distance to a set of cells (like the training target)."""
    rr, cc = np.mgrid[:n, :n]
    d = np.min([np.hypot(rr - r, cc - c) for r, c in cells], axis=0)
    return np.exp(-d ** 2 / (2 * sigma ** 2))


def test_walk_follows_straight_ridge_exactly():
    cells = [(10, c) for c in range(3, 28)]
    path = greedy_walk(ridge(32, cells), (10, 3), (10, 27), goal_radius=0)
    assert path.tolist() == [list(c) for c in cells]


def test_walk_follows_l_shaped_ridge():
    cells = [(5, c) for c in range(5, 20)] + [(r, 19) for r in range(6, 25)]
    path = greedy_walk(ridge(32, cells), (5, 5), (24, 19), goal_radius=0)
    corner_cut = [c for c in cells if c != (5, 19)]  # ties go to the goal side: diagonal at the corner
    assert [tuple(p) for p in path] == corner_cut


def test_walk_goal_radius_appends_goal():
    cells = [(10, c) for c in range(3, 28)]
    path = greedy_walk(ridge(32, cells), (10, 3), (10, 27), goal_radius=3)
    assert tuple(path[-1]) == (10, 27) and tuple(path[-2]) == (10, 24)


def test_walk_on_flat_corridor_is_not_centred():
    # the failure mode of a binary map: ties everywhere, the walk cuts to the corridor edge
    m = np.zeros((32, 32))
    m[8:13, 2:30] = 1.0
    path = greedy_walk(m, (10, 3), (10, 28), goal_radius=0)
    assert path is not None
    rows = path[:, 0]
    assert np.all((rows >= 8) & (rows <= 12))  # stays inside the corridor ...
    centred = greedy_walk(ridge(32, [(10, c) for c in range(2, 30)]), (10, 3), (10, 28), goal_radius=0)
    assert np.all(centred[:, 0] == 10)  # ... while the graded map keeps it on the centre line


def test_walk_dead_end_fails():
    m = np.zeros((16, 16))
    m[5, 2:9] = 1.0  # ridge ends at (5, 8); goal far away; then the walk wanders over zeros
    assert greedy_walk(m, (5, 2), (15, 15), goal_radius=0, max_steps=8) is None


def test_walk_boxed_in_fails():
    # flat strip: the tie goes towards the goal
    assert greedy_walk(np.ones((1, 5)), (0, 2), (0, 4), goal_radius=0).tolist() == [[0, 2], [0, 3], [0, 4]]
    # the higher neighbour is away from the goal: the walk goes there and is boxed in
    assert greedy_walk(np.array([[1.0, 0.0, 0.5]]), (0, 1), (0, 2), goal_radius=0) is None


def test_astar_in_l_corridor_is_shortest():
    mask = np.zeros((20, 20), bool)
    mask[2, 2:15] = True
    mask[2:18, 14] = True
    path = corridor_astar(mask, (2, 2), (17, 14))
    assert path is not None and mask[tuple(path.T)].all()
    steps = np.hypot(*np.diff(path, axis=0).T)
    assert np.all(steps <= np.sqrt(2) + 1e-9)
    assert np.isclose(steps.sum(), 11 + np.sqrt(2) + 14)  # cuts the corner diagonally


def test_astar_no_corridor_returns_none():
    mask = np.zeros((10, 10), bool)
    mask[0, :4] = True
    mask[9, 6:] = True
    assert corridor_astar(mask, (0, 0), (9, 9)) is None


def test_astar_centre_weight_prefers_high_probability():
    mask = np.ones((9, 20), bool)
    prob = np.zeros((9, 20))
    prob[6, :] = 1.0  # a longer route along row 6 is cheaper with the weight
    plain = corridor_astar(mask, (2, 0), (2, 19))
    centred = corridor_astar(mask, (2, 0), (2, 19), prob=prob, centre_weight=5.0)
    assert np.all(plain[:, 0] == 2)
    assert (centred[:, 0] == 6).sum() > 10


def test_shortcut_straightens_in_free_space_and_respects_obstacles():
    free = Problem(id=0, world_size=10.0, start=(1.0, 1.0), goal=(9.0, 1.0), clearance=0.5, circles=np.zeros((0, 3)))
    zig = np.array([[1, 1], [3, 4], [5, 1], [7, 4], [9, 1]], float)
    out = shortcut(zig, make_checker(free))
    assert out.tolist() == [[1, 1], [9, 1]]
    blocked = Problem(id=1, world_size=10.0, start=(1.0, 1.0), goal=(9.0, 1.0), clearance=0.5,
                      circles=np.array([[5.0, 1.0, 1.0]]))
    around = np.array([[1, 1], [3, 1], [5, 3], [7, 1], [9, 1]], float)
    out = shortcut(around, make_checker(blocked))
    assert len(out) >= 3 and out[0].tolist() == [1, 1] and out[-1].tolist() == [9, 1]
    assert make_checker(blocked).check_path(out).valid


def test_rc_to_world_uses_exact_endpoints():
    xy = rc_path_to_xy(np.array([[0, 0], [0, 1], [1, 2]]), (0.1, 0.2), (2.4, 1.3), 10.0, 4)
    assert xy[0].tolist() == [0.1, 0.2] and xy[-1].tolist() == [2.4, 1.3]
    assert xy[1].tolist() == [3.75, 1.25]  # pixel (r0, c1) centre: x = 1.5 * 2.5


def test_repair_pushes_path_off_obstacle_and_keeps_endpoints():
    from ppnet.geometry.paths import repair

    p = Problem(id=2, world_size=10.0, start=(1.0, 5.0), goal=(9.0, 5.0), clearance=1.0,
                circles=np.array([[5.0, 6.9, 1.0]]))  # the straight line is 0.9 from the circle
    chk = make_checker(p)
    line = np.array([[1.0, 5.0], [9.0, 5.0]])
    assert not chk.check_path(line).valid
    out = repair(line, chk, step=0.2)
    assert out[0].tolist() == [1.0, 5.0] and out[-1].tolist() == [9.0, 5.0]
    assert chk.check_path(out).valid and chk.check_path(shortcut(out, chk)).valid


def test_extract_path_both_decoders_on_ground_truth():
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.nn.data import graded_target
    from ppnet.planners.ppnet.extract import extract_path
    from ppnet.geometry.validity import check_path

    s = generate_sample(5, 0, EdageConfig(image_size=128))
    prob = graded_target(s.waypoints, 1.28)
    for dec in ("greedy", "astar"):
        path, figs = extract_path(s.problem, s.space, prob, dec)
        assert path is not None and check_path(s.problem, path).valid, dec
        assert figs["cost_raw"] >= check_path(s.problem, path).cost - 1e-9  # shortcutting never lengthens


def test_hybrid_walk_first_runs_the_corridor_search_only_where_the_walk_failed(monkeypatch):
    """walk_first (the default): on the safe cells the corridor search runs only when the walk gave
    no valid path; without it both run and the shorter valid path is kept."""
    import ppnet.planners.ppnet.extract as ex
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.geometry.validity import check_path
    from ppnet.nn.data import graded_target
    from ppnet.planners.ppnet.config import ExtractConfig

    calls = []
    real = ex._extract_one
    monkeypatch.setattr(ex, "_extract_one", lambda *a, **k: calls.append(a[2]) or real(*a, **k))
    s = generate_sample(5, 0, EdageConfig(image_size=128))
    prob, sp = graded_target(s.waypoints, 1.28), s.space.astype(np.float64)
    on = ExtractConfig(safe_circles=True)  # a circle world: the safe-cell stages only with safe_circles
    path, figs = ex.extract_path(s.problem, s.space, prob, on, space_prob=sp)
    assert calls == ["greedy"] and figs["decoder_used"] == "greedy" and check_path(s.problem, path).valid
    calls.clear()
    both, figs2 = ex.extract_path(s.problem, s.space, prob, ExtractConfig(walk_first=False, safe_circles=True),
                                  space_prob=sp)
    assert calls == ["astar", "greedy"] and check_path(s.problem, both).valid
    assert check_path(s.problem, both).cost <= check_path(s.problem, path).cost + 1e-9  # the shorter of the two
    calls.clear()  # a walk that does not reach the goal: the corridor search runs after it
    monkeypatch.setattr(ex, "greedy_walk", lambda *a, **k: None)
    path, figs = ex.extract_path(s.problem, s.space, prob, on, space_prob=sp)
    assert calls[:2] == ["greedy", "astar"] and figs["decoder_used"] == "astar" and check_path(s.problem, path).valid


def test_circle_worlds_skip_the_safe_cell_stages_unless_asked(monkeypatch):
    """safe_circles false (the default): on a circle world the decoders start unrestricted (no safe
    cells are made, the figures say safe False); true: the safe cells first, as on maps."""
    import ppnet.planners.ppnet.extract as ex
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.geometry.validity import check_path
    from ppnet.nn.data import graded_target
    from ppnet.planners.ppnet.config import ExtractConfig
    from ppnet.problem import Problem

    made = []
    real = ex.safe_cells
    monkeypatch.setattr(ex, "safe_cells", lambda *a, **k: made.append(a[1]) or real(*a, **k))
    s = generate_sample(5, 0, EdageConfig(image_size=128))
    prob, sp = graded_target(s.waypoints, 1.28), s.space.astype(np.float64)
    path, figs = ex.extract_path(s.problem, s.space, prob, ExtractConfig(), space_prob=sp)
    assert made == [] and figs["safe"] is False and check_path(s.problem, path).valid
    path, figs = ex.extract_path(s.problem, s.space, prob, ExtractConfig(safe_circles=True), space_prob=sp)
    assert made == [128] and figs["safe"] is True and check_path(s.problem, path).valid
    cfg = ExtractConfig()
    grid = np.zeros((64, 64), dtype=bool)
    on_map = Problem("m", 50.0, (1.0, 1.0), (49.0, 49.0), 1.0, grid=grid)
    assert cfg.safe_for(on_map) and not cfg.safe_for(s.problem)
    assert not ExtractConfig(safe=False, safe_circles=True).safe_for(s.problem)


def test_safe_cells_make_raw_paths_valid_and_pull_taut_shortens():
    """Stepping only on safe cells gives valid raw polylines (no repair) on ground-truth maps of
    circle and map problems; pull_taut keeps validity and never lengthens."""
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.nn.data import graded_target
    from ppnet.geometry.fields import safe_cells
    from ppnet.geometry.paths import pull_taut
    from ppnet.planners.ppnet.extract import extract_path
    from ppnet.geometry.validity import check_path

    repaired = 0
    for fam in ("circles", "maps"):
        for i in range(6):
            s = generate_sample(11, i, EdageConfig(image_size=128, clearance=2.0, obstacles=fam))
            chk = make_checker(s.problem)
            free = safe_cells(s.problem, 128, chk)
            ctr = rc_path_to_xy(np.argwhere(free)[:200], (0, 0), (0, 0), 50.0, 128)[1:-1]
            assert chk.points_valid(ctr).all()
            prob = graded_target(s.waypoints, 2.0)
            for dec in ("greedy", "astar"):
                path, figs = extract_path(s.problem, s.space, prob, dec)
                ok = check_path(s.problem, path)
                assert ok.valid, (fam, i, dec, ok.reason)
                assert ok.cost <= s.problem.extra["cost"] * 1.05, (fam, i, dec)
                repaired += figs["repaired"]
                longer = pull_taut(np.vstack([path[:1], (path[:1] + path[1:2]) / 2, path[1:]]), chk)
                assert check_path(s.problem, longer).valid and len(longer) <= len(path) + 1
    assert repaired <= 2


def _doorway_problem(gap: float, n: int = 256, S: float = 50.0, c: float = 1.0):
    """A wall across the world at x = 25 with one doorway of ``gap`` world units at y = 30.45
    (between two cell centres of a 64 px grid)."""
    grid = np.zeros((n, n), dtype=bool)
    px = S / n
    c0, c1 = int(24.5 / px), int(25.5 / px)
    grid[:, c0:c1] = True
    r0, r1 = int(round((30.45 - gap / 2) / px)), int(round((30.45 + gap / 2) / px))
    grid[r0:r1, c0:c1] = False
    return Problem("door", S, (10.0, 30.45), (40.0, 30.45), c, grid=grid)


def test_fine_search_finds_a_doorway_the_model_grid_loses():
    from ppnet.geometry.fields import safe_cells
    from ppnet.geometry.validity import check_path
    from ppnet.planners.ppnet.extract import ExtractConfig, extract_path, fine_search

    p = _doorway_problem(2.45)  # 2c + 0.45: open on the 256 px map, no safe cell on a 64 px grid
    chk = make_checker(p)
    n = 64
    assert not safe_cells(p, n, chk)[:, int(25 * n / 50)].any()
    band = np.zeros((n, n))
    r = int(30 * n / 50)
    band[r - 3:r + 4, :] = 1.0  # the predicted space: a band along y = 30
    path, figs = fine_search(p, band, chk, ExtractConfig())
    assert path is not None and check_path(p, path).valid and figs["decoder_used"] == "fine"
    assert figs["fine_grid"] == 256
    got, figs = extract_path(p, band > 0.5, band, ExtractConfig(), checker=chk, space_prob=band)
    assert got is not None and check_path(p, got).valid and figs["decoder_used"] == "fine"
    # off, or the doorway too narrow for the clearance: no fine path
    got, figs = extract_path(p, band > 0.5, band, ExtractConfig(fine=0, bridge=False), checker=chk, space_prob=band)
    assert figs["decoder_used"] != "fine"
    closed = _doorway_problem(1.9)
    assert fine_search(closed, band, make_checker(closed), ExtractConfig())[0] is None



def test_fine_search_in_the_band_about_the_coarse_path_gives_a_valid_path():
    from ppnet.geometry.fields import clearance_view, sure_view
    from ppnet.geometry.validity import check_path
    from ppnet.planners.ppnet.extract import ExtractConfig, fine_search

    p = _doorway_problem(2.45)
    chk = make_checker(p)
    n = 64
    wide = np.full((n, n), 0.5)  # a corridor over the whole map: only the band keeps the search small
    path, figs = fine_search(p, wide, chk, ExtractConfig(fine_corridors=((0.1, 2),)))
    assert path is not None and check_path(p, path).valid
    assert figs["fine_band"] is True and figs["fine_corridor"] == 0
    off, figs_off = fine_search(p, wide, chk, ExtractConfig(fine_corridors=((0.1, 2),), fine_band=0))
    assert off is not None and check_path(p, off).valid and figs_off["fine_band"] is False
    # the sure view is inside the clearance view (a pixel all of whose cells keep the need
    # has one that does); the doorway narrower than a view pixel is only in the latter
    from ppnet.geometry.fields import move_margin

    px = p.world_size / p.grid.shape[0]
    need = p.clearance + move_margin(px, 8, p.clearance)
    sure = sure_view(chk.centre_bound(), need, n)
    may = ~clearance_view(p.grid, p.world_size, p.clearance, n)
    assert sure.any() and not (sure & ~may).any() and (may & ~sure).any()



def test_window_cells_compiled_pass_equals_the_numpy_one():
    from ppnet.geometry.fields import move_margin
    from ppnet.planners.ppnet.extract import _FineFields, _window_cells, _window_cells_numpy

    p = _doorway_problem(2.45)
    chk = make_checker(p)
    m, n = p.grid.shape[0], 64
    px = p.world_size / m
    need = p.clearance + move_margin(px, 8, p.clearance)
    slack = (0.5 * np.sqrt(2.0) - 0.5) * px
    up = np.minimum((np.arange(m) * n) // m, n - 1)
    cv = np.zeros((n, n), dtype=bool)
    cv[30:45, 5:60] = True
    box = (30 * m // n, 45 * m // n, 5 * m // n, 60 * m // n)
    pen_view = np.random.default_rng(0).uniform(1, 5, (n, n))
    a = _FineFields(np.zeros((m, m)), np.zeros((m, m), bool), chk.centre_bound(), slack, need)
    free, pen = _window_cells(cv, up, box, (a.D, a.known, a.bound, pen_view), chk._feat, (need, slack, px))
    b = _FineFields(np.zeros((m, m)), np.zeros((m, m), bool), None, slack, need)
    want = _window_cells_numpy(cv, up, box, b, chk)
    assert free.any() and not free.all() and np.array_equal(free, want)
    assert np.array_equal(a.known, b.known)
    r0, r1, c0, c1 = box
    assert np.array_equal(pen[free], pen_view[np.ix_(up[r0:r1], up[c0:c1])][free])
    # the bound settles a cell only when it is free for sure or blocked for sure
    assert np.array_equal(a.D[a.known] >= need, b.D[b.known] >= need)


def _line_problem(circles):
    return Problem("line", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, circles=np.array(circles, dtype=np.float64).reshape(-1, 3))


def test_paper_rule_is_the_walk_alone_and_the_default_stages_differ():
    """decoder="paper": the arg-max walk on M as given (no blur, no safe cells, no trail
    exclusion), pixel centres with the exact ends, no shortcut / repair / pull-taut, so a ridge
    of M through an obstacle gives an invalid path; the default's stages go round it."""
    from ppnet.geometry.validity import check_path
    from ppnet.planners.ppnet.extract import ExtractConfig, extract_path, start_goal_rc

    n = 64
    p = _line_problem([[25.0, 25.0, 3.0]])
    s_rc, g_rc = start_goal_rc(p, n)
    M = ridge(n, [(s_rc[0], c) for c in range(s_rc[1], g_rc[1] + 1)])  # straight through the disc
    space = np.zeros((n, n), dtype=bool)
    space[s_rc[0] - 12:s_rc[0] + 13, 4:60] = True  # room to go round it
    soft = space.astype(np.float64)
    path, figs = extract_path(p, space, M, ExtractConfig(decoder="paper"), space_prob=soft)
    want = rc_path_to_xy(greedy_walk(M, s_rc, g_rc, exclude_trail=False), p.start, p.goal, 50.0, n)
    assert np.array_equal(path, want) and figs["decoder_used"] == "paper" and not figs["repaired"]
    assert len(path) == figs["waypoints_raw"] > 30  # every pixel centre kept: no shortcut
    assert not check_path(p, path).valid  # the paper's walk does not see the obstacle
    default, dfigs = extract_path(p, space, M, ExtractConfig(), space_prob=soft)
    assert check_path(p, default).valid and dfigs["decoder_used"] != "paper"
    # nothing in the way: the paper's path is valid but as walked (pixel centres), the default's simplified
    free = _line_problem([])
    path, figs = extract_path(free, space, M, "paper")
    default, _ = extract_path(free, space, M, ExtractConfig(), space_prob=soft)
    assert check_path(free, path).valid and len(path) > 30 and len(default) == 2
    assert check_path(free, default).cost <= check_path(free, path).cost
    with pytest.raises(ValueError, match="probability map"):
        extract_path(free, space, None, "paper")


def test_blur_is_scipys_gaussian_filter():
    from scipy.ndimage import gaussian_filter

    from ppnet.planners.ppnet.extract import blur

    rng = np.random.default_rng(3)
    for shape, sigma in (((96, 96), 1.0), ((40, 57), 0.6), ((12, 9), 2.5)):
        a = rng.random(shape)
        np.testing.assert_allclose(blur(a, sigma), gaussian_filter(a, sigma, mode="nearest"), atol=1e-12)
