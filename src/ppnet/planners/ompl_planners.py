"""OMPL's asymptotically optimal planners behind the planner contract. The ONLY module that
imports ``ompl``.

Two OMPL wheels are in play, and this module speaks to both (their Python APIs agree on
the names used here):

* ``ompl`` 2.0.x (nanobind): RRTstar, InformedRRTstar, BITstar, AORRTC;
* ``ompl`` 1.7.0 (Py++/boost.python): the above but AORRTC, plus ABITstar, AITstar,
  EITstar. Its interpreter aborts at exit (double free), so it only ever runs inside the
  worker processes of :mod:`ppnet.bench.workers`, in its own venv.

The setting (OMPL's vocabulary): a 2D real-vector state space with bounds [0, S]^2; a
state is valid when its distance to every obstacle is >= c; motions are checked exactly on
circle worlds (closed-form segment-to-centre distance against ``r + c``) and with the
problem's grid checker on maps (EIT* ignores motion validators and checks states along
its edges: it gets states every ``edge_step`` and a clearance raised by the margin that
makes those checks exact); the objective is path length. No path simplification: the
reported path is the planner's own (a benchmark's ``polish=true``, :mod:`ppnet.bench.polish`,
polishes every planner's path alike).

Modes (:class:`OmplConfig`): a fixed time budget (``until=None``); or run until the cost is
<= ``until`` x the reference cost (the problem's ``optimal_cost``/``target_cost`` extra, or
the exact optimum computed here) or the time limit. The objective's cost threshold stops
the planners that honour it; a termination condition that polls the planner's
``bestCost()`` between iterations stops the others (AORRTC ignores the threshold) and
records every improvement with its time, so the time at which the threshold was first
reached is known to within one planner iteration. (The intermediate-solution callback is
not callable from Python in the 2.0 bindings.)

Seeding: OMPL seeds every RNG it creates from one process-wide seed that can be set only
once, before any planning. :func:`seed_process` sets it; a worker process sets it once, so
a run is reproducible for a given assignment of problems to workers (``--workers 1``:
bit-for-bit).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from ppnet.geometry.distance import segment_clear_of_circles
from ppnet.planners.base import PlanResult, finish
from ppnet.problem import Problem

ou.setLogLevel(ou.LOG_NONE)

# planner name on the command line -> OMPL class name
OMPL_CLASSES = {
    "rrtstar": "RRTstar",
    "informed_rrtstar": "InformedRRTstar",
    "bitstar": "BITstar",
    "abitstar": "ABITstar",
    "aitstar": "AITstar",
    "eitstar": "EITstar",
    "aorrtc": "AORRTC",
}

# planners that check edges by sampling states instead of calling the motion validator
DENSE_STATE_PLANNERS = {"eitstar"}

_SEEDED: list[int] = []


def ompl_version() -> str:
    import ompl

    v = getattr(ompl, "__version__", None)
    if v:
        return str(v)
    try:
        from importlib.metadata import version

        return version("ompl")
    except Exception:  # pragma: no cover - metadata missing
        return "unknown"


def bound_planners() -> list[str]:
    """Our names of the planners this OMPL build binds."""
    return [name for name, cls in OMPL_CLASSES.items() if hasattr(og, cls)]


def seed_process(seed: int) -> None:
    """Set OMPL's process-wide seed (only the first call has an effect)."""
    if not _SEEDED:
        ou.RNG.setSeed(int(seed))
        _SEEDED.append(int(seed))


@dataclass
class OmplConfig:
    time_limit: float = 1.0  # seconds: the budget (fixed mode) or the cap (until mode)
    until: float | None = None  # stop once cost <= until * reference (e.g. 1.05); None: use the budget
    reference: str = "optimal_cost"  # problem.extra key of the reference cost (exact optimum if missing)
    seed: int = 0  # OMPL process seed (see module doc)
    range: float = 0.0  # RRT*/IRRT* extension range; 0: OMPL's default (0.2 x extent)
    edge_step: float = 0.05  # world units between the states EIT* checks along an edge

    def __post_init__(self):
        if not (self.time_limit > 0 and math.isfinite(self.time_limit)):
            raise ValueError(f"time_limit must be > 0 seconds, got {self.time_limit!r}")
        if self.until is not None and not self.until >= 1.0:
            raise ValueError(f"until must be >= 1 (a cost ratio), got {self.until!r}")


# ----------------------------------------------------------------------------- validity


