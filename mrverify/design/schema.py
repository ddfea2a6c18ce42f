"""What a design file may say: the validated, immutable :class:`Design`.

A design is everything the pipeline needs: the control-affine system
``x_dot = f(x) + g(x) w`` (w = u + v), the linear planning model, the timing,
the constraint sets, the error set S_e and how its polytopic outer bound is
built, the tube-MPC weights and feedback gain, the CLF-CBF QP parameters, the
simulation start and a bounded verification domain.

Matrices are stored as read-only ``numpy`` arrays. Sets are stored as
:class:`HalfSpaces` (``A x <= b``; no rows means the whole space) so that this
floor of the package does not depend on the set library.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from types import MappingProxyType
from typing import Any

import numpy as np
import sympy


def frozen_array(a: object) -> np.ndarray:
    """Return a read-only float copy of ``a``."""
    arr = np.array(a, dtype=float)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True)
class HalfSpaces:
    """An H-representation ``{x : A x <= b}``; zero rows is R^n."""

    A: np.ndarray
    b: np.ndarray

    @property
    def dim(self) -> int:
        return int(self.A.shape[1])

    @property
    def is_universe(self) -> bool:
        return self.A.shape[0] == 0

    @classmethod
    def universe(cls, n: int) -> HalfSpaces:
        return cls(frozen_array(np.zeros((0, n))), frozen_array(np.zeros(0)))

    @classmethod
    def from_box(cls, lower: np.ndarray, upper: np.ndarray) -> HalfSpaces:
        """Box ``lower <= x <= upper``; infinite sides give no row."""
        n = len(lower)
        rows, rhs = [], []
        for i in range(n):
            if np.isfinite(upper[i]):
                r = np.zeros(n)
                r[i] = 1.0
                rows.append(r)
                rhs.append(upper[i])
            if np.isfinite(lower[i]):
                r = np.zeros(n)
                r[i] = -1.0
                rows.append(r)
                rhs.append(-lower[i])
        A = np.array(rows).reshape(len(rows), n)
        return cls(frozen_array(A), frozen_array(np.array(rhs, dtype=float)))

    def to_polytope(self):
        """The set as a :class:`mrverify.sets.Polytope`."""
        from mrverify.sets import Polytope

        return Polytope(self.A, self.b)


@dataclass(frozen=True)
class ErrorSetSpec:
    """S_e = {e : h_e(e) >= 0}.

    ``kind`` is ``"ellipsoid"`` (then ``Q_e`` is set and h_e = 1 - e' Q_e e)
    or ``"expression"`` (then ``h_e`` is a sympy expression in the error
    symbols ``e_<state>``). ``Q_e_exact`` is Q_e in rationals from the file's
    decimals (``diag(1 / a_i^2)`` for semi-axes ``a``), for an ellipsoid;
    ``h_e`` has exactly these coefficients.
    """

    kind: str
    h_e: sympy.Expr
    Q_e: np.ndarray | None = None
    Q_e_exact: tuple[tuple[Fraction, ...], ...] | None = field(default=None, compare=False)


@dataclass(frozen=True)
class OuterBoundSpec:
    """How S_e_bar (the polytope containing S_e) is built.

    ``kind``: ``"box"`` (bounding box of the ellipsoid), ``"polytope"``
    (``facets`` supporting half-spaces of the ellipsoid) or ``"given"``
    (``given`` is the polytope itself, as in the published code) or ``"exact"``
    (no polytope in the tube: the tightening and the terminal set use the
    ellipsoid's own support; S_e_bar is then its bounding box, for reports only).
    """

    kind: str
    facets: int | None = None
    given: HalfSpaces | None = None


@dataclass(frozen=True)
class GainSpec:
    """The tube feedback gain K, in the paper's convention v = v_bar + K x.

    Either ``K`` is given (already converted to the paper's convention;
    ``source`` records the convention it was written in) or ``lqr`` holds
    (Q, R, state indices) for a discrete LQR computed by the tube floor.
    """

    K: np.ndarray | None
    source: str
    lqr_Q: np.ndarray | None = None
    lqr_R: np.ndarray | None = None
    lqr_states: tuple[int, ...] | None = None


@dataclass(frozen=True)
class LowLevelSpec:
    """CLF-CBF QP parameters: min ||u||^2 + c1 gamma^2, class-K gains linear."""

    c1: float
    c2: float
    Q_v: np.ndarray
    alpha_x: float
    alpha_e: float
    #: Every CBF row is enforced as ``L_f h + L_g h u + alpha h >= sampled_data_margin``
    #: (zero-order hold): a number >= 0 or ``"auto"`` (the certified nu).
    sampled_data_margin: float | str = 0.0


@dataclass(frozen=True)
class ModelParameters:
    """The named constants of ``[system.parameters]`` (the plant's physical parameters).

    ``f`` and ``g`` are the system's expressions with the parameters as
    symbols (real sympy symbols named ``names``); ``nominal`` holds their
    values exactly as written. :attr:`Design.f` and :attr:`Design.g` are these
    with the nominal values substituted, so every consumer that does not ask
    for parameters sees a design without them.
    """

    names: tuple[str, ...]
    nominal: tuple[Fraction, ...]
    f: sympy.Matrix
    g: sympy.Matrix

    def value(self, name: str) -> Fraction:
        return self.nominal[self.names.index(name)]


@dataclass(frozen=True)
class LinearizationPoint:
    """``planning_model.linearize_at`` as the file wrote it, exactly (``u`` zero when not written)."""

    x: tuple[Fraction, ...]
    u: tuple[Fraction, ...]


@dataclass(frozen=True)
class Design:
    """A validated design (see ``examples/segway/example1.toml``).

    Numbers are floats for numeric work. Three fields keep exact values:

    ``exact``
        The design file's numbers as they were written, exactly: a read-only
        mapping from the dotted key path to a :class:`fractions.Fraction`
        (integers too), or a nested tuple of them for lists, e.g.
        ``exact["timing.planner_period"] == Fraction(1, 2)``,
        ``exact["planner.Q"] == (0, 1/1000, 1/1000, 1/100)``,
        ``exact["sets.V.lower"] == (Fraction(-20),)``. Infinite bounds stay
        ``float("inf")``; strings (expressions) are not in it. Empty for a
        design built in code. Excluded from equality, like ``extra``.
    ``linearize_at``
        The linearisation point of the planning model (:class:`LinearizationPoint`,
        exact), or None when the file gives ``planning_model.A`` and ``B``.
    ``h_x_affine``
        ``(c, c0)`` with ``h_x(x) = c'x + c0`` exactly (Fractions), when
        ``h_x`` is affine; None when there is no ``h_x`` or it is nonlinear
        (the low level accepts a nonlinear ``h_x``; the tube tightening
        needs an affine one).

    Expressions (``f``, ``g``, ``h_x``, ``S_e.h_e``) hold exact sympy
    rationals for the numbers the file wrote. ``parameters``
    (:class:`ModelParameters`, None without ``[system.parameters]``) keeps
    ``f`` and ``g`` in the named parameters, for a plant whose parameters
    differ from the nominal ones (``[uncertainty.parameters]``).
    """

    name: str
    description: str
    path: str
    sha256: str
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    f: sympy.Matrix
    g: sympy.Matrix
    A: np.ndarray
    B: np.ndarray
    planning_model_source: str
    planner_period: float
    low_level_period: float
    reset_T: np.ndarray
    reset_p: np.ndarray
    X_c: HalfSpaces
    X_d: HalfSpaces
    U: HalfSpaces
    V: HalfSpaces
    h_x: sympy.Expr | None
    S_e: ErrorSetSpec
    S_e_outer: OuterBoundSpec
    horizon: int
    Q: np.ndarray
    R: np.ndarray
    Q_F: np.ndarray
    goal: np.ndarray
    gain: GainSpec
    cost_convention: str
    low_level: LowLevelSpec
    initial_state: np.ndarray
    duration: float
    domain_lower: np.ndarray
    domain_upper: np.ndarray
    h_x_affine: tuple[tuple[Fraction, ...], Fraction] | None = field(default=None, compare=False)
    linearize_at: LinearizationPoint | None = None
    exact: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}), compare=False)
    extra: dict = field(default_factory=dict, compare=False)
    parameters: ModelParameters | None = field(default=None, compare=False)
    toml: str = field(default="", compare=False, repr=False)
    #: ``[runtime] monitor``: the design is run by the certified runtime (``mrverify.runtime``),
    #: which checks every plan against the certified constraints before applying it; the
    #: certificate then lists the planner items under ``checked_at_run_time``, not ``trusted``.
    runtime_monitor: bool = False

    # cost_convention: "paper" = sum_{k=0}^{N} (|x_k - x_g|_Q + |v_bar_k|_R) + |x_N - x_g|_{Q_F}
    # (eq. ftocp read literally: R weighs the planner's correction v_bar); "published" =
    # sum_{k=0}^{N-1} (|x_k - x_g|_Q + |v_bar_k + K x_k|_R) + |x_N - x_g|_{Q_F} (the authors'
    # code: R weighs the total planned input).

    def to_toml(self) -> str:
        """The design as design-file text that loads back to an equal design.

        The canonical form of the tables the design was loaded from (comments and
        layout are not kept; every number keeps its exact decimal value).
        """
        if not self.toml:
            raise ValueError(f"design {self.name!r} was not built by the loader or mrverify.design.api")
        return self.toml

    @property
    def n(self) -> int:
        return len(self.states)

    @property
    def d(self) -> int:
        return len(self.inputs)

    @property
    def steps_per_period(self) -> int:
        """Low-level samples per planner period (an exact integer)."""
        return int(round(self.planner_period / self.low_level_period))

    def __repr__(self) -> str:
        return (
            f"Design(name={self.name!r}, n={self.n}, d={self.d}, "
            f"T={self.planner_period}, dt={self.low_level_period}, N={self.horizon})"
        )
