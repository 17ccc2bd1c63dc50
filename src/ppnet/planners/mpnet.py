"""The planner ``mpnet``: MPNetPath:NP(B), neural planning only (the paper's Table IV baseline).

Per problem (Qureshi et al., Alg. "MPNet" with neural replanning, no classical planner inside):

1. **Encode** the world: Enet's latent of the obstacle point cloud (:func:`ppnet.nn.mpnet.obstacle_cloud`).
2. **Bidirectional neural planning**: two paths grow from start and goal, alternately one Pnet
   step each (the growing end steps towards the other path's end), until the straight segment
   between the two ends is valid with the clearance (``plan_steps`` Pnet steps at most).
3. **Lazy states contraction**: drop every state a straight valid segment can skip
   (:func:`ppnet.geometry.paths.shortcut_exact`).
4. **Feasibility**: every state and every segment checked with the clearance by the exact checker.
5. **Neural replanning** of an infeasible path: states in collision are dropped, and each
   consecutive pair whose segment is not valid is re-planned by step 2 between the pair; then 3
   and 4 again, until the path is feasible or ``replan_steps`` Pnet steps are spent.

The paper's budget is 130 iterations, 50 of them for replanning: here 80 Pnet steps of planning
and 50 of replanning (a step = one new state from Pnet). Dropout stays on while planning, with
masks drawn from a generator seeded by (``seed``, problem id): same seed, same path. A success is
re-checked by :func:`ppnet.planners.base.finish` like every planner's; a failure says why (no
connection within the planning steps, or replanning steps spent).
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ppnet.geometry.paths import shortcut_exact
from ppnet.geometry.validity import make_checker
from ppnet.nn.checkpoint import load_model, model_kind
from ppnet.nn.mpnet import MPNetNumpy, cloud_input, from_unit, obstacle_cloud, problem_seed, to_unit
from ppnet.planners.base import PlanResult, finish
from ppnet.problem import Problem

MODEL_FILE = "mpnet.pt"


@dataclass(frozen=True)
class MPNetPlanConfig:
    plan_steps: int = 80  # Pnet steps of bidirectional planning (paper: 130 iterations in all ...)
    replan_steps: int = 50  # ... of which 50 for replanning
    seed: int = 0  # dropout masks and obstacle cloud, per problem

    def __post_init__(self):
        if self.plan_steps < 1 or self.replan_steps < 0:
            raise ValueError(f"need plan_steps >= 1 and replan_steps >= 0, got {self.plan_steps=}, "
                             f"{self.replan_steps=}")


def resolve_mpnet(model: str | Path | None, clearance: float = 1.0, world_size: float = 50.0) -> Path:
    """An MPNet model file from a folder holding ``mpnet.pt``, the file itself, a shipped name, or
    (None) the shipped MPNet whose card's clearance relative to its world is nearest (by ratio)
    ``clearance / world_size``, as PPNet's models are chosen."""
    import math

    from ppnet.nn.zoo import TRAIN_WORLD, weights_dir

    shipped = {p.name: p for p in sorted(weights_dir().glob("*")) if (p / MODEL_FILE).is_file()}
    if model is None:
        if not shipped:
            raise ValueError("no MPNet model is shipped in this installation; pass --option model=DIR")

        def gap(p: Path) -> float:
            card = json.loads((p / "model_card.json").read_text()) if (p / "model_card.json").exists() else {}
            rel = float(card.get("clearance", 1.0)) / float(card.get("world_size", TRAIN_WORLD))
            return round(abs(math.log(rel * world_size / clearance)), 12)

        return min(shipped.values(), key=lambda p: (gap(p), p.name)) / MODEL_FILE
    p = Path(model)
    if p.is_file():
        return p
    if (p / MODEL_FILE).is_file():
        return p / MODEL_FILE
    if str(model) in shipped:
        return shipped[str(model)] / MODEL_FILE
    raise ValueError(f"no MPNet model at {str(model)!r} (a folder with {MODEL_FILE}, the file, or a shipped name: "
                     f"{', '.join(shipped) or 'none'})")


