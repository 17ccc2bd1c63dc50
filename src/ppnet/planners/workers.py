"""Planners in worker processes: a native crash or a hang becomes a failure result, never a
lost one.

The parent (:func:`run_isolated`) starts ``workers`` processes ``python -m
ppnet.planners.workers`` with the interpreter the planner needs (the main venv, or the
``ompl`` 1.7.0 venv for ABIT*/AIT*/EIT*, see :mod:`ppnet.planners`), feeds them one
problem at a time and waits for each answer at most ``timeout_s``. A worker that exceeds
it is killed and replaced; a worker that dies (segfault, abort, OOM kill) is replaced; in
both cases the problem gets a failure result with the reason. Results come back in
problem order.

Protocol (JSON lines). Parent -> worker stdin: first ``{"planner": name, "options": {...}}``,
then ``{"i": k, "problem": <encoded problem>}`` per job. Worker -> parent, on a private
copy of the original stdout (fd 1 is pointed at stderr so that native code printing to
stdout cannot corrupt the channel): ``{"ready": true}`` (or ``{"error": "..."}``), then
``{"i": k, "result": {...}}`` per job. The worker warms its planner up on a tiny problem
before ``ready`` (numba compilation, first OMPL set-up stay out of the timings) and leaves
with ``os._exit`` (skipping the interpreter teardown where ompl 1.7.0 aborts).
"""

from __future__ import annotations

import base64
import json
import os
import queue
import selectors
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Callable

import numpy as np

from ppnet.problem import Problem

EOF = {"eof": True}  # read(): the worker closed its channel (exited or crashed)
READY_TIMEOUT_S = 180.0  # start-up + warm-up (imports, numba compilation) of one worker
THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMBA_NUM_THREADS": "1"}  # one core per worker: no BLAS thread pools spinning


# ----------------------------------------------------------------------------- encoding


def encode_problem(p: Problem) -> dict:
    d = {"id": p.id, "world_size": float(p.world_size), "start": list(map(float, p.start)),
         "goal": list(map(float, p.goal)), "clearance": float(p.clearance),
         "extra": {k: v for k, v in p.extra.items() if k not in ("path", "files")}}
    if p.circles is not None:
        d["circles"] = np.asarray(p.circles, dtype=np.float64).tolist()
    else:
        g = np.asarray(p.grid, dtype=bool)
        d["grid_n"] = int(g.shape[0])
        d["grid_bits"] = base64.b64encode(np.packbits(g.ravel()).tobytes()).decode()
        d["map"] = p.map_path
    return d


def decode_problem(d: dict) -> Problem:
    circles = grid = None
    if "circles" in d:
        circles = np.asarray(d["circles"], dtype=np.float64).reshape(-1, 3)
    else:
        n = d["grid_n"]
        bits = np.frombuffer(base64.b64decode(d["grid_bits"]), dtype=np.uint8)
        grid = np.unpackbits(bits)[: n * n].astype(bool).reshape(n, n)
    return Problem(d["id"], d["world_size"], tuple(d["start"]), tuple(d["goal"]), d["clearance"],
                   circles, d.get("map"), grid, dict(d.get("extra", {})))


def failure(problem: Problem, reason: str, time_ms: float = float("nan"), **extras) -> dict:
    d = {"id": problem.id, "success": False, "path": [], "cost": None, "time_ms": time_ms,
         "reason": reason}
    d.update(extras)
    return d


# ----------------------------------------------------------------------------- worker side


def _warmup_problem() -> Problem:
    """A tiny circle problem every planner solves before it is timed."""
    return Problem("warmup", 10.0, (1.5, 1.5), (8.5, 8.5), 1.0, np.array([[5.0, 5.0, 1.0]]))  # c = a shipped clearance


def worker_main() -> None:  # pragma: no cover - runs in the child process
    out = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # native prints go to stderr
    sys.stdout = sys.stderr

    def send(obj):
        out.write(json.dumps(obj) + "\n")
        out.flush()

    try:
        setup = json.loads(sys.stdin.readline())
        from ppnet.planners import make_planner_local

        planner = make_planner_local(setup["planner"], **setup.get("options", {}))
    except Exception as e:  # report and leave: the parent turns it into an error
        send({"error": f"{type(e).__name__}: {e}"})
        os._exit(0)
    try:
        planner.plan(_warmup_problem())
    except Exception:
        pass  # a planner that cannot do the warm-up problem still gets the real ones
    send({"ready": True, "pid": os.getpid()})
    for line in sys.stdin:
        if not line.strip():
            continue
        job = json.loads(line)
        try:
            problem = decode_problem(job["problem"])
            res = planner.plan(problem).to_dict()
        except Exception as e:
            res = {"id": job["problem"].get("id"), "success": False, "path": [], "cost": None,
                   "time_ms": float("nan"), "reason": f"planner error: {type(e).__name__}: {e}"}
        send({"i": job["i"], "result": res})
    out.flush()
    os._exit(0)


# ----------------------------------------------------------------------------- parent side


