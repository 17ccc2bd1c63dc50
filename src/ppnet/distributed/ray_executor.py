"""The ``ray`` executor: chunks as Ray tasks, on a local Ray instance or a running cluster.

The one module of ppnet that imports ``ray`` (the optional extra ``ppnet[ray]``). See
:mod:`ppnet.distributed` for the contract and docs/distributed.md for clusters.

* Start-up. Without an address a local instance is started that binds to 127.0.0.1, has no
  dashboard and sends no usage statistics (``RAY_USAGE_STATS_ENABLED=0``: Ray otherwise
  reports to the internet); with one, the driver joins that cluster. Either failure (Ray
  missing, address unreachable) is one ``ValueError`` line. A process in which Ray is already
  initialised (a test's instance) is used as it is and not shut down.
* Shared data. ``shared`` (settings, the problems with their maps inline, a model folder's
  files) goes into the object store once; a worker process fetches it with its first chunk and
  keeps it for the next ones (:func:`ppnet_chunk`), so what the callers load from it (a
  planner and its network) is loaded once per worker process, not once per task.
* Faults. Tasks have Ray's own retries off (``max_retries=0``): the driver sees a chunk whose
  worker process or node died (``WorkerCrashedError``, ``NodeDiedError``, lost objects ...),
  logs it on the ``ppnet.distributed`` logger and sends the chunk again, up to ``retries``
  times. An exception raised by the chunk function is not retried: it is the run's error.
* Flow. At most ``2 x`` the cluster's CPUs chunks are in flight (at least 4), so results do
  not pile up in the object store while the driver writes them.
* Workers run with one thread per BLAS / OpenMP / numba pool (a task has one CPU) and get the
  driver's ``PPNET_OMPL17_PYTHON`` when it is set (the ompl 1.7 interpreter, same path on
  every node); otherwise each node finds its own (``ppnet.bench.interpreters.ompl17_python``).
"""

from __future__ import annotations

import logging
import os
from collections import deque

log = logging.getLogger("ppnet.distributed")

WORKER_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMBA_NUM_THREADS": "1"}  # one core per task
PASS_ENV = ("PPNET_OMPL17_PYTHON",)  # driver variables a worker gets when they are set
LOOPBACK = "127.0.0.1"


