"""Benchmarks: run planners on a problem set, one row per (planner, problem), and summarise.

Every result row is the planner contract's result (re-checked by the exact checker) plus
``planner`` and ``cost_ratio = cost / optimum``. The optimum is the problem's
``optimal_cost`` when present, else :func:`ppnet.planners.optimum.optimum` (exact on
circle worlds, the documented fine-grid estimate on maps).

Files written by :func:`write_bench`: ``DIR/<planner>.jsonl`` (rows), ``summary.json``,
``summary.md`` (success rate, cost mean +- std, cost ratio mean / median / p95, time mean
+- std / median / p95, and for until-mode runs the time at which the target was reached)
and ``time_vs_ratio.png``.
"""

from __future__ import annotations

import json
import math
import threading
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ppnet.io import atomic_write_text
from ppnet.planners import PLANNERS, check_options, get_spec, make_planner_local, python_for
from ppnet.planners.workers import _warmup_problem, failure, run_isolated
from ppnet.problem import Problem, dumps_record


@dataclass
class RunConfig:
    time_limit: float = 1.0  # seconds per problem for planners with a budget (OMPL)
    until: float | None = None  # OMPL: stop once cost <= until x reference (e.g. 1.05); None: fixed budget
    reference: str = "optimal_cost"  # problem.extra key of that reference ("target_cost": another planner's cost)
    seed: int = 0  # OMPL process seed
    workers: int = 1  # parallel worker processes over problems
    timeout_s: float | None = None  # per-problem hard limit; None: 2 x time_limit + 30 s
    isolate: bool | None = None  # worker processes even for in-process planners; None: when needed
    options: dict = field(default_factory=dict)  # planner-specific options (checked by the planner)
    options_for: dict = field(default_factory=dict)  # {planner name: options for that planner only}

    def __post_init__(self):
        if not (self.time_limit > 0 and math.isfinite(self.time_limit)):
            raise ValueError(f"time limit must be > 0 seconds, got {self.time_limit!r}")
        if self.until is not None and not self.until >= 1.0:
            raise ValueError(f"target ratio must be >= 1, got {self.until!r}")
        if not (isinstance(self.workers, int) and self.workers >= 1):
            raise ValueError(f"workers must be an integer >= 1, got {self.workers!r}")
        if self.timeout_s is not None and not self.timeout_s > 0:
            raise ValueError(f"timeout must be > 0 seconds, got {self.timeout_s!r}")

    def hard_timeout(self) -> float:
        return self.timeout_s if self.timeout_s is not None else 2 * self.time_limit + 30.0


def planner_options(name: str, cfg: RunConfig) -> dict:
    """The run settings a planner takes, plus its own options (unknown ones raise)."""
    spec = get_spec(name) if ":" not in name else None
    common = {"time_limit": cfg.time_limit, "until": cfg.until, "seed": cfg.seed}
    if cfg.until is not None:
        common["reference"] = cfg.reference
    opts = {}
    if spec is not None and spec.options is not None:
        opts = {k: v for k, v in common.items() if k in spec.options and v is not None}
    opts.update(cfg.options)
    opts.update(cfg.options_for.get(name, {}))
    if spec is not None:
        check_options(name, opts)
    return opts


def needs_isolation(name: str, cfg: RunConfig) -> bool:
    """Worker processes when asked, when the planner lives in another venv, for OMPL (a native
    crash must not take the run with it) and for parallel runs."""
    spec = None if ":" in name else get_spec(name)
    other_env = spec is not None and spec.env != "main"
    if cfg.isolate is not None:
        return cfg.isolate or other_env
    return other_env or (spec is not None and spec.ompl_class is not None) or cfg.workers > 1


