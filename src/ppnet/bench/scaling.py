"""The scaling benchmark: time and success of planners against the map's side.

Problems come from :func:`ppnet.data.mapsuites.scaling_suite` (rooms, mazes, forests at 128 ..
2048 px, 50/256 world units per pixel); every planner runs through :func:`ppnet.bench.run.run_planner`
(every success re-checked by the exact checker). :func:`run_scaling` writes

* ``DIR/<planner>.jsonl``: the rows (:class:`ppnet.bench.rows.BenchRow`);
* ``DIR/scaling.json``: ``meta`` and, per planner, side and kind (and ``all``, the kinds pooled),
  :func:`cell`'s figures; ``crossings``, the sides where two planners' pooled median times cross;
* ``DIR/scaling.png``: median time vs side, log-log (:func:`scaling_figure`).

Time is the planner's own wall time per problem, re-check included, over **every** problem
(a failure's time counts: the time to answer), as in :func:`ppnet.bench.stats.summarize`;
``time_ms_median_solved`` is over the successes alone. A fixed-budget planner (BIT*) answers in
about its budget whatever the side: its curve is the budget, its success rate is the result.
"""

from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np

from ppnet.bench.rows import BenchRow, write_rows
from ppnet.bench.run import run_planner
from ppnet.bench.settings import RunConfig, resolve_planner
from ppnet.io import atomic_write_text
from ppnet.problem import Problem

POOLED = "all"  # the kind key of the kinds pooled


def _median(v) -> float | None:
    v = [x for x in v if x is not None and math.isfinite(x)]
    return float(np.median(v)) if v else None


def cell(rows: list[BenchRow]) -> dict:
    """Figures of one (planner, side, kind): problems, successes, success rate, median and p90
    time over every answer, median time of the successes, median cost of the successes."""
    t = [r.time_ms for r in rows if r.time_ms is not None and math.isfinite(r.time_ms)]
    ok = [r for r in rows if r.success]
    return {"problems": len(rows), "successes": len(ok), "success_rate": len(ok) / len(rows) if rows else None,
            "time_ms_median": float(np.median(t)) if t else None,
            "time_ms_p90": float(np.percentile(t, 90)) if t else None,
            "time_ms_median_solved": _median([r.time_ms for r in ok]),
            "cost_median": _median([r.cost for r in ok])}


def _side_kind(p: Problem) -> tuple[int, str]:
    side = p.extra.get("side", p.grid.shape[0] if p.grid is not None else None)
    if side is None or p.family is None:
        raise ValueError(f"problem {p.id!r}: a scaling problem needs a map kind and a side")
    return int(side), p.family


def scaling_table(problems: list[Problem], rows_by: dict[str, list[BenchRow]]) -> dict:
    """{planner: {side (str): {kind or "all": :func:`cell`}}}, sides ascending; rows in
    problem order."""
    keys = [_side_kind(p) for p in problems]
    sides = sorted({s for s, _ in keys})
    kinds = list(dict.fromkeys(k for _, k in keys))
    table = {}
    for name, rows in rows_by.items():
        if len(rows) != len(problems):
            raise ValueError(f"planner {name!r}: {len(rows)} rows for {len(problems)} problems")
        by_side = {}
        for side in sides:
            at = [(k, r) for (s, k), r in zip(keys, rows) if s == side]
            by_side[str(side)] = {kind: cell([r for k, r in at if k == kind]) for kind in kinds
                                  if any(k == kind for k, _ in at)}
            by_side[str(side)][POOLED] = cell([r for _, r in at])
        table[name] = by_side
    return table


def crossings(table: dict) -> list[dict]:
    """For every two planners, the sides (px) where their pooled median times cross,
    interpolated linearly in log time vs log side between measured sides; ``faster_above``
    names the one faster past the crossing, ``between`` the measured sides around it and
    ``success`` each planner's success rate there (a fast failure is no win)."""
    out = []
    names = list(table)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            pts = []
            for side in table[a]:
                ca, cb = (table[x].get(side, {}).get(POOLED, {}) for x in (a, b))
                if ca.get("time_ms_median") and cb.get("time_ms_median"):
                    pts.append((int(side), math.log(ca["time_ms_median"] / cb["time_ms_median"])))
            for (s0, d0), (s1, d1) in zip(pts, pts[1:]):
                if d0 == 0 or d0 * d1 < 0:
                    x0, x1 = math.log(s0), math.log(s1)
                    x = x0 if d0 == 0 else x0 + (x1 - x0) * d0 / (d0 - d1)
                    out.append({"planners": [a, b], "side": round(math.exp(x), 1),
                                "faster_above": a if d1 < 0 else b, "between": [s0, s1],
                                "success": {n: [table[n][str(s)][POOLED]["success_rate"] for s in (s0, s1)]
                                            for n in (a, b)}})
    return out


