"""Running planners over problems: in this process or in isolated worker processes, one
typed row per (planner, problem).

* :class:`BenchRow`, the row: the planner contract's result (:mod:`ppnet.planners.base`) plus
  the planner's name and, in benchmarks, the ratio to the optimum; one line of a results
  ``.jsonl`` (:func:`read_rows`, :func:`write_rows`);
* :class:`RunConfig` (time limits, workers, options) and :func:`run_planner`;
* :class:`PostProcess`: what the bench does to any planner's rows (``--option polish=true``:
  :func:`polish_row`, the same shortcut + pull-taut for every planner, both costs kept);
* the interpreters: this one, or the ``ompl`` 1.7.0 venv (:func:`ompl17_python`);
* worker processes (:func:`run_isolated`): a native crash or a hang becomes a failure
  result, never a lost one.

Worker processes. The parent starts ``workers`` processes ``python -m ppnet.bench.run``
with the interpreter the planner needs (the main venv, or the ``ompl`` 1.7.0 venv for
ABIT*/AIT*/EIT*), feeds them one problem at a time and waits for each answer at most
``timeout_s``. A worker that exceeds it is killed and replaced; a worker that dies
(segfault, abort, OOM kill) is replaced; in both cases the problem gets a failure result
with the reason. Results come back in problem order. The child imports only the standard
library, numpy and ppnet's problem and planner modules (the ompl 1.7.0 venv has no more).

Protocol (JSON lines). Parent -> worker stdin: first ``{"planner": name, "options": {...}}``,
then ``{"i": k, "problem": <Problem.to_dict(inline_grid=True)>}`` per job. Worker -> parent,
on a private copy of the original stdout (fd 1 is pointed at stderr so that native code
printing to stdout cannot corrupt the channel): ``{"ready": true}`` (or ``{"error": "..."}``),
then ``{"i": k, "result": PlanResult.to_dict()}`` per job. The worker warms its planner up on
a tiny problem before ``ready`` (numba compilation, first OMPL set-up stay out of the
timings) and leaves with ``os._exit`` (skipping the interpreter teardown where ompl 1.7.0
aborts).

The ompl 1.7.0 interpreter is ``$PPNET_OMPL17_PYTHON``, else ``.venv-ompl17/bin/python`` in
the current folder or in the source checkout. Create it with ``make venv-ompl17``, i.e.
``python3.11 -m venv .venv-ompl17 && .venv-ompl17/bin/pip install ompl==1.7.0 numpy scipy pillow numba``.
"""

from __future__ import annotations

import json
import math
import os
import queue
import selectors
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field, fields
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable, ClassVar

import numpy as np

from ppnet.geometry.validity import check_path, make_checker
from ppnet.io import atomic_write_text
from ppnet.planners import PLANNERS, PPNET_PLANNERS, check_options, get_spec, make_planner_local
from ppnet.problem import Problem, dumps_record, iter_records, problem_from_dict, read_problems

EOF = {"eof": True}  # read(): the worker closed its channel (exited or crashed)
READY_TIMEOUT_S = 180.0  # start-up + warm-up (imports, numba compilation) of one worker
IN_FLIGHT = 4  # problems sent to one worker ahead of its answers (docs/speed.md: the CLI's overhead)
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMBA_NUM_THREADS": "1"}  # one core per worker: no BLAS thread pools spinning
HIDDEN_KEYS = ("path", "files")  # a dataset's label path and files: the planner does not see them


# ----------------------------------------------------------------------------- records


@dataclass
class BenchRow:
    """One (planner, problem) result. As a results ``.jsonl`` line it is flat, in this order:
    ``planner, id, success, path, cost, time_ms, reason``, the planner's extras, then (in
    benchmarks) ``optimal_cost, cost_ratio``."""

    id: Any  # problem id
    planner: str  # planner name as run
    success: bool  # True only for a re-checked valid path
    path: list = field(default_factory=list)  # [[x, y], ...] world units
    cost: float | None = None  # path length; None on failure
    time_ms: float = float("nan")  # planner wall time, re-check included (nan: never answered)
    reason: str = ""  # why it failed ("" on success)
    optimal_cost: float | None = None  # the reference optimum (benchmarks); None when unknown or infinite
    cost_ratio: float | None = None  # cost / optimal_cost for successes
    extras: dict = field(default_factory=dict)  # planner-specific figures; generic ones the summary
    # reads: solved_by (the stage that produced a success), threshold_reached / threshold_ms (until mode),
    # cost_planned / cost_polished / polish_ms / cost_ratio_planned (polish=true: polish_row)

    CORE: ClassVar[tuple] = ("planner", "id", "success", "path", "cost", "time_ms", "reason")
    RATIOS: ClassVar[tuple] = ("optimal_cost", "cost_ratio")

    @classmethod
    def from_result(cls, planner: str, res) -> "BenchRow":
        """From a :class:`ppnet.planners.base.PlanResult`."""
        return cls.from_dict({"planner": planner, **res.to_dict()})

    @classmethod
    def from_dict(cls, d: dict) -> "BenchRow":
        """From a results line (or a worker's ``PlanResult.to_dict()`` with ``planner`` added);
        keys other than the fields are the extras."""
        if "id" not in d or "success" not in d:
            raise ValueError(f"a result row needs 'id' and 'success', got keys {sorted(d)}")
        time_ms = d.get("time_ms")
        return cls(d["id"], d.get("planner", ""), bool(d["success"]), d.get("path") or [], d.get("cost"),
                   float("nan") if time_ms is None else time_ms, d.get("reason") or "",
                   d.get("optimal_cost"), d.get("cost_ratio"),
                   {k: v for k, v in d.items() if k not in cls.CORE + cls.RATIOS})

    def to_dict(self, ratios: bool = True) -> dict:
        """The results line; ``ratios=False`` leaves out ``optimal_cost`` and ``cost_ratio``
        (``ppnet plan`` rows, which have no reference)."""
        d = {"planner": self.planner, "id": self.id, "success": bool(self.success), "path": self.path,
             "cost": self.cost, "time_ms": self.time_ms, "reason": self.reason}
        d.update(self.extras)
        if ratios:
            d.update(optimal_cost=self.optimal_cost, cost_ratio=self.cost_ratio)
        return d


