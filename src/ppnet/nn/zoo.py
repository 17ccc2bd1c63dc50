"""Shipped models: ``ppnet/weights/<name>/`` with ``seg.pt``, ``gen.pt`` and ``model_card.json``.

The card's ``"clearance"`` says which problems a model was trained for. ``AutoPPNetPlanner``
plans each problem with the shipped model of the nearest clearance (warning once when it is
not an exact match), loading each model once.
"""

from __future__ import annotations

import json
import sys

from ppnet.nn.planner import PPNetPlanner, shipped_models, weights_dir


def shipped_cards() -> dict[str, dict]:
    """Model name -> model card, for every shipped model that has one."""
    out = {}
    for name in shipped_models():
        card = weights_dir() / name / "model_card.json"
        if card.exists():
            out[name] = json.loads(card.read_text())
    return out


def model_for_clearance(clearance: float) -> tuple[str, float]:
    """(model name, its clearance) of the shipped model whose clearance is nearest."""
    cards = shipped_cards()
    if not cards:
        raise ValueError("no trained model is shipped in this installation (ppnet/weights is empty); "
                         "pass --model FOLDER")
    name = min(cards, key=lambda n: (abs(float(cards[n]["clearance"]) - clearance), n))
    return name, float(cards[name]["clearance"])


class AutoPPNetPlanner:
    """PPNet with the shipped model chosen per problem by its clearance."""

    name = "ppnet"

    def __init__(self, **options):
        self.options = options  # passed to every PPNetPlanner (backend, decoder, ...)
        self._planners: dict[str, PPNetPlanner] = {}
        self._warned: set = set()

    def planner_for(self, clearance: float) -> PPNetPlanner:
        name, c = model_for_clearance(clearance)
        if abs(c - clearance) > 1e-9 and clearance not in self._warned:
            print(f"ppnet: warning: no shipped model for clearance {clearance:g}; using {name} "
                  f"(trained for clearance {c:g})", file=sys.stderr)
            self._warned.add(clearance)
        if name not in self._planners:
            self._planners[name] = PPNetPlanner(model=name, **self.options)
        return self._planners[name]

    def plan(self, problem):
        return self.planner_for(problem.clearance).plan(problem)

    def plan_batch(self, problems, batch: int = 16):
        out = [None] * len(problems)
        groups: dict[str, list[int]] = {}
        for i, p in enumerate(problems):
            groups.setdefault(model_for_clearance(p.clearance)[0], []).append(i)
        for name, idx in groups.items():
            pl = self.planner_for(problems[idx[0]].clearance)
            for i, r in zip(idx, pl.plan_batch([problems[i] for i in idx], batch)):
                out[i] = r
        return out


def write_model_card(folder, clearance: float, **fields) -> dict:
    """``model_card.json`` of a packed model folder: the pack's ``card.json`` (presets,
    parameter counts, iterations, validation) plus ``clearance`` and whatever is given
    (training data, wall time, hardware, held-out figures)."""
    from pathlib import Path

    from ppnet.io import atomic_write_text

    folder = Path(folder)
    base = folder / "card.json"
    card = json.loads(base.read_text()) if base.exists() else {}
    card.update(fields)
    card["clearance"] = float(clearance)
    atomic_write_text(folder / "model_card.json", json.dumps(card, indent=2, sort_keys=True) + "\n")
    return card
