"""Benchmark files and figures: run planners on a problem set, one row per (planner,
problem), and write what a reader looks at.

Files written by :func:`run_bench`: ``DIR/<planner>.jsonl`` (rows, :class:`ppnet.bench.rows.BenchRow`),
``summary.json`` (:func:`ppnet.bench.stats.summarize` per planner), ``summary.md`` (success
rate, cost mean +- std, cost ratio mean / median / p95, time mean +- std / median / p95, and
for until-mode runs the time at which the target was reached; with ``polish=true`` the cost
ratio as planned and polished and the polish time; the successes of each stage per planner)
and ``time_vs_ratio.png``.
The cost ratio is cost / optimum: the problem's ``optimal_cost`` when present, else
:func:`ppnet.planners.optimum.optimum` (exact on circle worlds, the documented fine-grid
estimate on maps). Single results: :func:`draw_result`, :func:`plan_and_draw`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ppnet.bench.polish import polish_row
from ppnet.bench.rows import BenchRow, write_rows
from ppnet.bench.run import run_planner
from ppnet.bench.settings import RunConfig, planner_options, post_process, resolve_planner
from ppnet.bench.stats import add_labels, add_ratios, optimal_costs, summarize
from ppnet.io import atomic_write_text
from ppnet.planners import PLANNERS, PPNET_PLANNERS, make_planner_local
from ppnet.problem import Problem


def _fmt(x, nd=3):
    if x is None:
        return "–"
    if isinstance(x, float) and math.isinf(x):
        return "∞"
    return f"{x:.{nd}f}"


def summary_markdown(summary: dict, meta: dict) -> str:
    """summary.md: one table row per planner, then failures, stages and families."""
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
    polish = {n: s["polish"] for n, s in summary["planners"].items() if s.get("polish")}
    if polish:
        lines += ["", "Polished (`--option polish=true`: shortcut + pull-taut of each success, re-checked exactly; "
                  "the table above gives the polished paths; polish time is not in the planner's time):", "",
                  "| planner | ratio as planned mean / median / p95 | polished mean / median / p95 | shortened "
                  "| kept as planned | polish ms median / p95 |",
                  "|---|---|---|---|---|---|"]
        for n, f in polish.items():
            a, b, t = f["cost_ratio_planned"], f["cost_ratio_polished"], f["polish_ms"]
            lines.append(f"| {n} | {_fmt(a['mean'], 4)} / {_fmt(a['median'], 4)} / {_fmt(a['p95'], 4)} "
                         f"| {_fmt(b['mean'], 4)} / {_fmt(b['median'], 4)} / {_fmt(b['p95'], 4)} "
                         f"| {f['shortened']}/{a['n']} | {f['kept_planned']} | {_fmt(t['median'], 2)} / {_fmt(t['p95'], 2)} |")
    solved = {n: s["solved_by"] for n, s in summary["planners"].items() if s.get("solved_by")}
    if solved:
        lines += ["", "Successes by stage (`solved_by`: the stage that produced each success), per planner:", ""]
        lines += [f"- {n}: " + ", ".join(f"{k} {v}" for k, v in f.items())
                  + f" (of {summary['planners'][n]['successes']} successes)" for n, f in solved.items()]
    proven = {n: s for n, s in summary["planners"].items() if "no_path" in s}
    if proven:
        lines += ["", "Proven 'no path exists' (failures; on problems with a finite optimum, i.e. solvable, it "
                  "would be a false proof): " + "; ".join(
                      f"{n}: {s['no_path']} ({s['no_path_on_solvable']} on solvable)" for n, s in proven.items())]
    kinds = {n: s["by_kind"] for n, s in summary["planners"].items() if s.get("by_kind")}
    if kinds:
        lines += ["", "Success by map kind: " + "; ".join(
            f"{n}: " + ", ".join(f"{k} {v['successes']}/{v['problems']}" for k, v in f.items())
            for n, f in kinds.items())]
        octile = any("octile_ratio_mean" in v for f in kinds.values() for v in f.values())
        lines += ["", "| family | planner | success | no path | cost ratio mean | "
                  + ("octile ratio mean | " if octile else "") + "time median ms |",
                  "|---|---|---|---|---|" + ("---|" if octile else "") + "---|"]
        for fam in dict.fromkeys(k for f in kinds.values() for k in f):
            for n, f in kinds.items():
                v = f.get(fam)
                if v is not None:
                    lines.append(f"| {fam} | {n} | {v['successes']}/{v['problems']} | {v['no_path']} "
                                 f"| {_fmt(v['cost_ratio_mean'], 4)} | "
                                 + (f"{_fmt(v.get('octile_ratio_mean'), 4)} | " if octile else "")
                                 + f"{_fmt(v['time_ms_median'], 2)} |")
        if octile:
            overall = "; ".join(f"{n} {_fmt(s['octile_ratio']['mean'], 4)} / {_fmt(s['octile_ratio']['median'], 4)}"
                                f" / {_fmt(s['octile_ratio']['max'], 4)}"
                                for n, s in summary["planners"].items() if "octile_ratio" in s)
            lines += ["", f"Octile ratio mean / median / max over solved queries: {overall}. Octile ratio = cost / "
                      "the scenario's octile optimum: a grid length (8 moves, no corner cutting) of a point agent, "
                      "not the optimum of this problem (any angle, with a clearance): below 1 where going any-angle "
                      "saves more than the clearance costs."]
    return "\n".join(lines) + "\n"


def figure(rows_by_planner: dict[str, list[BenchRow]], path: Path) -> None:
    """Time vs cost ratio, one colour per planner, medians marked."""
    from ppnet.figures import pyplot, save_figure

    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=120)
    for name, rows in rows_by_planner.items():
        pts = np.array([(r.time_ms, r.cost_ratio) for r in rows if r.success and r.cost_ratio is not None])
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
    save_figure(fig, path)
    plt.close(fig)


def run_bench(problems: list[Problem], planners: list[str], cfg: RunConfig, out_dir, meta: dict | None = None,
              progress: bool = True) -> dict:
    """Run every planner on every problem and write the files; returns summary.json's content."""
    for name in planners:
        if ":" not in name and name not in PLANNERS and name not in cfg.variants:
            raise ValueError(f"unknown planner {name!r}; known: {', '.join(PLANNERS)} (or a --variant label)")
        resolve_planner(name, cfg)  # bad options fail before any work
    if not problems:
        raise ValueError("no problems to benchmark")
    out_dir = Path(out_dir)
    optima = optimal_costs(problems)
    families = [p.family for p in problems]
    rows_by = {}
    for name in planners:
        rows = add_labels(add_ratios(run_planner(name, problems, cfg, progress), optima), problems)
        rows_by[name] = rows
        safe = name.replace(":", "_").replace("/", "_")
        write_rows(out_dir / f"{safe}.jsonl", rows)
    meta = dict(meta or {})
    meta.update(problems=len(problems), time_limit=cfg.time_limit, until=cfg.until, workers=cfg.workers,
                seed=cfg.seed, timeout_s=cfg.hard_timeout())
    summary = {"meta": meta, "planners": {n: summarize(r, families) for n, r in rows_by.items()}}
    atomic_write_text(out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
    atomic_write_text(out_dir / "summary.md", summary_markdown(summary, meta))
    figure(rows_by, out_dir / "time_vs_ratio.png")
    return summary


def draw_result(problem: Problem, result: BenchRow, path) -> None:
    """PNG of one problem (atomic write): obstacles, inflated outlines (circles), path, start and
    goal; a ROS map problem is drawn in its map frame (metres, y up; with a non-zero yaw, along
    the image's own axes from its lower-left corner), only the image, not its padding."""
    results_figure([(problem, result, None)], path, cols=1)


def results_figure(panels: list[tuple[Problem, BenchRow, str | None]], path, cols: int = 3,
                   title: str = "") -> None:
    """One PNG (atomic write) of several results side by side, each panel drawn as
    :func:`draw_result` draws one; a panel's title defaults to planner, cost (or the failure)
    and time."""
    from ppnet.figures import pyplot, save_figure

    plt = pyplot()

    cols = max(1, min(cols, len(panels)))
    rows = (len(panels) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 5 * rows), dpi=120 if len(panels) == 1 else 80,
                             squeeze=False)
    for ax in axes.flat[len(panels):]:
        ax.axis("off")
    for ax, (problem, result, text) in zip(axes.flat, panels):
        _draw_on(ax, problem, result, text)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)


