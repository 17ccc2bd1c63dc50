"""Isolated worker processes: a native crash or a hang becomes a failure result, never a
lost one.

The parent starts ``workers`` processes ``python -m ppnet.bench.workers`` with the
interpreter the planner needs (the main venv, or the ``ompl`` 1.7.0 venv for ABIT*/AIT*/EIT*,
:mod:`ppnet.bench.interpreters`), feeds them one problem at a time and waits for each answer
at most ``timeout_s``. A worker that exceeds it is killed and replaced; a worker that dies
(segfault, abort, OOM kill) is replaced; in both cases the problem gets a failure result
with the reason. Results come back in problem order. The child imports only the standard
library, numpy and ppnet's problem and planner modules (the ompl 1.7.0 venv has no more).

Protocol (JSON lines). Parent -> worker stdin: first ``{"planner": name, "options": {...}}``,
then ``{"i": k, "problem": <Problem.to_dict(inline_grid=True)>}`` per job. Worker -> parent,
on a private copy of the original stdout (fd 1 is pointed at stderr so that native code
printing to stdout cannot corrupt the channel): ``{"ready": true}`` (or ``{"error": "..."}``),
then ``{"i": k, "result": PlanResult.to_dict()}`` per job. The worker warms its planner up on
a tiny problem before ``ready`` (numba compilation, first OMPL set-up stay out of the
timings) and leaves with ``os._exit`` (skipping the interpreter teardown where ompl 1.7.0
aborts).
"""

from __future__ import annotations

import json
import os
import queue
import selectors
import signal
import subprocess
import sys
import threading
import time
from typing import Callable

from ppnet.bench.inprocess import warm_up
from ppnet.bench.interpreters import child_env
from ppnet.bench.rows import failure
from ppnet.planners import make_planner_local
from ppnet.problem import Problem, problem_from_dict

EOF = {"eof": True}  # read(): the worker closed its channel (exited or crashed)
READY_TIMEOUT_S = 180.0  # start-up + warm-up (imports, numba compilation) of one worker
IN_FLIGHT = 4  # problems sent to one worker ahead of its answers (docs/speed.md: the CLI's overhead)
HIDDEN_KEYS = ("path", "files")  # a dataset's label path and files: the planner does not see them


# ----------------------------------------------------------------------------- worker side


def worker_main() -> None:  # pragma: no cover - runs in the child process
    out = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)  # native prints go to stderr
    sys.stdout = sys.stderr

    def send(obj):
        out.write(json.dumps(obj) + "\n")
        out.flush()

    try:
        setup = json.loads(sys.stdin.readline())
        planner = make_planner_local(setup["planner"], **setup.get("options", {}))
    except Exception as e:  # report and leave: the parent turns it into an error
        send({"error": f"{type(e).__name__}: {e}"})
        os._exit(0)
    warm_up(planner)
    send({"ready": True, "pid": os.getpid()})
    for line in sys.stdin:
        if not line.strip():
            continue
        job = json.loads(line)
        try:
            problem = problem_from_dict(job["problem"], check=False)  # the parent read and checked it
            res = planner.plan(problem).to_dict()
        except Exception as e:
            res = {"id": job["problem"].get("id"), "success": False, "path": [], "cost": None,
                   "time_ms": float("nan"), "reason": f"planner error: {type(e).__name__}: {e}"}
        send({"i": job["i"], "result": res})
    out.flush()
    os._exit(0)


# ----------------------------------------------------------------------------- parent side


def to_wire(p: Problem) -> dict:
    """The problem as a worker gets it: its grid inline, a dataset's label left out."""
    d = p.to_dict(inline_grid=True)
    for k in HIDDEN_KEYS:
        d.pop(k, None)
    return d


class _Worker:
    """One child process and its result channel."""

    def __init__(self, python: str, planner: str, options: dict):
        self.proc = subprocess.Popen([python, "-m", "ppnet.bench.workers"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, env=child_env(),
                                     text=True, bufsize=1, start_new_session=True)
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.proc.stdout, selectors.EVENT_READ)
        self.buf = b""  # what came from the worker after the last full line read
        sent = self.send({"planner": planner, "options": options})
        msg = self.read(READY_TIMEOUT_S) if sent else None
        if msg is None or msg is EOF:
            self.kill()
            raise ValueError(f"worker for planner {planner!r} did not start with {python} ({self.exit_reason()})")
        if "error" in msg:
            self.kill()
            raise ValueError(f"planner {planner!r} cannot start: {msg['error']}")

    def read(self, timeout: float | None):
        """Next message; None on timeout; EOF when the worker has gone. Lines are cut from this
        side's own buffer of the pipe (several answers may arrive in one read, IN_FLIGHT)."""
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            while b"\n" in self.buf:
                line, _, self.buf = self.buf.partition(b"\n")
                if line.strip():
                    try:
                        return json.loads(line)
                    except json.JSONDecodeError:
                        continue
            left = None if deadline is None else max(deadline - time.monotonic(), 0.0)
            if not self.sel.select(left):
                return None  # timeout
            chunk = os.read(self.proc.stdout.fileno(), 1 << 16)
            if not chunk:
                return EOF  # worker gone
            self.buf += chunk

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
    """Solve ``problems`` with ``planner`` in ``workers`` child processes; results in order,
    as ``PlanResult.to_dict()`` records (a :func:`failure` record, ``crashed: True``, for a
    problem whose worker died or ran out of time).

    ``timeout_s`` bounds each problem (from the answer before it, or from sending it, to its
    answer): each worker has up to IN_FLIGHT problems queued, answered in order; those queued
    behind a problem that timed out or crashed its worker are planned again by a fresh one.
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
        flight: list[int] = []  # sent to w, not yet answered, in the order sent (w answers in order)
        try:
            while True:
                while len(flight) < IN_FLIGHT:  # keep the worker busy while this side reads and writes
                    try:
                        k = jobs.get_nowait()
                    except queue.Empty:
                        break
                    if w is None or not w.alive():
                        w = _Worker(python, planner, options)
                    if not w.send({"i": k, "problem": to_wire(problems[k])}):
                        w.kill()
                        for j in flight:  # not started: another worker takes them
                            jobs.put(j)
                        flight = []
                        done(k, failure(problems[k], f"worker crashed before the problem ({w.exit_reason()})"))
                        w = None
                        continue
                    flight.append(k)
                if not flight:
                    break
                k = flight[0]
                t0 = time.perf_counter()  # the head problem's clock starts when the one before it is answered
                msg = w.read(timeout_s)
                wall = (time.perf_counter() - t0) * 1e3
                if msg is not None and msg is not EOF and msg.get("i") == k:
                    flight.pop(0)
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
                for j in flight[1:]:  # queued behind the failed one, not started: planned again
                    jobs.put(j)
                flight = []
                done(k, failure(problems[k], reason, wall, crashed=True))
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
