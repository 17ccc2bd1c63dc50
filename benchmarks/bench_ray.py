"""--executor ray against local, with the same cores; and a simulated multi-node cluster.

    python benchmarks/bench_ray.py --samples 10000 --problems 1000 --cpus 2 [--multinode] [--out out/bench_ray.json]

* samples/s: ``generate_dataset`` (EDaGe-PP, 224 px) with ``workers=CPUS`` processes here, then
  on a local Ray instance of CPUS CPUs (the driver writes every file either way);
* problems/s: ``run_planner`` for each of ``--planners`` on ``--problems`` EDaGe-PP problems,
  ``workers=CPUS`` isolated worker processes here, then Ray tasks of 25 problems;
* ``--multinode``: a head node with no CPUs and two worker nodes of one CPU each, started on
  this machine with ``ray start`` on loopback (a real cluster spreads them over machines; here
  they share the cores), the same two runs with ``--address``.

Ray's start-up (``ray.init``: a few seconds) is timed apart from the run; the ratio is
local s / ray s of the runs (> 1: Ray faster), with start-up and without. Every dataset made
on Ray is compared with the local one (file bytes), every result row too (times left out).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")


def files_of(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def no_times(rows) -> list[dict]:
    return [{k: v for k, v in r.to_dict().items() if not k.endswith("_ms")} for r in rows]


def gen(folder: Path, count: int, workers: int, executor=None) -> float:
    from ppnet.data.dataset import GenerateJob, generate_dataset
    from ppnet.data.edage import EdageConfig

    t = time.perf_counter()
    generate_dataset(GenerateJob(folder, EdageConfig(), 0, count), workers=workers, progress=False, executor=executor)
    return time.perf_counter() - t


def plan(name: str, problems, workers: int, executor=None):
    from ppnet.bench.run import run_planner
    from ppnet.bench.settings import RunConfig

    t = time.perf_counter()
    rows = run_planner(name, problems, RunConfig(workers=workers, executor=executor), progress=False)
    return time.perf_counter() - t, rows


def measure(label: str, executor, init_s: float, args, tmp: Path, local: dict, problems) -> dict:
    out = {"init_s": round(init_s, 2)}
    if args.samples:
        dt = gen(tmp / f"{label}_ds", args.samples, args.cpus, executor)
        same = files_of(tmp / f"{label}_ds") == files_of(tmp / "local_ds")
        shutil.rmtree(tmp / f"{label}_ds")
        out["samples"] = {"s": round(dt, 2), "per_s": round(args.samples / dt, 1), "same_bytes": same,
                          "local_over_ray": round(local["samples"]["s"] / dt, 3),
                          "local_over_ray_with_init": round(local["samples"]["s"] / (dt + init_s), 3)}
        print(f"{label}: {args.samples} samples {dt:.1f} s ({args.samples / dt:.1f}/s), same bytes: {same}", flush=True)
    for name in args.planners:
        dt, rows = plan(name, problems, args.cpus, executor)
        same = no_times(rows) == local[name]["rows"]
        out[name] = {"s": round(dt, 2), "per_s": round(len(problems) / dt, 1), "same_results": same,
                     "local_over_ray": round(local[name]["s"] / dt, 3),
                     "local_over_ray_with_init": round(local[name]["s"] / (dt + init_s), 3)}
        print(f"{label}: {name} on {len(problems)} problems {dt:.1f} s ({len(problems) / dt:.1f}/s), "
              f"same results: {same}", flush=True)
    return out


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_head() -> tuple[str, subprocess.Popen]:
    """A head node with no CPUs on loopback, ``ray start --block`` in its own session (stopped by
    :func:`stop_cluster`, never by ``ray stop``, which would stop every Ray node of this machine)."""
    port = free_port()
    p = subprocess.Popen([RAY_CLI, "start", "--head", "--port", str(port), "--include-dashboard=false",
                          "--num-cpus", "0", *NODE_ARGS], start_new_session=True,
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return f"127.0.0.1:{port}", p
        except OSError:
            time.sleep(0.5)
    raise RuntimeError("the head node did not start")


def add_worker_node(addr: str, ex) -> subprocess.Popen:
    """A worker node of one CPU, joined before this returns: nodes on one machine share Ray's
    session folder, and two starting at once can take the same socket name (one raylet then
    aborts), so they start one after the other."""
    want = ex.cpus() + 1
    p = subprocess.Popen([RAY_CLI, "start", "--address", addr, "--num-cpus", "1", *NODE_ARGS],
                         start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while ex.cpus() < want:
        if time.monotonic() > deadline or p.poll() is not None:
            raise RuntimeError("a worker node did not join")
        time.sleep(0.5)
    return p


RAY_CLI = str(Path(sys.executable).with_name("ray"))
NODE_ARGS = ["--node-ip-address", "127.0.0.1", "--block", "--disable-usage-stats"]


def stop_cluster(addr: str, procs: list[subprocess.Popen]) -> None:
    for p in reversed(procs):
        try:
            os.killpg(p.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    for p in reversed(procs):
        try:
            p.wait(15)
        except subprocess.TimeoutExpired:
            pass
        try:  # what is left of the node's process group (a gcs_server can outlive its `ray start`)
            os.killpg(p.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        p.wait()
    # what `ray start` left for a later ray.init() to find (it would try to join this dead head)
    current = Path(tempfile.gettempdir()) / "ray" / "ray_current_cluster"
    port = addr.rpartition(":")[2]
    if current.exists() and current.read_text().strip().endswith(f":{port}"):
        current.unlink()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=10000, help="dataset size (0: no dataset run)")
    ap.add_argument("--problems", type=int, default=1000, help="problems per planner")
    ap.add_argument("--planners", default="astar,ppnet", help="comma-separated ('' for none)")
    ap.add_argument("--cpus", type=int, default=2, help="local worker processes = the Ray instance's CPUs")
    ap.add_argument("--multinode", action="store_true", help="also a head + 2 one-CPU worker nodes on loopback")
    ap.add_argument("--out", type=Path, default=None, help="write the figures as JSON here")
    args = ap.parse_args()
    args.planners = [n for n in args.planners.split(",") if n]

    import ray

    from ppnet.distributed import ExecutorConfig
    from ppnet.distributed.ray_executor import RayExecutor
    from ppnet.problem import read_problems

    tmp = Path(tempfile.mkdtemp(prefix="bench_ray_"))
    res = {"uptime_start": subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip(),
           "samples": args.samples, "problems": args.problems, "cpus": args.cpus}
    try:
        gen(tmp / "problems", max(args.problems, 1), args.cpus)
        problems = read_problems(tmp / "problems" / "problems.jsonl")[:args.problems]
        local = {}
        if args.samples:
            dt = gen(tmp / "local_ds", args.samples, args.cpus)
            local["samples"] = {"s": round(dt, 2), "per_s": round(args.samples / dt, 1)}
            print(f"local: {args.samples} samples {dt:.1f} s ({args.samples / dt:.1f}/s)", flush=True)
        for name in args.planners:
            dt, rows = plan(name, problems, args.cpus)
            local[name] = {"s": round(dt, 2), "per_s": round(len(problems) / dt, 1), "rows": no_times(rows)}
            print(f"local: {name} on {len(problems)} problems {dt:.1f} s ({len(problems) / dt:.1f}/s)", flush=True)
        res["local"] = {k: {kk: vv for kk, vv in v.items() if kk != "rows"} for k, v in local.items()}

        t = time.perf_counter()
        ex = RayExecutor(ExecutorConfig(kind="ray", num_cpus=args.cpus))
        res["ray_local"] = measure("ray", ex, time.perf_counter() - t, args, tmp, local, problems)
        ex.close()

        if args.multinode:
            addr, head = start_head()
            procs = [head]
            try:
                t = time.perf_counter()
                ex = RayExecutor(ExecutorConfig(kind="ray", address=addr))
                init_s = time.perf_counter() - t
                procs += [add_worker_node(addr, ex) for _ in range(2)]
                nodes = [n["NodeManagerAddress"] for n in ray.nodes() if n["Alive"]]
                res["ray_multinode"] = {"nodes": len(nodes), "cpus": ex.cpus(),
                                        **measure("multinode", ex, init_s, args, tmp, local, problems)}
                ex.close()
                ray.shutdown()
            finally:
                stop_cluster(addr, procs)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    res["uptime_end"] = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    text = json.dumps(res, indent=2)
    print(text)
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
