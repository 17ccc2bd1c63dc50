"""PPNetPlanner behind the planner contract, with (untrained) micro models; ONNX agreement."""

import numpy as np
import pytest
import torch

from ppnet.nn.checkpoint import save_model
from ppnet.nn.gennet import PRESETS as GEN
from ppnet.nn.gennet import WaypointGenNet
from ppnet.planners.ppnet.planner import PPNetPlanner
from ppnet.nn.zoo import resolve_model, shipped_models
from ppnet.nn.segnet import PRESETS as SEG
from ppnet.nn.segnet import SpaceSegNet
from ppnet.problem import Problem
from ppnet.geometry.validity import check_path


@pytest.fixture(scope="module")
def model_dir(tmp_path_factory):
    torch.manual_seed(0)
    d = tmp_path_factory.mktemp("model")
    save_model(d / "seg.pt", SpaceSegNet(SEG["nat-micro"]).eval(), {"note": "untrained"})
    save_model(d / "gen.pt", WaypointGenNet(GEN["gen-micro"]).eval(), {"note": "untrained"})
    return d


def _problem(grid=None):
    if grid is not None:
        return Problem(id="g", world_size=50.0, start=(5.0, 25.0), goal=(45.0, 25.0), clearance=1.0, grid=grid)
    return Problem(id="c", world_size=50.0, start=(5.0, 25.0), goal=(45.0, 25.0), clearance=1.0,
                   circles=np.array([[25.0, 10.0, 3.0]]))


def _problems():
    """The one-circle problem and seven seeded five-circle worlds corner to corner."""
    out = [_problem()]
    rng = np.random.default_rng(0)
    for i in range(7):
        circles = np.column_stack([rng.uniform(10, 40, (5, 2)), rng.uniform(1, 4, 5)])
        out.append(Problem(id=f"r{i}", world_size=50.0, start=(3.0, 3.0 + 6 * i), goal=(47.0, 47.0 - 6 * i),
                           clearance=1.0, circles=circles))
    return out


def _check_contract(probs, results):
    """Both branches of the planner contract, per result."""
    for p, r in zip(probs, results):
        for k in ("seg_ms", "gen_ms", "extract_ms", "check_ms"):
            assert r.extras[k] >= 0
        assert r.time_ms >= r.extras["seg_ms"] + r.extras["gen_ms"]
        if r.success:
            chk = check_path(p, r.path)
            assert chk.valid and r.cost == pytest.approx(chk.cost)
            assert r.path[0] == list(p.start) and r.path[-1] == list(p.goal)
            assert r.extras["solved_by"] and r.reason == ""
        elif r.reason == "no path extracted":
            assert r.cost == float("inf") and r.path == []
        else:  # a path was extracted, and the final exact check refused it: kept, for a look
            assert r.reason.startswith("path invalid"), r.reason
            assert r.cost == float("inf") and not check_path(p, r.path).valid


# successes of 8 with the untrained micro models, measured: greedy 0, astar 8, hybrid 8, paper 0 (an
# untrained waypoint map has no ridge to walk; the A* stage plans on the path space). Minimums with margin:
MIN_SUCCESSES = {"greedy": 0, "astar": 6, "hybrid": 6, "paper": 0}
# ... and with stub networks drawing a ridge along the straight start-goal segment (_stub_segment_ridge),
# measured: greedy 7, astar 8, hybrid 8 (4 by the greedy walk, 4 by the bridge: on circle worlds its walk starts
# unrestricted, along the ridge through the circles; with safe_circles=true 7 by the walk, 1 by A*), paper 3 (5
# refused as "path invalid")
MIN_SUCCESSES_RIDGE = {"greedy": 5, "astar": 6, "hybrid": 6, "paper": 2}


