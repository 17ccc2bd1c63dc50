"""The learned planner behind the one planner contract: ``PPNetPlanner(...).plan(problem)``.

Pipeline, in the order it runs (each stage timed in ``extras``):

1. problem image (``ppnet.render.problem_tensor``) rendered directly at the view side N: the
   model's own, or larger where the problem's clearance spans fewer pixels than the model was
   trained on (``view="auto"``, :meth:`PPNetPlanner.view_size`; large maps);
2. SpaceSegNet -> logits -> the arg-max path space Y, the looser corridor P(space) > 0.3 and
   P(space) itself (``seg_ms``);
3. WaypointGenNet(Y) -> the probability map M (``gen_ms``);
4. decoding and simplification (``ppnet.planners.ppnet.extract.extract_path``, one ``ExtractConfig``;
   ``extract_ms``; ``decoder_used`` and ``safe`` say which stage produced the path). Decoder
   "hybrid" (the default, beyond the paper): the greedy walk on M (blurred by 1 px) on the safe
   cells, and the corridor search in the corridor mask there where the walk gave no valid path
   (``walk_first``; without it both, the shorter valid path wins; on circle worlds these two
   safe-cell stages run only with ``safe_circles``); then the fine corridor search on maps finer than the view; then both unrestricted, with
   repair; then the bridge over the safe cells; shortcut and pull-taut after each. Decoder
   "paper": the paper's rule exactly (``ppnet.planners.ppnet.extract.paper_path``: the arg-max walk on M,
   nothing else; no shortcut, no repair);
5. the exact re-check (``ppnet.planners.base.finish``; ``check_ms``);
6. only with ``fallback="astar"`` (planner ``ppnet_astar``; beyond the paper): grid A* from
   scratch when PPNet's path fails, flagged by ``extras["fallback_used"]``; when its search fails
   too, it tries to prove that no path exists (:mod:`ppnet.geometry.reach`: reason "no path
   exists", ``extras["no_path"]``, no path).

Every knob is a field of one :class:`ppnet.planners.ppnet.config.PPNetConfig` (``--option
key=value``; ``ppnet plan --list-planners --verbose`` lists them). ``time_ms`` is all of it,
after a warm-up at construction. ``plan_with_maps`` also returns the
intermediate maps (:class:`PPNetMaps`); ``plan_batch`` runs the networks on batches and, with
``workers`` > 1, spreads the problems over worker processes (one inference thread each).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from scipy.special import expit

from ppnet.geometry.fields import clearance_view
from ppnet.geometry.paths import pull_taut
from ppnet.geometry.validity import make_checker
from ppnet.planners.ppnet.config import VIEW_STEP, PPNetConfig
from ppnet.planners.ppnet.extract import extract_path
from ppnet.nn.runtime import make_net, resolve_backend
from ppnet.nn.zoo import TRAIN_WORLD, resolve_model
from ppnet.planners.ppnet.cascade import cascade_for_clearance, large_map_models
from ppnet.planners.base import PlanResult, finish
from ppnet.render import problem_tensor

# Measured reasons for the defaults of the knobs (PPNetConfig) used here:
# net_chunk 4: throughput must not fall as the batch grows (docs/benchmarks.md, "Batched throughput");
# batch_checker_cells 512^2: a 2048 px map's exact checker is 10s of MB, not held for a whole batch;
# cspace_view_cells 8: a clearance-view model's walls must span a view pixel to stay closed (a 2048 px map
#   at 256 px); cspace_small_view 3/8: a 256 px map at 96 px (on the 256 px suite 4.9 / 5.8 ms against
#   6.9 / 7.3 at 128, the same success); cspace_retry_view 3/16: a 2048 px maze solved 0/4 at 256 px, 4/4 at 384.


def _round_view(want: float) -> int:
    """``want`` rounded up to a multiple of VIEW_STEP."""
    return -(-int(np.ceil(want - 1e-9)) // VIEW_STEP) * VIEW_STEP


def _chunked(net, x: np.ndarray, chunk: int) -> np.ndarray:
    """``net(x)`` in calls of at most ``chunk`` problems (``net_chunk``)."""
    if len(x) <= chunk:
        return net(x)
    return np.concatenate([net(x[a:a + chunk]) for a in range(0, len(x), chunk)])


@dataclass(frozen=True)
class ModelView:
    """A model of the cascade: a shipped name (or folder), at a fixed view side (a retry of a
    large-map model at a finer view, :meth:`AutoPPNetPlanner._retries`) or at its own rule
    (``view`` None). ``str()`` is its label in extras: ``NAME``, or ``NAME@VIEW`` for a retry."""

    name: str
    view: int | None = None

    def __str__(self) -> str:
        return self.name if self.view is None else f"{self.name}@{self.view}"


@dataclass
class PPNetMaps:
    """One problem's intermediate maps, (N, N) at the view side (:meth:`PPNetPlanner.view_size`)."""

    space: np.ndarray  # bool: the arg-max path space Y (WaypointGenNet's input)
    corridor: np.ndarray  # bool: P(space) > corridor_threshold (the corridor search runs in it)
    prob: np.ndarray | None  # float: the waypoint probability map M (None without a WaypointGenNet)
    space_prob: np.ndarray  # float: P(space) (the bridge decoder's guide)
    view_free: np.ndarray | None = None  # bool: a clearance-view model's input on a map, free = True
    #                                       (the fine search's joined test reuses it)


