"""Process pools and Dask distributed clients, in one place for every command that scales out.

A process pool's workers receive what their tasks share once, from the pool's initializer,
into a :class:`PerProcess` holder (never a ``global`` assigned by hand): ``certify``'s
independent claims (the certificate's context) and Assumption 2's branch and bound (the
condition and its compiled enclosure) use one each.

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

__all__ = ["PerProcess", "dask_installed", "dask_client"]


class PerProcess:
    """One value per process: what a process pool's initializer hands to the pool's tasks.

    Create one holder at module level, install the value with a module-level initializer
    (``ProcessPoolExecutor(initializer=init, initargs=(value,))`` where ``init`` calls
    :meth:`set`; a module-level function pickles by reference under every start method),
    and read it in the tasks with :meth:`get`. In a single process, :meth:`set` it before
    running the tasks inline. Each worker process has its own copy, so nothing set in a
    worker is seen by the parent or by another worker.

    Parameters
    ----------
    name : str
        What the value is (named in the error of :meth:`get` before :meth:`set`).

    Examples
    --------
    >>> held = PerProcess("the run")
    >>> held.is_set()
    False
    >>> held.set({"workers": 2})
    >>> held.get()
    {'workers': 2}
    """

    __slots__ = ("name", "_value", "_set")

    def __init__(self, name: str) -> None:
        self.name = name
        self._value: Any = None
        self._set = False

    def set(self, value: Any) -> None:
        """Hold ``value`` in this process (replacing what was held)."""
        self._value = value
        self._set = True

    def get(self) -> Any:
        """The value held in this process.

        Raises
        ------
        RuntimeError
            If nothing was set in this process (the pool was made without the initializer).
        """
        if not self._set:
            raise RuntimeError(f"{self.name}: nothing is held in this process "
                               "(a pool made without its initializer?)")
        return self._value

    def is_set(self) -> bool:
        """Whether a value is held in this process."""
        return self._set

    def __repr__(self) -> str:
        return f"PerProcess({self.name!r}, {'set' if self._set else 'unset'})"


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