@pytest.mark.parametrize("decoder", ["greedy", "astar", "hybrid", "paper"])
def test_plan_result_follows_contract(model_dir, decoder):
    pl = PPNetPlanner(model=model_dir, decoder=decoder, threads=1, straight=False)  # the networks' path
    assert pl.name == "ppnet"
    probs = _problems()
    results = [pl.plan(p) for p in probs]
    _check_contract(probs, results)
    assert sum(r.success for r in results) >= MIN_SUCCESSES[decoder], [r.reason for r in results]


def _stub_segment_ridge(pl, p):
    """SpaceSegNet: everything is path space; WaypointGenNet: a ridge of M along the straight
    segment from the start's pixel to the goal's (logits)."""
    from ppnet.planners.ppnet.extract import start_goal_rc

    n = pl.size
    s, g = (np.asarray(v, float) for v in start_goal_rc(p, n))
    q = np.stack(np.mgrid[0:n, 0:n], -1).astype(float)  # (n, n, 2) rc
    t = np.clip(((q - s) @ (g - s)) / ((g - s) @ (g - s)), 0.0, 1.0)
    dist = np.linalg.norm(q - (s + t[..., None] * (g - s)), axis=-1)
    logits = (8.0 * np.exp(-dist ** 2 / 2.0) - 4.0).astype(np.float32)
    pl.seg = lambda x: np.stack([-np.ones((len(x), n, n)), np.ones((len(x), n, n))], 1).astype(np.float32)
    pl.gen = lambda y: np.broadcast_to(logits, (len(y), n, n)).copy()


@pytest.mark.parametrize("decoder", ["greedy", "astar", "hybrid", "paper"])
def test_every_decoder_walks_a_ridge_to_a_minimum_count(model_dir, decoder):
    pl = PPNetPlanner(model=model_dir, decoder=decoder, threads=1, backend="torch", straight=False)  # the decoders
    probs = _problems()
    results = []
    for p in probs:
        _stub_segment_ridge(pl, p)
        results.append(pl.plan(p))
    _check_contract(probs, results)
    assert sum(r.success for r in results) >= MIN_SUCCESSES_RIDGE[decoder], [r.reason for r in results]
    stages = {r.extras["solved_by"] for r in results if r.success}
    assert stages <= ({"greedy", "astar", "bridge"} if decoder == "hybrid" else {decoder}), stages
    if decoder == "hybrid":  # the safe-cell stages first on circle worlds too: the walk and A* answer
        pl = PPNetPlanner(model=model_dir, decoder=decoder, threads=1, backend="torch", straight=False,
                          safe_circles=True)
        results = []
        for p in probs:
            _stub_segment_ridge(pl, p)
            results.append(pl.plan(p))
        assert sum(r.success for r in results) >= MIN_SUCCESSES_RIDGE[decoder]
        assert {r.extras["solved_by"] for r in results if r.success} <= {"greedy", "astar"}


def test_any_square_grid_size_is_resampled(model_dir):
    pl = PPNetPlanner(model=model_dir, decoder="astar", threads=1)
    for n in (50, 200):
        grid = np.zeros((n, n), bool)
        r, maps = pl.plan_with_maps(_problem(grid))
        assert maps.space.shape == (64, 64)
        assert r.extras["model_size"] == 64


def test_batch_plans_match_single(model_dir):
    pl = PPNetPlanner(model=model_dir, decoder="greedy", threads=1, straight=False)  # the networks batched
    probs = [_problem(), _problem(np.zeros((64, 64), bool))]
    single = [pl.plan(p) for p in probs]
    batch = pl.plan_batch(probs, batch=2)
    assert [r.path for r in single] == [r.path for r in batch]
    assert all(r.extras["batch"] == 2 for r in batch)
    one = PPNetPlanner(model=model_dir, decoder="greedy", threads=1, straight=False, net_chunk=1)
    assert [r.path for r in one.plan_batch(probs, batch=2)] == [r.path for r in single]  # a batch > a network call