class RayExecutor:
    """A connection to a Ray instance (started here or joined); :meth:`map` runs chunks on it."""

    def __init__(self, cfg):
        os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # before ray is imported: no reports home
        try:
            import ray
        except ImportError:
            raise ValueError("--executor ray needs Ray: pip install 'ppnet[ray]'") from None
        self.ray = ray
        self.cfg = cfg
        self.owned = False
        if not ray.is_initialized():
            env = dict(WORKER_ENV, **{k: os.environ[k] for k in PASS_ENV if os.environ.get(k)})
            kw = dict(runtime_env={"env_vars": env}, logging_level=logging.WARNING, log_to_driver=True)
            try:
                if cfg.address is None:
                    ray.init(address="local", num_cpus=cfg.num_cpus or os.cpu_count(), include_dashboard=False,
                             _node_ip_address=LOOPBACK, **kw)
                else:
                    host = _reachable(cfg.address)
                    if host is not None and _is_loopback(host):  # else Ray swaps 127.0.0.1 for the machine's IP
                        kw["_node_ip_address"] = LOOPBACK
                    ray.init(address=cfg.address, **kw)
            except ValueError:
                raise
            except Exception as e:  # ConnectionError, RuntimeError, TimeoutError ... of ray.init
                where = "a local Ray instance" if cfg.address is None else f"the Ray cluster at {cfg.address}"
                msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
                raise ValueError(f"cannot start or reach {where}: {msg}") from None
            self.owned = True
        self._task = ray.remote(num_cpus=1, max_retries=0)(ppnet_chunk)
        if self.owned:
            self._warm_workers()

    def _warm_workers(self) -> None:
        """Start one worker process per CPU of the instance this driver started, each with ppnet's
        planning layers imported (numpy, scipy, numba, the compiled searches' cache): part of the
        instance's start-up, not of the first chunks of a run."""
        warm = self.ray.remote(num_cpus=1, max_retries=0)(_warm_worker)
        self.ray.get([warm.remote() for _ in range(max(1, self.cpus()))])

    def cpus(self) -> int:
        return int(self.ray.cluster_resources().get("CPU", 0))

    def map(self, fn, shared, chunks, what: str = "chunk"):
        """Yield ``(chunk, fn(shared, chunk))`` for every chunk, as they finish (any order)."""
        from ray.exceptions import RayError, RayTaskError

        box = [self.ray.put(shared)]  # in a list: the task resolves it itself, once per worker process
        todo = deque((c, 1) for c in chunks)
        pending: dict = {}
        window = max(4, 2 * self.cpus())
        while todo or pending:
            while todo and len(pending) < window:
                c, attempt = todo.popleft()
                pending[self._task.remote(fn, box, c)] = (c, attempt)
            ready, _ = self.ray.wait(list(pending), num_returns=1)
            for ref in ready:
                c, attempt = pending.pop(ref)
                try:
                    out = self.ray.get(ref)
                except RayTaskError as e:  # the chunk function raised: the run's error, not a fault
                    cause = getattr(e, "cause", None)
                    if isinstance(cause, (ValueError, FileNotFoundError)):
                        raise cause from None
                    raise RuntimeError(f"{what} {c} failed on a Ray worker: {cause!r}") from None
                except RayError as e:  # the worker process or its node died, an object was lost
                    reason = str(e).strip().splitlines()[0] if str(e).strip() else ""
                    if attempt > self.cfg.retries:
                        raise ValueError(f"{what} {c} lost {attempt} times on the Ray cluster, giving up "
                                         f"({type(e).__name__}: {reason})") from None
                    log.warning("ray: %s %s lost (%s: %s); retrying, attempt %d of %d", what, c,
                                type(e).__name__, reason, attempt + 1, self.cfg.retries + 1)
                    todo.appendleft((c, attempt + 1))
                    continue
                yield c, out

    def close(self) -> None:
        if self.owned and self.ray.is_initialized():
            self.ray.shutdown()
        self.owned = False


def _is_loopback(host: str) -> bool:
    return host == "localhost" or host.startswith("127.")


def _reachable(address: str, timeout_s: float = 5.0) -> str | None:
    """The host of a HOST:PORT address after checking that something listens there (Ray
    itself would wait minutes for an address that never answers); None for "auto" and
    ray:// addresses, which Ray resolves itself."""
    import socket

    if address == "auto" or "://" in address:
        return None
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ValueError(f"--address must be HOST:PORT (or auto), got {address!r}")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout_s):
            pass
    except OSError as e:
        raise ValueError(f"cannot reach the Ray cluster at {address}: {e.strerror or e}") from None
    return host


# ----------------------------------------------------------------------------- worker side

_SHARED: dict = {}  # object id -> the shared object, per worker process (the latest two runs)


def _warm_worker() -> int:  # runs in a Ray worker process
    import ppnet.bench.remote  # noqa: F401  (the planning layers a chunk needs)
    import ppnet.geometry.gridpath  # noqa: F401
    from ppnet.geometry.search import search

    import numpy as np

    search(np.ones((4, 4), bool), ([0], [0.0]), ([15], [0.0]), (3, 3))  # load the compiled search from its cache
    return os.getpid()


def ppnet_chunk(fn, box, chunk):  # runs in a Ray worker process (its title: ray::ppnet_chunk)
    ref = box[0]
    key = ref.hex()
    if key not in _SHARED:
        import ray

        while len(_SHARED) >= 2:
            _SHARED.pop(next(iter(_SHARED)))
        _SHARED[key] = ray.get(ref)
    return fn(_SHARED[key], chunk)