def read_rows(path) -> list[BenchRow]:
    """The rows of a results ``.jsonl`` (``ppnet plan --out`` or ``ppnet bench``'s DIR/<planner>.jsonl)."""
    try:
        return [BenchRow.from_dict(r) for r in iter_records(path)]
    except (OSError, json.JSONDecodeError, TypeError, ValueError) as e:
        raise ValueError(f"cannot read result rows from {path}: {e}") from None


def write_rows(path, rows: list[BenchRow], ratios: bool = True) -> None:
    atomic_write_text(path, "".join(dumps_record(r.to_dict(ratios)) + "\n" for r in rows))


def failure(problem: Problem, reason: str, time_ms: float = float("nan"), **extras) -> dict:
    """A failure result (``PlanResult.to_dict()`` form) for a problem the planner did not answer."""
    d = {"id": problem.id, "success": False, "path": [], "cost": None, "time_ms": time_ms,
         "reason": reason}
    d.update(extras)
    return d


def warmup_problem(like: Problem | None = None) -> Problem:
    """The untimed problem a planner solves before the timed ones: ``like`` under another id
    (the run's first problem: the same world, map size and clearance, so the model it needs and
    its kernels are loaded), or a small circle world."""
    if like is not None:
        return Problem("warmup", like.world_size, like.start, like.goal, like.clearance, like.circles,
                       like.map_path, like.grid, {})
    return Problem("warmup", 50.0, (7.5, 7.5), (42.5, 42.5), 1.0, np.array([[25.0, 25.0, 5.0]]))


# ----------------------------------------------------------------------------- post-processing


@dataclass(frozen=True)
class PostProcess:
    """Options the bench takes itself, for every planner alike (``--option KEY=VALUE``, a
    ``--variant``'s options): read out of the merged options before the planner sees them."""

    polish: bool = False  # shortcut + pull-taut of each success, re-checked (polish_row); rows keep both costs

    @classmethod
    def split(cls, opts: dict) -> tuple["PostProcess", dict]:
        """(these settings, the planner's own options) of one merged option dict."""
        polish = opts.get("polish", False)
        if not isinstance(polish, bool):
            raise ValueError(f"option polish must be true or false, got {polish!r}")
        return cls(polish=polish), {k: v for k, v in opts.items() if k not in POST_OPTIONS}


POST_OPTIONS = tuple(f.name for f in fields(PostProcess))  # known to every planner, never passed to one


def polish_row(problem: Problem, row: BenchRow) -> BenchRow:
    """The same post-processing for any planner's success: shortcut + pull-taut
    (:func:`ppnet.geometry.paths.simplify`, the simplification PPNet's extraction ends with),
    then the exact re-check; the polished path replaces the planned one only when it is valid
    and not longer (else ``extras["polish_kept"]`` says why the planned one stayed). ``cost``
    is then the cost of the path reported; extras ``cost_planned`` (as the planner returned it),
    ``cost_polished`` (= ``cost``) and ``polish_ms`` (checker, simplification and re-check; not
    part of ``time_ms``, the planner's own time). A failure is left as it is (both costs None)."""
    from ppnet.geometry.paths import simplify  # here: the worker processes do not need it

    if not row.success or row.cost is None or len(row.path) < 2:
        row.extras.update(cost_planned=None, cost_polished=None)
        return row
    t0 = time.perf_counter()
    planned = float(row.cost)
    P = np.asarray(row.path, dtype=np.float64).reshape(-1, 2)
    kept = None
    if len(P) > 2:  # a single segment has nothing to polish
        chk = make_checker(problem)
        Q = simplify(P, chk)
        res = check_path(problem, Q, chk)
        if not res.valid:
            kept = f"polished path invalid: {res.reason}"
        elif res.cost > planned:
            kept = "polished path longer"
        else:
            row.path, row.cost = Q.tolist(), float(res.cost)
    row.extras.update(cost_planned=planned, cost_polished=row.cost, polish_ms=(time.perf_counter() - t0) * 1e3)
    if kept is not None:
        row.extras["polish_kept"] = kept
    return row


