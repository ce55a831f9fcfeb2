"""Executors for parallel runs (campaigns, replays): a local process pool or Dask.

Both are ``concurrent.futures.Executor``s. The local pool spawns fresh interpreters (fork is
unsafe once threads exist) and pins BLAS/OpenMP to one thread per worker, so two workers on
two cores do not oversubscribe. Dask is the distributed engine:
``distributed.Client(address).get_executor(pure=False)`` (``pure=False``: identical tasks
are not deduplicated), or a local Dask cluster of single-threaded worker processes.

Shutdown. A local worker ignores SIGINT (Ctrl-C reaches the whole process group; the parent
decides what happens) and watches its parent: when the parent dies, however it dies
(SIGKILL, out of memory), the worker exits within :data:`PARENT_WATCH_S`. Once the workers
are gone the multiprocessing resource tracker, whose pipe they held open, reads EOF and
exits too, so nothing is left behind. :meth:`LocalPool.terminate` cancels queued work and
stops the workers at once (the parent's SIGINT/SIGTERM path).
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.connection
import multiprocessing.context
import os
import signal
import threading
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager

EXECUTORS = ("local", "dask")
#: seconds between two checks of a worker's parent (the sentinel wakes it at once)
PARENT_WATCH_S = 0.5


def _watch_parent(ppid: int) -> None:
    parent = multiprocessing.parent_process()
    sentinel = parent.sentinel if parent is not None else None
    while True:
        if sentinel is not None:
            # readable (EOF) as soon as the parent's end of the spawn pipe closes: it died
            if multiprocessing.connection.wait([sentinel], timeout=PARENT_WATCH_S):
                os._exit(1)
        else:  # pragma: no cover - a worker not started by multiprocessing
            threading.Event().wait(PARENT_WATCH_S)
        if os.getppid() != ppid:  # re-parented: the parent is gone
            os._exit(1)


def worker_init() -> None:
    """Pool initializer: one BLAS/OpenMP thread, SIGINT ignored, exit when the parent dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # blocked since the worker's start (QuietSpawnProcess); a Ctrl-C pending from its
    # start-up is now discarded, as ignored
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    threading.Thread(target=_watch_parent, args=(os.getppid(),), daemon=True,
                     name="saferad-parent-watch").start()
    limit_threads()


def limit_threads() -> None:
    """One BLAS/OpenMP thread in this process."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


class QuietSpawnProcess(multiprocessing.context.SpawnProcess):
    """A spawned process that starts with SIGINT blocked (the signal mask survives fork and
    exec), so a Ctrl-C to the process group while the interpreter boots — before
    :func:`worker_init` ignores SIGINT — is no KeyboardInterrupt traceback in it; the
    resource tracker is started the same way by the standard library."""

    def start(self) -> None:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            super().start()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


class QuietSpawnContext(multiprocessing.context.SpawnContext):
    """The spawn context whose processes are :class:`QuietSpawnProcess`."""

    Process = QuietSpawnProcess


class LocalPool(ProcessPoolExecutor):
    """A spawn-context process pool whose workers exit with their parent; see the module
    docstring. :meth:`terminate` is the fast stop for signals."""

    def __init__(self, workers: int) -> None:
        super().__init__(max_workers=workers, mp_context=QuietSpawnContext(),
                         initializer=worker_init)

    def __exit__(self, exc_type: object, exc: object, tb: object) -> bool:
        if exc_type is not None:  # an error or Ctrl-C: do not wait for the queued work
            self.terminate()
            return False
        return bool(super().__exit__(exc_type, exc, tb))

    def worker_pids(self) -> list[int]:
        """Process ids of the live workers (for tests and diagnostics)."""
        return [p.pid for p in list((self._processes or {}).values()) if p.pid is not None]

    def terminate(self, timeout: float = 1.0) -> None:
        """Cancel every queued task and stop the workers now (a running task is lost: it
        was not finished). Returns once the workers have exited, at most ``timeout`` s
        after SIGTERM, SIGKILL for any still alive."""
        # private attributes, stable since Python 3.9; shutdown(wait=False) drops them
        procs = list((self._processes or {}).values())
        manager = self._executor_manager_thread
        self.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout)
            if p.is_alive():
                p.kill()
                p.join(timeout)
        if manager is not None:
            # it sees the dead workers and closes its pipes; joined here, it cannot race the
            # interpreter's exit hook that would write to them (EBADF noise on stderr)
            manager.join(timeout)


def local_executor(workers: int) -> LocalPool:
    """A spawn-context process pool of ``workers`` processes, one BLAS thread each."""
    if isinstance(workers, bool) or not isinstance(workers, int):
        raise TypeError(f"workers must be an integer, got {type(workers).__name__}")
    if workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    return LocalPool(workers)


def check_executor(kind: str, workers: int, scheduler: str | None = None) -> None:
    """The checks of :func:`open_executor`, to run before anything is written."""
    if kind not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {kind!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers!r}")
    if scheduler and kind != "dask":
        raise ValueError("--scheduler goes with --executor dask")


@contextmanager
def open_executor(kind: str = "local", workers: int = 1, scheduler: str | None = None
                  ) -> Iterator[Executor]:
    """The executor ``kind`` (``"local"`` or ``"dask"``), closed on exit.

    With Dask, ``scheduler`` is the address of a running scheduler (``tcp://host:8786``);
    without it a local Dask cluster of ``workers`` single-threaded processes is started.
    Dask workers must have this package installed.
    """
    check_executor(kind, workers, scheduler)
    if kind == "local":
        with local_executor(workers) as ex:
            yield ex
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ValueError("the dask executor needs dask[distributed]: pip install "
                         "'saferad-testbed[dask]'") from None
    if scheduler:
        with Client(scheduler) as client:
            yield client.get_executor(pure=False)
        return
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        yield client.get_executor(pure=False)