def _circle_callbacks(circles: np.ndarray, clearance: float):
    """Closures: exact point and segment tests against inflated circles (the segment test is
    the compiled one of :mod:`ppnet.geometry.distance`)."""
    C = np.ascontiguousarray(circles, dtype=np.float64).reshape(-1, 3)
    clearance = float(clearance)
    cx = C[:, 0].tolist()
    cy = C[:, 1].tolist()
    R = (C[:, 2] + clearance).tolist()
    R2 = [r * r for r in R]
    data = list(zip(cx, cy, R, R2))

    def point_ok(x: float, y: float) -> bool:
        for px, py, _, r2 in data:
            dx = x - px
            dy = y - py
            if dx * dx + dy * dy < r2:
                return False
        return True

    def segment_ok(ax: float, ay: float, bx: float, by: float) -> bool:
        return segment_clear_of_circles(ax, ay, bx, by, C, clearance)

    return point_ok, segment_ok


def _grid_callbacks(problem: Problem, clearance: float):
    from ppnet.geometry.validity import make_checker

    chk = make_checker(problem, clearance)

    def point_ok(x: float, y: float) -> bool:
        return bool(chk.points_valid(np.array([[x, y]]))[0])

    def segment_ok(ax: float, ay: float, bx: float, by: float) -> bool:
        return bool(chk.segments_valid(np.array([[ax, ay]]), np.array([[bx, by]]))[0])

    return point_ok, segment_ok


class _MotionValidator(ob.MotionValidator):
    def __init__(self, si, segment_ok):
        super().__init__(si)
        self._segment_ok = segment_ok

    def checkMotion(self, *args):  # (s1, s2) or (s1, s2, last_valid): the exact test either way
        s1, s2 = args[0], args[1]
        return self._segment_ok(s1[0], s1[1], s2[0], s2[1])


BOOST_PYTHON = not ompl_version().startswith("2.")  # ompl 1.7.0: Py++/boost.python wrappers


def _state_space(S: float):
    """R^2 with bounds [0, S]^2. On ompl 1.7.0 a space constructed from Python is a
    boost.python wrapper whose every virtual call (distance, interpolate, ... millions per
    solve) first looks for a Python override: 5x slower planners. The R^2 subspace that
    SE2StateSpace's C++ constructor makes is a plain C++ object; we use that one.
    Returns (space, owner to keep alive)."""
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0.0)
    bounds.setHigh(S)
    if BOOST_PYTHON:
        se2 = ob.SE2StateSpace()
        se2.setBounds(bounds)  # the bounds of its R^2 subspace
        space = se2.getSubspace(0)
        return space, se2
    space = ob.RealVectorStateSpace(2)
    space.setBounds(bounds)
    return space, None


def _state(space, x: float, y: float):
    try:
        st = ob.State(space)  # ompl 1.7
    except TypeError:
        st = space.allocState()  # ompl 2.0
    st[0] = float(x)
    st[1] = float(y)
    return st


def _termination_condition(fn):
    fn_type = getattr(ob, "PlannerTerminationConditionFn", None)  # ompl 1.7 wraps callables
    return ob.PlannerTerminationCondition(fn_type(fn) if fn_type else fn)


def reference_cost(problem: Problem, key: str) -> float:
    v = problem.extra.get(key)
    if v is None and key != "target_cost":
        v = problem.extra.get("target_cost")
    if v is not None:
        return float(v)
    from ppnet.planners.optimum import optimum

    return float(optimum(problem, with_path=False).cost)


# ----------------------------------------------------------------------------- planner