class MPNetPlanner:
    """MPNetPath:NP(B) behind the planner contract (name ``mpnet``)."""

    name = "mpnet"

    def __init__(self, model: str | Path | None = None, seed: int = 0, plan_steps: int = 80,
                 replan_steps: int = 50):
        self.config = MPNetPlanConfig(int(plan_steps), int(replan_steps), int(seed))
        self._model_arg = model
        self._nets: dict[Path, MPNetNumpy] = {}  # loaded model files
        self._chosen: dict[tuple[float, float], Path] = {}  # (clearance, world size) -> model file
        self._fixed: tuple[MPNetNumpy, Path] | None = None

    @classmethod
    def from_model(cls, model, seed: int = 0, **kw) -> "MPNetPlanner":
        """A planner on an in-memory :class:`ppnet.nn.mpnet.MPNet` (training's validation)."""
        planner = cls(seed=seed, **kw)
        planner._fixed = (MPNetNumpy(model), Path("(in memory)") / MODEL_FILE)
        return planner

    def net_for(self, clearance: float, world_size: float = 50.0) -> tuple[MPNetNumpy, Path]:
        if self._fixed is not None:
            return self._fixed
        key = (float(clearance), float(world_size))
        if key not in self._chosen:  # the weights folder and cards are read once per key, not per problem
            self._chosen[key] = resolve_mpnet(self._model_arg, clearance, world_size)
        path = self._chosen[key]
        if path not in self._nets:
            model, _ = load_model(path)
            if model_kind(model) != "mpnet":
                raise ValueError(f"{path} is a {model_kind(model)} model, not an MPNet")
            self._nets[path] = MPNetNumpy(model)
        return self._nets[path], path

    def plan(self, problem: Problem) -> PlanResult:
        t0 = time.perf_counter()
        cfg = self.config
        net, path = self.net_for(problem.clearance, problem.world_size)
        chk = make_checker(problem)
        S = float(problem.world_size)
        start, goal = np.asarray(problem.start, float), np.asarray(problem.goal, float)
        extras = {"model": path.parent.name, "steps_plan": 0, "steps_replan": 0, "replans": 0}
        if not chk.points_valid(np.stack([start, goal])).all():
            return finish(problem, None, t0, extras, "start or goal violates the clearance", chk)
        rng = np.random.default_rng(problem_seed(cfg.seed, problem.id))
        z = net.encode(cloud_input(obstacle_cloud(problem, net.cfg.points, cfg.seed), S))

        def seg_ok(a, b) -> bool:
            return bool(chk.segments_valid(a[None], b[None])[0])

        def neural(a, b, budget: int):
            """Bidirectional neural planning a -> b: (states or None, steps used)."""
            A, B = [a], [b]
            za, zb = to_unit(a, S), to_unit(b, S)
            ends = [za, zb]
            used = 0
            grow_a = True
            while not seg_ok(A[-1], B[-1]):
                if used >= budget:
                    return None, used
                i = 0 if grow_a else 1
                u = np.clip(net.step(z, ends[i], ends[1 - i], rng), -1.0, 1.0)
                ends[i] = u.astype(np.float32)
                (A if grow_a else B).append(np.clip(from_unit(u, S), 0.0, S))
                used += 1
                grow_a = not grow_a
            return np.array(A + B[::-1]), used

        P, used = neural(start, goal, cfg.plan_steps)
        extras["steps_plan"] = used
        if P is None:
            return finish(problem, None, t0, extras,
                          f"no feasible connection: the two ends did not meet in {cfg.plan_steps} neural steps", chk)
        left = cfg.replan_steps
        while True:
            P = shortcut_exact(P, chk)  # lazy states contraction
            ok_pts = chk.points_valid(P)
            ok_seg = chk.segments_valid(P[:-1], P[1:])
            if ok_pts.all() and ok_seg.all():
                extras["solved_by"] = "neural replanning" if extras["replans"] else "neural planning"
                return finish(problem, P, t0, extras, checker=chk)
            if left <= 0:
                return finish(problem, None, t0, extras,
                              f"iterations exhausted: {cfg.replan_steps} replanning steps spent, "
                              f"{int((~ok_seg).sum())} segments still infeasible", chk)
            extras["replans"] += 1
            P = P[ok_pts]  # states in collision are dropped (start and goal are valid)
            out = [P[0]]
            for a, b in zip(P[:-1], P[1:]):
                if left > 0 and not seg_ok(a, b):
                    mini, used = neural(a, b, left)
                    left -= used
                    extras["steps_replan"] += used
                    if mini is not None:
                        out.extend(mini[1:-1])
                out.append(b)
            P = np.array(out)
