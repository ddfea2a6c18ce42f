"""The ``--engine`` option of the commands that run a closed loop, and what ``auto`` means there.

One definition for ``simulate``, ``check`` (its ``--simulate`` run and ``--falsify`` trials),
``sweep`` and ``demo``. On the command line ``auto`` takes the compiled flow
(:mod:`mrverify.loop.compiled`) wherever it applies to the design and the strategy's low
level, compiling it on first use (then cached on disk); else the Python loop, and the
summary line says why. ``numba`` where it does not apply is exit 2 with the reason.
"""

from __future__ import annotations

import logging

logger = logging.getLogger(__name__)

__all__ = ["ENGINES", "add_engine_argument", "resolve_engine", "with_engine_note"]

#: The values of ``--engine``.
ENGINES = ("auto", "python", "numba")


def add_engine_argument(parser, what: str) -> None:
    """Add ``--engine auto|python|numba`` to ``parser`` (a parser or an argument group)."""
    parser.add_argument("--engine", choices=ENGINES, default="auto",
                        help=f"{what}: auto (default: compiled with numba wherever the design "
                             "and its low level allow it, else Python, and the output says why), "
                             "python, or numba (exit 2, with the reason, where it does not apply)")


def resolve_engine(requested: str, design, controller: str) -> tuple[str, str]:
    """``(engine, note)`` for a closed-loop run of ``controller`` on ``design``.

    ``engine`` is ``"numba"`` or ``"python"`` (what :func:`mrverify.loop.hybrid.simulate`
    is given); ``note`` is why the Python loop runs under ``auto`` (``""`` otherwise).

    Raises
    ------
    UsageError
        ``requested`` is ``"numba"`` where the compiled flow does not apply or does not build
        (exit 2, with the reason).
    """
    from mrverify.certify.assumption2.sampled import controller_margin
    from mrverify.control.registry import build_low_level
    from mrverify.errors import UsageError, excerpt
    from mrverify.loop import compiled

    if requested not in ENGINES:
        raise UsageError(f"--engine: expected one of {', '.join(ENGINES)}, got {excerpt(requested)}")
    if requested == "python":
        return "python", ""
    low = build_low_level(design, controller,
                          sampled_data_margin=controller_margin(design, controller))
    ok, reason = compiled.available(design, low)
    if ok:
        try:
            compiled.kernel(design, low)            # compile now (or load the cache), once
        except Exception as exc:  # noqa: BLE001 -- a kernel that does not build is not a result
            ok, reason = False, (f"the kernel did not build: {type(exc).__name__}: "
                                 f"{excerpt(str(exc))}")
    if ok:
        return "numba", ""
    if requested == "numba":
        raise UsageError(f"--engine numba: the compiled flow does not apply: {reason}")
    logger.info("low-level flow in Python: %s", reason)
    return "python", reason


def with_engine_note(traj, note: str):
    """``traj`` with :func:`resolve_engine`'s ``note`` as why the Python loop ran (if any)."""
    if not note or traj.engine != "python":
        return traj
    import dataclasses

    return dataclasses.replace(traj, engine_note=note)
