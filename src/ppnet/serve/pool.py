"""Planner worker processes for the page: warm, one run at a time each, a time limit per run.

A :class:`PlannerPool` starts ``workers`` processes (``spawn``). Each builds the planners it is
asked for once (``ppnet.planners.make_planner_local``; a learned planner's models for a problem
are loaded, and every planner solves a warm-up problem, before the run's clock starts) and keeps
them. :meth:`PlannerPool.run` takes an idle worker, sends it one job and waits for its answer at
most the run's time limit; a worker past it is killed and replaced (its replacement starts in the
background), and the run is a failure "timed out". A worker that dies (a native crash) is a
failure too, and replaced. Several requests run at once on several workers, so one slow run does
not hold up the others; with every worker busy a request waits for one (at most ``wait_s``).

Messages (``multiprocessing`` pipe, pickled): worker -> parent ``("ready",)`` once, then per job
``("built",)`` and ``("result", PlanResult.to_dict(), overlays)`` or ``("error", text)``.
``overlays``: for a learned planner asked for its maps, PNG data URLs of the predicted path space
and of the waypoint probability map (:func:`overlay_pngs`), else None.
"""

from __future__ import annotations

import base64
import io
import multiprocessing as mp
import os
import queue
import threading
import time
from dataclasses import dataclass

import numpy as np

BUILD_TIMEOUT_S = 240.0  # start-up (imports), building a planner and its warm-up: not the run's time limit
WARM_UP = ("ppnet", "ppnet_astar", "astar", "mpnet")  # planners warmed on a copy of each new kind of problem
#   (models, numba kernels); OMPL planners would spend their whole budget on it, the optimum its search
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}  # BLAS pools idle

# colour map of the waypoint probability overlay (black-purple-orange-yellow, as figures' "magma")
_PROB_STOPS = np.array([[0.0, 0, 0, 4], [0.25, 81, 18, 124], [0.5, 183, 55, 121], [0.75, 252, 137, 97],
                        [1.0, 252, 253, 191]])


def _png_data_url(rgba: np.ndarray) -> str:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(rgba, "RGBA").save(buf, format="PNG", compress_level=1)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode()


def overlay_pngs(maps) -> dict:
    """PNG data URLs (RGBA, transparent where empty) of a ``ppnet.nn.planner.PPNetMaps``:
    ``space``: the predicted path space Y in green; ``prob``: the waypoint probability map M
    (None without a WaypointGenNet), coloured by probability, opacity rising with it; ``side``:
    their side in pixels (they cover the whole world)."""
    space = np.asarray(maps.space, dtype=bool)
    n = space.shape[0]
    rgba = np.zeros((n, n, 4), np.uint8)
    rgba[space] = (20, 190, 90, 120)
    out = {"side": int(n), "space": _png_data_url(rgba), "prob": None}
    if maps.prob is not None:
        p = np.clip(np.asarray(maps.prob, dtype=np.float64), 0.0, 1.0)
        col = np.stack([np.interp(p, _PROB_STOPS[:, 0], _PROB_STOPS[:, k]) for k in (1, 2, 3)], axis=-1)
        alpha = np.clip(p * 2.0, 0.0, 1.0) * 230
        out["prob"] = _png_data_url(np.concatenate([col, alpha[..., None]], axis=-1).astype(np.uint8))
    return out


# ----------------------------------------------------------------------------- the worker process


def _warm(name: str, planner, problem) -> None:
    """A planner of WARM_UP solves a copy of ``problem`` (numba kernels, first models: out of
    the timed run); its models for that kind of problem are loaded first."""
    from ppnet.bench.inprocess import warm_up

    if name not in WARM_UP:
        return
    _load_models(planner, problem)
    warm_up(planner, problem)  # a planner that cannot do the warm-up still gets the real problem


def _load_models(planner, problem) -> None:
    """A shipped-model cascade loads its models per problem kind (clearance, map side): here,
    before the run's clock starts."""
    if hasattr(planner, "problem_models") and hasattr(planner, "planner"):
        for m in planner.problem_models(problem):
            planner.planner(m)


def worker_main(conn, preload: tuple, options_for: dict) -> None:  # pragma: no cover - runs in the worker
    from ppnet.bench.inprocess import warmup_problem
    from ppnet.planners import make_planner_local
    from ppnet.problem import problem_from_dict

    planners: dict = {}
    warm: set = set()  # (planner key, problem kind) pairs warmed up
    for name in preload:
        try:
            opts = dict(options_for.get(name, {}))
            planners[(name, repr(sorted(opts.items())))] = pl = make_planner_local(name, **opts)
            _warm(name, pl, warmup_problem(None))
        except Exception:  # noqa: BLE001 - a planner that cannot run here fails on its first job instead
            pass
    conn.send(("ready",))
    while True:
        try:
            job = conn.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        name, options, record, want_maps = job
        try:
            problem = problem_from_dict(record, check=False)  # checked by the parent
            options = {**options_for.get(name, {}), **options}
            key = (name, repr(sorted(options.items())))
            if key not in planners:
                planners[key] = make_planner_local(name, **options)
            planner = planners[key]
            kind = (key, problem.kind, float(problem.clearance), float(problem.world_size),
                    None if problem.grid is None else problem.grid.shape)
            if kind not in warm:  # models and kernels of a new kind of problem (view side, map side): untimed
                _warm(name, planner, problem)
                warm.add(kind)
            conn.send(("built",))
            overlays = None
            if want_maps and hasattr(planner, "plan_with_maps"):
                res, maps = planner.plan_with_maps(problem)
                overlays = overlay_pngs(maps)
            else:
                res = planner.plan(problem)
            conn.send(("result", res.to_dict(), overlays))
        except Exception as e:  # noqa: BLE001 - the page shows it; the worker keeps serving
            conn.send(("error", f"{type(e).__name__}: {e}"))