def growth_rates(table: dict) -> dict:
    """{planner: {"slope": the least-squares slope of log median time against log side over every
    side it answered at, "slope_last": the slope between its two largest sides}} (time grows as
    side^slope; 2 = with the number of cells); planners with fewer than two sides are left out."""
    out = {}
    for name, by_side in table.items():
        pts = [(math.log(int(s)), math.log(c[POOLED]["time_ms_median"])) for s, c in by_side.items()
               if c.get(POOLED, {}).get("time_ms_median")]
        pts.sort()
        if len(pts) < 2:
            continue
        x, y = np.array(pts).T
        slope = float(np.polyfit(x, y, 1)[0])
        out[name] = {"slope": slope, "slope_last": float((y[-1] - y[-2]) / (x[-1] - x[-2]))}
    return out


def _fmt(x, nd=1) -> str:
    return "–" if x is None else f"{x:.{nd}f}"


def scaling_markdown(doc: dict) -> str:
    """A markdown table: one row per (side, planner), successes per kind, pooled times."""
    meta, table = doc["meta"], doc["planners"]
    kinds = meta["kinds"]
    lines = ["| side px | world | planner | success | " + " | ".join(kinds)
             + " | median ms | p90 ms | median ms " + " / ".join(kinds) + " | median ms solved | median cost |",
             "|---|---|---|---|" + "---|" * len(kinds) + "---|---|---|---|---|"]
    for side in map(str, sorted(meta["sides"])):
        for name in table:
            cells = table[name].get(side)
            if not cells:
                continue
            a = cells[POOLED]
            per = [f"{cells[k]['successes']}/{cells[k]['problems']}" if k in cells else "–" for k in kinds]
            tk = " / ".join(_fmt(cells[k]["time_ms_median"]) if k in cells else "–" for k in kinds)
            lines.append(f"| {side} | {int(side) * meta['world_units_per_px']:g} | {name} "
                         f"| {a['successes']}/{a['problems']} ({100 * (a['success_rate'] or 0):.0f} %) | "
                         + " | ".join(per) + f" | {_fmt(a['time_ms_median'])} | {_fmt(a['time_ms_p90'])} | {tk} "
                         f"| {_fmt(a['time_ms_median_solved'])} | {_fmt(a['cost_median'])} |")
    lines += ["", _footnote(meta)]
    for name, g in growth_rates(table).items():
        lines.append(f"- {name}: median time grows as side^{g['slope']:.2f} (log-log slope over every side; "
                     f"{g['slope_last']:.2f} between the two largest)")
    for c in doc.get("crossings", []):
        a, b = c["planners"]
        ok = ", ".join(f"{n} {' -> '.join(f'{100 * r:.0f} %' for r in v)}" for n, v in c["success"].items())
        lines.append(f"- {a} and {b}: median times cross near {c['side']:g} px ({c['faster_above']} faster above; "
                     f"success at {c['between'][0]} -> {c['between'][1]} px: {ok})")
    return "\n".join(lines) + "\n"


def _footnote(meta: dict) -> str:
    l0, l1 = meta.get("load_start"), meta.get("load_end")
    load = (f"load {l0[0]:.2f} at start, {l1[0]:.2f} at end (1-min avg), {meta.get('cpus')} CPUs"
            if l0 and l1 else "")
    return (f"{meta.get('date', '')}; {load}; c = {meta['clearance']:g}; {meta['per_kind']} problems per "
            f"(side, kind), seed {meta['seed']}; time limit {meta['time_limit']:g} s (fixed budget); "
            f"time = every answer's wall time, re-check included; commit {meta.get('commit', '')[:10]}")


