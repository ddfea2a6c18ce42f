"""The one place that opens Dask clients."""

import pytest

from mrverify.errors import BadInput
from mrverify.parallel import PerProcess, dask_client, dask_installed

needs_dask = pytest.mark.skipif(not dask_installed(), reason="extra 'dask' not installed")


@needs_dask
@pytest.mark.parametrize("address", ["local:0", "local:x", "local:-1"])
def test_bad_local_cluster_size_is_bad_input(address):
    with pytest.raises(BadInput, match="local:N"), dask_client(address):
        pass


@needs_dask
def test_local_cluster_runs_and_closes():
    with dask_client("local:1") as client:
        assert client.submit(pow, 2, 10).result() == 1024
    assert client.status == "closed"


_HELD = PerProcess("a test's value")


def _hold(value):
    _HELD.set(value)


def _read(k):
    return _HELD.get() * k


def test_per_process_holder_carries_the_initializer_value_to_every_task():
    import concurrent.futures as cf
    import multiprocessing

    for method in ("fork", "spawn"):
        ctx = multiprocessing.get_context(method)
        with cf.ProcessPoolExecutor(max_workers=2, mp_context=ctx, initializer=_hold,
                                    initargs=(7,)) as pool:
            assert list(pool.map(_read, [1, 2, 3])) == [7, 14, 21], method
    assert not _HELD.is_set()          # the workers' values never reach the parent


def test_per_process_holder_refuses_a_read_before_it_is_set():
    held = PerProcess("the run")
    with pytest.raises(RuntimeError, match="the run: nothing is held"):
        held.get()
    held.set(None)
    assert held.get() is None and held.is_set()
