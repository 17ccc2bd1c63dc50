"""PPNet's knobs: one PPNetConfig, checked at the door, every knob settable, the defaults as
before, listed by ``ppnet plan --list-planners --verbose`` and in docs/usage.md; and the one
checked simplification that extraction ends with and ``polish=true`` applies."""

from __future__ import annotations

import json
import re
from dataclasses import fields
from pathlib import Path

import numpy as np
import pytest

from ppnet.cli import main
from ppnet.planners.ppnet.config import ExtractConfig, PPNetConfig, coerce, knob_names, knobs, knobs_markdown
from ppnet.planners.registry import OMPL_OPTIONS, PLANNERS, planner_knobs

ROOT = Path(__file__).resolve().parents[1]
ARENA = ROOT / "tests" / "data" / "movingai" / "arena.map"

# the values these knobs had before they had one home (module constants of planner.py / extract.py /
# cascade.py, PPNetPlanner's keyword defaults, ExtractConfig's defaults)
OLD = {"model": None, "seg": None, "gen": None, "device": "cpu", "backend": "auto", "threads": None,
       "fallback": None, "corridor_threshold": 0.3, "view": "model", "view_max": 512, "overlap": False,
       "straight": True, "net_chunk": 4, "frozen_views": 8, "batch_checker_cells": 512 * 512,
       "cspace_view_cells": 8,
       "cspace_small_view": 3 / 8, "cspace_retry_view": 3 / 16, "large_map_side": 256,
       "decoder": "hybrid", "repair": True, "shortcut": True, "taut": True, "goal_radius": 1.5, "walk_steps": 4, "paper_trail": False,
       "centre_weight": 4.0, "safe": True, "smooth_px": 1.0, "bridge": True, "fine": 2048,
       "fine_corridors": ((0.1, 2), (0.02, 6), (0.005, 12), (0.001, 24)), "fine_seed_radius": 2.5, "fine_band": 3,
       "bridge_weight": 10.0, "bridge_min_inside": 0.5, "repair_step": 0.5,
       "walk_first": True,  # new (issue 23): the old behaviour is walk_first=False
       "safe_circles": False}  # new (issue 23): the old behaviour is safe_circles=True

# a valid value other than the default, for every knob, as --option would give it (JSON-parsed)
OTHER = {"model": "ppnet-c1", "seg": "a/seg.pt", "gen": "a/gen.pt", "device": "cuda", "backend": "torch",
         "threads": 2, "fallback": "astar", "corridor_threshold": 0.25, "view": 128, "view_max": 256,
         "overlap": True, "straight": False, "net_chunk": 1, "frozen_views": 2, "batch_checker_cells": 4096,
         "cspace_view_cells": 4,
         "cspace_small_view": 0.5, "cspace_retry_view": 0.25, "large_map_side": 512, "decoder": "astar",
         "repair": False, "shortcut": False, "taut": False, "goal_radius": 2.0, "walk_steps": 8, "paper_trail": True, "centre_weight": 2.0,
         "safe": False, "smooth_px": 0.0, "bridge": False, "fine": 0, "fine_corridors": [[0.2, 3]],
         "fine_seed_radius": 3.5, "fine_band": 0, "bridge_weight": 5.0, "bridge_min_inside": 0.25, "repair_step": 0.25,
         "walk_first": False, "safe_circles": True}


def test_the_defaults_are_the_old_values():
    assert PPNetConfig().options() == OLD
    assert set(OTHER) == set(OLD) == set(knob_names())


def test_every_knob_is_settable_and_read_back():
    for name, value in OTHER.items():
        cfg = PPNetConfig.from_options({name: value})
        got = cfg.options()[name]
        want = tuple(map(tuple, value)) if name == "fine_corridors" else value
        assert got == want and got != OLD[name], name
        assert {k: v for k, v in cfg.options().items() if k != name} == {k: v for k, v in OLD.items() if k != name}
    # all at once, as the command line's strings
    as_text = {k: (json.dumps(v) if not isinstance(v, str) else v) for k, v in OTHER.items()}
    assert PPNetConfig.from_options(as_text).options()["fine_corridors"] == ((0.2, 3),)
    assert PPNetConfig.from_options(as_text).options() == {**OTHER, "fine_corridors": ((0.2, 3),)}


def test_unknown_keys_raise_naming_them_and_the_valid_ones():
    with pytest.raises(ValueError) as e:
        PPNetConfig.from_options({"decoderr": "astar", "bridge": False})
    msg = str(e.value)
    assert "'decoderr'" in msg and all(n in msg for n in knob_names())


