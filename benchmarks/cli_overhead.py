"""Where the CLI's own time goes for grid A* (issue 23's overhead target), in this process, one core:
parsing the records (json.loads against orjson, then the whole ProblemFile read), the planner call
beyond A*'s own timer, the hand-back (pickle of runs of 32), the rows, the writing; and the
problems per network call (``net_chunk``) of PPNet: each network alone by batch size, and the whole
pipeline at B = 64 with net_chunk 4 and 16 in turns.

    .venv/bin/python benchmarks/cli_overhead.py [--problems data/tp_c1/problems.jsonl] [--rounds 5]
"""

from __future__ import annotations

import argparse
import json
import pickle
import time

import numpy as np


def per_problem(f, items) -> float:
    t = time.perf_counter()
    for x in items:
        f(x)
    return 1e3 * (time.perf_counter() - t) / len(items)


def cli_costs(path: str) -> None:
    import orjson

    from ppnet.bench.inprocess import plan_chunk, warm_up
    from ppnet.bench.rows import BenchRow, write_rows
    from ppnet.planners import make_planner_local
    from ppnet.problem import ProblemFile

    pf = ProblemFile(path)
    lines = [ln for _, ln in pf.lines]
    print(f"json.loads {per_problem(json.loads, lines):.4f} ms a record, orjson.loads {per_problem(orjson.loads, lines):.4f}")
    list(pf)
    t0 = time.perf_counter()
    probs = list(pf)
    t_parsed = time.perf_counter()
    planner = make_planner_local("astar")  # made and warmed up before the clock: start-up, not a problem's cost
    warm_up(planner, probs[0])
    res, own = [], 0.0
    t1 = time.perf_counter()
    for p in probs:
        r = plan_chunk(planner, [p], 1)
        res += r
        own += r[0]["time_ms"]
    t2 = time.perf_counter()
    blobs = [pickle.dumps(res[a:a + 32]) for a in range(0, len(res), 32)]
    t3 = time.perf_counter()
    rows = [BenchRow.from_dict({"planner": "astar", **r}) for b in blobs for r in pickle.loads(b)]
    t4 = time.perf_counter()
    write_rows("out/cli_overhead_rows.jsonl", rows, ratios=False)
    t5 = time.perf_counter()
    n = len(probs)
    parts = {"parse (ProblemFile)": t_parsed - t0, "call beyond A*'s timer": (t2 - t1) - own / 1e3,
             "pickle": t3 - t2, "unpickle + rows": t4 - t3, "write": t5 - t4}
    total = sum(parts.values())
    print(", ".join(f"{k} {1e3 * v / n:.4f}" for k, v in parts.items()) +
          f" ms a problem; together {1e3 * total / n:.4f} ms = {100 * total / (own / 1e3):.1f} % of A*'s own "
          f"{own / n:.3f} ms")


def net_chunk(path: str, rounds: int) -> None:
    import onnxruntime as ort

    from ppnet.nn.zoo import weights_dir
    from ppnet.planners.ppnet.cascade import model_for_clearance
    from ppnet.planners.ppnet.planner import AutoPPNetPlanner
    from ppnet.problem import read_problems

    first = model_for_clearance(1.0)[0]  # the first model of the c = 1 cascade
    for part in ("seg", "gen"):
        so = ort.SessionOptions()
        so.intra_op_num_threads = so.inter_op_num_threads = 1
        s = ort.InferenceSession(str(weights_dir() / first / f"{part}.onnx"), so,
                                 providers=["CPUExecutionProvider"])
        name, got = s.get_inputs()[0].name, {}
        for b in (1, 4, 16):
            x = np.random.default_rng(0).random((b, 3 if part == "seg" else 1, 64, 64), dtype=np.float32)
            for _ in range(5):
                s.run(None, {name: x})
            t = []
            for _ in range(max(10, 160 // b)):
                a = time.perf_counter()
                s.run(None, {name: x})
                t.append(time.perf_counter() - a)
            got[b] = round(1e3 * float(np.median(t)) / b, 3)
        print(f"{first} {part}: ms a problem by batch {got}")
    probs = read_problems(path)[:1000]
    pls = {c: AutoPPNetPlanner(net_chunk=c) for c in (4, 16)}
    for pl in pls.values():
        pl.plan_batch(probs[:64], 64)
    rate = {c: [] for c in pls}
    for _ in range(rounds):
        for c, pl in pls.items():
            t = time.perf_counter()
            for a in range(0, len(probs), 64):
                pl.plan_batch(probs[a:a + 64], 64)
            rate[c].append(len(probs) / (time.perf_counter() - t))
    print("PPNet at B = 64, problems/s by net_chunk (median, rounds): " +
          "; ".join(f"{c}: {np.median(v):.0f} {[round(x) for x in v]}" for c, v in rate.items()))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--problems", default="data/tp_c1/problems.jsonl")
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    cli_costs(args.problems)
    net_chunk(args.problems, args.rounds)


if __name__ == "__main__":
    main()