def test_bad_model_names_raise(model_dir):
    with pytest.raises(ValueError, match="shipped"):
        resolve_model("no-such-model")
    with pytest.raises(ValueError, match="backend"):
        PPNetPlanner(model=model_dir, backend="tensorrt")
    with pytest.raises(ValueError, match="astar"):
        PPNetPlanner(seg=model_dir / "seg.pt", decoder="greedy")
    with pytest.raises(ValueError, match="corridor_threshold"):
        PPNetPlanner(model=model_dir, corridor_threshold=1.5)


@pytest.mark.slow
def test_onnx_backend_exports_into_cache_when_missing(model_dir, tmp_path, monkeypatch):
    pytest.importorskip("onnxscript")
    import shutil

    d = tmp_path / "m"
    d.mkdir()
    for f in ("seg.pt", "seg.json", "gen.pt", "gen.json"):
        shutil.copyfile(model_dir / f, d / f)
    monkeypatch.setenv("PPNET_CACHE", str(tmp_path / "cache"))
    pl = PPNetPlanner(model=d, backend="onnx", threads=1)
    assert len(list((tmp_path / "cache").glob("*.onnx"))) == 2 and not list(d.glob("*.onnx"))
    assert pl.plan(_problem()).time_ms > 0


@pytest.mark.slow
def test_onnx_backend_agrees_with_torch(model_dir):
    pytest.importorskip("onnxscript")
    from ppnet.nn.export import export_onnx

    for f in ("seg.pt", "gen.pt"):
        r = export_onnx(model_dir / f)
        assert r["max_abs_diff"] < 1e-4
    a = PPNetPlanner(model=model_dir, backend="torch", threads=1)
    b = PPNetPlanner(model=model_dir, backend="onnx", threads=1)
    (ra, ma), (rb, mb) = a.plan_with_maps(_problem()), b.plan_with_maps(_problem())
    assert np.mean(ma.space == mb.space) > 0.999
    assert np.allclose(ma.prob, mb.prob, atol=1e-4)


def test_evaluate_reports_every_decoder(model_dir):
    from ppnet.bench.evaluate import EvalConfig, evaluate

    figs = evaluate(model_dir, EvalConfig(count=2, seed=3, threads=1))
    assert 0.0 <= figs["iou"] <= 1.0 and figs["model_size"] == 64
    for d in ("greedy", "astar", "hybrid"):
        assert 0.0 <= figs[d]["success"] <= 1.0
        assert set(figs[d]["stage_ms_median"]) == {"seg_ms", "gen_ms", "extract_ms", "check_ms"}
        assert sum(figs[d]["failures"].values()) == round(2 * (1 - figs[d]["success"]))
        assert figs[d]["success"] <= figs[d]["image_success"] <= 1.0  # the looser judge accepts every exact success
    assert figs["image_tolerance"] == pytest.approx(50.0 / 64 / 2)


def test_astar_fallback_only_when_ppnet_fails(model_dir):
    """ppnet_astar: a PPNet failure becomes grid A*'s (re-checked) answer, flagged as such;
    a PPNet success is left alone."""
    pl = PPNetPlanner(model=model_dir, threads=1, fallback="astar", straight=False)  # the networks' answer
    n = pl.size
    # the bridge decoder refuses paths outside the predicted space: with none, PPNet fails
    pl.seg = lambda x: np.stack([np.ones((len(x), n, n)), -np.ones((len(x), n, n))], 1).astype(np.float32)
    r = pl.plan(_problem())  # no predicted path space at all: PPNet cannot extract a path
    assert r.success and r.extras["fallback_used"] and r.extras["ppnet_reason"] == "no path extracted"
    assert check_path(_problem(), r.path).valid and r.time_ms >= r.extras["fallback_ms"]
    pl.seg = lambda x: np.stack([-np.ones((len(x), n, n)), np.ones((len(x), n, n))], 1).astype(np.float32)
    pl.decoder = "astar"  # everything predicted free: corridor A* succeeds on its own
    r = pl.plan(_problem())
    assert r.success and not r.extras["fallback_used"]
    with pytest.raises(ValueError, match="fallback"):
        PPNetPlanner(model=model_dir, fallback="rrt")


