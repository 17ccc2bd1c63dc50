"""Planner-labelled datasets (the paper's Table III): the dataset format, labels by a planner.

For dataset index k the problem (circles, start, goal, clearance) is EDaGe-PP sample i of
the same seed (i = k unless earlier problems failed); the planner runs until its cost is
<= ``ratio`` (1.05, as in the paper) x the EDaGe-PP label cost, or ``time_limit``. A
solved problem becomes sample k with the planner's path as label: the same files and
record as :mod:`ppnet.data.dataset` (``ppnet verify`` checks it the same way), a manifest
whose generator is ``planner-labelled/1`` (:mod:`ppnet.data.registry`) and whose ``labels``
say which planner, with what budget and at what cost in time. Unsolved problems are
skipped (and counted); the next EDaGe-PP problems fill their places. Written in one go
into a new folder: not resumable, not shardable.

Times are kept apart, per sample: ``problem`` (drawing the problem: EDaGe-PP's own
generation, which also makes its label, so this overstates what a planner method needs),
``solve`` (the planner's wall time, failed attempts included) and ``format`` (tube and
waypoint masks, problem image, PNG files). ``solve + format`` is what a planner method
costs beyond a problem generator; EDaGe-PP costs ``problem + its own format``.

Seeding: the problems are pure functions of (seed, index); the planners get ``seed`` (OMPL
seeds its sampling per worker process), so paths are reproducible for a given worker
count, while the recorded times (``solve_ms``, ``threshold_ms``, the manifest's timing) are
measurements and differ from run to run.

The planners run in isolated worker processes (:mod:`ppnet.bench.workers`): this is
the one module of ``ppnet.data`` that reaches up into the planner layer, and it does so only
inside :func:`generate_planner_dataset`.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ppnet.data.edage import EdageConfig
from ppnet.data.registry import LABEL_PLANNERS, generate_sample, generator_for
from ppnet.data.sample import Sample, labelled_sample, sample_files, write_sample
from ppnet.io import atomic_write_text
from ppnet.problem import Problem, dumps_record
from ppnet.render import circles_grid


@dataclass(frozen=True)
class PlannerJob:
    """A planner-labelled dataset: which problems, which planner, and how long it may try."""

    out: Path  # the dataset folder: new, or empty
    count: int  # samples wanted
    seed: int = 0  # EDaGe-PP seed of the problems
    cfg: EdageConfig = field(default_factory=EdageConfig)  # the problems' world: clearance, world and image size
    method: str = "rrtstar"  # the labelling planner (LABEL_PLANNERS)
    ratio: float = 1.05  # the planner stops once its cost <= ratio x the reference cost (the paper's 1.05) ...
    time_limit: float = 5.0  # ... or after this many seconds per problem (ratio 0: no target, the planner's
    #                          path after this budget, as it returns it)
    max_rounds: int = 5  # rounds of fresh problems that fill the places of unsolved ones


def format_sample(index: int, problem: Problem, path: np.ndarray, cfg: EdageConfig, extra: dict) -> Sample:
    """The Sample of a solved circle problem (label = ``path``)."""
    grid = circles_grid(problem.circles, problem.world_size, cfg.image_size)
    return labelled_sample(index, path, grid, cfg, circles=problem.circles, ends=(problem.start, problem.goal),
                           extra=extra)


def generate_planner_dataset(job: PlannerJob, solve, workers: int = 1, progress: bool = True, reference=None,
                             reference_name: str = "") -> dict:
    """Write the dataset of ``job`` (``job.count`` planner-labelled samples into ``job.out``);
    returns a summary.

    ``solve(method, problems, options, workers, timeout_s) -> result dicts`` runs the planner
    (the data layer sits below the planners): ``ppnet.bench.labels.label_solver`` runs it in
    ``workers`` isolated worker processes, as ``ppnet generate --method`` does. ``reference(problem) ->
    cost``: the cost the planner must come within ``ratio`` of (the paper's Table III: a
    PPNet solution's cost; a non-finite value falls back to the label's); default the
    EDaGe-PP label's cost. ``reference_name`` names it in the manifest."""
    out_dir, count, seed, method = job.out, job.count, job.seed, job.method
    ratio, time_limit, max_rounds = job.ratio, job.time_limit, job.max_rounds
    if solve is None:
        raise ValueError("generate_planner_dataset needs solve=, e.g. ppnet.bench.labels.label_solver")
    if method not in LABEL_PLANNERS:
        raise ValueError(f"unknown planner method {method!r}; valid: {', '.join(LABEL_PLANNERS)}")
    if not (isinstance(count, int) and count >= 1):
        raise ValueError(f"count must be an integer >= 1, got {count!r}")
    if not (ratio == 0 or ratio >= 1.0):
        raise ValueError(f"ratio must be >= 1 (or 0: no target), got {ratio!r}")
    out = Path(out_dir)
    if out.exists() and any(out.iterdir()):
        raise ValueError(f"{out} is not empty; planner datasets are written into a new folder")
    cfg = job.cfg
    opts = {"time_limit": float(time_limit), "seed": int(seed)}
    if ratio:
        opts.update(until=float(ratio), reference="target_cost")

    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=count, desc=f"generate ({method})", unit="sample")
    t_problem = t_solve = t_format = 0.0
    records: list[dict] = []
    attempts = failures = 0
    next_source = 0
    for _round in range(max_rounds):
        need = count - len(records)
        if need <= 0:
            break
        # a little headroom for failures after the first round
        batch = need if _round == 0 else max(need, int(1.5 * need) + 1)
        probs, labels = [], []
        for i in range(next_source, next_source + batch):
            t = time.perf_counter()
            s = generate_sample(seed, i, cfg)
            t_problem += time.perf_counter() - t
            p = s.problem
            label = float(p.extra["cost"])
            q = Problem(i, p.world_size, p.start, p.goal, p.clearance, p.circles)
            target = float(reference(q)) if reference is not None else label
            q.extra["target_cost"] = target if np.isfinite(target) and target > 0 else label
            probs.append(q)
            labels.append(label)
        next_source += batch
        results = solve(method, probs, opts, workers, 2 * time_limit + 30)
        for p, label, res in zip(probs, labels, results):
            attempts += 1
            tm = res.get("time_ms")
            t_solve += tm / 1e3 if tm is not None and np.isfinite(tm) else time_limit  # lost: charge the budget
            ok = res.get("success") and (not ratio or res.get("threshold_reached"))
            if not ok or len(records) >= count:
                failures += int(not ok)
                continue
            k = len(records)
            t = time.perf_counter()
            sample = format_sample(k, p, np.asarray(res["path"], dtype=np.float64), cfg,
                                    {"source_index": int(p.id), "label_cost": label, "method": method,
                                     "solve_ms": res.get("time_ms"), "threshold_ms": res.get("threshold_ms")})
            (out / sample_files(k)["problem"]).parent.mkdir(parents=True, exist_ok=True)
            records.append(write_sample(out, sample))
            t_format += time.perf_counter() - t
            if bar is not None:
                bar.update(1)
    if bar is not None:
        bar.close()
    n = len(records)
    timing = {"problem_s": t_problem, "solve_s": t_solve, "format_s": t_format,
              "planner_method_s": t_solve + t_format,
              "per_sample_ms": {"problem": 1e3 * t_problem / max(attempts, 1), "solve": 1e3 * t_solve / max(n, 1),
                                "format": 1e3 * t_format / max(n, 1)}}
    manifest = {"generator": generator_for(method, cfg.obstacles).version, "seed": int(seed), "count": n, "shard": None,
                "index_range": [0, n], "config": cfg.to_dict(),
                "labels": {"method": method, "ratio": ratio, "time_limit": time_limit, "attempts": attempts,
                           "reference": reference_name or ("given" if reference is not None else "edage-pp label"),
                           "failures": failures, "requested": count, "timing": timing}}
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "manifest.json", json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    atomic_write_text(out / "problems.jsonl", "".join(dumps_record(r) + "\n" for r in records))
    return {"out": str(out), "method": method, "generated": n, "requested": count, "attempts": attempts,
            "failures": failures, "success_rate": n / attempts if attempts else None, "timing": timing}
