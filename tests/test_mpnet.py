"""MPNet (Table IV baseline): networks, inputs, training (resume), planner, CLI, bench variants."""

import json
import subprocess
import sys

import numpy as np
import pytest
import torch

from ppnet.data.dataset import GenerateJob, generate_dataset
from ppnet.data.edage import EdageConfig
from ppnet.geometry.validity import check_path
from ppnet.nn.checkpoint import load_model
from ppnet.nn.mpnet import MPNet, MPNetConfig, MPNetNumpy, cloud_input, obstacle_cloud, pnet_input, to_unit
from ppnet.planners.mpnet import MPNetPlanner
from ppnet.nn.mpnet_train import MPNetTrainConfig, load_mpnet_data, train_mpnet, waypoint_pairs
from ppnet.problem import Problem, write_problems

SMALL = dict(points=64, latent=8, enc_widths="32", pnet_widths="64,32,16", val_count=4, ckpt_every=20,
             log_every=10, progress=False, threads=1)


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("mpdata") / "ds"
    generate_dataset(GenerateJob(root, EdageConfig(image_size=64), seed=3, count=16), workers=1, progress=False)
    return root


@pytest.fixture(scope="module")
def trained(tmp_path_factory, dataset):
    out = tmp_path_factory.mktemp("mprun") / "run"
    cfg = MPNetTrainConfig(data=str(dataset), out=str(out), cae_iters=20, pnet_iters=40, **SMALL)
    train_mpnet(cfg, planner_from_model=MPNetPlanner.from_model)  # the validation plans with it
    return out


def test_numpy_copy_matches_torch():
    torch.manual_seed(0)
    m = MPNet(MPNetConfig(points=16, latent=6, enc_widths=(20,), pnet_widths=(24, 12)))
    with torch.no_grad():
        for mod in m.modules():  # distinct PReLU slopes, so a slope mix-up would show
            if isinstance(mod, torch.nn.PReLU):
                mod.weight.uniform_(0.05, 0.5)
    m.eval()
    npm = MPNetNumpy(m)
    cloud = torch.randn(3, 32)
    z = m.encode(cloud)
    assert np.allclose(npm.encode(cloud.numpy()), z.detach().numpy(), atol=1e-5)
    x, g = torch.randn(3, 2), torch.randn(3, 2)
    out, _ = m(z, x, g)
    got = npm.step(z.detach().numpy(), x.numpy(), g.numpy(), rng=None)
    assert np.allclose(got, out.detach().numpy(), atol=1e-5)
    # the input order is [latent, state, goal] on both sides: swapping state and goal changes the answer
    swapped = npm.step(z.detach().numpy(), g.numpy(), x.numpy(), rng=None)
    assert not np.allclose(swapped, got)
    assert np.array_equal(pnet_input(np.array([1.0]), np.array([2.0]), np.array([3.0])), [1.0, 2.0, 3.0])


def test_dropout_is_on_while_planning_and_seeded():
    torch.manual_seed(1)
    m = MPNet(MPNetConfig(points=8, latent=4, enc_widths=(8,), pnet_widths=(32, 32, 8)))
    npm = MPNetNumpy(m)
    z, x, g = np.zeros(4), np.zeros(2), np.ones(2)
    a = npm.step(z, x, g, np.random.default_rng(5))
    b = npm.step(z, x, g, np.random.default_rng(5))
    c = npm.step(z, x, g, np.random.default_rng(6))
    assert np.array_equal(a, b) and not np.allclose(a, c)


def test_obstacle_cloud_lies_on_obstacles():
    circles = np.array([[10.0, 10.0, 2.0], [30.0, 40.0, 5.0]])
    p = Problem(1, 50.0, (1, 1), (49, 49), 1.0, circles)
    cl = obstacle_cloud(p, 300, seed=0)
    d = np.min(np.hypot(cl[:, None, 0] - circles[:, 0], cl[:, None, 1] - circles[:, 1]) - circles[:, 2], axis=1)
    assert cl.shape == (300, 2) and (d <= 1e-9).all()
    assert np.array_equal(cl, obstacle_cloud(p, 300, seed=0))
    assert np.all(np.diff(cl[:, 0]) >= 0)  # sorted by x
    grid = np.zeros((20, 20), bool)
    grid[5:8, 10:15] = True
    q = Problem("m", 20.0, (1, 1), (19, 19), 0.5, grid=grid)
    cq = obstacle_cloud(q, 200, seed=0)
    rc = np.floor(cq[:, ::-1]).astype(int)  # one cell = one unit here
    assert grid[rc[:, 0], rc[:, 1]].all()
    assert cloud_input(cq, 20.0).shape == (400,) and np.abs(cloud_input(cq, 20.0)).max() <= 1


