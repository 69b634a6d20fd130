"""Where the pieces of a big mesh run: on Dask (``dask.distributed``) where it is installed, a
local cluster of this machine's cores or a user's cluster; else this machine's processes.

A piece is a function of one item (and, optionally, data every piece shares, sent once): a
window of a raster, a strip of the quality mesh, the depths of the nodes over one window. A
:class:`Runner` maps the function over the items and returns the results in the items' order,
so the mesh never depends on which worker ran what, nor on how many there were.

Dask is optional (``python3 -m pip install "dask[distributed]"``, BSD-3-Clause). Which cluster:
:class:`Cluster` (``address`` of a scheduler, e.g. ``tcp://10.0.0.5:8786``; none: a local
cluster of ``workers`` processes). The Processing setting "AutoMesh: Dask scheduler" or the
environment variable ``AUTOMESH_DASK_SCHEDULER`` give the address; ``AUTOMESH_WORKERS`` the local
worker count; ``AUTOMESH_DASK=0`` keeps to local processes even where Dask is installed.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import multiprocessing
import multiprocessing.spawn
import os
import sys
import tempfile
import time
import uuid
from concurrent import futures as local_futures
from dataclasses import dataclass
from typing import Callable, Iterator, List, Optional, Sequence

from .progress import Progress, as_progress

DASK_HINT = 'python3 -m pip install "dask[distributed]"'
ADDRESS_VARIABLE = "AUTOMESH_DASK_SCHEDULER"
WORKERS_VARIABLE = "AUTOMESH_WORKERS"
DASK_VARIABLE = "AUTOMESH_DASK"
POLL_SECONDS = 0.2
CONNECT_SECONDS = 20  # a user's scheduler that does not answer within this is reported unreachable


@functools.lru_cache(maxsize=1)
def dask_version() -> Optional[str]:
    """dask.distributed's version where it can be imported, else None."""
    try:
        import distributed
    except ImportError:
        return None
    return str(distributed.__version__)


def local_cores() -> int:
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@dataclass(frozen=True)
class Cluster:
    """Where pieces run. ``address``: a Dask scheduler to connect to (its workers need this
    plugin's Python packages: numpy, scipy, shapely, GDAL and Gmsh as the pieces use them; the
    plugin's own code is uploaded to them); None: a local cluster. ``workers``: local worker
    processes (0: one per core). ``dask``: False keeps to local processes."""

    address: Optional[str] = None
    workers: int = 0
    dask: bool = True

    def __post_init__(self) -> None:
        if int(self.workers) != self.workers or self.workers < 0:
            raise ValueError(f"the worker count must be a whole number of at least 0 (0: one per core), not "
                             f"{self.workers!r}; check {WORKERS_VARIABLE}")
        if self.address and not dask_version():
            raise ValueError(f"a Dask scheduler ({self.address}) is given, but dask.distributed is not installed: "
                             f"{DASK_HINT}, or clear the scheduler setting and {ADDRESS_VARIABLE}")

    @property
    def local_workers(self) -> int:
        return int(self.workers) or local_cores()

    @property
    def uses_dask(self) -> bool:
        return bool(self.address) or (self.dask and dask_version() is not None)


def cluster_from_environment(address: Optional[str] = None) -> Cluster:
    """The :class:`Cluster` of ``address`` (a Processing setting; empty: ``AUTOMESH_DASK_SCHEDULER``),
    ``AUTOMESH_WORKERS`` and ``AUTOMESH_DASK``."""
    address = (address or os.environ.get(ADDRESS_VARIABLE) or "").strip() or None
    text = os.environ.get(WORKERS_VARIABLE, "").strip() or "0"
    try:
        workers = int(text)
    except ValueError:
        raise ValueError(f"{WORKERS_VARIABLE} must be a whole number of worker processes (0: one per core), not "
                         f"{text!r}") from None
    return Cluster(address=address, workers=workers, dask=os.environ.get(DASK_VARIABLE, "1").strip() != "0")


class _Here:
    """The pieces run one after another in this process."""

    workers = 1
    description = "this process"

    def map(self, function, items, progress=None, shared=None, weights=None, expected_seconds=0.0):
        progress = as_progress(progress)
        out = []
        for k, item in enumerate(items):
            progress.check()
            out.append(function(item, shared) if shared is not None else function(item))
            progress.report((k + 1) / max(len(items), 1))
        return out

    def close(self) -> None:
        pass