def _warm_polish() -> None:
    """Polish once on a circle world and on a map: numba's kernels load here, not in the
    first timed polish."""
    grid = np.zeros((32, 32), dtype=bool)
    grid[:8, :8] = True
    for p in (warmup_problem(), Problem("warmup", 50.0, (5.0, 30.0), (45.0, 40.0), 1.0, grid=grid)):
        path = [list(p.start), [p.start[0], p.goal[1]], list(p.goal)]  # round the corner: pull-taut has work
        polish_row(p, BenchRow(p.id, "warmup", True, path, float(check_path(p, path).cost)))


# ----------------------------------------------------------------------------- running


@dataclass
class RunConfig:
    time_limit: float = 1.0  # seconds per problem for planners with a budget (OMPL)
    until: float | None = None  # OMPL: stop once cost <= until x reference (e.g. 1.05); None: fixed budget
    reference: str = "optimal_cost"  # problem.extra key of that reference ("target_cost": another planner's cost)
    seed: int = 0  # OMPL process seed
    workers: int = 1  # parallel worker processes over problems
    timeout_s: float | None = None  # per-problem hard limit; None: 2 x time_limit + 30 s
    isolate: bool | None = None  # worker processes even for in-process planners; None: when needed
    batch: int = 1  # in-process: problems per plan_batch(problems, batch) call where the planner has one
    options: dict = field(default_factory=dict)  # planner-specific options (checked by the planner)
    options_for: dict = field(default_factory=dict)  # {planner name: options for that planner only}
    variants: dict = field(default_factory=dict)  # {label: (planner name, options)}: a planner run as "label"
    executor: Any = None  # a Ray executor (ppnet.distributed) that plans the problems in chunks; None: this machine

    def __post_init__(self):
        if not (self.time_limit > 0 and math.isfinite(self.time_limit)):
            raise ValueError(f"time limit must be > 0 seconds, got {self.time_limit!r}")
        if self.until is not None and not self.until >= 1.0:
            raise ValueError(f"target ratio must be >= 1, got {self.until!r}")
        if not (isinstance(self.workers, int) and self.workers >= 1):
            raise ValueError(f"workers must be an integer >= 1, got {self.workers!r}")
        if self.timeout_s is not None and not self.timeout_s > 0:
            raise ValueError(f"timeout must be > 0 seconds, got {self.timeout_s!r}")
        if not (isinstance(self.batch, int) and self.batch >= 1):
            raise ValueError(f"batch must be an integer >= 1, got {self.batch!r}")
        for label, (name, _opts) in self.variants.items():
            if label in PLANNERS:
                raise ValueError(f"variant label {label!r} is a planner's name; choose another")
            if ":" not in name:
                get_spec(name)

    def hard_timeout(self) -> float:
        return self.timeout_s if self.timeout_s is not None else 2 * self.time_limit + 30.0


def _merged_options(label: str, cfg: RunConfig) -> tuple[str, dict]:
    """(planner name, every option of a ``--planners`` entry): the run settings its planner
    takes, ``cfg.options``, ``cfg.options_for`` of the planner, and for a variant label of
    ``cfg.variants`` those of the label and the variant's fixed options (later ones win);
    the bench's own options (:data:`POST_OPTIONS`) included."""
    name, fixed = cfg.variants.get(label, (label, {}))
    spec = get_spec(name) if ":" not in name else None
    common = {"time_limit": cfg.time_limit, "until": cfg.until, "seed": cfg.seed}
    if cfg.until is not None:
        common["reference"] = cfg.reference
    opts = {}
    if spec is not None and spec.options is not None:
        opts = {k: v for k, v in common.items() if k in spec.options and v is not None}
    opts.update(cfg.options)
    opts.update(cfg.options_for.get(name, {}))
    if label != name:
        opts.update(cfg.options_for.get(label, {}))
        opts.update(fixed)
    return name, opts


def planner_options(name: str, cfg: RunConfig) -> dict:
    """The run settings a planner takes, plus its own options (unknown ones raise; the
    bench's own, :data:`POST_OPTIONS`, are known to every planner and left out)."""
    return resolve_planner(name, cfg)[1]


def post_process(label: str, cfg: RunConfig) -> PostProcess:
    """What the bench does to the rows of a ``--planners`` entry (``polish``)."""
    return PostProcess.split(_merged_options(label, cfg)[1])[0]