# ----------------------------------------------------------------------------- the parent side


@dataclass
class RunAnswer:
    """One run's answer: the planner's result (``PlanResult.to_dict()``) and its overlays, or
    ``error`` (a timed-out, crashed or failing run; ``timed_out`` for the first)."""

    result: dict | None = None
    overlays: dict | None = None
    error: str | None = None
    timed_out: bool = False


class _Slot:
    def __init__(self, ctx, preload: tuple, options_for: dict):
        self.conn, child = ctx.Pipe()
        env_before = {k: os.environ.get(k) for k in THREAD_ENV}
        os.environ.update(THREAD_ENV)  # the child's environment at spawn
        try:
            self.proc = ctx.Process(target=worker_main, args=(child, tuple(preload), dict(options_for)),
                                    daemon=True)
            self.proc.start()
        finally:
            for k, v in env_before.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
        child.close()
        self.ready = False

    def recv(self, timeout: float):
        """Next message, None on timeout, ("gone",) when the worker died."""
        try:
            if not self.conn.poll(timeout):
                return None
            return self.conn.recv()
        except (EOFError, OSError):
            return ("gone",)

    def exit_reason(self) -> str:
        self.proc.join(0.5)
        rc = self.proc.exitcode
        return "still running" if rc is None else f"exit code {rc}"

    def kill(self) -> None:
        if self.proc.is_alive():
            self.proc.kill()
        self.proc.join(5)
        self.conn.close()


class PlannerPool:
    """``workers`` warm planner processes (see the module doc); ``options_for``: {planner: options}
    every run of that planner gets (a run's own options win)."""

    def __init__(self, workers: int = 2, preload: tuple = ("ppnet", "astar"), wait_s: float = 60.0,
                 options_for: dict | None = None):
        if not (isinstance(workers, int) and workers >= 1):
            raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
        self._ctx = mp.get_context("spawn")
        self.preload, self.wait_s = tuple(preload), float(wait_s)
        self.options_for = {k: dict(v) for k, v in (options_for or {}).items()}
        self._idle: queue.Queue = queue.Queue()
        self._lock = threading.Lock()
        self._closed = False
        self.replaced = 0  # workers killed (time limit) or died, and replaced
        for _ in range(workers):
            self._idle.put(_Slot(self._ctx, self.preload, self.options_for))

    def run(self, name: str, options: dict, record: dict, want_maps: bool, timeout_s: float) -> RunAnswer:
        """Run planner ``name`` (with ``options``) on the problem ``record`` (a checked
        ``Problem.to_dict(inline_grid=True)``) in a worker; at most ``timeout_s`` for the run."""
        try:
            slot = self._idle.get(timeout=self.wait_s)
        except queue.Empty:
            return RunAnswer(error=f"every planner worker is busy (waited {self.wait_s:g} s); try again")
        keep = True
        try:
            if not slot.ready:
                msg = slot.recv(BUILD_TIMEOUT_S)
                if msg is None or msg[0] != "ready":
                    keep = False
                    return RunAnswer(error=f"planner worker did not start ({slot.exit_reason()})")
                slot.ready = True
            slot.conn.send((name, dict(options), record, bool(want_maps)))
            msg = slot.recv(BUILD_TIMEOUT_S)
            if msg is None or msg[0] == "gone":
                keep = False
                return RunAnswer(error=f"planner {name!r} could not be built in a worker ({slot.exit_reason()})")
            if msg[0] == "error":
                return RunAnswer(error=msg[1])
            t0 = time.monotonic()
            msg = slot.recv(timeout_s)
            if msg is None:
                keep = False
                return RunAnswer(error=f"planner {name!r} timed out after {timeout_s:g} s (the run was stopped)",
                                 timed_out=True)
            if msg[0] == "gone":
                keep = False
                return RunAnswer(error=f"planner {name!r} crashed after {time.monotonic() - t0:.1f} s "
                                       f"({slot.exit_reason()}); its worker was replaced")
            if msg[0] == "error":
                return RunAnswer(error=msg[1])
            return RunAnswer(result=msg[1], overlays=msg[2])
        except (BrokenPipeError, OSError) as e:
            keep = False
            return RunAnswer(error=f"planner worker lost: {e}")
        finally:
            self._give_back(slot, keep)

    def _give_back(self, slot: _Slot, keep: bool) -> None:
        with self._lock:
            if self._closed:
                slot.kill()
                return
            if keep:
                self._idle.put(slot)
                return
            slot.kill()
            self.replaced += 1
            self._idle.put(_Slot(self._ctx, self.preload, self.options_for))

    def close(self) -> None:
        """Stop every worker (idle ones now; busy ones when their run returns)."""
        with self._lock:
            self._closed = True
        while True:
            try:
                slot = self._idle.get_nowait()
            except queue.Empty:
                break
            try:
                slot.conn.send(None)
            except (BrokenPipeError, OSError):
                pass
            slot.proc.join(2)
            slot.kill()
