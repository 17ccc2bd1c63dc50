"""Issue 23's measurements in one run: every planner in the same run, ratios to grid A* (and to
the C++ A* ``astar_cpp``) reported beside the times. Writes OUT/speed.md (docs/speed.md-ready
tables) and OUT/speed.json; the load (``uptime``) is recorded at the start and the end.

    .venv/bin/python benchmarks/bench_speed.py [--out out/speed] [--stages circles levers maps large throughput]
        [--count 1000] [--lever-count 300] [--large-per-kind 4] [--base-src /work/main/src]

Stages:
  circles     ``ppnet bench`` of ppnet (the shipped cascade, no fallback), astar, astar_cpp on the 1,000
              held-out EDaGe-PP problems of c = 1 and c = 3 (data/test_c{1,3}, seed 20261216; made
              when missing), one process, one problem at a time; cost ratio to the exact optimum.
  levers      the speed levers interleaved problem by problem with grid A* (the same
              problems, the same moments of load): the shipped cascade; the networks in a second
              thread (``overlap=True``); the safe-cell stages first on circle worlds
              (``safe_circles=True``), and both decoders there (with ``walk_first=False``); the
              first model at a 32 px view; the two networks as one
              fused onnxruntime graph (the networks alone, against two sessions); with
              ``--base-src`` the cascade of another checkout (e.g. main before this work) beside A*.
  maps        ``ppnet bench`` of ppnet, astar, astar_cpp on the 256 px map suite (data/maps_c{1,3}).
  outside     the same on the outside-style families (mazes, bug traps, rooms, rectangles, walls, narrow
              gaps, forests; 256 px, 20 per kind) drawn from fresh seeds 20261218 / 20261220
              (data/outside_c{1,3}; seeds no model, knob or corridor was chosen on), success per kind.
  large       benchmarks/bench_scaling.py at 1024 and 2048 px (rooms, maze, forest) with ppnet,
              astar, astar_cpp: median per side and the log-log slope of time against side.
  throughput  ``ppnet plan --problems P`` wall time over 2,000 fresh c = 1 problems (data/tp_c1, seed
              20261217) taken 3 times over (6,000, renumbered) less that of their first 64 (start-up
              cancelled), the median of ``--tp-repeats`` (3) runs of each: ppnet at batch 1, 16, 64
              with 1 and 2 workers, astar with 1 and 2 workers; against grid A*'s throughput as its own
              time_ms gives it (2 x 1000 / median on two cores, the target's yardstick, and 2 x 1000 /
              mean, what the sum of its times allows).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

PPNET = os.environ.get("PPNET", ".venv/bin/ppnet")
PY = os.environ.get("PY", sys.executable)
STAGES = ("circles", "levers", "maps", "outside", "large", "throughput")
OUTSIDE_KINDS = "maze,bugtrap,rooms,rectangles,walls,narrow,forest"  # the outside-style families, 256 px


def sh(cmd: list[str], env: dict | None = None) -> float:
    """Run ``cmd`` (output to stderr); its wall seconds."""
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=sys.stderr, env=env)
    return time.perf_counter() - t


def uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def ensure_data() -> None:
    for c in (1, 3):
        if not Path(f"data/test_c{c}/problems.jsonl").exists():
            sh([PPNET, "generate", "--out", f"data/test_c{c}", "--count", "1000", "--clearance", str(c),
                "--seed", "20261216", "--image-size", "96", "--quiet"])
        if not Path(f"data/maps_c{c}/problems.jsonl").exists():
            sh([PPNET, "map-suite", "--out", f"data/maps_c{c}", "--per-kind", "40", "--clearance", str(c),
                "--seed", str(4 + c)])
        if not Path(f"data/outside_c{c}/problems.jsonl").exists():
            sh([PPNET, "map-suite", "--out", f"data/outside_c{c}", "--per-kind", "20", "--clearance", str(c),
                "--kinds", OUTSIDE_KINDS, "--seed", str(20261217 + c)])
    if not Path("data/tp_c1/problems.jsonl").exists():
        sh([PPNET, "generate", "--out", "data/tp_c1", "--count", "2000", "--clearance", "1", "--seed", "20261217",
            "--image-size", "96", "--quiet"])


def bench_table(folder: Path, planners: list[str]) -> tuple[list[str], dict]:
    """Markdown rows (success, cost ratio, median, ratio of medians to astar and astar_cpp) of a
    ``ppnet bench`` summary."""
    s = json.loads((folder / "summary.json").read_text())["planners"]
    med = {p: s[p]["time_ms"]["median"] for p in planners}
    rows, figs = [], {}
    for p in planners:
        r = s[p]
        cr = r.get("cost_ratio", {}).get("mean")
        figs[p] = {"success": r["success_rate"], "cost_ratio": cr, "median_ms": med[p],
                   "mean_ms": r["time_ms"]["mean"], "to_astar": med[p] / med["astar"],
                   "to_astar_cpp": med[p] / med["astar_cpp"]}
        rows.append(f"| {p} | {r['successes']}/{r['problems']} ({100 * r['success_rate']:.1f} %) | "
                    f"{'–' if cr is None else f'{cr:.4f}'} | {med[p]:.2f} | {r['time_ms']['mean']:.2f} | "
                    f"{med[p] / med['astar']:.2f} × | {med[p] / med['astar_cpp']:.2f} × |")
    return rows, figs


HEAD = ("| planner | verified success | mean cost ratio (to the optimum) | median ms | mean ms | median / astar's | "
        "median / astar_cpp's |\n|---|---|---|---|---|---|---|")


def _suite_stage(out: Path, md: list[str], res: dict, kind: str, title: str, head: str) -> None:
    """ppnet, astar and astar_cpp on data/{kind}_c{1,3}/problems.jsonl, one worker; a table per clearance."""
    planners = ["ppnet", "astar", "astar_cpp"]
    for c in (1, 3):
        f = out / f"{kind}_c{c}"
        sh([PPNET, "bench", "--problems", f"data/{'test' if kind == 'circles' else kind}_c{c}/problems.jsonl",
            "--planners", ",".join(planners), "--workers", "1", "--quiet", "--out", str(f)])
        rows, figs = bench_table(f, planners)
        res[f"{kind}_c{c}"] = figs
        md += [f"\n### {title}, c = {c}\n", head, *rows]
        if kind == "outside":
            md += kind_rows(f, planners)


def kind_rows(folder: Path, planners: list[str]) -> list[str]:
    """Markdown rows of each planner's verified success and median time per map kind."""
    s = json.loads((folder / "summary.json").read_text())["planners"]
    kinds = sorted(s[planners[0]]["by_kind"])
    out = ["", "| planner | " + " | ".join(kinds) + " |", "|---|" + "---|" * len(kinds)]
    for p in planners:
        bk = s[p]["by_kind"]
        out.append(f"| {p} | " + " | ".join(f"{bk[k]['successes']}/{bk[k]['problems']}, "
                                             f"{bk[k]['time_ms_median']:.1f} ms" for k in kinds) + " |")
    return out


