"""What the closed loop and the falsifier need of a low-level controller.

A low level is any object with :meth:`LowLevel.solve`. Two facts about it are
*declared* as class attributes, so that the registry and the falsifier read them
before anything is built:

* ``properties``: the Properties 1-4 (:mod:`mrverify.loop.properties`) the closed
  loop with this low level is designed to keep, hence what a campaign attacks by
  default;
* ``error_state``: True when it keeps the error ``e = x - x_bar`` in ``S_e``
  (Properties 2 and 4), so that a campaign also attacks ``e(0)`` and a reset point.

Three faster forms are *optional*, each found by its attribute (absent means not
offered, and the slower path is taken):

* ``solve_flat(args) -> (u, gamma, code)``: the allocation-free scalar form on the
  flat tuple ``(*x, *x_bar, *v)``; ``code`` is the position of the outcome in
  :class:`~mrverify.errors.LowLevelStatus` (:data:`STATUS_TABLE`);
* ``batch_solver()``: a callable ``f(cols, lanes) -> (u (B, d), gamma (B,), code (B,))``
  over the columns of B trials (what :func:`mrverify.loop.batch.simulate_batch`
  vectorises), or None; its codes are ``solve_flat``'s, so it comes with ``solve_flat``;
* ``kernel_form()``: ``(KernelForm, "")`` when the compiled kernel of
  :mod:`mrverify.loop.compiled` can generate the low level, else ``(None, reason)``.

The loop and the falsifier dispatch on these and on nothing else (no class, no
strategy name), so a new low level needs only its own module and a registry entry
(:func:`mrverify.control.registry.register_low_level`).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, ClassVar, Protocol

import numpy as np

from mrverify.errors import LowLevelStatus

if TYPE_CHECKING:
    from mrverify.control.low_level.lie import QpRows

__all__ = ["NO_LOW_LEVEL", "STATUS_TABLE", "KernelForm", "LowLevel", "LowLevelResult", "Traits",
           "status_code", "traits_of"]

#: ``(status, ok)`` per code of ``solve_flat``: the members of LowLevelStatus in order.
STATUS_TABLE: tuple[tuple[LowLevelStatus, bool], ...] = tuple(
    (s, s is LowLevelStatus.OPTIMAL) for s in LowLevelStatus)


def status_code(status: LowLevelStatus) -> int:
    """The code of ``status`` in the compiled flow and in ``solve_flat`` (its position).

    Examples
    --------
    >>> status_code(LowLevelStatus.NONFINITE)
    2
    """
    return list(LowLevelStatus).index(LowLevelStatus(status))


@dataclass(frozen=True)
class LowLevelResult:
    """One low-level solve.

    ``ok`` is False when the QP is infeasible or the solver failed; ``u`` is
    then what the controller applies instead (documented by the controller)
    and ``status`` says what happened.
    """

    u: np.ndarray
    gamma: float
    status: str
    ok: bool
    solve_time: float


@dataclass(frozen=True)
class KernelForm:
    """A one-input CLF-CBF QP in closed form, as the compiled kernel generates it.

    Attributes
    ----------
    rows : QpRows
        The CLF and CBF rows (:func:`mrverify.control.low_level.lie.derive_rows`).
    evaluator : callable
        Their compiled scalar evaluator (:func:`~mrverify.control.low_level.lie.compile_rows`),
        whose text the kernel copies.
    c1 : float
        The CLF slack weight.
    ulo, uhi : float
        The input set U as an interval.
    """

    rows: QpRows
    evaluator: Callable[..., Sequence[float]]
    c1: float
    ulo: float
    uhi: float


@dataclass(frozen=True)
class Traits:
    """What a low level declares: the Properties it keeps and whether it has an error state."""

    properties: tuple[str, ...]
    error_state: bool


#: The traits of a strategy without a low level (u = 0, the baselines): Properties 1 and 3,
#: no controller keeping e = x - x_bar in S_e.
NO_LOW_LEVEL = Traits(("property_1", "property_3"), False)


def traits_of(low_level: object | None) -> Traits:
    """The declared :class:`Traits` of a low level, its class or factory (None: none).

    Raises
    ------
    TypeError
        When ``properties`` is not a tuple of strings or ``error_state`` not a bool.

    Examples
    --------
    >>> traits_of(None)
    Traits(properties=('property_1', 'property_3'), error_state=False)
    """
    if low_level is None:
        return NO_LOW_LEVEL
    props = getattr(low_level, "properties", None)
    error_state = getattr(low_level, "error_state", None)
    name = getattr(low_level, "__name__", type(low_level).__name__)
    if not (isinstance(props, tuple) and all(isinstance(p, str) for p in props)):
        raise TypeError(f"low level {name}: expected a class attribute 'properties', a tuple of "
                        f"property names, got {props!r}")
    if not isinstance(error_state, bool):
        raise TypeError(f"low level {name}: expected a class attribute 'error_state', a bool, "
                        f"got {error_state!r}")
    return Traits(props, error_state)


class LowLevel(Protocol):
    """A low-level controller ``u = pi^u(x, x_bar, v)`` (see the module docstring)."""

    #: The Properties the closed loop with this low level is designed to keep.
    properties: ClassVar[tuple[str, ...]]
    #: True when it keeps e = x - x_bar in S_e (a campaign then attacks e(0) and resets).
    error_state: ClassVar[bool]

    def solve(self, x: np.ndarray, xbar: np.ndarray, v: np.ndarray) -> LowLevelResult:
        """The input u for the current state, planner state and high-level input."""
        ...