def scaling_figure(doc: dict, path) -> None:
    """Two panels: median time vs side (log-log; thick: kinds pooled, labelled with the success
    rate; thin dashed: each kind) and success rate vs side; load and date in the footnote."""
    from ppnet.figures import pyplot, save_figure

    plt = pyplot()

    meta, table = doc["meta"], doc["planners"]
    markers = {"rooms": "s", "maze": "^", "forest": "o"}
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(12, 5), dpi=110, gridspec_kw={"width_ratios": [3, 2]})
    growth = growth_rates(table)
    for j, (name, by_side) in enumerate(table.items()):
        colour = f"C{j}"
        sides = sorted(int(s) for s in by_side)
        pooled = [by_side[str(s)][POOLED] for s in sides]
        xs = [s for s, c in zip(sides, pooled) if c["time_ms_median"]]
        ys = [c["time_ms_median"] for c in pooled if c["time_ms_median"]]
        label = f"{name} (time ∝ side^{growth[name]['slope']:.2f})" if name in growth else name  # the growth rate
        ax.plot(xs, ys, "-o", color=colour, lw=2.2, ms=6, label=label, zorder=3)
        for s, c in zip(sides, pooled):
            if c["time_ms_median"]:
                ax.annotate(f"{100 * (c['success_rate'] or 0):.0f}%", (s, c["time_ms_median"]), fontsize=7,
                            color=colour, xytext=(4, 4), textcoords="offset points")
        ax2.plot(sides, [100 * (c["success_rate"] or 0) for c in pooled], "-o", color=colour,
                 lw=max(4.5 - 1.2 * j, 1.2), ms=max(9 - 2 * j, 4), label=name)  # later planners drawn thinner on top
        for kind in meta["kinds"]:
            ks = [s for s in sides if kind in by_side[str(s)] and by_side[str(s)][kind]["time_ms_median"]]
            if not ks:
                continue
            m = markers.get(kind, "x")
            ax.plot(ks, [by_side[str(s)][kind]["time_ms_median"] for s in ks], "--", marker=m, color=colour,
                    lw=0.8, ms=3.5, alpha=0.6)
            ax2.plot(ks, [100 * (by_side[str(s)][kind]["success_rate"] or 0) for s in ks], "--", marker=m,
                     color=colour, lw=0.8, ms=3.5, alpha=0.6)
    for a in (ax, ax2):
        a.set_xscale("log", base=2)
        a.set_xticks(meta["sides"], [str(s) for s in meta["sides"]])
        a.set_xlabel("map side (px)")
        a.grid(True, which="both", alpha=0.3)
    if any(ln.get_ydata().size for ln in ax.get_lines()):
        ax.set_yscale("log")  # (not when no planner answered anything: nothing to scale)
    ax.set_ylabel("median time per problem (ms, log)")
    ax.set_title("median time vs map side (thick: kinds pooled, % = success)", fontsize=10)
    ax2.set_ylim(-3, 103)
    ax2.set_ylabel("verified success (%)")
    ax2.set_title("verified success vs map side (thin: each kind)", fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    from matplotlib.lines import Line2D

    ax2.legend([Line2D([], [], ls="--", lw=0.8, color="grey", marker=markers.get(k, "x"), ms=4)
                for k in meta["kinds"]], meta["kinds"], fontsize=8, loc="lower left")
    fig.text(0.01, 0.01, _footnote(meta), fontsize=7, ha="left", va="bottom")
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    save_figure(fig, Path(path))
    plt.close(fig)


def run_scaling(problems: list[Problem], planners: list[str], cfg: RunConfig, out_dir, meta: dict,
                progress: bool = True) -> dict:
    """Run every planner on every problem (one planner after the other, problems in order),
    write the rows, ``scaling.json`` and ``scaling.png``; returns scaling.json's content.
    ``meta`` must name sides, kinds, per_kind, clearance, seed; the scale, load (start and
    end), date, time limit, variants, CPUs and commit are added."""
    from ppnet.data.mapsuites import SCALING_PX
    from ppnet.io import git_commit

    if not problems:
        raise ValueError("no problems to run")
    for name in planners:
        resolve_planner(name, cfg)  # bad names and options fail before any work
    out_dir = Path(out_dir)
    meta = {**meta, "world_units_per_px": SCALING_PX, "planners": list(planners), "variants":
            {k: [n, o] for k, (n, o) in cfg.variants.items()}, "time_limit": cfg.time_limit, "cpus": os.cpu_count(),
            "date": time.strftime("%Y-%m-%d %H:%M %Z"), "load_start": list(os.getloadavg()),
            "commit": git_commit()}
    t0 = time.perf_counter()
    rows_by = {}
    for name in planners:
        rows_by[name] = run_planner(name, problems, cfg, progress)
        write_rows(out_dir / f"{name.replace(':', '_').replace('/', '_')}.jsonl", rows_by[name], ratios=False)
    meta.update(load_end=list(os.getloadavg()), run_s=round(time.perf_counter() - t0, 1))
    table = scaling_table(problems, rows_by)
    doc = {"meta": meta, "planners": table, "crossings": crossings(table)}
    atomic_write_text(out_dir / "scaling.json", json.dumps(doc, indent=2) + "\n")
    scaling_figure(doc, out_dir / "scaling.png")
    return doc
