"""Checker: the closed leaves of a bisection tree re-evaluated on local processes or on Dask.

The checker's own small pool, sharing nothing with the generator (which has its own in
``mrverify.parallel`` and ``mrverify.certify.assumption2.bnb``). Every worker builds its own
:class:`Evaluator` from the checker's derivation
(:class:`~mrverify.check.assumption2.derive.Derived`, with any row shift already applied).
Local processes receive the derivation and the closed leaves once (inherited on fork) and
a task is a stride of the leaves; on Dask the derivation is scattered once per worker and
each task carries its own slice. A task returns its first failing leaf. The verdict is the
failing leaf of least index over all tasks, which is the one a serial walk reports first,
so the verdict and its message do not depend on the number of workers or on Dask.

``dask`` is ``"local"`` / ``"local:N"`` (a local cluster of N worker processes, default 2,
one thread each) or a scheduler address. Dask's ``distributed`` (the ``dask`` extra) is
imported only when asked for.
"""

from __future__ import annotations

from collections.abc import Callable

from mrverify.check._exact import CheckFailure

__all__ = ["parse_dask", "run_leaves"]

#: Trees with fewer closed leaves than this are checked in the calling process.
MIN_PARALLEL = 64
#: Tasks per Dask worker (smaller tasks balance better; each costs a round trip).
TASKS_PER_WORKER = 4

_WORKER: dict = {}


def parse_dask(spec: str) -> tuple[str, int | None]:
    """``("local", N)`` or ``(address, None)``; ValueError naming ``--dask`` otherwise.

    Examples
    --------
    >>> parse_dask("local"), parse_dask("local:3"), parse_dask("tcp://10.0.0.1:8786")
    (('local', 2), ('local', 3), ('tcp://10.0.0.1:8786', None))
    """
    if spec == "local" or spec.startswith("local:"):
        text = spec.split(":", 1)[1] if ":" in spec else "2"
        if not text.isdigit() or int(text) < 1:
            raise ValueError(f"--dask: expected 'local:N' with N a positive integer, or a scheduler "
                             f"address; got {spec[:60]!r}")
        return "local", int(text)
    if not spec.strip():
        raise ValueError("--dask: expected a scheduler address or local[:N]; got an empty string")
    return spec, None


class _Job:
    """One run: the derivation, the ``(index, node)`` pairs of the closed leaves, and the
    caller's ``make(der) -> evaluator`` and ``check(ev, idx, node, box)``, which raises a
    CheckFailure for a failing leaf (module-level functions, so they travel by name; this
    module imports neither)."""

    def __init__(self, der, pairs: list, make: Callable, check: Callable) -> None:
        self.der, self.pairs, self.make, self.check = der, pairs, make, check


def _init(job: _Job) -> None:
    _WORKER["job"], _WORKER["ev"] = job, job.make(job.der)


def _slice(part: tuple[int, int, int]) -> list[tuple[int, str, str | None]]:
    """The first failing leaf of ``pairs[start:stop:step]`` of the worker's job, as a list.

    A leaf's box is read from the node's own text, which the caller has already found
    equal to the box its place in the tree implies.
    """
    from fractions import Fraction

    ev, job = _WORKER["ev"], _WORKER["job"]
    for idx, node in job.pairs[slice(*part)]:
        box = [(Fraction(lo), Fraction(hi)) for lo, hi in node["box"]]
        try:
            job.check(ev, idx, node, box)
        except CheckFailure as exc:     # sent back as data: (index, message, key)
            return [(idx, str(exc), exc.key)]
    return []


def _dask_slice(der, pairs: list, make: Callable, check: Callable) -> list[tuple[int, str, str | None]]:
    """A Dask task: the leaves ``pairs`` (their own slice of the tree, sent with the task)."""
    if _WORKER.get("der") is not der:       # one evaluator per worker process and derivation
        _init(_Job(der, [], make, check))
        _WORKER["der"] = der
    _WORKER["job"] = _Job(der, pairs, make, check)
    return _slice((0, len(pairs), 1))


def _on_processes(job: _Job, workers: int) -> list[tuple[int, str, str | None]]:
    import gc
    from concurrent.futures import ProcessPoolExecutor

    # the job goes to each worker once (inherited where processes fork); a task is a stride.
    # gc.freeze: the children's collector leaves the parent's objects (shared pages) alone.
    parts = [(j, len(job.pairs), workers) for j in range(workers)]
    gc.freeze()
    try:
        with ProcessPoolExecutor(max_workers=workers, initializer=_init, initargs=(job,)) as pool:
            return [w for found in pool.map(_slice, parts) for w in found]
    finally:
        gc.unfreeze()


def _on_dask(job: _Job, spec: str) -> list[tuple[int, str, str | None]]:
    from distributed import Client, LocalCluster

    where, n = parse_dask(spec)
    cluster = (LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0")
               if where == "local" else None)
    client = Client(cluster if cluster is not None else where)
    try:
        k = max(1, len(client.scheduler_info().get("workers", {}))) * TASKS_PER_WORKER
        size = -(-len(job.pairs) // k)
        # the derivation once per worker; each task carries its own leaves (each sent once)
        remote = client.scatter(job.der, broadcast=True)
        futures = [client.submit(_dask_slice, remote, job.pairs[i:i + size], job.make, job.check, pure=False)
                   for i in range(0, len(job.pairs), size)]
        return [w for found in client.gather(futures) for w in found]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def run_leaves(ev, closed: list, make: Callable, check: Callable, *, workers: int = 1,
               dask: str | None = None) -> None:
    """Check every leaf of ``closed`` (``(index, node, box)``); the :class:`CheckFailure` of
    the first failing leaf is raised.

    ``check(ev, idx, node, box)`` judges one leaf with the evaluator ``ev`` (it raises a
    CheckFailure when the leaf fails); a worker builds its own as ``make(ev.der)``. Both must
    be module-level functions (they are sent by name).
    """
    if len(closed) > MIN_PARALLEL and (dask is not None or workers > 1):
        job = _Job(ev.der, [(idx, node) for idx, node, _ in closed], make, check)
        found = _on_dask(job, dask) if dask is not None else _on_processes(job, workers)
        if found:
            _, message, key = min(found)
            raise CheckFailure(message, key=key)
        return
    for idx, node, box in closed:
        check(ev, idx, node, box)