class Runner:
    """Maps a function over items on the workers of a :class:`Cluster` (None: this process),
    started at the first map of more than one item and stopped by :meth:`close` (a local
    cluster's workers stop; a user's cluster keeps its own). A context manager."""

    def __init__(self, cluster: Optional[Cluster] = None) -> None:
        self.cluster = cluster
        self._backend = None

    @property
    def uses_dask(self) -> bool:
        return self.cluster is not None and self.cluster.uses_dask

    @property
    def workers(self) -> int:
        return self._started().workers if self.cluster is not None else 1

    @property
    def description(self) -> str:
        return self._started().description if self.cluster is not None else _Here.description

    def map(self, function: Callable, items: Sequence, progress: Optional[Progress] = None, shared=None,
            weights: Optional[Sequence[float]] = None, expected_seconds: float = 0.0) -> List:
        """``[function(item, shared) for item in items]`` (``function(item)`` without ``shared``),
        reporting to ``progress`` the share of ``weights`` done (or of ``expected_seconds`` passed,
        whichever is more) and stopping every piece when the run is cancelled."""
        backend = _Here() if self.cluster is None or len(items) <= 1 else self._started()
        return backend.map(function, list(items), progress, shared, weights, expected_seconds)

    def cancel_token(self) -> Optional[str]:
        """The name a long piece polls (:func:`cancel_poll`) to stop early (Dask); None: not polled."""
        return getattr(self._started(), "token", None) if self.uses_dask else None

    def close(self) -> None:
        if self._backend is not None:
            backend, self._backend = self._backend, None
            backend.close()

    def __enter__(self) -> Runner:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _started(self):
        if self._backend is None:
            self._backend = _start(self.cluster)
        return self._backend


def cancel_requested(token: Optional[str]) -> bool:
    """Whether the run behind ``token`` (from :meth:`Runner.cancel_token`) was cancelled: called
    by a piece on a Dask worker."""
    if not token:
        return False
    from distributed import Event

    try:
        return bool(Event(token).is_set())
    except Exception:  # noqa: BLE001 (the scheduler gone: the run is over)
        return True


def cancel_poll(token: Optional[str], every: float = 1.0) -> Callable[[], bool]:
    """An ``is_cancelled()`` for a :class:`Progress` in a piece: :func:`cancel_requested` at most
    once every ``every`` seconds (each asks the scheduler)."""
    last = [0.0, False]

    def poll() -> bool:
        now = time.perf_counter()
        if token and now - last[0] >= every:
            last[0], last[1] = now, cancel_requested(token)
        return bool(last[1])

    return poll


def _follow(submitted: list, failed: Callable, progress: Progress, weights: Optional[Sequence[float]],
            expected_seconds: float) -> None:
    """Wait for the futures ``submitted`` (Dask's or concurrent.futures'), reporting the share of
    ``weights`` done (or of ``expected_seconds`` passed, whichever is more) every POLL_SECONDS and
    raising the first error of a piece (``failed(future)``: it ended in one) or a cancel."""
    weights = list(weights) if weights is not None else [1.0] * len(submitted)
    total = sum(weights)
    started = time.perf_counter()
    while True:
        done = [future.done() for future in submitted]
        for future, over in zip(submitted, done):
            if over and failed(future):
                future.result()  # raises the piece's own error (a ValueError with its fix)
        share = sum(w for over, w in zip(done, weights) if over) / total if total > 0 else 0.0
        if expected_seconds > 0:
            share = max(share, min(0.95, (time.perf_counter() - started) / expected_seconds))
        progress.report(min(share, 1.0))
        if all(done):
            return
        time.sleep(POLL_SECONDS)


class _Dask:
    """The pieces as tasks of a Dask cluster; ``close`` stops what was started for them."""

    def __init__(self, client, workers: int, description: str, stop: Callable[[], None]) -> None:
        self.client, self.workers, self.description, self.close = client, workers, description, stop
        self.token = f"automesh-cancel-{uuid.uuid4().hex}"

    def map(self, function, items, progress=None, shared=None, weights=None, expected_seconds=0.0):
        from distributed import Event, wait

        arguments = () if shared is None else (self.client.scatter(shared, broadcast=False, hash=False),)
        submitted = [self.client.submit(function, item, *arguments, pure=False) for item in items]
        try:
            _follow(submitted, lambda future: future.status == "error", as_progress(progress), weights,
                    expected_seconds)
            return self.client.gather(submitted)
        except BaseException:
            with contextlib.suppress(Exception):
                Event(self.token, client=self.client).set()  # long pieces stop their own processes
                with contextlib.suppress(TimeoutError):
                    wait(submitted, timeout=3.0 * POLL_SECONDS + 2.0)  # ... within a second or so
                self.client.cancel(submitted, force=True)
            raise