def parse_options(items: list[str]) -> dict:
    """``KEY=VALUE`` strings (``--option``) -> {key: value}, each value read as JSON when it can be."""
    out = {}
    for item in items:
        key, sep, val = item.partition("=")
        if not sep or not key:
            raise ValueError(f"--option expects KEY=VALUE, got {item!r}")
        try:
            out[key] = json.loads(val)
        except json.JSONDecodeError:
            out[key] = val
    return out


def parse_variants(items: list[str]) -> dict:
    """``LABEL=PLANNER[:K=V,K=V]`` strings (``--variant``) -> {label: (planner, options)}."""
    out = {}
    for item in items:
        label, sep, rest = item.partition("=")
        name, _, opts = rest.partition(":")
        if not sep or not label or not name:
            raise ValueError(f"--variant expects LABEL=PLANNER[:KEY=VALUE,...], got {item!r}")
        out[label] = (name, parse_options([o for o in opts.split(",") if o]))
    return out


def resolve_planner(label: str, cfg: RunConfig) -> tuple[str, dict]:
    """(planner name, the planner's options) of a ``--planners`` entry: a planner, or a
    variant label of ``cfg.variants`` (a planner under another name, with its fixed options).
    Unknown options raise; the bench's own (:class:`PostProcess`) are checked and left out."""
    name, opts = _merged_options(label, cfg)
    _, opts = PostProcess.split(opts)
    if ":" not in name:
        check_options(name, opts)
    return name, opts


def needs_isolation(name: str, cfg: RunConfig) -> bool:
    """Worker processes when asked, when the planner lives in another venv, for OMPL (a native
    crash must not take the run with it) and for parallel runs."""
    spec = None if ":" in name else get_spec(name)
    other_env = spec is not None and spec.env != "main"
    if cfg.isolate is not None:
        return cfg.isolate or other_env
    if batch_workers(name, cfg) > 1:
        return False  # the learned planner spreads its batches over its own worker processes
    return other_env or (spec is not None and spec.ompl_class is not None) or cfg.workers > 1


def batch_workers(name: str, cfg: RunConfig) -> int:
    """Worker processes a learned planner's ``plan_batch`` gets: ``cfg.workers`` for a learned
    planner of this environment run with ``batch > 1`` (batched networks in each worker), else 1."""
    spec = None if ":" in name else get_spec(name)
    if spec is None or not spec.learned or spec.env != "main" or cfg.batch <= 1 or cfg.isolate:
        return 1
    return cfg.workers


def run_planner(name: str, problems: list[Problem], cfg: RunConfig, progress: bool = True) -> list[BenchRow]:
    """One row per problem, in problem order (no ratios: :func:`ppnet.bench.stats.add_ratios`).

    In this process, a planner with ``plan_batch(problems, batch)`` gets ``cfg.batch``
    problems at a time when ``cfg.batch > 1``, and a learned planner its ``cfg.workers`` worker
    processes (:func:`batch_workers`); otherwise worker processes plan one by one. With
    ``polish`` (:class:`PostProcess`) every row then goes through :func:`polish_row`, here in
    the parent, whichever interpreter planned it.
    """
    label = name
    name, opts = resolve_planner(label, cfg)
    post = post_process(label, cfg)
    rows = _run_rows(label, name, opts, problems, cfg, progress)
    if post.polish:
        _warm_polish()
        rows = [polish_row(p, r) for p, r in zip(problems, rows)]
    return rows


def _run_rows(label: str, name: str, opts: dict, problems: list[Problem], cfg: RunConfig,
              progress: bool) -> list[BenchRow]:
    """:func:`run_planner`'s rows as the planner returned them."""
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(problems), desc=label, unit="problem", leave=True)
    lock = threading.Lock()

    def tick(_k=None, _res=None, n=1):
        if bar is not None:
            with lock:
                bar.update(n)

    try:
        if cfg.executor is not None:
            res = solve_remote(cfg.executor, name, problems, opts, cfg.hard_timeout(), cfg.isolate, cfg.batch,
                               on_result=tick)
            return [BenchRow.from_dict({"planner": label, **r}) for r in res]
        if needs_isolation(name, cfg):
            res = run_isolated(name, problems, opts, workers=cfg.workers, timeout_s=cfg.hard_timeout(),
                               python=python_for(name), on_result=tick)
            return [BenchRow.from_dict({"planner": label, **r}) for r in res]
        planner = make_planner_local(name, **opts)
        try:
            planner.plan(warmup_problem(problems[0] if problems else None))  # set-up stays out of the timings
        except Exception:
            pass  # a planner that cannot do the warm-up problem still gets the real ones
        step = cfg.batch if cfg.batch > 1 and hasattr(planner, "plan_batch") else 1
        workers = batch_workers(name, cfg) if step > 1 else 1
        chunk_len = step * workers * (4 if workers > 1 else 1)  # each worker gets whole batches
        rows = []
        try:
            for a in range(0, len(problems), chunk_len):
                chunk = problems[a:a + chunk_len]
                rows += [BenchRow.from_dict({"planner": label, **res})
                         for res in _plan_chunk(planner, chunk, step, workers)]
                tick(n=len(chunk))
        finally:
            if hasattr(planner, "close"):
                planner.close()
        return rows
    finally:
        if bar is not None:
            bar.close()