def run_planner(name: str, problems: list[Problem], cfg: RunConfig, progress: bool = True) -> list[dict]:
    """Result dicts (planner contract), in problem order."""
    opts = planner_options(name, cfg)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(problems), desc=name, unit="problem", leave=True)
    lock = threading.Lock()

    def tick(_k, _res):
        if bar is not None:
            with lock:
                bar.update(1)

    try:
        if needs_isolation(name, cfg):
            return run_isolated(name, problems, opts, workers=cfg.workers, timeout_s=cfg.hard_timeout(),
                                python=python_for(name), on_result=tick)
        planner = make_planner_local(name, **opts)
        try:
            planner.plan(_warmup_problem())  # compilation and first-call set-up stay out of the timings
        except Exception:
            pass  # a planner that cannot do the warm-up problem still gets the real ones
        out = []
        for k, p in enumerate(problems):
            try:
                res = planner.plan(p).to_dict()
            except Exception as e:  # a planner bug is a failure of that problem
                res = failure(p, f"planner error: {type(e).__name__}: {e}")
            out.append(res)
            tick(k, res)
        return out
    finally:
        if bar is not None:
            bar.close()


def optimal_costs(problems: list[Problem]) -> list[float]:
    from ppnet.planners.optimum import optimum

    out = []
    for p in problems:
        v = p.extra.get("optimal_cost")
        out.append(float(v) if v is not None else float(optimum(p, with_path=False).cost))
    return out


def add_ratios(name: str, results: list[dict], optima: list[float]) -> list[dict]:
    rows = []
    for res, opt in zip(results, optima):
        row = {"planner": name, **res}
        ok = res.get("success") and res.get("cost") is not None and math.isfinite(opt) and opt > 0
        row["optimal_cost"] = opt if math.isfinite(opt) else None
        row["cost_ratio"] = res["cost"] / opt if ok else None
        rows.append(row)
    return rows


def attach_targets(problems: list[Problem], results_path) -> tuple[list[Problem], int]:
    """Set ``extra["target_cost"]`` from another planner's results (by id); keep only the
    problems it solved. Returns (problems, number left out)."""
    from ppnet.problem import iter_records

    try:
        cost = {r["id"]: r["cost"] for r in iter_records(results_path) if r.get("success") and r.get("cost")}
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as e:
        raise ValueError(f"cannot read target costs from {results_path}: {e}") from None
    kept = []
    for p in problems:
        if p.id in cost:
            p.extra["target_cost"] = float(cost[p.id])
            kept.append(p)
    if not kept:
        raise ValueError(f"{results_path} has no successful result for any of the {len(problems)} problems")
    return kept, len(problems) - len(kept)


def _stats(v) -> dict:
    v = np.asarray([x for x in v if x is not None and math.isfinite(x)], dtype=np.float64)
    if len(v) == 0:
        return {"n": 0, "mean": None, "std": None, "median": None, "p90": None, "p95": None, "p99": None,
                "max": None}
    return {"n": int(len(v)), "mean": float(v.mean()), "std": float(v.std()), "median": float(np.median(v)),
            "p90": float(np.percentile(v, 90)), "p95": float(np.percentile(v, 95)),
            "p99": float(np.percentile(v, 99)), "max": float(v.max())}


def _quantile(v: np.ndarray, q: float) -> float:
    """A sample quantile that stays meaningful with +inf entries (unreached targets)."""
    return float(np.quantile(np.sort(v), q, method="inverted_cdf"))


