"""The generator registry: one entry per generator, every obstacle family and label planner
covered once, the manifest names the generator that ran, contradictory requests fail."""

import pytest

from ppnet.data.dataset import GenerateJob
from ppnet.data.edage import EdageConfig, edage_sample
from ppnet.data.families import OBSTACLES
from ppnet.data.registry import GENERATORS, LABEL_PLANNERS, METHODS, SAMPLED, generate_sample, generator_for


def test_every_obstacle_family_has_one_per_sample_generator():
    for obstacles in OBSTACLES:
        makers = [g for g in GENERATORS.values() if g.method == SAMPLED and obstacles in g.obstacles]
        assert len(makers) == 1 and makers[0].sample is not None, obstacles
    assert METHODS == (SAMPLED,) + LABEL_PLANNERS


def test_label_planners_are_planners_and_write_whole_datasets():
    from ppnet.planners import PLANNERS

    for m in LABEL_PLANNERS:
        g = generator_for(m, "circles")
        assert m in PLANNERS and g.sample is None and g.version == "planner-labelled/1"


def test_manifest_names_the_generator_that_ran(tmp_path):
    names = {o: GenerateJob(tmp_path, EdageConfig(obstacles=o), seed=0, count=1).manifest()["generator"]
             for o in OBSTACLES}
    assert names == {"circles": "edage-pp/1", "mixed": "edage-pp/1", "maps": "map-kind-astar/1",
                     "cspace": "map-kind-cspace/1"}


def test_generate_sample_picks_the_generator_of_the_config():
    cfg = EdageConfig(image_size=64, obstacles="maps")
    s = generate_sample(3, 1, cfg)
    assert s.problem.kind == "map" and "map_kind" in s.problem.extra
    with pytest.raises(ValueError, match="EDaGe-PP makes circles or mixed"):
        edage_sample(3, 1, cfg)
    c = EdageConfig(image_size=64)
    assert generate_sample(3, 1, c).problem.to_dict() == edage_sample(3, 1, c).problem.to_dict()


@pytest.mark.parametrize("method, obstacles, message", [
    ("bogus", "circles", "unknown generation method 'bogus'"),
    (SAMPLED, "lava", "unknown obstacles 'lava'"),
    ("rrtstar", "maps", "makes obstacles circles only"),
])
def test_bad_requests_name_what_is_valid(method, obstacles, message):
    with pytest.raises(ValueError, match=message):
        generator_for(method, obstacles)


def test_cli_refuses_a_planner_on_map_obstacles(tmp_path, capsys):
    from ppnet.cli import main

    rc = main(["generate", "--out", str(tmp_path / "d"), "--count", "2", "--method", "rrtstar",
               "--obstacles", "maps", "--quiet"])
    err = capsys.readouterr().err
    assert rc == 2 and err.count("\n") == 1 and "circles only" in err
    assert not (tmp_path / "d").exists()


def test_a_planner_labelled_dataset_names_its_label_source_and_verifies(tmp_path):
    """The manifest of a planner-labelled dataset says planner-labelled/1 (not edage-pp/1) and
    which planner made the labels; ``verify`` passes. A stand-in for the planner: grid A*."""
    from ppnet.data.dataset import read_manifest, verify_dataset
    from ppnet.data.edage import EdageConfig
    from ppnet.data.planned import PlannerJob, generate_planner_dataset
    from ppnet.planners.astar import AStarPlanner

    def solve(method, problems, options, workers, timeout_s):
        return [{**AStarPlanner().plan(p).to_dict(), "threshold_reached": True} for p in problems]

    job = PlannerJob(tmp_path / "ds", 2, seed=1, cfg=EdageConfig(image_size=64), method="bitstar")
    s = generate_planner_dataset(job, solve, progress=False)
    man = read_manifest(tmp_path / "ds")
    assert s["generated"] == 2 and man["generator"] == "planner-labelled/1" and man["labels"]["method"] == "bitstar"
    assert verify_dataset(tmp_path / "ds", progress=False) == (2, [])


def test_cspace_samples_are_pure_and_their_label_is_valid_on_the_map():
    import numpy as np

    from ppnet.data.edage import EdageConfig
    from ppnet.data.maptraining import CSPACE_CELLS, cspace_arrays
    from ppnet.data.registry import GENERATORS, generate_sample
    from ppnet.geometry.validity import check_path

    cfg = EdageConfig(clearance=1.0, world_size=200.0, image_size=32, obstacles="cspace")
    a, b = generate_sample(3, 1, cfg), generate_sample(3, 1, cfg)
    assert np.array_equal(a.image, b.image) and np.array_equal(a.path, b.path)
    assert a.problem.grid.shape == (CSPACE_CELLS * 32,) * 2  # the problem is the map itself
    assert check_path(a.problem, a.path).valid
    img, space, wp = cspace_arrays(a.problem.grid, a.path, a.problem.start, a.problem.goal, 200.0, 1.0, 32, cfg.marker)
    assert np.array_equal(img, a.image) and np.array_equal(space, a.space) and np.array_equal(wp, a.waypoints)
    assert space.sum() > wp.sum()  # the tube is wider than the line
    assert GENERATORS["map-kind-cspace"].version == "map-kind-cspace/1"