def stage_circles(out: Path, md: list[str], res: dict) -> None:
    _suite_stage(out, md, res, "circles", "Circle worlds (1,000 held-out problems)", HEAD)


def stage_outside(out: Path, md: list[str], res: dict) -> None:
    _suite_stage(out, md, res, "outside", "Outside-style families (256 px, fresh seeds, 20 per kind)",
                 HEAD.replace("(to the optimum)", "(to the optimum, where known)"))


def stage_maps(out: Path, md: list[str], res: dict) -> None:
    _suite_stage(out, md, res, "maps", "The 256 px map suite",
                 HEAD.replace("(to the optimum)", "(to the optimum, where known)"))


def lever_rows(problems_file: str, count: int, base_src: str | None) -> dict:
    """{label: (median ms, astar median ms in the same loop, success, mean cost / astar's)} of each
    lever, interleaved with grid A* problem by problem."""
    cmd = [PY, __file__, "--lever-worker", problems_file, "--lever-count", str(count)]
    got = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout)
    if base_src:  # the other checkout's cascade and this one's, in turns (2 rounds each): the load drifts
        env = {**os.environ, "PYTHONPATH": base_src}
        pre = {}
        for r in (1, 2):
            base = json.loads(subprocess.run(cmd + ["--base-only"], check=True, capture_output=True, text=True,
                                             env=env).stdout)["shipped cascade"]
            this = json.loads(subprocess.run(cmd + ["--base-only"], check=True, capture_output=True,
                                             text=True).stdout)["shipped cascade"]
            pre[f"round {r}: shipped cascade of {base_src}"] = base
            pre[f"round {r}: shipped cascade of this checkout"] = this
        got = {**pre, **got}
    return got