def summarize(rows: list[dict]) -> dict:
    n = len(rows)
    ok = [r for r in rows if r.get("success")]
    reasons: dict[str, int] = {}
    for r in rows:
        if not r.get("success"):
            key = (r.get("reason") or "?").split(":")[0]
            reasons[key] = reasons.get(key, 0) + 1
    s = {"problems": n, "successes": len(ok), "success_rate": len(ok) / n if n else None,
         "cost": _stats([r["cost"] for r in ok]), "cost_ratio": _stats([r["cost_ratio"] for r in ok]),
         "time_ms": _stats([r["time_ms"] for r in rows if r.get("time_ms") is not None]),
         "failures": reasons}
    # learned planners: which stage produced each success (PPNet's decoders, the A* fallback)
    stages: dict[str, int] = {}
    for r in ok:
        key = "fallback astar" if r.get("fallback_used") else r.get("decoder_used")
        if key:
            stages[key] = stages.get(key, 0) + 1
    if stages:
        s["solved_by"] = stages
    # map suites name problems KIND_NNN: success per kind
    kinds = [str(r.get("id")).rsplit("_", 1) for r in rows]
    if n and all(len(k) == 2 and k[1].isdigit() and not k[0].isdigit() for k in kinds):
        by: dict[str, list[int]] = {}
        for (kind, _), r in zip(kinds, rows):
            by.setdefault(kind, [0, 0])
            by[kind][0] += bool(r.get("success"))
            by[kind][1] += 1
        s["by_kind"] = {k: {"successes": a, "problems": b} for k, (a, b) in by.items()}
    if any("threshold_reached" in r for r in rows):
        hit = [r["threshold_ms"] for r in rows if r.get("threshold_reached") and r.get("success")]
        # problems that never reached the target count as +inf in the percentiles
        allv = np.array([r["threshold_ms"] if (r.get("threshold_reached") and r.get("success")) else np.inf
                         for r in rows])
        s["target"] = {"reached": len(hit), "reached_rate": len(hit) / n if n else None,
                       "time_ms_median": _quantile(allv, 0.5) if n else None,
                       "time_ms_p90": _quantile(allv, 0.9) if n else None,
                       "time_ms_of_reached": _stats(hit)}
    return s


def _fmt(x, nd=3):
    if x is None:
        return "–"
    if isinstance(x, float) and math.isinf(x):
        return "∞"
    return f"{x:.{nd}f}"


