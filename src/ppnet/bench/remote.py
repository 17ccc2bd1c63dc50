"""Planning on an executor of :mod:`ppnet.distributed` (Ray): a run's problems in chunks of
:data:`PROBLEM_CHUNK`, each planned in a worker process of the executor."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Callable

from ppnet.bench.inprocess import plan_chunk, warm_up
from ppnet.bench.interpreters import python_for
from ppnet.bench.settings import RunConfig
from ppnet.bench.workers import run_isolated, to_wire
from ppnet.planners import get_spec, make_planner_local
from ppnet.problem import Problem, problem_from_dict

PROBLEM_CHUNK = 25  # problems per task: fixed, so that OMPL's per-chunk seeding does not depend on the cluster


def solve_remote(name: str, problems: list[Problem], options: dict, cfg: RunConfig,
                 on_result: Callable | None = None) -> list[dict]:
    """Results (``PlanResult.to_dict()`` form, in problem order) of planner ``name`` on
    ``problems``, planned in chunks of :data:`PROBLEM_CHUNK` problems (whole batches of
    ``cfg.batch``) by ``cfg.executor``, an executor of :mod:`ppnet.distributed` (Ray); each
    problem bounded by ``cfg.hard_timeout()``. Each worker process makes the planner once (and warms it up
    on the run's first problem, as a local run does) and keeps it for its next chunks; a
    planner that needs isolation (OMPL, the ompl 1.7 venv, ``cfg.isolate``) runs as locally in a
    child process, a fresh one per chunk, seeded at its start: a native crash fails one
    problem, and a chunk's results do not depend on which worker ran it or what it ran before.
    A model folder named by the ``model`` option travels in the object store with the problems
    (a cluster node need not have it)."""
    isolate, batch, executor = cfg.isolate, cfg.batch, cfg.executor
    chunk = -(-PROBLEM_CHUNK // batch) * batch  # whole batches per chunk, as a local run groups them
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
              "timeout_s": float(cfg.hard_timeout()), "batch": int(batch),
              "problems": [to_wire(p) for p in problems]}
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
        warm_up(planner, problem_from_dict(shared["problems"][0], check=False))  # as in a local run
        _REMOTE[key] = planner
    step = shared["batch"] if shared["batch"] > 1 and hasattr(planner, "plan_batch") else 1
    out = []
    for c in range(0, len(chunk), step):
        out += plan_chunk(planner, chunk[c:c + step], step)
    return out
