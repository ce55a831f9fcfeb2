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