def lever_worker(problems_file: str, count: int, base_only: bool) -> None:  # runs in a child process
    from ppnet.planners import make_planner_local
    from ppnet.planners.ppnet.planner import AutoPPNetPlanner, PPNetPlanner
    from ppnet.problem import read_problems

    probs = read_problems(problems_file)[:count]
    astar = make_planner_local("astar")
    variants = {"shipped cascade": AutoPPNetPlanner()}
    if not base_only:
        first = variants["shipped cascade"].model_name(probs[0].clearance, probs[0].world_size)
        variants["networks in a second thread (overlap=True)"] = AutoPPNetPlanner(overlap=True)
        variants["the safe-cell stages first (safe_circles=true)"] = AutoPPNetPlanner(safe_circles=True)
        variants["both decoders on the safe cells (safe_circles=true, walk_first=false)"] = AutoPPNetPlanner(
            safe_circles=True, walk_first=False)
        variants[f"first model alone ({first}) at a 32 px view"] = PPNetPlanner(model=first, view=32)
        variants["astar_cpp (C++ search)"] = make_planner_local("astar_cpp")
    for p in probs[:5]:
        astar.plan(p)
        for v in variants.values():
            v.plan(p)
    t = {k: [] for k in variants}
    ta = {k: [] for k in variants}
    ok = {k: 0 for k in variants}
    cr = {k: [] for k in variants}
    for p in probs:
        for k, v in variants.items():  # each lever beside its own A* run of the same problem
            a, r = astar.plan(p), v.plan(p)
            t[k].append(r.time_ms)
            ta[k].append(a.time_ms)
            ok[k] += r.success
            if r.success and a.success:
                cr[k].append(r.cost / a.cost)
    out = {k: {"median_ms": float(np.median(t[k])), "astar_median_ms": float(np.median(ta[k])),
               "success": ok[k] / len(probs), "cost_to_astar": float(np.mean(cr[k])) if cr[k] else None}
           for k in variants}
    if not base_only:
        out["nets"] = fused_nets(variants["shipped cascade"].planner(first))
    print(json.dumps(out))


def fused_nets(pl) -> dict:
    """The two networks of ``pl`` (onnxruntime) as two sessions (as the planner runs them, with its
    numpy step between) and as one fused graph (SpaceSegNet, the arg-max space, WaypointGenNet in
    one session): median ms of each, interleaved, on zero and random inputs at the model's side."""
    import onnx
    import onnxruntime as ort
    from onnx import TensorProto, compose, helper

    seg = compose.add_prefix(onnx.load(pl.seg.path.with_suffix(".onnx")), "seg/")
    gen = compose.add_prefix(onnx.load(pl.gen.path.with_suffix(".onnx")), "gen/")
    const = [helper.make_node("Constant", [], [f"c{i}"], value=helper.make_tensor(f"v{i}", TensorProto.INT64, [1], [i]))
             for i in range(3)]
    nodes = const + [
        helper.make_node("Constant", [], ["z"], value=helper.make_tensor("vz", TensorProto.FLOAT, [], [0.0])),
        helper.make_node("Slice", ["seg_logits", "c0", "c1", "c1"], ["l0"]),
        helper.make_node("Slice", ["seg_logits", "c1", "c2", "c1"], ["l1"]),
        helper.make_node("Sub", ["l1", "l0"], ["diff"]),  # (B, 1, N, N): logit of P(space)
        helper.make_node("Greater", ["diff", "z"], ["space"]),
        helper.make_node("Cast", ["space"], ["gen_x"], to=TensorProto.FLOAT)]
    io = lambda name, ch: helper.make_tensor_value_info(name, TensorProto.FLOAT, ["b", ch, "n", "n"])  # noqa: E731
    glue = helper.make_model(helper.make_graph(nodes, "glue", [io("seg_logits", 2)], [io("diff", 1), io("gen_x", 1)]),
                             opset_imports=[helper.make_opsetid("", 20)])
    glue.ir_version = seg.ir_version
    fused = compose.merge_models(seg, glue, io_map=[("seg/logits", "seg_logits")])
    fused = compose.merge_models(fused, gen, io_map=[("gen_x", "gen/x")], outputs=["diff", "gen/logits"])
    so = ort.SessionOptions()
    so.intra_op_num_threads = so.inter_op_num_threads = 1
    one = ort.InferenceSession(fused.SerializeToString(), so, providers=["CPUExecutionProvider"])
    n = pl.size
    xs = [np.zeros((1, 3, n, n), np.float32), np.random.default_rng(0).random((1, 3, n, n), dtype=np.float32)]

    def two(x):
        lg = pl.seg(x)
        d = lg[:, 1] - lg[:, 0]
        return d, pl.gen((d > 0)[:, None].astype(np.float32))

    t1, t2 = [], []
    for k in range(400):
        x = xs[k % 2]
        a = time.perf_counter()
        two(x)
        b = time.perf_counter()
        one.run(None, {"seg/x": x})
        t1.append(b - a)
        t2.append(time.perf_counter() - b)
    same = np.array_equal(two(xs[1])[1], one.run(None, {"seg/x": xs[1]})[1])
    return {"two_sessions_ms": 1e3 * float(np.median(t1)), "fused_ms": 1e3 * float(np.median(t2)), "same": bool(same)}


