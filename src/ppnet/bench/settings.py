"""A run's settings: :class:`RunConfig` (time limits, workers, options, variants), the
``--option`` / ``--variant`` parsers, and what each ``--planners`` entry resolves to (planner
name and options, post-processing, worker processes or not)."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

from ppnet.bench.polish import PostProcess
from ppnet.planners import PLANNERS, check_options, get_spec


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
    the bench's own options (:data:`~ppnet.bench.polish.POST_OPTIONS`) included."""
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
    bench's own, :data:`~ppnet.bench.polish.POST_OPTIONS`, are known to every planner and left out)."""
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


def forks(name: str, cfg: RunConfig, opts: dict | None = None) -> bool:
    """Forked workers (:mod:`ppnet.bench.forked`: runs of problems, one message each) for
    ``--workers`` > 1 with a planner of this environment that is not OMPL, unless the per-problem
    protocol was asked for (``--isolate``, or a ``--timeout`` to enforce). A learned planner forks
    when its networks run on onnxruntime on the CPU (``opts``: its resolved options): each worker
    loads its own models after the fork, and with ``batch`` > 1 plans its runs through
    ``plan_batch``; on torch it keeps its own spawned pool (:func:`batch_workers`)."""
    spec = None if ":" in name else get_spec(name)
    if not (cfg.workers > 1 and cfg.isolate is None and cfg.timeout_s is None and spec is not None
            and spec.env == "main" and spec.ompl_class is None):
        return False
    if spec.learned:
        o = cfg.options if opts is None else opts
        return o.get("backend", "auto") in ("auto", "onnx", "onnx-int8") and o.get("device", "cpu") == "cpu"
    return True


def batch_workers(name: str, cfg: RunConfig) -> int:
    """Worker processes a learned planner's ``plan_batch`` gets: ``cfg.workers`` for a learned
    planner of this environment run with ``batch > 1`` (batched networks in each worker), else 1."""
    spec = None if ":" in name else get_spec(name)
    if spec is None or not spec.learned or spec.env != "main" or cfg.batch <= 1 or cfg.isolate:
        return 1
    return cfg.workers