def _plan_chunk(planner, chunk: list[Problem], batch: int, workers: int = 1) -> list[dict]:
    """Results (``PlanResult.to_dict()`` form) of one problem, or of ``batch`` problems through
    ``plan_batch``; a planner error is a failure of those problems. Either way every success
    went through the planner's ``finish`` (the exact re-check)."""
    try:
        if batch == 1:
            return [planner.plan(chunk[0]).to_dict()]
        res = planner.plan_batch(chunk, batch, workers) if workers > 1 else planner.plan_batch(chunk, batch)
        out = [r.to_dict() for r in res]
        if len(out) != len(chunk):
            raise ValueError(f"plan_batch returned {len(out)} results for {len(chunk)} problems")
        return out
    except Exception as e:  # a planner bug is a failure of those problems
        return [failure(p, f"planner error: {type(e).__name__}: {e}") for p in chunk]


# ----------------------------------------------------------------------------- on an executor (Ray)

PROBLEM_CHUNK = 25  # problems per task: fixed, so that OMPL's per-chunk seeding does not depend on the cluster


def solve_remote(executor, name: str, problems: list[Problem], options: dict, timeout_s: float,
                 isolate: bool | None = None, batch: int = 1, chunk: int = PROBLEM_CHUNK,
                 on_result: Callable | None = None) -> list[dict]:
    """Results (``PlanResult.to_dict()`` form, in problem order) of planner ``name`` on
    ``problems``, planned in chunks of ``chunk`` problems by an executor of
    :mod:`ppnet.distributed` (Ray). Each worker process makes the planner once (and warms it up
    on the run's first problem, as a local run does) and keeps it for its next chunks; a
    planner that needs isolation (OMPL, the ompl 1.7 venv, ``isolate``) runs as locally in a
    child process, a fresh one per chunk, seeded at its start: a native crash fails one
    problem, and a chunk's results do not depend on which worker ran it or what it ran before.
    A model folder named by the ``model`` option travels in the object store with the problems
    (a cluster node need not have it)."""
    if not (isinstance(chunk, int) and chunk >= 1):
        raise ValueError(f"chunk must be an integer >= 1, got {chunk!r}")
    chunk = -(-chunk // batch) * batch  # whole batches per chunk, as a local run groups them
    spec = None if ":" in name else get_spec(name)
    if isolate is None:
        isolate = spec is not None and (spec.env != "main" or spec.ompl_class is not None)
    elif spec is not None and spec.env != "main":
        isolate = True
    opts = dict(options)
    model_files = None
    if isinstance(opts.get("model"), str) and Path(opts["model"]).is_dir():
        folder = Path(opts["model"])
        model_files = {str(f.relative_to(folder)): f.read_bytes() for f in sorted(folder.rglob("*")) if f.is_file()}
    shared = {"planner": name, "options": opts, "model_files": model_files, "isolate": bool(isolate),
              "timeout_s": float(timeout_s), "batch": int(batch), "problems": [_wire(p) for p in problems]}
    results: list[dict | None] = [None] * len(problems)
    spans = [(a, min(a + chunk, len(problems))) for a in range(0, len(problems), chunk)]
    for (a, b), res in executor.map(_remote_chunk, shared, spans, what=f"{name} problems"):
        results[a:b] = res
        if on_result is not None:
            on_result(n=b - a)
    return results  # type: ignore[return-value]


_REMOTE: dict = {}  # per worker process: (planner, options) -> planner, model digest -> folder


def _remote_options(shared: dict) -> dict:
    """The planner's options on this worker: a shipped model folder written out once, locally."""
    opts = dict(shared["options"])
    if shared["model_files"] is not None:
        import hashlib
        import tempfile

        digest = hashlib.sha256(b"".join(k.encode() + v for k, v in sorted(shared["model_files"].items()))).hexdigest()
        if ("model", digest) not in _REMOTE:  # one folder per node and model (named by its content), kept
            folder = Path(tempfile.gettempdir()) / f"ppnet-model-{digest[:16]}"
            if not folder.is_dir():
                import shutil

                tmp = Path(tempfile.mkdtemp(prefix=f".{folder.name}-"))
                for rel, data in shared["model_files"].items():
                    (tmp / rel).parent.mkdir(parents=True, exist_ok=True)
                    (tmp / rel).write_bytes(data)
                try:
                    os.rename(tmp, folder)  # whole or not at all
                except OSError:  # another worker of this node was first
                    shutil.rmtree(tmp, ignore_errors=True)
            _REMOTE[("model", digest)] = str(folder)
        opts["model"] = _REMOTE[("model", digest)]
    return opts


def _remote_chunk(shared: dict, span: tuple[int, int]) -> list[dict]:
    """One chunk of :func:`solve_remote`, in a worker process of the executor."""
    a, b = span
    chunk = [problem_from_dict(d, check=False) for d in shared["problems"][a:b]]
    name, opts = shared["planner"], _remote_options(shared)
    if shared["isolate"]:
        return run_isolated(name, chunk, opts, workers=1, timeout_s=shared["timeout_s"], python=python_for(name))
    key = ("planner", name, json.dumps(opts, sort_keys=True, default=str))
    planner = _REMOTE.get(key)
    if planner is None:
        planner = make_planner_local(name, **opts)
        try:
            planner.plan(warmup_problem(problem_from_dict(shared["problems"][0], check=False)))
        except Exception:
            pass  # as in a local run: the real problems still go to it
        _REMOTE[key] = planner
    step = shared["batch"] if shared["batch"] > 1 and hasattr(planner, "plan_batch") else 1
    out = []
    for c in range(0, len(chunk), step):
        out += _plan_chunk(planner, chunk[c:c + step], step)
    return out


def remote_label_solver(executor):
    """A ``solve`` for :func:`ppnet.data.planned.generate_planner_dataset` on ``executor``:
    :func:`label_solver`'s planner, in chunks on the cluster (isolated, as there)."""

    def solve(method: str, problems: list[Problem], options: dict, workers: int, timeout_s: float) -> list[dict]:
        return solve_remote(executor, method, problems, options, timeout_s, isolate=True)

    return solve


def bench_problems(path, limit: int | None = None, targets=None,
                   scen_clearance: float | None = None) -> tuple[list[Problem], dict]:
    """The problems of a benchmark: the first ``limit`` of ``path`` (a problems .jsonl, or with
    ``scen_clearance`` a MovingAI .scen: one problem per query at that clearance, in cells, see
    :mod:`ppnet.scenario`); with ``targets`` (another planner's results) each gets
    ``extra["target_cost"]`` and the ones it did not solve are left out. Returns (problems, what
    summary.json's meta records about them)."""
    if limit is not None and limit < 1:
        raise ValueError(f"--limit must be >= 1, got {limit}")
    meta = {"problems_file": str(path)}
    if scen_clearance is not None:
        from ppnet.scenario import read_scenario

        problems = read_scenario(path, scen_clearance)[:limit]
        meta.update(scenario=str(path), clearance=scen_clearance)
    else:
        problems = read_problems(path)[:limit]
    if targets is not None:
        problems, left_out = attach_targets(problems, targets)
        meta.update(targets=str(targets), left_out_without_target=left_out)
    return problems, meta


def attach_targets(problems: list[Problem], results_path) -> tuple[list[Problem], int]:
    """Set ``extra["target_cost"]`` from another planner's results (by id); keep only the
    problems it solved. Returns (problems, number left out)."""
    cost = {r.id: r.cost for r in read_rows(results_path) if r.success and r.cost}
    kept = []
    for p in problems:
        if p.id in cost:
            p.extra["target_cost"] = float(cost[p.id])
            kept.append(p)
    if not kept:
        raise ValueError(f"{results_path} has no successful result for any of the {len(problems)} problems")
    return kept, len(problems) - len(kept)


# ----------------------------------------------------------------------------- interpreters


def ompl17_python() -> str | None:
    """Interpreter of the ompl 1.7.0 venv, or None if there is none."""
    env = os.environ.get("PPNET_OMPL17_PYTHON")
    if env:
        return env if Path(env).exists() else None
    here = Path(__file__).resolve()
    for root in (Path.cwd(), here.parents[3] if len(here.parents) > 3 else Path.cwd()):
        p = root / ".venv-ompl17" / "bin" / "python"
        if p.exists():
            return str(p)
    return None


def python_for(name: str) -> str:
    """The interpreter that runs planner ``name`` (ValueError if its environment is missing)."""
    if ":" in name:
        return sys.executable
    spec = get_spec(name)
    if spec.env == "main":
        return sys.executable
    py = ompl17_python()
    if py is None:
        raise ValueError(f"planner {name!r} needs the ompl 1.7.0 venv: run `make venv-ompl17` "
                         f"or set PPNET_OMPL17_PYTHON")
    return py


_PROBE = ("import json, os, sys\n"
          "try:\n"
          "    from ppnet.planners.ompl_planners import bound_planners, ompl_version\n"
          "    r = {'planners': bound_planners(), 'version': ompl_version()}\n"
          "except Exception as e:\n"
          "    r = {'planners': [], 'error': repr(e)}\n"
          "sys.stdout.write(json.dumps(r)); sys.stdout.flush(); os._exit(0)\n")


@lru_cache(maxsize=None)
def probe_ompl(python: str) -> dict:
    """Which OMPL planners an interpreter binds (run in a child: ompl stays out of this one)."""
    try:
        out = subprocess.run([python, "-c", _PROBE], capture_output=True, text=True, timeout=120,
                             env=_child_env())
        return json.loads(out.stdout or "{}") or {"planners": []}
    except (OSError, subprocess.TimeoutExpired, json.JSONDecodeError) as e:
        return {"planners": [], "error": repr(e)}


def available_planners() -> dict[str, str]:
    """name -> description, for the planners that can actually run here."""
    import importlib.util

    out = {}
    bound = {"main": None, "ompl17": None}
    for name, spec in PLANNERS.items():
        if name in PPNET_PLANNERS:
            if importlib.util.find_spec("ppnet.planners.ppnet.planner") is None:
                continue
        elif name == "astar_cpp":
            if importlib.util.find_spec("pyastar2d") is None:
                continue
        elif spec.ompl_class:
            if bound[spec.env] is None:
                py = sys.executable if spec.env == "main" else ompl17_python()
                bound[spec.env] = probe_ompl(py) if py else {"planners": []}
            if spec.ompl_class not in bound[spec.env].get("planners", []):
                continue
        out[name] = spec.doc
    return out


# ----------------------------------------------------------------------------- worker side


def worker_main() -> None:  # pragma: no cover - runs in the child process
    out = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # native prints go to stderr
    sys.stdout = sys.stderr

    def send(obj):
        out.write(json.dumps(obj) + "\n")
        out.flush()

    try:
        setup = json.loads(sys.stdin.readline())
        planner = make_planner_local(setup["planner"], **setup.get("options", {}))
    except Exception as e:  # report and leave: the parent turns it into an error
        send({"error": f"{type(e).__name__}: {e}"})
        os._exit(0)
    try:
        planner.plan(warmup_problem())
    except Exception:
        pass  # a planner that cannot do the warm-up problem still gets the real ones
    send({"ready": True, "pid": os.getpid()})
    for line in sys.stdin:
        if not line.strip():
            continue
        job = json.loads(line)
        try:
            problem = problem_from_dict(job["problem"], check=False)  # the parent read and checked it
            res = planner.plan(problem).to_dict()
        except Exception as e:
            res = {"id": job["problem"].get("id"), "success": False, "path": [], "cost": None,
                   "time_ms": float("nan"), "reason": f"planner error: {type(e).__name__}: {e}"}
        send({"i": job["i"], "result": res})
    out.flush()
    os._exit(0)


# ----------------------------------------------------------------------------- parent side


def _package_root() -> str:
    """A folder whose only content is (a link to) the ppnet package: what a foreign
    interpreter (the ompl 1.7.0 venv) needs on its path, without this venv's site-packages."""
    import ppnet

    pkg = Path(ppnet.__file__).resolve().parent
    if (pkg.parent / "ppnet" == pkg) and pkg.parent.name == "src":
        return str(pkg.parent)  # a source checkout: src/ holds only ppnet
    global _LINK_DIR
    if _LINK_DIR is None:
        import atexit
        import shutil
        import tempfile

        _LINK_DIR = tempfile.mkdtemp(prefix="ppnet-path-")
        os.symlink(pkg, Path(_LINK_DIR) / "ppnet")
        atexit.register(shutil.rmtree, _LINK_DIR, True)
    return _LINK_DIR


_LINK_DIR: str | None = None


def _child_env() -> dict:
    """The environment of a child interpreter: this process's ppnet first on its path (the
    copy the parent imported, not whichever one the child's site-packages hold) and one
    thread per BLAS / OpenMP / numba pool."""
    env = dict(os.environ)
    env.update(THREAD_ENV)
    root = _package_root()
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def _wire(p: Problem) -> dict:
    """The problem as a worker gets it: its grid inline, a dataset's label left out."""
    d = p.to_dict(inline_grid=True)
    for k in HIDDEN_KEYS:
        d.pop(k, None)
    return d


class _Worker:
    """One child process and its result channel."""

    def __init__(self, python: str, planner: str, options: dict):
        self.proc = subprocess.Popen([python, "-m", "ppnet.bench.run"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=_child_env(),
                                     text=True, bufsize=1, start_new_session=True)
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.proc.stdout, selectors.EVENT_READ)
        self.buf = b""  # what came from the worker after the last full line read
        sent = self.send({"planner": planner, "options": options})
        msg = self.read(READY_TIMEOUT_S) if sent else None
        if msg is None or msg is EOF:
            self.kill()
            raise ValueError(f"worker for planner {planner!r} did not start with {python} ({self.exit_reason()})")
        if "error" in msg:
            self.kill()
            raise ValueError(f"planner {planner!r} cannot start: {msg['error']}")

    def read(self, timeout: float | None):
        """Next message; None on timeout; EOF when the worker has gone. Lines are cut from this
        side's own buffer of the pipe (several answers may arrive in one read, IN_FLIGHT)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            while b"\n" in self.buf:
                line, _, self.buf = self.buf.partition(b"\n")
                if line.strip():
                    try:
                        return json.loads(line)
                    except json.JSONDecodeError:
                        continue
            left = None if deadline is None else max(deadline - time.monotonic(), 0.0)
            if not self.sel.select(left):
                return None  # timeout
            chunk = os.read(self.proc.stdout.fileno(), 1 << 16)
            if not chunk:
                return EOF  # worker gone
            self.buf += chunk

    def send(self, obj) -> bool:
        try:
            self.proc.stdin.write(json.dumps(obj) + "\n")
            self.proc.stdin.flush()
            return True
        except (BrokenPipeError, OSError):
            return False

    def alive(self) -> bool:
        return self.proc.poll() is None

    def exit_reason(self) -> str:
        rc = self.proc.poll()
        if rc is None:
            return "still running"
        if rc < 0:
            try:
                return f"killed by {signal.Signals(-rc).name}"
            except ValueError:
                return f"killed by signal {-rc}"
        return f"exit code {rc}"

    def kill(self) -> None:
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                self.proc.kill()
        self.proc.wait()
        self.sel.close()

    def close(self) -> None:
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        self.kill()


def run_isolated(planner: str, problems: list[Problem], options: dict | None = None,
                 workers: int = 1, timeout_s: float = 60.0, python: str | None = None,
                 on_result: Callable[[int, dict], None] | None = None) -> list[dict]:
    """Solve ``problems`` with ``planner`` in ``workers`` child processes; results in order,
    as ``PlanResult.to_dict()`` records (a :func:`failure` record, ``crashed: True``, for a
    problem whose worker died or ran out of time).

    ``timeout_s`` bounds each problem (from the answer before it, or from sending it, to its
    answer): each worker has up to IN_FLIGHT problems queued, answered in order; those queued
    behind a problem that timed out or crashed its worker are planned again by a fresh one.
    ``on_result(k, result)`` is called as results arrive (progress bars).
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if not timeout_s > 0:
        raise ValueError(f"timeout must be > 0 seconds, got {timeout_s}")
    options = dict(options or {})
    python = python or sys.executable
    results: list[dict | None] = [None] * len(problems)
    jobs: queue.Queue = queue.Queue()
    for k in range(len(problems)):
        jobs.put(k)
    errors: list[BaseException] = []
    lock = threading.Lock()

    def done(k, res):
        with lock:
            results[k] = res
        if on_result is not None:
            on_result(k, res)

    def slot():
        w = None
        flight: list[int] = []  # sent to w, not yet answered, in the order sent (w answers in order)
        try:
            while True:
                while len(flight) < IN_FLIGHT:  # keep the worker busy while this side reads and writes
                    try:
                        k = jobs.get_nowait()
                    except queue.Empty:
                        break
                    if w is None or not w.alive():
                        w = _Worker(python, planner, options)
                    if not w.send({"i": k, "problem": _wire(problems[k])}):
                        w.kill()
                        for j in flight:  # not started: another worker takes them
                            jobs.put(j)
                        flight = []
                        done(k, failure(problems[k], f"worker crashed before the problem ({w.exit_reason()})"))
                        w = None
                        continue
                    flight.append(k)
                if not flight:
                    break
                k = flight[0]
                t0 = time.perf_counter()  # the head problem's clock starts when the one before it is answered
                msg = w.read(timeout_s)
                wall = (time.perf_counter() - t0) * 1e3
                if msg is not None and msg is not EOF and msg.get("i") == k:
                    flight.pop(0)
                    done(k, msg["result"])
                    continue
                if msg is None:
                    reason = f"timeout: no answer within {timeout_s:g} s (worker killed)"
                else:
                    try:
                        w.proc.wait(timeout=5)
                    except subprocess.TimeoutExpired:
                        pass
                    reason = f"worker crashed ({w.exit_reason()})"
                w.kill()
                w = None
                for j in flight[1:]:  # queued behind the failed one, not started: planned again
                    jobs.put(j)
                flight = []
                done(k, failure(problems[k], reason, wall, crashed=True))
        except BaseException as e:  # start-up failure: stop every slot
            errors.append(e)
            while True:
                try:
                    jobs.get_nowait()
                except queue.Empty:
                    break
        finally:
            if w is not None:
                w.close()

    threads = [threading.Thread(target=slot, daemon=True) for _ in range(min(workers, max(len(problems), 1)))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    return results  # type: ignore[return-value]


if __name__ == "__main__":  # pragma: no cover
    worker_main()


def label_solver(method: str, problems: list[Problem], options: dict, workers: int, timeout_s: float) -> list[dict]:
    """The ``solve`` of :func:`ppnet.data.planned.generate_planner_dataset`: planner ``method``
    in isolated worker processes (its own interpreter where it needs one)."""
    return run_isolated(method, problems, options, workers=workers, timeout_s=timeout_s, python=python_for(method))