def stage_levers(out: Path, md: list[str], res: dict, count: int, base_src: str | None) -> None:
    for c in (1, 3):
        got = lever_rows(f"data/test_c{c}/problems.jsonl", count, base_src if c == 1 else None)
        res[f"levers_c{c}"] = got
        nets = got.pop("nets")
        md += [f"\n### Levers, c = {c} (first {count} held-out problems, each beside grid A* on the same problem)\n",
               "| lever | median ms | grid A* median ms (same loop) | ratio to A* | verified success | "
               "mean cost / A*'s |", "|---|---|---|---|---|---|"]
        for k, v in got.items():
            cr = "–" if v["cost_to_astar"] is None else f"{v['cost_to_astar']:.4f}"
            md.append(f"| {k} | {v['median_ms']:.2f} | {v['astar_median_ms']:.2f} | "
                      f"{v['median_ms'] / v['astar_median_ms']:.2f} × | {100 * v['success']:.1f} % | {cr} |")
        md.append(f"| the two networks alone: two sessions / one fused graph | {nets['two_sessions_ms']:.3f} / "
                  f"{nets['fused_ms']:.3f} | | | same output: {nets['same']} | |")


def stage_large(out: Path, md: list[str], res: dict, per_kind: int) -> None:
    f = out / "large"
    table = subprocess.run([PY, "benchmarks/bench_scaling.py", "--sides", "1024,2048", "--planners",
                            "ppnet,astar,astar_cpp", "--per-kind", str(per_kind), "--out", str(f), "--quiet"],
                           check=True, capture_output=True, text=True).stdout
    res["large"] = json.loads((f / "scaling.json").read_text())
    md += [f"\n### Large maps (benchmarks/bench_scaling.py, 1024 and 2048 px, {per_kind} problems per side and kind)\n",
           table.strip()]


def plan_wall(problems: Path, planner: str, extra: list[str], out: Path) -> float:
    return sh([PPNET, "plan", "--problems", str(problems), "--planner", planner, "--out", str(out), "--quiet", *extra])


