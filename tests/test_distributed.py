"""--executor ray: the same datasets and results as local, faults survived (ppnet.distributed).

One local Ray instance (2 CPUs, loopback, no dashboard, no usage statistics) serves every
test of this module: the in-process tests use it directly, the command-line ones join it
with ``--address``.
"""

from __future__ import annotations

import json
import logging
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

os.environ["RAY_USAGE_STATS_ENABLED"] = "0"
ray = pytest.importorskip("ray")

from ppnet.bench.report import run_bench  # noqa: E402
from ppnet.bench.labels import label_solver, remote_label_solver  # noqa: E402
from ppnet.bench.rows import read_rows  # noqa: E402
from ppnet.bench.settings import RunConfig  # noqa: E402
from ppnet.data.dataset import GenerateJob, generate_dataset, verify_dataset  # noqa: E402
from ppnet.data.edage import EdageConfig  # noqa: E402
from ppnet.data.planned import PlannerJob, generate_planner_dataset  # noqa: E402
from ppnet.distributed import ExecutorConfig  # noqa: E402
from ppnet.distributed.ray_executor import LOOPBACK, WORKER_ENV, RayExecutor  # noqa: E402
from ppnet.problem import read_problems  # noqa: E402

pytestmark = pytest.mark.ray
PPNET = [sys.executable, "-m", "ppnet.cli"]


@pytest.fixture(scope="module")
def executor():
    ray.init(address="local", num_cpus=2, include_dashboard=False, _node_ip_address=LOOPBACK, logging_level=logging.WARNING,
             runtime_env={"env_vars": WORKER_ENV})
    try:
        yield RayExecutor(ExecutorConfig(kind="ray"))  # uses this instance (and leaves it running)
    finally:
        ray.shutdown()


@pytest.fixture(scope="module")
def address(executor) -> str:
    return ray.get_runtime_context().gcs_address