@pytest.mark.parametrize("options, message", [
    ({"view_max": "abc"}, "option view_max must be int, got 'abc'"),
    ({"overlap": "yes"}, "option overlap must be bool, got 'yes'"),
    ({"threads": 1.5}, "option threads must be int or none, got 1.5"),
    ({"fine_corridors": [[0.1]]}, "option fine_corridors must be list of [threshold, dilation]"),
    ({"fine_corridors": [[1.5, 2]]}, "fine_corridors must be (threshold in (0, 1), dilation >= 0) pairs"),
    ({"decoder": "walk"}, "unknown decoder 'walk'; valid: greedy, astar, hybrid, bridge, paper"),
    ({"corridor_threshold": 1.5}, "corridor_threshold must be in (0, 1), got 1.5"),
    ({"view": 100}, "view must be 'auto', 'model' or a multiple of 32, got 100"),
    ({"fallback": "rrt"}, "unknown fallback 'rrt'; valid: astar (or none)"),
    ({"cspace_retry_view": 2}, "cspace_retry_view must be in (0, 1], got 2.0"),
])
def test_bad_values_raise_one_clear_error(options, message):
    with pytest.raises(ValueError) as e:
        PPNetConfig.from_options(options)
    assert message in str(e.value)


def test_coercion_of_command_line_strings():
    assert coerce("view", "auto") == "auto" and coerce("view", "128") == 128 and coerce("view", 96) == 96
    assert coerce("threads", "none") is None and coerce("threads", "3") == 3
    assert coerce("straight", "false") is False and coerce("bridge_weight", 3) == 3.0
    assert coerce("model", Path("runs/x")) == "runs/x"


def test_the_extraction_knobs_are_nested_and_flat_in_options():
    cfg = PPNetConfig.from_options({"decoder": "greedy", "fine": 512, "view": "auto"})
    assert cfg.extract == ExtractConfig(decoder="greedy", fine=512) and cfg.view == "auto"
    assert knob_names() == tuple(f.name for f in fields(PPNetConfig) if f.name != "extract") + tuple(
        f.name for f in fields(ExtractConfig))


def test_the_planners_take_their_knobs_through_the_config():
    from ppnet.planners.ppnet.planner import AutoPPNetPlanner, PPNetPlanner

    pl = PPNetPlanner(model="ppnet-c1-64", net_chunk=2, bridge_weight=3.0, straight=False)
    assert pl.config.net_chunk == 2 and pl.extract.bridge_weight == 3.0 and not pl.straight
    assert not hasattr(pl, "options")  # no second copy of the knobs
    with pytest.raises(ValueError, match="unknown PPNet option"):
        PPNetPlanner(model="ppnet-c1-64", no_such_knob=1)
    with pytest.raises(ValueError, match="unknown PPNet option"):
        AutoPPNetPlanner(no_such_knob=1)
    with pytest.raises(ValueError, match="option large_map_side must be int"):
        AutoPPNetPlanner(large_map_side="big")
    auto = AutoPPNetPlanner(large_map_side=4096, straight=False)
    grid = np.zeros((256, 256), bool)
    from ppnet.problem import Problem

    p = Problem("open", 50.0, (5.0, 5.0), (45.0, 45.0), 1.0, grid=grid)
    names = [str(m) for m in auto.problem_models(p)]
    assert "ppnet-large" not in names  # a 256 px map is no large map at large_map_side 4096
    assert "ppnet-large" in [str(m) for m in AutoPPNetPlanner().problem_models(p)]
    assert auto.planner(names[0]).config.straight is False  # every model's planner gets the knobs


def test_list_planners_verbose_lists_every_knob_of_the_dataclass(capsys):
    assert main(["plan", "--list-planners", "--verbose"]) == 0
    out = capsys.readouterr().out
    blocks = dict(re.findall(r"^(\S+) .*\n((?:    .*\n)*)", out, re.M))
    for name in ("ppnet", "ppnet_astar"):
        listed = [line.split()[0] for line in blocks[name].splitlines()]
        assert listed == list(knob_names()) == [k.name for k in knobs()]
        assert "default 0.3 " in blocks[name] and "fine_corridors" in blocks[name]
    assert re.search(r"fallback +str \| none +default \"astar\"", blocks["ppnet_astar"])
    assert [line.split()[0] for line in blocks["astar"].splitlines()] == list(PLANNERS["astar"].options)
    assert blocks["optimum"].strip() == "(no options)"
    for k in planner_knobs("astar") + planner_knobs("bitstar") + planner_knobs("mpnet"):
        assert k.type != "?" and k.doc, k
    assert [k.name for k in planner_knobs("bitstar")] == list(OMPL_OPTIONS)
    assert [k.default for k in planner_knobs("astar")][:2] == [0, 8]


def test_an_unknown_option_exits_2_with_the_valid_keys(capsys):
    argv = ["plan", "--map", str(ARENA), "--start", "5", "5", "--goal", "40", "40", "--clearance", "1"]
    assert main(argv + ["--planner", "ppnet", "--option", "bridge_wieght=3"]) == 2
    err = capsys.readouterr().err
    assert "bridge_wieght" in err and "bridge_weight" in err and "large_map_side" in err and len(err.splitlines()) == 1
    assert main(argv + ["--planner", "ppnet", "--option", "fine=lots"]) == 2
    assert "option fine must be int, got 'lots'" in capsys.readouterr().err
    # knobs set per run on the command line: the plan runs and says so
    assert main(argv + ["--planner", "ppnet", "--option", "fine_corridors=[[0.1, 2]]", "--option",
                        "bridge_weight=2.5", "--option", "straight=false"]) == 0
    assert json.loads(capsys.readouterr().out)["success"] is True