def stage_throughput(out: Path, md: list[str], res: dict, repeats: int = 3, copies: int = 3) -> None:
    """``repeats`` runs of the big file and of its first 64 problems per configuration, in turns,
    and the difference of the median walls (one run each swung by 30 % on this VM). The big file is
    the 2,000 problems ``copies`` times over (renumbered ids): a longer run than start-up's noise."""
    from ppnet.problem import iter_records, write_problems

    lines = Path("data/tp_c1/problems.jsonl").read_text().splitlines()
    big = out / "tp_big.jsonl"
    recs0 = list(iter_records("data/tp_c1/problems.jsonl"))
    write_problems(big, ({**r, "id": k * len(recs0) + i} for k in range(copies) for i, r in enumerate(recs0)))
    small = out / "tp_first64.jsonl"
    small.write_text("\n".join(lines[:64]) + "\n")
    n = copies * len(lines) - 64
    runs = [("astar", 1, w) for w in (1, 2)] + [("ppnet", b, w) for w in (1, 2) for b in (1, 16, 64)]
    rows, figs = [], {}
    astar_med = astar_mean = None
    for planner, b, w in runs:
        extra = ["--workers", str(w)] + (["--batch", str(b)] if b > 1 else [])
        r_small = out / f"tp_{planner}_b{b}_w{w}_small.jsonl"
        r_big = out / f"tp_{planner}_b{b}_w{w}.jsonl"
        walls_small, walls_big = [], []
        for _ in range(repeats):
            walls_small.append(plan_wall(small, planner, extra, r_small))
            walls_big.append(plan_wall(big, planner, extra, r_big))
        t_small, t_big = float(np.median(walls_small)), float(np.median(walls_big))
        recs = [json.loads(x) for x in r_big.read_text().splitlines()]
        ok = sum(bool(r["success"]) for r in recs)
        tps = n / (t_big - t_small) if t_big > t_small + 0.1 else float("nan")  # nan: start-up noise swamped it
        t = np.array([r["time_ms"] for r in recs], dtype=float)
        if planner == "astar" and w == 1:
            astar_med, astar_mean = float(np.median(t)), float(np.mean(t))
        figs[f"{planner} b{b} w{w}"] = {"problems_per_s": tps, "successes": ok, "median_ms": float(np.median(t)),
                                        "mean_ms": float(np.mean(t)), "walls_big_s": walls_big,
                                        "walls_first64_s": walls_small}
        rows.append((planner, b, w, tps, ok, len(recs), float(np.median(t)), float(np.mean(t))))
    two_med, two_mean = 2e3 / astar_med, 2e3 / astar_mean
    res["throughput"] = {"runs": figs, "astar_median_ms": astar_med, "astar_mean_ms": astar_mean}
    md += [f"\n### Throughput (`ppnet plan`, {n} problems: the 2,000 {copies} times over less the first 64; "
           f"median of {repeats} runs each)\n",
           f"Grid A*'s own time_ms in its one-worker run: median {astar_med:.2f} ms, mean {astar_mean:.2f} ms: "
           f"on two cores {two_med:.0f} problems/s by the median (the target's yardstick), {two_mean:.0f}/s by the mean.\n",
           "| planner | batch | workers | problems/s | verified | its median / mean ms | / A* 2-core (median) | "
           "/ A* 2-core (mean) |", "|---|---|---|---|---|---|---|---|"]
    for planner, b, w, tps, ok, total, med, mean in rows:
        md.append(f"| {planner} | {b} | {w} | {tps:.0f} | {ok}/{total} | {med:.2f} / {mean:.2f} | "
                  f"{tps / two_med:.2f} × | {tps / two_mean:.2f} × |")
    for w in (1, 2):
        own = figs[f"astar b1 w{w}"]
        md.append(f"\nastar with {w} worker(s): {own['problems_per_s']:.0f} problems/s through the CLI against "
                  f"{1e3 * w / own['mean_ms']:.0f}/s that the sum of its own times allows ({w} × 1000 / mean) and "
                  f"{1e3 * w / own['median_ms']:.0f}/s by its median: "
                  f"{own['problems_per_s'] * own['mean_ms'] / (1e3 * w):.0%} / "
                  f"{own['problems_per_s'] * own['median_ms'] / (1e3 * w):.0%}.")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="out/speed")
    ap.add_argument("--stages", nargs="+", default=list(STAGES), choices=STAGES)
    ap.add_argument("--lever-count", type=int, default=300)
    ap.add_argument("--tp-repeats", type=int, default=3, help="throughput: runs of each configuration (the median)")
    ap.add_argument("--large-per-kind", type=int, default=4, help="problems per (side, kind) at 1024 / 2048 px")
    ap.add_argument("--base-src", default=None, help="levers: also the cascade of this src folder (e.g. main's)")
    ap.add_argument("--lever-worker", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--base-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.lever_worker:
        return lever_worker(args.lever_worker, args.lever_count, args.base_only)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    ensure_data()
    md = [f"Load at the start: `{uptime()}`"]
    res: dict = {"uptime_start": md[0]}
    for stage in args.stages:
        t = time.perf_counter()
        if stage == "circles":
            stage_circles(out, md, res)
        elif stage == "levers":
            stage_levers(out, md, res, args.lever_count, args.base_src)
        elif stage == "maps":
            stage_maps(out, md, res)
        elif stage == "outside":
            stage_outside(out, md, res)
        elif stage == "large":
            stage_large(out, md, res, args.large_per_kind)
        elif stage == "throughput":
            stage_throughput(out, md, res, args.tp_repeats)
        md.append(f"\n({stage}: {time.perf_counter() - t:.0f} s; load after it: `{uptime()}`)")
        (out / "speed.md").write_text("\n".join(md) + "\n")
        (out / "speed.json").write_text(json.dumps(res, indent=1, default=float))
    print("\n".join(md))


if __name__ == "__main__":
    main()