def test_bridge_closes_a_gap_in_the_predicted_space(model_dir):
    """hybrid + bridge: a predicted corridor with a gap is crossed through free space; the
    same corridor without the bridge gives no path."""
    from ppnet.planners.ppnet.extract import ExtractConfig, extract_path

    p = Problem(id="gap", world_size=50.0, start=(5.0, 25.0), goal=(45.0, 25.0), clearance=1.0,
                circles=np.array([[25.0, 5.0, 2.0]]))
    n = 64
    space = np.zeros((n, n), dtype=bool)
    space[30:34, 4:60] = True
    space[:, 30:33] = False  # a 3-pixel gap
    walk = np.where(space, 1.0, -np.inf)  # the walk cannot cross the gap either
    soft = space.astype(np.float64)
    path, figs = extract_path(p, space, walk, ExtractConfig(smooth_px=0), space_prob=soft)
    assert path is not None and check_path(p, path).valid and figs["decoder_used"] == "bridge"
    assert extract_path(p, space, walk, ExtractConfig(smooth_px=0))[0] is None
    far = np.zeros((n, n))  # nothing predicted: the bridge refuses
    assert extract_path(p, far > 0, np.full((n, n), -np.inf), ExtractConfig(smooth_px=0), space_prob=far)[0] is None


def test_view_side_follows_the_clearance_when_asked(model_dir):
    pl = PPNetPlanner(model=model_dir, decoder="astar", threads=1, view="auto", backend="torch")  # 64 px, c = 1 over 50 units
    big = Problem("big", 100.0, (5.0, 5.0), (95.0, 95.0), 1.0, grid=np.zeros((256, 256), bool))
    assert pl.view_size(big) == 128  # 100 units x (1 x 64 / 50) px per unit
    assert pl.view_size(_problem()) == 64
    assert pl.view_size(Problem("c3", 50.0, (5, 5), (45, 45), 3.0, circles=np.zeros((0, 3)))) == 64  # never below
    r, maps = pl.plan_with_maps(big)
    assert maps.space.shape == (128, 128) and r.extras["view"] == 128
    assert PPNetPlanner(model=model_dir, decoder="astar", threads=1, backend="torch").view_size(big) == 64  # default: the model's
    with pytest.raises(ValueError, match="view must be"):
        PPNetPlanner(model=model_dir, view=100, backend="torch")


