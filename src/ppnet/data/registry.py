"""The generators of training data, in one dict.

``GENERATORS`` is read by ``ppnet generate`` (the choices of ``--method`` and ``--obstacles``
and the generator they select), by the dataset writer (which per-sample function runs) and
by the manifest (its ``"generator"`` field names the generator that made the data):

* ``edage-pp/1``: EDaGe-PP (:mod:`ppnet.data.edage`): a path first, obstacles set around it;
  the label is the (tightened) path. Circle worlds, or circles + rectangles + walls.
* ``map-kind-astar/1``: the map-kind generator (:mod:`ppnet.data.mapmakers`, :mod:`ppnet.data.maptraining`): a maze, bug trap,
  rooms, rectangles or walls first; the label is grid A* + shortcut.
* ``map-kind-cspace/1``: large maps (:func:`ppnet.data.maptraining.cspace_sample`) at 4 cells per
  image pixel, the image their clearance view (``ppnet.geometry.fields.clearance_view``); the
  label is grid A* on the map's own cells + shortcut. For the large-map model.
* ``planner-labelled/1``: EDaGe-PP circle problems labelled by a classical planner
  (:mod:`ppnet.data.planned`, the paper's Table III); ``labels.method`` says which.

On the command line ``--method edage`` (the default) means "no planner": the per-sample
generator of ``--obstacles``, EDaGe-PP or, for ``maps``, the map-kind generator.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ppnet.data.families import OBSTACLES

if TYPE_CHECKING:
    from ppnet.data.edage import EdageConfig
    from ppnet.data.sample import Sample

SAMPLED = "edage"  # the --method of the per-sample generators (no planner in the loop)
# planners (names of ppnet.planners.PLANNERS) that can label a dataset (ppnet.data.planned)
LABEL_PLANNERS = ("rrtstar", "informed_rrtstar", "bitstar", "abitstar", "aitstar", "eitstar", "aorrtc")


@dataclass(frozen=True)
class Generator:
    version: str  # the manifest's "generator" field
    about: str  # what makes the problems and what makes the labels, one line
    method: str  # the `ppnet generate --method` that selects it: SAMPLED or a planner name
    obstacles: tuple[str, ...]  # the `--obstacles` families (EdageConfig.obstacles) it makes
    sample: Callable[[int, int, EdageConfig], Sample] | None = None  # pure (seed, index, cfg) -> Sample;
    #                                                           None: a whole dataset (ppnet.data.planned)


# The per-sample functions, imported when a sample is made: reading this dict (the CLI's choices)
# imports no generator (nor numba, which they compile with).
def edage_sample(seed: int, index: int, cfg: EdageConfig) -> Sample:
    from ppnet.data.edage import edage_sample

    return edage_sample(seed, index, cfg)


def map_sample(seed: int, index: int, cfg: EdageConfig) -> Sample:
    from ppnet.data.maptraining import map_sample

    return map_sample(seed, index, cfg)


def cspace_sample(seed: int, index: int, cfg: EdageConfig) -> Sample:
    from ppnet.data.maptraining import cspace_sample

    return cspace_sample(seed, index, cfg)


GENERATORS: dict[str, Generator] = {
    "edage": Generator("edage-pp/1", "EDaGe-PP: path first, obstacles around it; label = the tightened path",
                       SAMPLED, ("circles", "mixed"), edage_sample),
    "map-kind": Generator("map-kind-astar/1", "mazes, bug traps, rooms, rectangles, walls; label = grid A* + "
                          "shortcut (not EDaGe-PP)", SAMPLED, ("maps",), map_sample),
    "map-kind-cspace": Generator("map-kind-cspace/1", "large rooms, mazes, forests, map kinds seen in their clearance "
                                 "view; label = grid A* on the map's cells + shortcut", SAMPLED, ("cspace",), cspace_sample),
    **{m: Generator("planner-labelled/1", f"EDaGe-PP circle problems; label = {m} until 1.05 x EDaGe-PP's cost",
                    m, ("circles",)) for m in LABEL_PLANNERS},
}

METHODS = tuple(dict.fromkeys(g.method for g in GENERATORS.values()))  # --method choices, SAMPLED first
assert set(o for g in GENERATORS.values() for o in g.obstacles) == set(OBSTACLES), "a family without a generator"


def generator_for(method: str, obstacles: str) -> Generator:
    """The generator that ``ppnet generate --method METHOD --obstacles OBSTACLES`` runs."""
    for g in GENERATORS.values():
        if g.method == method and obstacles in g.obstacles:
            return g
    if method not in METHODS:
        raise ValueError(f"unknown generation method {method!r}; valid: {', '.join(METHODS)}")
    if obstacles not in OBSTACLES:
        raise ValueError(f"unknown obstacles {obstacles!r}; valid: {', '.join(OBSTACLES)}")
    valid = sorted({o for g in GENERATORS.values() if g.method == method for o in g.obstacles})
    raise ValueError(f"method {method!r} makes obstacles {', '.join(valid)} only, got {obstacles!r}")


def generate_sample(seed: int, index: int, cfg: EdageConfig | None = None) -> Sample:
    """Sample ``index`` of dataset ``seed`` from the per-sample generator of ``cfg.obstacles``
    (EDaGe-PP for circles and mixed, the map-kind generator for maps): pure in (seed, index, cfg)."""
    if cfg is None:
        from ppnet.data.edage import EdageConfig

        cfg = EdageConfig()
    return generator_for(SAMPLED, cfg.obstacles).sample(seed, index, cfg)
