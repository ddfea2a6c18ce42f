"""Dask distributed clients, in one place for every command that scales out.

``certify`` (Assumption 2's branch and bound), ``check --falsify`` and ``sweep`` take
``--dask ADDRESS``: the address of a running scheduler, or ``local`` / ``local:N`` for a
local cluster of N worker processes (default 2) with one thread each. Dask is the
optional extra ``dask``; without it, asking for it is bad input (exit 2), not a crash.
"""

from __future__ import annotations

import contextlib
import importlib.util
from collections.abc import Iterator
from typing import Any

from mrverify.errors import UnsupportedDesign

__all__ = ["dask_installed", "dask_client"]


def dask_installed() -> bool:
    """Whether Dask's distributed scheduler (extra ``dask``) can be imported."""
    return importlib.util.find_spec("distributed") is not None


def open_dask_client(address: str) -> tuple[Any, Any]:
    """``(client, cluster)`` for ``address``; ``cluster`` is None for a remote scheduler.

    The caller closes both (:func:`dask_client` does it for a ``with`` block).
    """
    if not dask_installed():
        raise UnsupportedDesign("--dask", "Dask's distributed scheduler installed "
                                "(pip install mrverify[dask])")
    from distributed import Client, LocalCluster

    if address == "local" or address.startswith("local:"):
        text = address.split(":", 1)[1] if ":" in address else "2"
        if not text.isdigit() or int(text) < 1:
            raise UnsupportedDesign("--dask", f"'local:N' with N a positive integer; got {address!r}")
        cluster = LocalCluster(n_workers=int(text), threads_per_worker=1, processes=True,
                               dashboard_address=None)
        return Client(cluster), cluster
    return Client(address), None


@contextlib.contextmanager
def dask_client(address: str) -> Iterator[Any]:
    """A Dask client for ``address`` (see the module docstring), closed on exit."""
    client, cluster = open_dask_client(address)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