def test_waypoint_pairs_both_directions():
    path = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    pr = waypoint_pairs(path, 20.0)
    u = to_unit(path, 20.0)
    assert pr.shape == (4, 3, 2)
    assert np.allclose(pr[0], [u[0], u[2], u[1]]) and np.allclose(pr[1], [u[1], u[2], u[2]])
    assert np.allclose(pr[2], [u[2], u[0], u[1]]) and np.allclose(pr[3], [u[1], u[0], u[0]])


def test_data_lsc_has_fewer_states(dataset):
    raw = load_mpnet_data(str(dataset), 16, "raw")
    lsc = load_mpnet_data(str(dataset), 16, "lsc")
    assert raw.clouds.shape == (16, 32) and raw.clearance == 1.0
    assert len(lsc.pairs) <= len(raw.pairs) and (raw.pair_problem < 16).all()


def test_training_resumes_to_the_same_weights(tmp_path, dataset, trained):
    out = tmp_path / "killed"
    cfg = MPNetTrainConfig(data=str(dataset), out=str(out), cae_iters=20, pnet_iters=40, **SMALL)
    train_mpnet(cfg, stop_after=30)  # killed in the Pnet stage, after the checkpoint at 20
    train_mpnet(MPNetTrainConfig(data=str(dataset), out=str(out), cae_iters=20, pnet_iters=40, **SMALL))
    a, _ = load_model(out / "mpnet.pt")
    b, meta = load_model(trained / "mpnet.pt")
    for (k, v), (_, w) in zip(a.state_dict().items(), b.state_dict().items()):
        assert torch.equal(v, w), k
    assert meta["iter"] == 60 and 0.0 <= meta["val"]["val_success"] <= 1.0
    rows = (trained / "log.csv").read_text().splitlines()
    assert rows[0].startswith("iter,stage,loss") and rows[-1].startswith("60,pnet")
    with pytest.raises(ValueError, match="holds a run with"):
        train_mpnet(MPNetTrainConfig(data=str(dataset), out=str(out), cae_iters=20, pnet_iters=41, **SMALL))


def test_encoder_reuse_skips_the_enet_stage(tmp_path, dataset, trained):
    out = tmp_path / "reuse"
    cfg = MPNetTrainConfig(data=str(dataset), out=str(out), encoder=str(trained), pnet_iters=20, **SMALL)
    assert cfg.cae_iters == 0
    train_mpnet(cfg)
    a, _ = load_model(out / "mpnet.pt")
    b, _ = load_model(trained / "mpnet.pt")
    assert all(torch.equal(v, b.encoder.state_dict()[k]) for k, v in a.encoder.state_dict().items())


def _check_outcomes(probs, res, cfg):
    """Both branches: a success is valid, said by which stage; a failure says which budget ran out,
    and that budget is spent exactly."""
    for p, r in zip(probs, res):
        if r.success:
            assert check_path(p, np.array(r.path)).valid
            assert r.extras["solved_by"] == ("neural replanning" if r.extras["replans"] else "neural planning")
        elif r.reason.startswith("no feasible connection"):
            assert r.extras["steps_plan"] == cfg.plan_steps and r.path == [] and r.extras["steps_replan"] == 0
        else:
            assert r.reason.startswith(f"iterations exhausted: {cfg.replan_steps} replanning steps spent"), r.reason
            assert r.extras["steps_replan"] == cfg.replan_steps and r.path == []
        assert r.extras["steps_plan"] <= cfg.plan_steps and r.extras["steps_replan"] <= cfg.replan_steps


def test_planner_successes_are_valid_and_seeded(dataset, trained):
    from ppnet.problem import read_problems

    probs = read_problems(dataset / "problems.jsonl")
    pl = MPNetPlanner(model=trained, seed=0)
    res = [pl.plan(p) for p in probs]
    _check_outcomes(probs, res, pl.config)  # this 60-iteration net solves none of the 16 (measured)
    again = [MPNetPlanner(model=trained, seed=0).plan(p) for p in probs]
    assert [r.path for r in res] == [r.path for r in again]
    assert [r.reason for r in res] == [r.reason for r in again]