class PPNetPlanner:
    name = "ppnet"

    def __init__(self, config: PPNetConfig | str | Path | None = None, **options):
        """``config``: a :class:`PPNetConfig` (or, for short, a model folder / shipped name);
        ``options``: knobs set on top of it (:meth:`PPNetConfig.from_options`: flat names,
        checked; unknown ones raise)."""
        if isinstance(config, (str, Path)):
            config, options = None, {"model": config, **options}
        cfg = PPNetConfig.from_options(options, config)
        self.config = cfg
        auto = cfg.backend == "auto"  # onnxruntime when installed (faster here, docs/benchmarks.md), else torch
        backend = resolve_backend(cfg.backend, cfg.device)
        self.fallback = make_fallback(cfg.fallback)
        decoder = cfg.extract.decoder
        seg, gen = cfg.seg, cfg.gen
        if cfg.model is not None:
            d = resolve_model(cfg.model)
            seg = seg or d / "seg.pt"
            gen = gen or (d / "gen.pt" if (d / "gen.pt").exists() else None)
        if seg is None:
            raise ValueError("PPNetPlanner needs model=FOLDER_OR_NAME or seg=FILE")
        if gen is None and decoder != "astar":
            raise ValueError("the greedy decoder needs a WaypointGenNet (gen.pt); use decoder='astar'")
        threads, device = cfg.threads, cfg.device
        if threads and backend == "torch":
            import torch

            torch.set_num_threads(threads)
        try:
            self.seg = make_net(seg, backend, device, threads)
            self.gen = make_net(gen, backend, device, threads) if gen is not None else None
        except Exception as e:  # noqa: BLE001 - auto: any ONNX export / load problem -> torch
            if not (auto and backend == "onnx"):
                raise
            print(f"ppnet: warning: onnxruntime backend unavailable ({type(e).__name__}: {e}); using torch",
                  file=sys.stderr)
            backend = "torch"
            self.seg = make_net(seg, backend, device)
            self.gen = make_net(gen, backend, device) if gen is not None else None
        self.size = self.seg.size
        if self.gen is not None and self.gen.size != self.size:
            raise ValueError(f"seg and gen resolutions differ: {self.size} vs {self.gen.size}")
        self.backend = backend
        self.view, self.view_max = cfg.view, int(cfg.view_max)
        data = self.seg.meta.get("data", {})  # the training problems' scale: the model's clearance in pixels
        self.clearance_px = float(data.get("clearance", 1.0)) * self.size / float(data.get("world_size", TRAIN_WORLD))
        # what the networks are shown: the obstacles ("grid"), or the map's clearance view
        # ("cspace": a model trained on the data family of that name, ppnet.geometry.fields.clearance_view)
        self.render = "cspace" if "cspace" in str(data.get("obstacles", "")).split(",") else "grid"
        self.extract = cfg.extract
        self.corridor_logit = float(np.log(cfg.corridor_threshold / (1.0 - cfg.corridor_threshold)))
        self._pool = None
        # plan(): the networks in a second thread while this one does the CPU work that does not
        # wait for them (the checker and safe cells during SpaceSegNet, the corridor search during
        # WaypointGenNet); the same result; off by default: slower on this loaded VM (docs/speed.md)
        self.overlap = bool(cfg.overlap) and self.gen is not None and decoder == "hybrid"
        # plan / plan_batch: the straight segment first (straight_line); not for the paper's rule alone
        self.straight = bool(cfg.straight) and decoder != "paper"
        self._thread = None
        z = np.zeros((1, 3, self.size, self.size), np.float32)  # warm-up: allocations, kernels
        for _ in range(2):
            self.seg(z)
            if self.gen is not None:
                self.gen(np.zeros((1, 1, self.size, self.size), np.float32))
        self._warm_extraction()

    def _warm_extraction(self) -> None:
        """Run the extraction once on a circle world and on a map: lazy imports (scipy) and
        numba's compiled kernels load here, not in the first timed plan."""
        from ppnet.problem import Problem

        n = self.size
        space = np.zeros((n, n), dtype=bool)
        space[n // 2 - 2:n // 2 + 3, :] = True
        prob = space.astype(np.float64)
        grid = np.zeros((n, n), dtype=bool)
        grid[:n // 4, :n // 4] = True
        for p in (Problem("warm-up", 50.0, (1.0, 25.0), (49.0, 25.0), 1.0, circles=np.array([[25.0, 40.0, 2.0]])),
                  Problem("warm-up", 50.0, (1.0, 25.0), (49.0, 25.0), 1.0, grid=grid)):
            for dec in ("greedy", "astar"):
                extract_path(p, space, prob, dec, space_prob=prob)
            chk = make_checker(p)  # kernels only long / bent paths reach
            pull_taut(np.array([[1.0, 25.0], [25.0, 24.0], [49.0, 25.0]]), chk)
            extract_path(p, space, prob, "hybrid", space_prob=prob)
        if self.overlap:  # the thread started, its first calls made
            for p in (Problem("warm-up", 50.0, (1.0, 25.0), (49.0, 25.0), 1.0, circles=np.array([[25.0, 25.0, 2.0]])),):
                self.plan(p)

    def view_size(self, problem) -> int:
        """The networks' input side for ``problem``. ``view="model"`` (the default): the model's
        own side; for a clearance-view model (``render == "cspace"``) on a map, the model's side or
        side / ``cspace_view_cells``, whichever is larger, and ``cspace_small_view`` (3/8) of the
        side of a map smaller than that. ``view="auto"``: the side at which the problem's clearance spans as many pixels
        as the model's training clearance did (a map of a 200-unit world at c = 1 is seen at
        384 px by a model trained at 96 px on 50-unit worlds), in steps of 32, at least the
        model's own side, at most ``view_max`` and the map's own side (rounded up). An int: that
        side. "auto" is measured, not the default: the shipped models, trained at one scale,
        solve fewer large maps at 192 or 384 px than at their own 96 (docs/benchmarks.md, "Any map")."""
        if self.view == "model":
            if self.render == "cspace" and problem.grid is not None:  # a wall must span a view pixel
                side = max(problem.grid.shape)
                want = max(side / self.config.cspace_view_cells, min(self.size, side * self.config.cspace_small_view))
                return int(min(max(2 * VIEW_STEP, _round_view(want)), self.view_max))
            return self.size
        if isinstance(self.view, int):
            return self.view
        want = problem.world_size * self.clearance_px / problem.clearance
        cap = self.view_max
        if problem.grid is not None:
            cap = min(cap, -(-problem.grid.shape[0] // VIEW_STEP) * VIEW_STEP)
        return int(max(self.size, min(_round_view(want), cap)))

    def view_grid(self, problem, n: int) -> np.ndarray:
        """(n, n) bool, True = blocked: the obstacles as the networks see them: pooled to the view
        (``Problem.occupancy``), or, for a clearance-view model, the map's clearance view
        (circle worlds: of their raster at 4 n). A frozen map grid's view is kept with this planner
        (a few, the latest): a map planned on again and again (the ROS 2 node) is pooled once per
        view side and clearance, not per problem."""
        from ppnet.geometry.validity import is_frozen

        key = None
        if is_frozen(problem.grid):
            key = (id(problem.grid), n, float(problem.world_size),
                   float(problem.clearance) if self.render == "cspace" else None)
            views = self.__dict__.setdefault("_frozen_views", {})
            hit = views.get(key)
            if hit is not None and hit[0] is problem.grid:
                return hit[1]
        if self.render != "cspace":
            view = problem.occupancy(n)
        else:
            grid = problem.grid if problem.grid is not None else problem.occupancy(4 * n)
            view = clearance_view(grid, problem.world_size, problem.clearance, n)
        if key is not None:
            while len(views) >= self.config.frozen_views:
                views.pop(next(iter(views)))
            view = np.array(view, dtype=bool)
            view.flags.writeable = False
            views[key] = (problem.grid, view)  # the entry holds its grid: its id is not reused meanwhile
        return view

    def maps(self, problems) -> tuple[list[PPNetMaps], float, float]:
        """The networks on a batch: (one PPNetMaps per problem, seg_ms, gen_ms) for the batch.
        Problems seen at different sides (:meth:`view_size`) run as separate batches."""
        sizes = [self.view_size(p) for p in problems]
        if len(set(sizes)) > 1:
            out, seg_ms, gen_ms = [None] * len(problems), 0.0, 0.0
            for n in sorted(set(sizes)):
                idx = [i for i, m in enumerate(sizes) if m == n]
                part, a, b = self.maps([problems[i] for i in idx])
                seg_ms, gen_ms = seg_ms + a, gen_ms + b
                for i, m in zip(idx, part):
                    out[i] = m
            return out, seg_ms, gen_ms
        n = sizes[0]
        x = np.empty((len(problems), 3, n, n), np.float32)  # (B, 3, N, N): problem images / 255
        views = [self.view_grid(p, n) for p in problems]
        for k, p in enumerate(problems):
            problem_tensor(views[k], p.start, p.goal, p.world_size, out=x[k])
        t = time.perf_counter()
        logits = _chunked(self.seg, x, self.config.net_chunk)  # (B, 2, N, N)
        diff = logits[:, 1] - logits[:, 0]  # (B, N, N): logit of P(space)
        space, corridor = diff > 0, diff > self.corridor_logit
        t1 = time.perf_counter()
        prob = None
        if self.gen is not None:
            m = _chunked(self.gen, space[:, None].astype(np.float32), self.config.net_chunk)  # (B, N, N) logits
            prob = expit(m)
        t2 = time.perf_counter()
        space_prob = expit(diff)
        cview = self.render == "cspace"  # the view is the map's clearance view: the fine search's too
        out = [PPNetMaps(space[k], corridor[k], None if prob is None else prob[k], space_prob[k],
                         ~views[k] if cview and p.grid is not None else None)
               for k, p in enumerate(problems)]
        return out, (t1 - t) * 1e3, (t2 - t1) * 1e3

    def _extract(self, problem, maps: PPNetMaps, t0, seg_ms, gen_ms, prob=None, chk=None, free=None) -> PlanResult:
        """The extraction and the re-check of ``maps``; ``prob`` (M or a callable giving it),
        ``chk`` and ``free`` (safe cells): the overlapped plan's, made while the networks ran."""
        t = time.perf_counter()
        hybrid = self.extract.decoder == "hybrid"  # P(space) guides its corridor search and its bridge
        chk = make_checker(problem) if chk is None else chk  # one exact checker for the extraction and the re-check
        path, figs = extract_path(problem, maps.corridor, maps.prob if prob is None else prob, self.extract,
                                  checker=chk, space_prob=maps.space_prob if hybrid else None,
                                  view_free=maps.view_free, free=free)
        extras = {"seg_ms": seg_ms, "gen_ms": gen_ms, "decoder": self.extract.decoder, "backend": self.backend,
                  "model_size": self.size, "view": int(maps.space.shape[0]), **figs}
        t_check = time.perf_counter()
        extras["extract_ms"] = (t_check - t) * 1e3
        res = finish(problem, path, t0, extras, reason_if_none="no path extracted", checker=chk)
        res.extras["check_ms"] = (time.perf_counter() - t_check) * 1e3
        stage = figs.get("decoder_used")
        if res.success and stage:  # the stage that produced the path (benchmark summaries count them)
            res.extras["solved_by"] = stage
        if self.fallback is not None:
            res = with_fallback(problem, res, self.fallback)
        res.time_ms = (time.perf_counter() - t0) * 1e3
        return res

    def plan(self, problem) -> PlanResult:
        """The straight segment when it is valid (``straight``; :func:`straight_line`), else
        :meth:`plan_with_maps`'s result (the same exact checker for both)."""
        t0 = time.perf_counter()
        chk = make_checker(problem)
        if self.straight:
            hit = straight_line(problem, chk, t0)
            if hit is not None:
                return self._finish_straight(problem, hit)
        return self.plan_with_maps(problem, chk, t0)[0]

    def _finish_straight(self, problem, res: PlanResult) -> PlanResult:
        res.extras.update(backend=self.backend, model_size=self.size)
        return res if self.fallback is None else with_fallback(problem, res, self.fallback)

    def plan_with_maps(self, problem, checker=None, t0: float | None = None) -> tuple[PlanResult, PPNetMaps]:
        """The result and the intermediate maps it was extracted from (the networks always run).
        ``checker``: the problem's exact checker when the caller made it (at ``t0``)."""
        t0 = time.perf_counter() if t0 is None else t0
        if self.overlap:
            return self._plan_overlapped(problem, t0, checker)
        maps, seg_ms, gen_ms = self.maps([problem])
        return self._extract(problem, maps[0], t0, seg_ms, gen_ms, chk=checker), maps[0]

    def extract_from(self, problem, maps: PPNetMaps, seg_ms: float, gen_ms: float) -> PlanResult:
        """This planner's extraction and re-check of ``maps`` that another planner of the same
        model gave (its networks' times ``seg_ms`` and ``gen_ms`` counted in ``time_ms``, as if
        they had run here): one network pass judged by several decoders (``ppnet model-eval``)."""
        return self._extract(problem, maps, time.perf_counter() - (seg_ms + gen_ms) / 1e3, seg_ms, gen_ms)

    def _plan_overlapped(self, problem, t0: float, chk=None) -> tuple[PlanResult, PPNetMaps]:
        """:meth:`plan_with_maps` with the networks in a second thread (onnxruntime and torch
        release the GIL): the exact checker and the safe cells are made while SpaceSegNet runs;
        with ``walk_first=False`` also the corridor search on the safe cells while WaypointGenNet
        runs, the walk on M after it (with ``walk_first``, the default, the walk comes first and
        waits for M). The same maps and the same path as one after the other (``extras["overlap"]``)."""
        from concurrent.futures import ThreadPoolExecutor

        from ppnet.geometry.fields import safe_cells

        if self._thread is None:
            self._thread = ThreadPoolExecutor(1, thread_name_prefix="ppnet-net")
        n = self.view_size(problem)
        view = self.view_grid(problem, n)
        x = np.empty((1, 3, n, n), np.float32)  # (1, 3, N, N): the problem image / 255
        problem_tensor(view, problem.start, problem.goal, problem.world_size, out=x[0])
        seg = self._thread.submit(_timed, self.seg, x)
        chk = make_checker(problem) if chk is None else chk  # meanwhile: the exact checker and the safe cells
        free = safe_cells(problem, n, chk) if self.extract.safe_for(problem) else None
        logits, seg_ms = seg.result()  # (1, 2, N, N)
        diff = logits[0, 1] - logits[0, 0]  # (N, N): logit of P(space)
        space = diff > 0
        gen = self._thread.submit(_timed, self.gen, space[None, None].astype(np.float32))
        got = {}

        def prob():  # M, once WaypointGenNet has given it (the corridor search ran meanwhile)
            if "M" not in got:
                m, got["gen_ms"] = gen.result()  # (1, N, N) logits
                got["M"] = expit(m[0])
            return got["M"]

        cview = self.render == "cspace" and problem.grid is not None
        maps = PPNetMaps(space, diff > self.corridor_logit, None, expit(diff), ~view if cview else None)
        res = self._extract(problem, maps, t0, seg_ms, 0.0, prob=prob, chk=chk, free=free)
        maps.prob = prob()  # waited for even when no stage asked for it
        res.extras.update(gen_ms=got["gen_ms"], overlap=True)
        return res, maps

    def plan_batch(self, problems, batch: int = 16, workers: int = 1) -> list[PlanResult]:
        """Networks run ``batch`` problems at a time; each result's time_ms is its share of the
        batch's network time plus its own extraction and check. ``workers`` > 1: the problems
        are split into that many contiguous parts planned by worker processes (started once per
        planner, one inference thread each); results come back in order."""
        if workers > 1 and len(problems) > 1:
            return self._pool_plan(problems, batch, workers)
        out: list = [None] * len(problems)
        todo, chks = [], {}  # the problems the networks plan; their checkers and the milliseconds spent so far
        for i, p in enumerate(problems):
            if p.grid is not None and p.grid.size > self.config.batch_checker_cells:
                todo.append(i)  # a large map: its checker is made at its extraction, not held meanwhile
                chks[i] = (None, 0.0)
                continue
            t0 = time.perf_counter()
            chk = make_checker(p)
            hit = straight_line(p, chk, t0) if self.straight else None
            if hit is not None:
                out[i] = self._finish_straight(p, hit)
            else:
                todo.append(i)
                chks[i] = (chk, (time.perf_counter() - t0) * 1e3)
        for a in range(0, len(todo), batch):
            idx = todo[a:a + batch]
            chunk = [problems[i] for i in idx]
            t0 = time.perf_counter()
            maps, seg_ms, gen_ms = self.maps(chunk)
            share = (time.perf_counter() - t0) * 1e3 / len(chunk)
            for i, p, m in zip(idx, chunk, maps):
                chk, before = chks[i]
                r = self._extract(p, m, time.perf_counter(), seg_ms / len(chunk), gen_ms / len(chunk), chk=chk)
                r.time_ms += share + before
                r.extras["batch"] = len(chunk)
                out[i] = r
        return out

    def _pool_plan(self, problems, batch: int, workers: int) -> list[PlanResult]:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        if self._pool is None or self._pool[1] != workers:
            self.close()
            cfg = replace(self.config, threads=1)  # one inference thread per worker
            self._pool = (ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_init_worker,
                                              initargs=(cfg,)), workers)
            list(self._pool[0].map(_worker_ready, range(workers)))  # every worker loaded and warm
        k = -(-len(problems) // workers)
        parts = [problems[i:i + k] for i in range(0, len(problems), k)]
        out = []
        for res in self._pool[0].map(_worker_plan, parts, [batch] * len(parts)):
            out.extend(res)
        return out

    def close(self) -> None:
        """Stop the worker processes of ``plan_batch(..., workers > 1)`` and the network thread, if any."""
        if self._pool is not None:
            self._pool[0].shutdown()
            self._pool = None
        if getattr(self, "_thread", None) is not None:
            self._thread.shutdown()
            self._thread = None

    def __del__(self):
        try:
            self.close()
        except Exception:  # noqa: BLE001 - interpreter shutdown
            pass


STRAIGHT = "straight line"  # solved_by of a straight-line success


def straight_line(problem, checker, t0: float) -> PlanResult | None:
    """The straight segment start -> goal as a success when the exact checker passes it (then it
    is the optimum: nothing is shorter), else None: a check of one segment before the networks
    (the fast path for easy problems; ``extras["solved_by"]`` "straight line"). ``t0``:
    ``time.perf_counter()`` when the plan began (its time_ms counts from there)."""
    seg = np.array([problem.start, problem.goal], dtype=np.float64)
    t = time.perf_counter()
    if not checker.check_path(seg).valid:
        return None
    res = finish(problem, seg, t0, {"solved_by": STRAIGHT, "decoder_used": STRAIGHT, "seg_ms": 0.0, "gen_ms": 0.0,
                                    "extract_ms": 0.0}, checker=checker)
    res.extras["check_ms"] = (time.perf_counter() - t) * 1e3
    return res if res.success else None


def _timed(net, x: np.ndarray) -> tuple[np.ndarray, float]:
    """(net(x), its milliseconds): a network call in the overlap thread."""
    t = time.perf_counter()
    out = net(x)
    return out, (time.perf_counter() - t) * 1e3


def make_fallback(fallback: str | None):
    """The planner behind ``fallback="astar"`` (grid A*), or None for no fallback."""
    if fallback not in (None, "", "astar"):
        raise ValueError(f"unknown fallback {fallback!r}; valid: astar (or none)")
    if not fallback:
        return None
    from ppnet.planners.astar import AStarPlanner

    return AStarPlanner()


def with_fallback(problem, res: PlanResult, fallback) -> PlanResult:
    """``res`` flagged ``fallback_used`` / ``no_path``; when it failed, grid A* from scratch
    instead (its own exact re-check, its no-path proof; ``solved_by`` "fallback astar",
    ``fallback_ms``, PPNet's own reason kept as ``ppnet_reason``; ``time_ms`` = PPNet's time +
    grid A*'s)."""
    res.extras.update(fallback_used=False, no_path=False)
    if res.success:
        return res
    fb = fallback.plan(problem)
    reach = {k: fb.extras[k] for k in ("reach_ms", "reach_cells") if k in fb.extras}
    extras = {**res.extras, "fallback_used": True, "no_path": fb.extras["no_path"], "ppnet_reason": res.reason,
              "fallback_ms": fb.time_ms, **reach}
    if fb.success:
        extras["solved_by"] = "fallback astar"
    return PlanResult(problem.id, fb.success, fb.path, fb.cost, res.time_ms + fb.time_ms, fb.reason, extras)


_WORKER: dict = {}


def _init_worker(config: PPNetConfig) -> None:  # pragma: no cover - runs in the worker process
    _WORKER["planner"] = PPNetPlanner(config)


def _worker_ready(_) -> bool:  # pragma: no cover - runs in the worker process
    return "planner" in _WORKER


def _worker_plan(problems, batch) -> list[PlanResult]:  # pragma: no cover - runs in the worker process
    return _WORKER["planner"].plan_batch(problems, batch)


class AutoPPNetPlanner:
    """PPNet with the shipped models chosen per problem by its clearance relative to the world's
    side (the clearance in the network's pixels; :func:`ppnet.planners.ppnet.cascade.cascade_for_clearance`).
    Where several are shipped for that clearance they form a cascade: the first (the fastest)
    plans every problem, the next only those its predecessor did not solve (two views of one
    problem fail on different problems). ``extras["model"]`` names the model whose result is
    returned, ``extras["models_tried"]`` every model that ran; a success of a later model is
    counted as ``solved_by`` "STAGE (MODEL)". ``time_ms`` is the sum of every model's time.
    On maps of at least ``large_map_side`` cells per side the large-map models run first, and on
    very large maps again at a finer view where they failed (a :class:`ModelView` with its view;
    labelled "NAME@VIEW" in extras; :meth:`problem_models`). ``fallback="astar"`` (planner
    ``ppnet_astar``): grid A* after the last model (:func:`with_fallback`). Its knobs are
    :class:`PPNetConfig`'s, checked as :class:`PPNetPlanner`'s (every model's planner gets them)."""

    name = "ppnet"

    def __init__(self, config: PPNetConfig | None = None, **options):
        cfg = PPNetConfig.from_options(options, config)
        for key in ("model", "seg", "gen"):
            if getattr(cfg, key) is not None:
                raise ValueError(f"AutoPPNetPlanner chooses the shipped models itself; with {key}=... use PPNetPlanner")
        self.config = cfg
        self.fallback = make_fallback(cfg.fallback)
        self._model_config = replace(cfg, fallback=None)  # each model's planner: the fallback runs after the last
        # the caller fixed the view: no retries at a finer one (_retries)
        self._view_fixed = "view" in options or cfg.view != PPNetConfig().view
        self._planners: dict[ModelView, PPNetPlanner] = {}
        self._chosen: dict[tuple[float, float], list[str]] = {}  # (clearance, world size) -> model names
        self._large: list[str] | None = None  # the large-map models, read once

    def model_names(self, clearance: float, world_size: float = TRAIN_WORLD) -> list[str]:
        """The cascade of shipped models for ``clearance`` in a world of side ``world_size``
        (:func:`ppnet.planners.ppnet.cascade.cascade_for_clearance`: by the clearance relative to the world, i.e.
        in the network's pixels), chosen once per pair (the cards are read then); says so on
        stderr when the models were trained for another relative clearance."""
        key = (float(clearance), float(world_size))
        if key not in self._chosen:
            names, c = cascade_for_clearance(clearance, world_size)
            rel = TRAIN_WORLD * clearance / world_size
            if abs(c - rel) > 1e-9:
                print(f"ppnet: warning: no shipped model for clearance {clearance:g} in a {world_size:g}-unit world "
                      f"(= {rel:.3g} in the {TRAIN_WORLD:g}-unit training worlds); using {', '.join(names)} "
                      f"(trained for {c:g}; on maps of at least {self.config.large_map_side} px per side after the "
                      f"large-map models)",
                      file=sys.stderr)
            self._chosen[key] = names
        return self._chosen[key]

    def problem_models(self, problem) -> list[ModelView]:
        """The models that plan ``problem``, in order: on a map of at least ``large_map_side``
        cells per side the shipped large-map models first
        (:func:`ppnet.planners.ppnet.cascade.large_map_models`), then, on very large maps, the
        same at a finer view (:meth:`_retries`), then the clearance's cascade (:meth:`model_names`)."""
        names = [ModelView(n) for n in self.model_names(problem.clearance, problem.world_size)]
        if problem.grid is not None and max(problem.grid.shape) >= self.config.large_map_side:
            if self._large is None:
                self._large = large_map_models()
            names = [ModelView(n) for n in self._large] + self._retries(problem) + names
        return names

    def _retries(self, problem) -> list[ModelView]:
        """Each large-map model again at ``cspace_retry_view`` of the map's side where that is
        finer than its first view (a 2048 px map: 384 px after 256), unless the caller fixed the
        view."""
        if self._view_fixed:
            return []
        side = max(problem.grid.shape)
        out = []
        for name in self._large:
            pl = self.planner(name)
            v = min(max(2 * VIEW_STEP, _round_view(side * self.config.cspace_retry_view)), pl.view_max)
            if v > pl.view_size(problem):
                out.append(ModelView(name, v))
        return out

    def model_name(self, clearance: float, world_size: float = TRAIN_WORLD) -> str:
        """The first model of :meth:`model_names`."""
        return self.model_names(clearance, world_size)[0]

    def planner(self, model: ModelView | str) -> PPNetPlanner:
        """The planner of ``model`` (a :class:`ModelView`, or a shipped name / folder at its own
        view rule), made once."""
        mv = model if isinstance(model, ModelView) else ModelView(str(model))
        if mv not in self._planners:
            cfg = replace(self._model_config, model=mv.name)
            self._planners[mv] = PPNetPlanner(cfg if mv.view is None else replace(cfg, view=mv.view))
        return self._planners[mv]

    def planner_for(self, clearance: float, world_size: float = TRAIN_WORLD) -> PPNetPlanner:
        """The planner of the cascade's first model."""
        return self.planner(self.model_name(clearance, world_size))

    def for_problem(self, problem) -> PPNetPlanner:
        return self.planner_for(problem.clearance, problem.world_size)

    def _finish(self, problem, res: PlanResult, tried: list[ModelView], total_ms: float) -> PlanResult:
        tried = [str(m) for m in tried]  # labels: NAME, or NAME@VIEW for a retry at a finer view
        res.extras["model"], res.extras["models_tried"] = tried[-1], list(tried)
        if res.extras.get("solved_by") == STRAIGHT:  # no network ran (straight_line)
            res.extras["models_tried"] = []
        if res.success and len(tried) > 1:
            res.extras["solved_by"] = f"{res.extras['solved_by']} ({tried[-1]})"
        res.time_ms = total_ms
        return res if self.fallback is None else with_fallback(problem, res, self.fallback)

    def plan(self, problem):
        """The straight segment when it is valid (the first model's ``straight``,
        :func:`straight_line`: no network runs; ``models_tried`` empty), else the cascade's
        result (:meth:`plan_with_maps`; one exact checker for all of it)."""
        names = self.problem_models(problem)
        first = self.planner(names[0])  # loaded (once) before the clock starts
        if not getattr(first, "straight", False):
            return self.plan_with_maps(problem)[0]
        t0 = time.perf_counter()
        chk = make_checker(problem)
        hit = straight_line(problem, chk, t0)
        if hit is not None:
            hit.extras.update(model=str(names[0]), models_tried=[])
            return hit if self.fallback is None else with_fallback(problem, hit, self.fallback)
        return self.plan_with_maps(problem, chk, t0)[0]

    def plan_with_maps(self, problem, checker=None, t0: float | None = None) -> tuple[PlanResult, PPNetMaps]:
        """The cascade's result and the maps of the last model that ran (the one whose result
        is returned; grid A*'s path when the fallback answered). ``checker``: the problem's exact
        checker when the caller made it (at ``t0``), shared by every model."""
        tried, total = [], 0.0
        for name in self.problem_models(problem):
            pl = self.planner(name)
            res, maps = pl.plan_with_maps(problem) if checker is None else pl.plan_with_maps(problem, checker, t0)
            t0 = None  # the next model's time counts from its own start
            tried.append(name)
            total += res.time_ms
            if res.success:
                break
        return self._finish(problem, res, tried, total), maps

    def plan_batch(self, problems, batch: int = 16, workers: int = 1):
        """:meth:`plan` for many: each model of a cascade runs on the problems still unsolved, in
        batches (``workers`` processes for the first model; the few left over run here)."""
        out = [None] * len(problems)
        groups: dict[tuple[ModelView, ...], list[int]] = {}
        for i, p in enumerate(problems):
            groups.setdefault(tuple(self.problem_models(p)), []).append(i)
        for names, idx in groups.items():
            tried = {i: [] for i in idx}
            total = dict.fromkeys(idx, 0.0)
            todo = idx
            for k, name in enumerate(names):
                got = self.planner(name).plan_batch([problems[i] for i in todo], batch, workers if k == 0 else 1)
                for i, r in zip(todo, got):
                    out[i] = r
                    tried[i].append(name)
                    total[i] += r.time_ms
                todo = [i for i in todo if not out[i].success]
                if not todo:
                    break
            for i in idx:
                out[i] = self._finish(problems[i], out[i], tried[i], total[i])
        return out

    def close(self) -> None:
        for pl in self._planners.values():
            pl.close()
