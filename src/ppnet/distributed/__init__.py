"""Where the chunks of a run go: this machine's worker processes (``local``, the default) or a
Ray cluster (``ray``, :mod:`ppnet.distributed.ray_executor`, the optional extra ``ppnet[ray]``).

The contract an executor keeps (what :mod:`ppnet.data.dataset` and :mod:`ppnet.bench.remote` call)::

    ex.map(fn, shared, chunks)  ->  iterator of (chunk, fn(shared, chunk)), in completion order

``fn`` is a module-level function (sent by reference), ``shared`` one object every chunk reads
(settings, problems, model weights): put once into the cluster's object store and kept by each
worker process after its first chunk; ``chunks`` are small picklable values (index ranges). A
chunk whose worker or node died is sent again (``retries`` times, logged); an error raised by
``fn`` itself is the run's error. Results travel back to the caller, which writes every file:
the output is the same bytes as a local run, and a run killed and started again resumes from
what the caller wrote.

``local`` is not an object here: it is the code path each caller already had (a process pool
for datasets, isolated planner workers for problems), unchanged. This module imports nothing
heavy; :func:`open_executor` imports Ray only when ``ray`` is asked for.
"""

from __future__ import annotations

import argparse
from contextlib import contextmanager
from dataclasses import dataclass

EXECUTORS = ("local", "ray")


@dataclass(frozen=True)
class ExecutorConfig:
    kind: str = "local"  # "local": this machine's worker processes (--workers); "ray": Ray tasks
    address: str | None = None  # ray: HOST:PORT of a running cluster's head (or "auto"); None: start a local instance
    num_cpus: int | None = None  # ray, local instance only: CPUs it offers (None: every core of this machine)
    retries: int = 3  # ray: times a chunk whose worker or node died is sent again before the run fails

    def __post_init__(self):
        if self.kind not in EXECUTORS:
            raise ValueError(f"unknown executor {self.kind!r}; valid: {', '.join(EXECUTORS)}")
        if self.address is not None and self.kind != "ray":
            raise ValueError(f"--address is for --executor ray, got --executor {self.kind}")
        if self.num_cpus is not None and not (isinstance(self.num_cpus, int) and self.num_cpus >= 1):
            raise ValueError(f"num_cpus must be an integer >= 1, got {self.num_cpus!r}")
        if not (isinstance(self.retries, int) and self.retries >= 0):
            raise ValueError(f"retries must be an integer >= 0, got {self.retries!r}")


def add_executor_args(p: argparse.ArgumentParser) -> None:
    """``--executor`` and ``--address``: the one helper every fanning-out command uses."""
    p.add_argument("--executor", choices=EXECUTORS, default="local",
                   help="local (default): worker processes on this machine (--workers); ray: chunks as Ray tasks, "
                        "on a local Ray instance (--workers CPUs when > 1, else every core) or the cluster at "
                        "--address (needs ppnet[ray]; see docs/distributed.md)")
    p.add_argument("--address", default=None, metavar="HOST:PORT",
                   help="with --executor ray: join the running Ray cluster whose head is HOST:PORT ('auto': the "
                        "one started on this machine by `ray start`)")


def executor_config(args) -> ExecutorConfig:
    """The ExecutorConfig of a command's parsed ``--executor`` / ``--address`` (and ``--workers``)."""
    workers = getattr(args, "workers", None)
    num_cpus = workers if args.executor == "ray" and args.address is None and workers and workers > 1 else None
    return ExecutorConfig(kind=args.executor, address=args.address, num_cpus=num_cpus)


@contextmanager
def open_executor(cfg: ExecutorConfig):
    """``None`` for ``local`` (the callers' own process pools), a started
    :class:`ppnet.distributed.ray_executor.RayExecutor` for ``ray``, closed on exit."""
    if cfg.kind == "local":
        yield None
        return
    from ppnet.distributed.ray_executor import RayExecutor

    ex = RayExecutor(cfg)
    try:
        yield ex
    finally:
        ex.close()


def with_executor(args, fn):
    """``fn(args, executor)`` inside :func:`open_executor` of the command's flags: how a command
    runs on the executor its user chose."""
    with open_executor(executor_config(args)) as ex:
        return fn(args, ex)
