"""Executor selection: argument checks, and a real spawned pool with one BLAS thread."""

from __future__ import annotations

import pytest

from saferad.parallel import local_executor, open_executor


def _blas_threads() -> int:
    from threadpoolctl import threadpool_info

    return max((i["num_threads"] for i in threadpool_info()), default=1)


@pytest.mark.parametrize("kw, match", [
    ({"kind": "ray"}, "executor must be one of local, dask"),
    ({"workers": 0}, "--workers must be >= 1"),
    ({"scheduler": "tcp://127.0.0.1:8786"}, "--scheduler goes with --executor dask"),
])
def test_bad_choices(kw, match):
    with pytest.raises(ValueError, match=match), open_executor(**kw):
        pass


def test_local_pool_workers_run_one_blas_thread():
    with pytest.raises(ValueError, match="positive integer"):
        local_executor(0)
    with open_executor("local", 1) as ex:
        assert ex.submit(_blas_threads).result() == 1


def _sigint_state(out) -> None:
    import signal

    out.put((signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []),
             signal.getsignal(signal.SIGINT) is signal.SIG_IGN))


def _pool_sigint_state() -> tuple[bool, bool]:
    import signal

    return (signal.SIGINT in signal.pthread_sigmask(signal.SIG_BLOCK, []),
            signal.getsignal(signal.SIGINT) is signal.SIG_IGN)


def test_workers_boot_with_sigint_blocked_then_ignore_it():
    # a Ctrl-C while a worker's interpreter boots (before worker_init) must not be a
    # KeyboardInterrupt traceback in it: the process starts with SIGINT blocked ...
    import signal

    from saferad.parallel import QuietSpawnContext

    ctx = QuietSpawnContext()
    out = ctx.SimpleQueue()
    p = ctx.Process(target=_sigint_state, args=(out,))
    p.start()
    blocked, _ = out.get()
    p.join(30)
    assert blocked and p.exitcode == 0
    assert signal.SIGINT not in signal.pthread_sigmask(signal.SIG_BLOCK, [])  # parent unchanged
    # ... and a pool worker, once initialised, ignores it and no longer blocks it
    with open_executor("local", 1) as ex:
        assert ex.submit(_pool_sigint_state).result() == (False, True)