class OmplPlanner:
    """One OMPL planner (``name`` in :data:`OMPL_CLASSES`) behind the planner contract."""

    def __init__(self, name: str, config: OmplConfig | None = None, **kwargs):
        if name not in OMPL_CLASSES:
            raise ValueError(f"unknown OMPL planner {name!r}; known: {sorted(OMPL_CLASSES)}")
        if not hasattr(og, OMPL_CLASSES[name]):
            raise ValueError(f"planner {name!r} is not bound by ompl {ompl_version()} "
                             f"(this build binds {bound_planners()})")
        self.name = name  # may be renamed by the caller (e.g. "bitstar_ompl17")
        self.ompl_name = name
        self.config = config or OmplConfig(**kwargs)
        seed_process(self.config.seed)

    def plan(self, problem: Problem) -> PlanResult:
        cfg = self.config
        threshold = None
        extras: dict = {"ompl": ompl_version(), "time_limit_s": cfg.time_limit}
        if cfg.until is not None:
            ref = reference_cost(problem, cfg.reference)
            threshold = cfg.until * ref
            extras.update(reference_cost=ref, threshold=threshold)

        t0 = time.perf_counter()
        space, _keep = _state_space(float(problem.world_size))
        si = ob.SpaceInformation(space)
        c = problem.clearance
        if self.ompl_name in DENSE_STATE_PLANNERS:
            # edges are checked at states every edge_step: states need c + m so that the
            # segments between them keep c (see ppnet.planners.astar.move_margin)
            h = cfg.edge_step
            c = math.sqrt(c * c + h * h / 4)  # = c + m
            si.setStateValidityCheckingResolution(h / space.getMaximumExtent())
            extras["edge_step"] = h
        if problem.circles is not None:
            point_ok, segment_ok = _circle_callbacks(problem.circles, c)
        else:
            point_ok, segment_ok = _grid_callbacks(problem, c)
        if self.ompl_name in DENSE_STATE_PLANNERS:
            ends = {tuple(map(float, problem.start)), tuple(map(float, problem.goal))}
            inner_ok = point_ok

            def point_ok(x, y):  # start and goal are valid at c by the problem's own check
                return (x, y) in ends or inner_ok(x, y)
        si.setStateValidityChecker(ob.StateValidityCheckerFn(lambda s: point_ok(s[0], s[1]))
                                   if hasattr(ob, "StateValidityCheckerFn")
                                   else (lambda s: point_ok(s[0], s[1])))
        mv = _MotionValidator(si, segment_ok)
        si.setMotionValidator(mv)
        si.setup()
        pdef = ob.ProblemDefinition(si)
        pdef.setStartAndGoalStates(_state(space, *problem.start), _state(space, *problem.goal))
        planner = getattr(og, OMPL_CLASSES[self.ompl_name])(si)
        if cfg.range > 0 and hasattr(planner, "setRange"):
            planner.setRange(cfg.range)
        planner.setProblemDefinition(pdef)
        # no objective set from Python: the planner allocates OMPL's path-length objective in
        # C++ during setup. (A Python-made one is a boost.python wrapper in ompl 1.7.0, and
        # every virtual call on it, millions per solve, first looks for a Python override.)
        planner.setup()
        objective = pdef.getOptimizationObjective()
        if objective is None or "PathLength" not in type(objective).__name__:
            objective = ob.PathLengthOptimizationObjective(si)  # planners that did not make one
            pdef.setOptimizationObjective(objective)
            planner.setup()
        objective.setCostThreshold(ob.Cost(threshold if threshold is not None else 0.0))  # 0: whole budget

        trace: list[tuple[float, float]] = []  # (ms since solve start, cost) per improvement
        reached: list[float] = []
        t_solve = [0.0]
        best = [math.inf]

        def watch() -> bool:  # polled by the planner between iterations
            best_now = planner.bestCost().value()
            if best_now < best[0]:
                best[0] = best_now
                trace.append(((time.perf_counter() - t_solve[0]) * 1e3, best_now))
                if threshold is not None and best_now <= threshold and not reached:
                    reached.append(trace[-1][0])
            return bool(reached)

        ptc = ob.plannerOrTerminationCondition(ob.timedPlannerTerminationCondition(cfg.time_limit),
                                               _termination_condition(watch))
        t_solve[0] = time.perf_counter()
        status = planner.solve(ptc)
        solve_ms = (time.perf_counter() - t_solve[0]) * 1e3
        extras.update(status=str(status), solve_ms=solve_ms, setup_ms=(t_solve[0] - t0) * 1e3)

        path = None
        if pdef.hasExactSolution():
            sol = pdef.getSolutionPath()
            path = [[sol.getState(i)[0], sol.getState(i)[1]] for i in range(sol.getStateCount())]
            length = float(sol.length())
            if not trace or length < trace[-1][1] - 1e-12:  # planners that report only at the end
                trace.append((solve_ms, length))
            if threshold is not None and not reached and length <= threshold:
                reached.append(solve_ms)
        extras["first_solution_ms"] = trace[0][0] if trace else None
        extras["improvements"] = [[round(t, 4), cost] for t, cost in trace]
        if threshold is not None:
            extras["threshold_ms"] = reached[0] if reached else None
            extras["threshold_reached"] = bool(reached)
        reason = "no exact solution within the time limit"
        res = finish(problem, path, t0, extras, reason_if_none=reason)
        # drop references to the native objects before the next problem
        del planner, pdef, si, mv, space, _keep
        return res