def test_clearance_view_model_sees_the_maps_clearance_view(tmp_path):
    """A model trained on the "cspace" family is shown the map's clearance view, at a side
    that keeps at most ``cspace_view_cells`` map cells per view pixel."""
    from ppnet.geometry.fields import clearance_view

    torch.manual_seed(0)
    meta = {"data": {"obstacles": "cspace", "clearance": 1.0, "world_size": 200.0}}
    save_model(tmp_path / "seg.pt", SpaceSegNet(SEG["nat-micro"]).eval(), meta)
    save_model(tmp_path / "gen.pt", WaypointGenNet(GEN["gen-micro"]).eval(), meta)
    pl = PPNetPlanner(model=tmp_path, threads=1, backend="torch")
    assert pl.render == "cspace" and pl.size == 64
    g = np.zeros((512, 512), bool)
    g[:, 250:262] = True
    g[300:306, 250:262] = False  # a doorway 2.3 units wide at c = 1: gone when pooled to 64 px
    p = Problem("door", 200.0, (20.0, 20.0), (180.0, 20.0), 1.0, grid=g)
    assert pl.view_size(p) == 64
    assert pl.view_size(Problem("big", 400.0, (5.0, 5.0), (395.0, 5.0), 1.0, grid=np.zeros((2048, 2048), bool))) == 256
    pl.size = 128  # as a 128 px model (ppnet-large): a 256 px map at 3/8 of its side, 1024 px at the model's side
    small, big = (Problem("m", 50.0, (1.0, 1.0), (49.0, 1.0), 1.0, grid=np.zeros((s, s), bool)) for s in (256, 1024))
    assert pl.view_size(small) == 96 and pl.view_size(big) == 128
    pl.size = 64
    from ppnet.planners.ppnet.planner import AutoPPNetPlanner, ModelView

    again = AutoPPNetPlanner(threads=1, backend="torch").planner(ModelView(str(tmp_path), 128))  # a finer retry
    assert again.view == 128 and again.view_size(p) == 128 and again.render == "cspace"
    view = pl.view_grid(p, 64)
    assert np.array_equal(view, clearance_view(g, 200.0, 1.0, 64)) and not np.array_equal(view, p.occupancy(64))
    r, maps = pl.plan_with_maps(p)
    assert maps.space.shape == (64, 64) and r.extras["view"] == 64
    # measured: the untrained networks' path (through the wall, the doorway gone at 64 px) is caught by
    # the final exact check: a failure that says why, never an invalid success
    assert not r.success and r.reason.startswith("path invalid: segment"), r.reason
    assert r.cost == float("inf") and not check_path(p, r.path).valid  # the rejected path is kept, for a look
    assert r.extras["invalid_cost"] == pytest.approx(check_path(p, r.path).cost)
    if "ppnet-c1-64" in shipped_models():  # a model trained on obstacles is shown them
        plain = PPNetPlanner(model="ppnet-c1-64", threads=1)
        assert plain.render == "grid" and np.array_equal(plain.view_grid(p, 64), p.occupancy(64))


def _stub_networks(pl, ridge_row: int):
    """SpaceSegNet: everything is path space; WaypointGenNet: a straight ridge of M along
    ``ridge_row`` (logits)."""
    n = pl.size
    rows = np.arange(n)[:, None] - ridge_row
    logits = np.broadcast_to(8.0 * np.exp(-rows ** 2 / 2.0) - 4.0, (n, n)).astype(np.float32)
    pl.seg = lambda x: np.stack([-np.ones((len(x), n, n)), np.ones((len(x), n, n))], 1).astype(np.float32)
    pl.gen = lambda y: np.broadcast_to(logits, (len(y), n, n)).copy()


def test_paper_decoder_is_rechecked_and_never_reports_an_invalid_path(model_dir):
    """decoder="paper": the paper's walk alone, re-checked exactly. A ridge of M through an
    obstacle gives a failure ("path invalid"), where the default decoder's stages find a valid
    path; without the obstacle the paper's path succeeds, solved_by "paper", as walked."""
    from ppnet.planners.ppnet.extract import start_goal_rc

    paper = PPNetPlanner(model=model_dir, decoder="paper", threads=1, backend="torch")
    default = PPNetPlanner(model=model_dir, threads=1, backend="torch")
    blocked = Problem("b", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, circles=np.array([[25.0, 25.0, 3.0]]))
    row = int(start_goal_rc(blocked, paper.size)[0][0])
    for pl in (paper, default):
        _stub_networks(pl, row)
    r = paper.plan(blocked)
    assert not r.success and r.reason.startswith("path invalid") and r.cost == float("inf")
    assert r.extras["decoder_used"] == "paper" and "solved_by" not in r.extras
    d = default.plan(blocked)
    assert d.success and check_path(blocked, d.path).valid and d.extras["solved_by"] != "paper"
    free = Problem("f", 50.0, (5.0, 25.0), (45.0, 25.0), 1.0, circles=np.zeros((0, 3)))
    r = paper.plan(free)
    assert r.success and r.extras["solved_by"] == "paper" and check_path(free, r.path).valid
    assert len(r.path) == r.extras["waypoints_raw"] > 2 and r.cost == pytest.approx(r.extras["cost_raw"])