def _package_root() -> str:
    """A folder whose only content is (a link to) the ppnet package: what a foreign
    interpreter (the ompl 1.7.0 venv) needs on its path, without this venv's site-packages."""
    import ppnet

    pkg = Path(ppnet.__file__).resolve().parent
    if (pkg.parent / "ppnet" == pkg) and pkg.parent.name == "src":
        return str(pkg.parent)  # a source checkout: src/ holds only ppnet
    global _LINK_DIR
    if _LINK_DIR is None:
        import atexit
        import shutil
        import tempfile

        _LINK_DIR = tempfile.mkdtemp(prefix="ppnet-path-")
        os.symlink(pkg, Path(_LINK_DIR) / "ppnet")
        atexit.register(shutil.rmtree, _LINK_DIR, True)
    return _LINK_DIR


_LINK_DIR: str | None = None


class _Worker:
    """One child process and its result channel."""

    def __init__(self, python: str, planner: str, options: dict, log: Callable[[str], None] | None):
        env = dict(os.environ)
        env.update(THREAD_ENV)
        root = _package_root()
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        self.proc = subprocess.Popen([python, "-m", "ppnet.planners.workers"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=env,
                                     text=True, bufsize=1, start_new_session=True)
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.proc.stdout, selectors.EVENT_READ)
        sent = self.send({"planner": planner, "options": options})
        msg = self.read(READY_TIMEOUT_S) if sent else None
        if msg is None or msg is EOF:
            self.kill()
            raise ValueError(f"worker for planner {planner!r} did not start with {python} ({self.exit_reason()})")
        if "error" in msg:
            self.kill()
            raise ValueError(f"planner {planner!r} cannot start: {msg['error']}")

    def read(self, timeout: float | None):
        """Next message; None on timeout; EOF when the worker has gone."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            left = None if deadline is None else max(deadline - time.monotonic(), 0.0)
            if not self.sel.select(left):
                return None  # timeout
            line = self.proc.stdout.readline()
            if not line:
                return EOF  # worker gone
            line = line.strip()
            if line:
                try:
                    return json.loads(line)
                except json.JSONDecodeError:
                    continue

    def send(self, obj) -> bool:
        try:
            self.proc.stdin.write(json.dumps(obj) + "\n")
            self.proc.stdin.flush()
            return True
        except (BrokenPipeError, OSError):
            return False

    def alive(self) -> bool:
        return self.proc.poll() is None

    def exit_reason(self) -> str:
        rc = self.proc.poll()
        if rc is None:
            return "still running"
        if rc < 0:
            try:
                return f"killed by {signal.Signals(-rc).name}"
            except ValueError:
                return f"killed by signal {-rc}"
        return f"exit code {rc}"

    def kill(self) -> None:
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                self.proc.kill()
        self.proc.wait()
        self.sel.close()

    def close(self) -> None:
        try:
            self.proc.stdin.close()
        except OSError:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        self.kill()


def run_isolated(planner: str, problems: list[Problem], options: dict | None = None,
                 workers: int = 1, timeout_s: float = 60.0, python: str | None = None,
                 on_result: Callable[[int, dict], None] | None = None) -> list[dict]:
    """Solve ``problems`` with ``planner`` in ``workers`` child processes; results in order.

    ``timeout_s`` bounds each problem (from sending it to receiving the answer).
    ``on_result(k, result)`` is called as results arrive (progress bars).
    """
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    if not timeout_s > 0:
        raise ValueError(f"timeout must be > 0 seconds, got {timeout_s}")
    options = dict(options or {})
    python = python or sys.executable
    results: list[dict | None] = [None] * len(problems)
    jobs: queue.Queue = queue.Queue()
    for k in range(len(problems)):
        jobs.put(k)
    errors: list[BaseException] = []
    lock = threading.Lock()

    def done(k, res):
        with lock:
            results[k] = res
        if on_result is not None:
            on_result(k, res)

    def slot():
        w = None
        try:
            while True:
                try:
                    k = jobs.get_nowait()
                except queue.Empty:
                    break
                p = problems[k]
                if w is None or not w.alive():
                    w = _Worker(python, planner, options, None)
                t0 = time.perf_counter()
                if not w.send({"i": k, "problem": encode_problem(p)}):
                    w.kill()
                    done(k, failure(p, f"worker crashed before the problem ({w.exit_reason()})"))
                    w = None
                    continue
                msg = w.read(timeout_s)
                wall = (time.perf_counter() - t0) * 1e3
                if msg is not None and msg is not EOF and msg.get("i") == k:
                    done(k, msg["result"])
                    continue
                if msg is None:
                    reason = f"timeout: no answer within {timeout_s:g} s (worker killed)"
                else:
                    try:
                        w.proc.wait(timeout=5)
                    except subprocess.TimeoutExpired:
                        pass
                    reason = f"worker crashed ({w.exit_reason()})"
                w.kill()
                w = None
                done(k, failure(p, reason, wall, crashed=True))
        except BaseException as e:  # start-up failure: stop every slot
            errors.append(e)
            while True:
                try:
                    jobs.get_nowait()
                except queue.Empty:
                    break
        finally:
            if w is not None:
                w.close()

    threads = [threading.Thread(target=slot, daemon=True) for _ in range(min(workers, max(len(problems), 1)))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    if errors:
        raise errors[0]
    return results  # type: ignore[return-value]


if __name__ == "__main__":  # pragma: no cover
    worker_main()