def files_of(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def local_dataset(root: Path, count: int, obstacles: str = "circles", image_size: int = 64) -> Path:
    folder = root / f"local_{obstacles}_{count}_{image_size}"
    if not (folder / "problems.jsonl").exists():
        generate_dataset(GenerateJob(folder, EdageConfig(image_size=image_size, obstacles=obstacles), 7, count),
                         progress=False)
    return folder


@pytest.fixture(scope="module")
def shared_tmp(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("ray")


@pytest.mark.parametrize("obstacles, count", [("circles", 250), ("maps", 12)])
def test_generate_on_ray_is_the_local_dataset_byte_for_byte(executor, shared_tmp, tmp_path, obstacles, count):
    local = local_dataset(shared_tmp, count, obstacles)
    job = GenerateJob(tmp_path / "ray", EdageConfig(image_size=64, obstacles=obstacles), 7, count)
    s = generate_dataset(job, progress=False, executor=executor)
    assert s["generated"] == count
    got, want = files_of(tmp_path / "ray"), files_of(local)
    assert sorted(got) == sorted(want) and len(got) > 3 * count
    assert all(got[k] == want[k] for k in want)


def _without_times(rec: dict) -> dict:
    return {k: v for k, v in rec.items() if not (k.endswith("_ms") or k in ("timing", "time_ms"))}


@pytest.mark.ompl
def test_planner_labelled_dataset_on_ray_equals_local(executor, tmp_path):
    """RRT* labels (seed 3, until 1.05 x the EDaGe-PP cost): the same samples, the same images
    and the same records but for the measured times (one chunk: one seeded OMPL process, as a
    local run with one worker)."""
    kw = dict(count=3, seed=3, cfg=EdageConfig(clearance=1.0, image_size=64), method="rrtstar", time_limit=5.0)
    a = generate_planner_dataset(PlannerJob(tmp_path / "local", **kw), label_solver, progress=False)
    b = generate_planner_dataset(PlannerJob(tmp_path / "ray", **kw), remote_label_solver(executor), progress=False)
    assert a["generated"] == b["generated"] == 3 and a["attempts"] == b["attempts"]
    fa, fb = files_of(tmp_path / "local"), files_of(tmp_path / "ray")
    assert sorted(fa) == sorted(fb)
    pngs = [k for k in fa if k.endswith(".png")]
    assert len(pngs) == 9 and all(fa[k] == fb[k] for k in pngs)
    ra = [_without_times(json.loads(x)) for x in fa["problems.jsonl"].decode().splitlines()]
    rb = [_without_times(json.loads(x)) for x in fb["problems.jsonl"].decode().splitlines()]
    assert ra == rb and all(r["method"] == "rrtstar" for r in ra)
    ma, mb = (json.loads(f["manifest.json"]) for f in (fa, fb))
    for m in (ma, mb):
        m["labels"].pop("timing")
    assert ma == mb


def test_bench_on_ray_equals_local_for_astar_and_ppnet(executor, shared_tmp, tmp_path):
    problems = read_problems(local_dataset(shared_tmp, 30) / "problems.jsonl")  # 2 chunks of problems
    for name, ex in (("local", None), ("ray", executor)):
        run_bench(problems, ["astar", "ppnet"], RunConfig(executor=ex), tmp_path / name, progress=False)
    for planner in ("astar", "ppnet"):
        a = [_without_times(r.to_dict()) for r in read_rows(tmp_path / "local" / f"{planner}.jsonl")]
        b = [_without_times(r.to_dict()) for r in read_rows(tmp_path / "ray" / f"{planner}.jsonl")]
        assert len(a) == 30 and a == b
        assert sum(r["success"] for r in a) >= 25  # real plans were compared, not 30 failures
    sa, sb = (json.loads((tmp_path / n / "summary.json").read_text()) for n in ("local", "ray"))
    assert [p["success_rate"] for p in sa["planners"].values()] == [p["success_rate"] for p in sb["planners"].values()]


def _ray_chunk_pids() -> list[int]:
    """Ray worker processes running a chunk now (their title is ray::ppnet_chunk)."""
    pids = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                if (d / "cmdline").read_bytes().startswith(b"ray::ppnet_chunk"):
                    pids.append(int(d.name))
            except OSError:
                pass
    return pids


def test_a_killed_ray_worker_costs_only_its_chunk(executor, tmp_path, caplog):
    job = GenerateJob(tmp_path / "ds", EdageConfig(image_size=160), 11, 600)
    result, killed = {}, []
    t = threading.Thread(target=lambda: result.update(generate_dataset(job, progress=False, executor=executor)))
    with caplog.at_level(logging.WARNING, logger="ppnet.distributed"):
        t.start()
        deadline = time.monotonic() + 120
        while not killed and time.monotonic() < deadline and t.is_alive():
            pids = _ray_chunk_pids()
            if pids:
                time.sleep(0.3)  # well inside the chunk
                os.kill(pids[0], signal.SIGKILL)
                killed.append(pids[0])
            time.sleep(0.05)
        t.join(300)
    assert killed and not t.is_alive()
    assert result["generated"] == 600
    retries = [r.getMessage() for r in caplog.records if "retrying" in r.getMessage()]
    assert retries and ("WorkerCrashedError" in retries[0] or "died" in retries[0]), retries
    n, errs = verify_dataset(tmp_path / "ds", progress=False)
    assert n == 600 and errs == []


def test_a_killed_driver_resumes_to_the_uninterrupted_dataset(address, shared_tmp, tmp_path):
    local = local_dataset(shared_tmp, 600)
    out = tmp_path / "ds"
    cmd = PPNET + ["generate", "--out", str(out), "--count", "600", "--seed", "7", "--image-size", "64", "--quiet",
                   "--executor", "ray", "--address", address]
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    p = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and p.poll() is None and len(list((out / ".chunks").glob("*.jsonl"))
                                                                     if (out / ".chunks").exists() else []) < 2:
        time.sleep(0.05)
    assert p.poll() is None, p.stderr.read().decode()[-2000:]
    p.send_signal(signal.SIGKILL)
    p.wait()
    p.stderr.close()
    done_before = len(list((out / ".chunks").glob("*.jsonl")))
    assert 2 <= done_before < 6 and not (out / "problems.jsonl").exists()
    r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert f"{done_before * 100} already there" in r.stdout
    assert files_of(out) == files_of(local)


def test_unreachable_address_and_missing_ray_are_one_line_errors(tmp_path, monkeypatch):
    cmd = PPNET + ["generate", "--out", str(tmp_path / "x"), "--count", "5", "--executor", "ray",
                   "--address", "127.0.0.1:9", "--quiet"]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stderr.strip() == (
        "ppnet generate: error: cannot reach the Ray cluster at 127.0.0.1:9: Connection refused")
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ValueError, match=r"needs Ray: pip install 'ppnet\[ray\]'"):
        RayExecutor(ExecutorConfig(kind="ray"))
    with pytest.raises(ValueError, match="--address is for --executor ray"):
        ExecutorConfig(kind="local", address="127.0.0.1:6379")


def test_a_model_folder_travels_through_the_object_store(executor, shared_tmp, tmp_path):
    """--model DIR: the folder's files go to the workers with the problems (a cluster node need
    not have it) and each worker plans with its own copy; the same rows as a local run."""
    import shutil

    import ppnet
    from ppnet.bench.run import run_planner

    problems = read_problems(local_dataset(shared_tmp, 30) / "problems.jsonl")[:10]
    folder = tmp_path / "my-model"
    shutil.copytree(Path(ppnet.__file__).parent / "weights" / "ppnet-c1", folder)
    cfg = RunConfig(options_for={"ppnet": {"model": str(folder)}})
    local = [_without_times(r.to_dict()) for r in run_planner("ppnet", problems, cfg, progress=False)]
    from ppnet.bench import remote as remote_mod

    real = remote_mod._remote_chunk

    def spy(shared, span):  # sent by value, runs in the Ray worker: its rows say what the worker got
        return [dict(r, model_shipped=shared["model_files"] is not None,
                     model_dir=remote_mod._remote_options(shared)["model"]) for r in real(shared, span)]

    remote_mod._remote_chunk = spy
    try:
        rows = run_planner("ppnet", problems, RunConfig(options_for=cfg.options_for, executor=executor), progress=False)
    finally:
        remote_mod._remote_chunk = real
    got = [_without_times(r.to_dict()) for r in rows]
    assert all(r.pop("model_shipped") for r in got)
    dirs = {r.pop("model_dir") for r in got}
    assert dirs and all("ppnet-model-" in d and d != str(folder) for d in dirs)
    assert got == local and sum(r["success"] for r in got) >= 8
