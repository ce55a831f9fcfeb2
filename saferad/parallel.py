"""Executors for parallel runs (campaigns, replays): a local process pool or Dask.

Both are ``concurrent.futures.Executor``s. The local pool spawns fresh interpreters (fork is
unsafe once threads exist) and pins BLAS/OpenMP to one thread per worker, so two workers on
two cores do not oversubscribe. Dask is the distributed engine:
``distributed.Client(address).get_executor(pure=False)`` (``pure=False``: identical tasks
are not deduplicated), or a local Dask cluster of single-threaded worker processes.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor
from contextlib import contextmanager

EXECUTORS = ("local", "dask")


def limit_threads() -> None:
    """Pool initializer: one BLAS/OpenMP thread in this worker process."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


def local_executor(workers: int) -> Executor:
    """A spawn-context process pool of ``workers`` processes, one BLAS thread each."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"workers must be a positive integer, got {workers!r}")
    return ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context(
        "spawn"), initializer=limit_threads)


@contextmanager
def open_executor(kind: str = "local", workers: int = 1, scheduler: str | None = None
                  ) -> Iterator[Executor]:
    """The executor ``kind`` (``"local"`` or ``"dask"``), closed on exit.

    With Dask, ``scheduler`` is the address of a running scheduler (``tcp://host:8786``);
    without it a local Dask cluster of ``workers`` single-threaded processes is started.
    Dask workers must have this package installed.
    """
    if kind not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got {kind!r}")
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers!r}")
    if scheduler and kind != "dask":
        raise ValueError("--scheduler goes with --executor dask")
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