def summary_markdown(summary: dict, meta: dict) -> str:
    lines = [f"# Benchmark: {meta.get('problems_file', '')}", "",
             f"{meta.get('problems')} problems; time limit {meta.get('time_limit')} s; "
             f"target ratio {meta.get('until')}; workers {meta.get('workers')}; seed {meta.get('seed')}.", "",
             "| planner | success | cost mean ± std | ratio mean | ratio median | ratio p95 "
             "| time ms mean ± std | median | p95 | to target median / p90 ms |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for name, s in summary["planners"].items():
        c, r, t = s["cost"], s["cost_ratio"], s["time_ms"]
        tgt = s.get("target")
        tg = f"{_fmt(tgt['time_ms_median'], 1)} / {_fmt(tgt['time_ms_p90'], 1)} ({tgt['reached']} reached)" if tgt else "–"
        lines.append(f"| {name} | {s['successes']}/{s['problems']} ({100 * (s['success_rate'] or 0):.1f} %) "
                     f"| {_fmt(c['mean'], 2)} ± {_fmt(c['std'], 2)} | {_fmt(r['mean'], 4)} | {_fmt(r['median'], 4)} "
                     f"| {_fmt(r['p95'], 4)} | {_fmt(t['mean'], 2)} ± {_fmt(t['std'], 2)} | {_fmt(t['median'], 2)} "
                     f"| {_fmt(t['p95'], 2)} | {tg} |")
    lines += ["", "Cost ratio = cost / optimum (exact tangent-graph optimum on circle worlds). Time = the "
              "planner's wall time per problem, validity re-check included; 'to target' = time at which an "
              "OMPL planner's cost first reached the target ratio (unreached counts as ∞)."]
    fails = {n: s["failures"] for n, s in summary["planners"].items() if s["failures"]}
    if fails:
        lines += ["", "Failures: " + "; ".join(f"{n}: {f}" for n, f in fails.items())]
    solved = {n: s["solved_by"] for n, s in summary["planners"].items() if s.get("solved_by")}
    if solved:
        lines += ["", "Successes by stage: " + "; ".join(f"{n}: {f}" for n, f in solved.items())]
    kinds = {n: s["by_kind"] for n, s in summary["planners"].items() if s.get("by_kind")}
    if kinds:
        lines += ["", "Success by map kind: " + "; ".join(
            f"{n}: " + ", ".join(f"{k} {v['successes']}/{v['problems']}" for k, v in f.items())
            for n, f in kinds.items())]
    return "\n".join(lines) + "\n"


def figure(rows_by_planner: dict[str, list[dict]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    for name, rows in rows_by_planner.items():
        pts = np.array([(r["time_ms"], r["cost_ratio"]) for r in rows
                        if r.get("success") and r.get("cost_ratio") is not None])
        if len(pts) == 0:
            continue
        sc = ax.scatter(pts[:, 0], pts[:, 1], s=6, alpha=0.35, label=name)
        ax.scatter([np.median(pts[:, 0])], [np.median(pts[:, 1])], s=80, marker="X",
                   color=sc.get_facecolor()[0][:3], edgecolor="k", zorder=5)
    ax.set_xscale("log")
    ax.set_xlabel("time per problem (ms, log)")
    ax.set_ylabel("cost / optimum")
    ax.set_title("time vs cost ratio (X = medians)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def run_bench(problems: list[Problem], planners: list[str], cfg: RunConfig, out_dir, meta: dict | None = None,
              progress: bool = True) -> dict:
    """Run every planner on every problem and write the files; returns summary.json's content."""
    for name in planners:
        if ":" not in name and name not in PLANNERS:
            raise ValueError(f"unknown planner {name!r}; known: {', '.join(PLANNERS)}")
        planner_options(name, cfg)  # bad options fail before any work
    if not problems:
        raise ValueError("no problems to benchmark")
    out_dir = Path(out_dir)
    optima = optimal_costs(problems)
    rows_by = {}
    for name in planners:
        rows = add_ratios(name, run_planner(name, problems, cfg, progress), optima)
        rows_by[name] = rows
        safe = name.replace(":", "_").replace("/", "_")
        atomic_write_text(out_dir / f"{safe}.jsonl", "".join(dumps_record(r) + "\n" for r in rows))
    meta = dict(meta or {})
    meta.update(problems=len(problems), time_limit=cfg.time_limit, until=cfg.until, workers=cfg.workers,
                seed=cfg.seed, timeout_s=cfg.hard_timeout())
    summary = {"meta": meta, "planners": {n: summarize(r) for n, r in rows_by.items()}}
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    atomic_write_text(out_dir / "summary.md", summary_markdown(summary, meta))
    figure(rows_by, out_dir / "time_vs_ratio.png")
    return summary


def draw_result(problem: Problem, result: dict, path) -> None:
    """PNG of one problem: obstacles, inflated outlines (circles), path, start and goal."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    S = problem.world_size
    fig, ax = plt.subplots(figsize=(5, 5), dpi=120)
    if problem.circles is not None:
        for x, y, r in problem.circles:
            ax.add_patch(Circle((x, y), r, color="0.15"))
            ax.add_patch(Circle((x, y), r + problem.clearance, fill=False, ls=":", lw=0.6, color="0.4"))
    else:
        ax.imshow(~problem.grid, cmap="gray", extent=(0, S, S, 0), vmin=0, vmax=1, interpolation="nearest")
    P = np.asarray(result.get("path") or [], dtype=np.float64).reshape(-1, 2)
    if len(P):
        ax.plot(P[:, 0], P[:, 1], "-", color="tab:blue" if result.get("success") else "tab:orange", lw=1.5)
    ax.plot(*problem.start, "o", color="tab:green", ms=7, label="start")
    ax.plot(*problem.goal, "*", color="tab:red", ms=11, label="goal")
    ax.set_xlim(0, S)
    ax.set_ylim(S, 0)  # y runs down, as in the map image
    ax.set_aspect("equal")
    cost = result.get("cost")
    status = f"cost {cost:.3f}" if result.get("success") and cost is not None else f"failed: {result.get('reason')}"
    ax.set_title(f"{result.get('planner', '')}: {status}, {result.get('time_ms', float('nan')):.1f} ms", fontsize=9)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
