"""BLAS on one thread in campaigns: held for a whole serial campaign and for the life of a
pool worker, not set and restored per batch (which cost a third of a worker's CPU)."""

from __future__ import annotations

import pytest

from mrverify.falsify import evaluate as ev_module
from mrverify.falsify.campaign import _Runner
from mrverify.falsify.evaluate import Setup, blas_on_one_thread, default_attacked

threadpoolctl = pytest.importorskip("threadpoolctl")

EX2 = "examples/segway/published-code/example2.toml"


def _blas_threads() -> set[int]:
    return {lib["num_threads"] for lib in threadpoolctl.threadpool_info()
            if lib["user_api"] == "blas"}


def _held_in_worker() -> tuple[bool, set[int]]:
    return ev_module._BLAS_HELD, _blas_threads()


def test_a_serial_campaign_holds_one_thread_and_restores_it():
    before = _blas_threads()
    assert before and not ev_module._BLAS_HELD          # numpy's BLAS is loaded
    with blas_on_one_thread():
        assert ev_module._BLAS_HELD and _blas_threads() == {1}
        with blas_on_one_thread():                      # nested: nothing more to do
            assert ev_module._BLAS_HELD
        assert ev_module._BLAS_HELD
    assert not ev_module._BLAS_HELD and _blas_threads() == before


def test_pool_workers_hold_one_thread_for_their_life():
    setup = Setup(EX2, "proposed", 0.2, 2, 1e-6, default_attacked("proposed"))
    runner = _Runner(setup, workers=2)
    try:
        held, threads = runner.pool.submit(_held_in_worker).result()
    finally:
        runner.close()
    assert held and threads == {1}
    assert not ev_module._BLAS_HELD                     # the parent is left as it was


def test_a_local_dask_cluster_of_our_own_holds_one_thread():
    pytest.importorskip("distributed")
    setup = Setup(EX2, "proposed", 0.2, 2, 1e-6, default_attacked("proposed"))
    runner = _Runner(setup, workers=1, dask="local:1")
    try:
        (held, threads), = runner.client.run(_held_in_worker).values()
    finally:
        runner.close()
    assert held and threads == {1}