def test_usage_md_lists_the_knobs_as_the_dataclass_has_them():
    text = (ROOT / "docs" / "usage.md").read_text()
    m = re.search(r"<!-- knobs: begin.*?-->\n(.*?)<!-- knobs: end -->", text, re.S)
    assert m, "docs/usage.md lacks the knobs table"
    assert m.group(1) == knobs_markdown(), ("docs/usage.md's knobs table is stale: regenerate it with "
                                            "python -c 'from ppnet.planners.ppnet.config import knobs_markdown; "
                                            "print(knobs_markdown(), end=\"\")'")


# ------------------------------------------------------------------ one checked simplification


def _old_sequence(raw, chk, step, shortcut=True, taut=True, repair=True):
    """The sequence extraction ran itself before it called simplify_checked (the reference)."""
    from ppnet.geometry.paths import pull_taut
    from ppnet.geometry.paths import repair as repair_path
    from ppnet.geometry.paths import shortcut as shortcut_path

    path = shortcut_path(raw, chk) if shortcut else raw
    valid = chk.check_path(path).valid
    repaired = False
    if repair and not valid:
        fixed = repair_path(raw, chk, step)
        repaired = True
        path = shortcut_path(fixed, chk) if shortcut else fixed
        if not chk.check_path(path).valid and shortcut:
            path = shortcut_path(repair_path(path, chk, step), chk)
        valid = chk.check_path(path).valid
    if shortcut and taut and len(path) > 2 and valid:
        path = pull_taut(path, chk)
        valid = chk.check_path(path).valid
    return path, valid, repaired


def _noisy_paths(rng, problem, k=6):
    """Polylines from start to goal through random points (many cross obstacles)."""
    for _ in range(k):
        mid = rng.uniform(2.0, problem.world_size - 2.0, (rng.integers(3, 30), 2))
        yield np.vstack([problem.start, mid[np.argsort(mid[:, 0])], problem.goal])


def test_simplify_checked_is_the_old_extraction_sequence():
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.geometry.paths import simplify, simplify_checked
    from ppnet.geometry.validity import make_checker
    from ppnet.problem import map_problem

    rng = np.random.default_rng(3)
    problems = [generate_sample(i, 0, EdageConfig(image_size=64)).problem for i in range(4)]
    problems.append(map_problem(ARENA, (5, 5), (40, 40), 1.0))
    seen = {"repaired": 0, "valid": 0, "invalid": 0}
    for p in problems:
        chk = make_checker(p)
        for raw in _noisy_paths(rng, p):
            for flags in ((True, True, True), (True, False, True), (False, False, True), (True, True, False)):
                want = _old_sequence(raw, chk, 0.4, *flags)
                got = simplify_checked(raw, chk, flags[0], flags[0] and flags[1], 0.4 if flags[2] else None)
                np.testing.assert_array_equal(got.path, want[0])
                assert (got.valid, got.repaired) == want[1:]
                seen["repaired"] += got.repaired
                seen["valid" if got.valid else "invalid"] += 1
            np.testing.assert_array_equal(simplify(raw, chk), simplify_checked(raw, chk).path)
    assert min(seen.values()) >= 5, seen  # every branch ran


def test_extraction_ends_with_simplify_checked(monkeypatch):
    """Each decoder's raw path goes through ``simplify_checked`` and its result is the stage's."""
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.geometry import paths
    from ppnet.planners.ppnet import extract

    calls = []

    def spy(*args):
        out = paths.simplify_checked(*args)
        calls.append(out)
        return out

    monkeypatch.setattr(extract, "simplify_checked", spy)
    solved = 0
    for i in range(6):
        s = generate_sample(i, 0, EdageConfig(image_size=64))
        calls.clear()
        path, figs = extract.extract_path(s.problem, s.space, s.space.astype(float), ExtractConfig(fine=0))
        assert calls, "the extraction did not end with simplify_checked"
        if path is not None and figs["decoder_used"] != "fine":
            assert any(c.path is path for c in calls)  # the returned path is simplify_checked's own
            solved += 1
    assert solved >= 5


def test_worker_processes_get_the_config():
    """plan_batch(workers=2): each worker builds its planner from this planner's PPNetConfig
    (one inference thread), and plans as this one does."""
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.planners.ppnet.planner import PPNetPlanner

    probs = [generate_sample(7, i, EdageConfig(image_size=64)).problem for i in range(4)]
    pl = PPNetPlanner(model="ppnet-c1-64", straight=False, bridge_weight=10.0)
    try:
        single = [pl.plan(p) for p in probs]
        pooled = pl.plan_batch(probs, batch=2, workers=2)
        assert [r.path for r in pooled] == [r.path for r in single] and all(r.success for r in single)
    finally:
        pl.close()
