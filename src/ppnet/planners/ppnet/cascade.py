"""Which shipped model plans which problem: the cascade of a clearance, the large-map models.

The card's ``"clearance"`` says which problems a model was trained for;
:func:`model_for_clearance` picks the nearest relative to the world's side, and
:func:`cascade_for_clearance` the models shipped for that clearance in the order of their
cards' ``"cascade"`` (:class:`ppnet.planners.ppnet.planner.AutoPPNetPlanner` plans with them: the
first on every problem, the next on what the one before it did not solve). Large-map models
(card ``"render": "cspace"``, :func:`large_map_models`) are chosen by the map's size instead and
run first on maps of at least ``large_map_side`` cells per side (:class:`ppnet.planners.ppnet.config.PPNetConfig`).
"""

from __future__ import annotations

import math

from ppnet.nn.zoo import TRAIN_WORLD, shipped_cards


def model_for_clearance(clearance: float, world_size: float = TRAIN_WORLD) -> tuple[str, float]:
    """(model name, its clearance) of the shipped model whose clearance, relative to its training
    world's side, is nearest (by ratio) to ``clearance / world_size``: what matters is how many
    pixels the clearance spans in the network's view, not its value in the user's units (c = 0.3 m
    on a 20 m floor plan is the c = 0.75 of a 50-unit world). Among equals: the model whose card
    does not say "default": false, then the lowest ``"cascade"`` (the first of a cascade), then
    by name."""
    return _nearest(shipped_cards(), clearance, world_size)


def _nearest(cards: dict[str, dict], clearance: float, world_size: float) -> tuple[str, float]:
    """:func:`model_for_clearance` among ``cards``."""
    if not cards:
        raise ValueError("no trained model is shipped in this installation (ppnet/weights is empty); "
                         "pass --model FOLDER")
    if not (clearance > 0 and world_size > 0):
        raise ValueError(f"clearance and world size must be > 0, got {clearance!r}, {world_size!r}")
    cards = {n: c for n, c in cards.items() if not is_large_map_model(c)}
    if not cards:
        raise ValueError("only large-map models are shipped in this installation; pass --model FOLDER")
    rel = clearance / world_size

    def gap(n: str) -> float:
        c = float(cards[n]["clearance"]) / float(cards[n].get("world_size", TRAIN_WORLD))
        return abs(math.log(c / rel))

    name = min(cards, key=lambda n: (round(gap(n), 12), cards[n].get("default", True) is False,
                                     int(cards[n].get("cascade", 0)), n))
    return name, float(cards[name]["clearance"])


# the knob large_map_side (PPNetConfig, default 256): maps of at least that many cells per side go to
# the large-map models first: on the 256 px map suite ppnet-large alone solves 199/200 (c = 1 and 3)
# against the cascade's 97.0 / 95.5 %, on 128 px maps 90 / 73 % against the cascade's 99 % (docs/benchmarks.md, "Any map")


def is_large_map_model(card: dict) -> bool:
    """A model trained on the clearance views of large maps (card ``"render": "cspace"``,
    data family "cspace"): it sees the clearance in its input, so it is chosen by the map's
    size (:func:`large_map_models`), not by the clearance."""
    return card.get("render") == "cspace"


def large_map_models() -> list[str]:
    """The shipped large-map models (:func:`is_large_map_model`) that are defaults, in the
    order of their cards' ``"cascade"``: ``ppnet.planners.ppnet.planner.AutoPPNetPlanner`` runs them first
    on maps of at least ``large_map_side`` cells per side, before the clearance's cascade."""
    cards = shipped_cards()
    names = [n for n, c in cards.items() if is_large_map_model(c) and c.get("default", True) is not False]
    return sorted(names, key=lambda n: (int(cards[n].get("cascade", 0)), n))


def cascade_for_clearance(clearance: float, world_size: float = TRAIN_WORLD) -> tuple[list[str], float]:
    """(model names, their clearance): :func:`model_for_clearance`'s model and every other
    default model shipped for the same clearance and training world, in the order of their
    cards' ``"cascade"`` (0 first; then by name). A model that is not the default is only in a
    cascade when it is the nearest one itself."""
    cards = {n: c for n, c in shipped_cards().items() if not is_large_map_model(c)}  # read once
    name, c = _nearest(cards, clearance, world_size)
    world = float(cards[name].get("world_size", TRAIN_WORLD))
    same = [n for n, card in cards.items()
            if n == name or (card.get("default", True) is not False and float(card["clearance"]) == c
                             and float(card.get("world_size", TRAIN_WORLD)) == world)]
    return sorted(same, key=lambda n: (int(cards[n].get("cascade", 0)), n)), c