class _Processes:
    """The pieces in a pool of local processes (where Dask is not installed or not wanted)."""

    def __init__(self, pool: local_futures.ProcessPoolExecutor, workers: int, stop: Callable[[], None]) -> None:
        self.pool, self.workers, self.close = pool, workers, stop
        why = "AUTOMESH_DASK=0" if dask_version() else f"Dask is not installed: {DASK_HINT}"
        self.description = f"{workers} local process{'es' if workers != 1 else ''} ({why})"

    def map(self, function, items, progress=None, shared=None, weights=None, expected_seconds=0.0):
        arguments = () if shared is None else (shared,)
        submitted = [self.pool.submit(function, item, *arguments) for item in items]
        try:
            _follow(submitted, lambda future: future.exception() is not None, as_progress(progress), weights,
                    expected_seconds)
            return [future.result() for future in submitted]
        except BaseException:
            for future in submitted:
                future.cancel()
            raise


@contextlib.contextmanager
def _python_for_children() -> Iterator[None]:
    """Child processes started by multiprocessing run Python, also inside QGIS (whose
    ``sys.executable`` is QGIS itself)."""
    from .remesh.gmsh_mesher import worker_python

    spawn = multiprocessing.get_context("spawn")
    before = getattr(multiprocessing.spawn, "get_executable", lambda: sys.executable)()
    python = worker_python()
    spawn.set_executable(python)
    try:
        yield
    finally:
        spawn.set_executable(before)


def _package_zip(folder: str) -> str:
    """A zip of this plugin's package (its Python files), for a remote cluster's workers."""
    import zipfile

    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    name = __name__.split(".")[0]  # the name the pieces' functions are pickled under, whatever the folder's
    target = os.path.join(folder, f"{name}.zip")
    with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as archive:
        for here, dirs, files in os.walk(root):
            dirs[:] = [d for d in dirs if not d.startswith(".") and d not in ("tests", "bench", "__pycache__", "docs")]
            for file in files:
                if file.endswith(".py"):
                    path = os.path.join(here, file)
                    archive.write(path, os.path.join(name, os.path.relpath(path, root)))
    return target


def _start(cluster: Cluster):
    """The backend of ``cluster``: a client of its Dask cluster, or a pool of local processes."""
    if cluster.address:
        from distributed import Client

        logging.getLogger("distributed").setLevel(logging.ERROR)
        try:
            client = Client(cluster.address, timeout=f"{CONNECT_SECONDS}s")
        except (OSError, TimeoutError) as error:
            raise ValueError(f"cannot reach the Dask scheduler at {cluster.address} ({error}); check the address "
                             f"(the Processing setting or {ADDRESS_VARIABLE}) and that the scheduler runs") from None
        with tempfile.TemporaryDirectory(prefix="automesh-upload-") as folder:
            client.upload_file(_package_zip(folder), load=False)
        workers = max(len(client.scheduler_info().get("workers", {})), 1)
        return _Dask(client, workers, f"the Dask cluster at {cluster.address} ({workers} workers)", client.close)
    workers = cluster.local_workers
    children = _python_for_children()
    children.__enter__()  # for the workers' whole life: a worker that dies is restarted
    if cluster.uses_dask:
        from distributed import Client, LocalCluster

        local = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                             silence_logs=logging.ERROR)
        client = Client(local)

        def stop() -> None:
            client.close()
            local.close()
            children.__exit__(None, None, None)

        plural = "es" if workers != 1 else ""
        return _Dask(client, workers, f"a local Dask cluster of {workers} worker process{plural}", stop)
    pool = local_futures.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn"))

    def shut() -> None:
        pool.shutdown(wait=True, cancel_futures=True)
        children.__exit__(None, None, None)

    return _Processes(pool, workers, shut)