def test_shipped_planner_solves_a_minimum_of_the_problems(dataset):
    from ppnet.planners.mpnet import resolve_mpnet
    from ppnet.problem import read_problems

    try:
        resolve_mpnet(None)
    except ValueError:
        pytest.skip("no shipped MPNet model")
    probs = read_problems(dataset / "problems.jsonl")
    pl = MPNetPlanner(seed=0)
    res = [pl.plan(p) for p in probs]
    _check_outcomes(probs, res, pl.config)
    # measured with mpnet-c1: 7 of 16 (all by neural replanning); a margin of 2
    assert sum(r.success for r in res) >= 5, [r.reason for r in res]


def test_planner_straight_line_and_bad_start(trained):
    pl = MPNetPlanner(model=trained)
    free = Problem(0, 50.0, (5, 5), (45, 45), 1.0, np.array([[40.0, 5.0, 2.0]]))
    r = pl.plan(free)
    assert r.success and len(r.path) == 2 and r.extras["steps_plan"] == 0
    blocked = Problem(1, 50.0, (5, 5), (45, 45), 1.0, np.array([[5.5, 5.0, 2.0]]))
    r = pl.plan(blocked)
    assert not r.success and "start or goal" in r.reason
    wall = Problem(2, 50.0, (5, 25), (45, 25), 1.0, np.array([[25.0, y, 1.0] for y in np.arange(0.0, 51.0, 1.0)]))
    for steps, replan in ((3, 0), (3, 7)):  # no way through: a failure with its reason, within the budget
        r = MPNetPlanner(model=trained, plan_steps=steps, replan_steps=replan).plan(wall)
        assert not r.success and r.path == []
        assert r.reason.startswith(("no feasible connection", "iterations exhausted"))
        assert r.extras["steps_plan"] <= steps and r.extras["steps_replan"] <= replan


def test_cli_train_plan_and_bench_variants(tmp_path, dataset, trained):
    exe = [sys.executable, "-m", "ppnet.cli"]
    out = tmp_path / "cli_run"
    r = subprocess.run(exe + ["train", "mpnet", "--data", str(dataset), "--out", str(out), "--cae-iters", "4",
                              "--pnet-iters", "4", "--points", "64", "--latent", "8", "--enc-widths", "32",
                              "--pnet-widths", "32,16", "--val-count", "2", "--no-progress"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout.strip().splitlines()[-1])["out"] == str(out) and (out / "mpnet.pt").exists()
    probs = tmp_path / "p.jsonl"
    write_problems(probs, [Problem(0, 50.0, (5, 5), (45, 45), 1.0, np.array([[40.0, 5.0, 2.0]]))])
    r = subprocess.run(exe + ["bench", "--problems", str(probs), "--planners", "mpnet_a,mpnet_b", "--out",
                              str(tmp_path / "b"), "--variant", f"mpnet_a=mpnet:model={trained}",
                              "--variant", f"mpnet_b=mpnet:model={out},seed=3", "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "b" / "summary.json").read_text())
    assert set(summary["planners"]) == {"mpnet_a", "mpnet_b"}
    row = json.loads((tmp_path / "b" / "mpnet_b.jsonl").read_text().splitlines()[0])
    assert row["planner"] == "mpnet_b" and row["model"] == out.name and row["success"]
    r = subprocess.run(exe + ["bench", "--problems", str(probs), "--planners", "mpnet_a", "--out",
                              str(tmp_path / "c"), "--variant", f"mpnet_a=mpnet:model={trained},bogus=1", "--quiet"],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "bogus" in r.stderr


def test_packed_model_plans_without_the_decoder(tmp_path, dataset, trained):
    from ppnet.nn.zoo import pack_mpnet

    card = pack_mpnet(trained, tmp_path / "pk", half=False)
    small, _ = load_model(tmp_path / "pk" / "mpnet.pt")
    full, _ = load_model(trained / "mpnet.pt")
    assert small.decoder is None and card["mpnet"]["params"] < sum(p.numel() for p in full.parameters())
    with pytest.raises(ValueError, match="without Enet's decoder"):
        small.cae_forward(torch.zeros(1, 2 * small.cfg.points))
    from ppnet.problem import read_problems

    probs = read_problems(dataset / "problems.jsonl")[:6]
    a = [MPNetPlanner(model=tmp_path / "pk").plan(p).path for p in probs]
    b = [MPNetPlanner(model=trained).plan(p).path for p in probs]
    assert a == b  # same weights (float32 here), same masks: the same paths