def _draw_on(ax, problem: Problem, result: BenchRow, text: str | None = None) -> None:
    from matplotlib.patches import Circle

    S = problem.world_size
    frame = problem.frame

    def axes_xy(P):  # world -> the drawing's coordinates
        P = np.asarray(P, dtype=np.float64).reshape(-1, 2)
        if frame is None:
            return P
        return np.stack([frame.origin[0] + P[:, 0], frame.origin[1] + frame.height * frame.resolution - P[:, 1]], 1)

    if problem.circles is not None:
        for x, y, r in problem.circles:
            ax.add_patch(Circle((x, y), r, color="0.15"))
            ax.add_patch(Circle((x, y), r + problem.clearance, fill=False, ls=":", lw=0.6, color="0.4"))
    else:
        (x0, y1), (x1, y0) = axes_xy([[0.0, 0.0], [S, S]])
        ax.imshow(~problem.grid, cmap="gray", extent=(x0, x1, y0, y1), vmin=0, vmax=1, interpolation="nearest")
    P = axes_xy(result.path or [])
    if len(P):
        ax.plot(P[:, 0], P[:, 1], "-", color="tab:blue" if result.success else "tab:orange", lw=1.5)
    (sx, sy), (gx, gy) = axes_xy([problem.start, problem.goal])
    ax.plot(sx, sy, "o", color="tab:green", ms=7, label="start")
    ax.plot(gx, gy, "*", color="tab:red", ms=11, label="goal")
    if frame is None:
        ax.set_xlim(0, S)
        ax.set_ylim(S, 0)  # y runs down, as in the map image
    else:
        (x0, y0), (x1, y1) = frame.origin, axes_xy([[frame.width * frame.resolution, 0.0]])[0]
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)  # map frame: y up
        along = "" if frame.yaw == 0 else f" (image axes; yaw {frame.yaw:g} not drawn)"
        ax.set_xlabel(f"x, m{along}", fontsize=8)
        ax.set_ylabel(f"y, m{along}", fontsize=8)
    ax.set_aspect("equal")
    if text is None:
        cost = result.cost
        status = f"cost {cost:.3f}" if result.success and cost is not None else f"failed: {result.reason}"
        text = f"{result.planner}: {status}, {result.time_ms:.1f} ms"
    ax.set_title(text, fontsize=9)


def plan_and_draw(name: str, problem: Problem, cfg: RunConfig, png) -> BenchRow:
    """Solve one problem and draw it to ``png``: a learned planner with its predicted space
    and probability map, any other with :func:`draw_result`."""
    if name not in PPNET_PLANNERS:
        [row] = run_planner(name, [problem], cfg, progress=False)
        draw_result(problem, row, png)
        return row
    from ppnet.figures import ppnet_figure

    planner = make_planner_local(name, **planner_options(name, cfg))
    res, maps = planner.plan_with_maps(problem)  # the shipped cascade (and ppnet_astar's fallback) included
    row = BenchRow.from_result(name, res)
    if post_process(name, cfg).polish:
        row = polish_row(problem, row)
    ppnet_figure(png, problem, row, maps, f"PPNet, problem {problem.id}")
    return row
