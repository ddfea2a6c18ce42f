"""From a design to the sets the planner needs (the paper's Section IV).

``compute_sets(design)`` builds, in order: the polytopic outer bound S_e_bar of
S_e, the discrete uncertain model (A_bar, B_bar, A_K, W = Delta(S_e_bar)), the
tube E_k by exact support sums, the tightened constraints (X_d ∩ S_x) ⊖ E_k and
V ⊖ K E_k, and the terminal set X_F (maximal RPI set inside the state
constraints and {x : K x ∈ V}), with X_F ⊖ E_N. Nothing here says "proved":
the results carry their own status (e.g. the terminal set's), and the
certificate floor decides what they establish.
"""

from __future__ import annotations

import logging
from collections import OrderedDict
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from mrverify.design import Design
from mrverify.design.schema import HalfSpaces
from mrverify.errors import SetResult, UnsupportedDesign, excerpt
from mrverify.sets import Ellipsoid, Polytope
from mrverify.tube.discretise import DiscreteModel, discretise, lqr_gain, spectral_radius
from mrverify.tube.invariant import RPIResult, maximal_rpi
from mrverify.tube.tighten import tightened_constraints
from mrverify.tube.tube import tube_interface

logger = logging.getLogger(__name__)

#: The names :class:`DesignSets` reads through from its :attr:`DesignSets.model`.
_MODEL_FIELDS = frozenset(f.name for f in fields(DiscreteModel))

__all__ = ["DesignSets", "UnsupportedDesign", "compute_sets", "disturbance_source", "error_set_outer",
           "resolve_gain"]


@dataclass(frozen=True)
class DesignSets:
    """The one record of everything the planner and the certificate need from the tube floor.

    Every array is read-only; each quantity is stored once (the planners read
    this record as it is, see :meth:`mrverify.control.planner.mpc_sets.MpcSets.from_design_sets`).
    The discrete model is held as its own record, :attr:`model`, and stored there only;
    its fields read through (``ds.A_K is ds.model.A_K``).

    Attributes
    ----------
    design : Design
    horizon : int
        N.
    S_e_outer : Polytope
        S_e_bar, the polytope containing the error set S_e (for ``kind = "exact"`` its
        bounding box, reported only: W is then the image of the ellipsoid S_e itself).
    model : DiscreteModel
        The discrete uncertain model at the planner period: ``A_bar``, ``B_bar`` (zero-order
        hold), the tube gain ``K`` in the paper's convention (given or by LQR,
        :func:`resolve_gain`), ``A_K``, ``B_K``, the disturbance ``W = T_reset S_e_bar + p``
        (``T_reset S_e + p``, an ellipsoid, for ``kind = "exact"``), the reset map
        ``reset_T``, ``reset_p`` and the period T.
    state_rows, state_rhs : ndarray, shapes (m_x, n), (N + 1, m_x)
        ``(X_d ∩ S_x) ⊖ E_k`` as ``state_rows @ x <= state_rhs[k]`` (inner, rounded down).
    input_rows, input_rhs : ndarray, shapes (m_v, d), (N + 1, m_v)
        ``V ⊖ K E_k`` on the applied input ``v_k + K x_k``.
    state_support, input_support : ndarray
        The certified supports ``h(E_k, a_i)`` and ``h(K E_k, a_j)`` that were subtracted.
    terminal_rows, terminal_rhs : ndarray or None
        ``X_F ⊖ E_N``, or None when there is no terminal set.
    empty : tuple of Emptiness
        Every tightened set found empty.
    terminal : RPIResult
        The terminal-set computation: its set, status (a :class:`mrverify.errors.SetResult`
        value) and reason.
    constraint_set : Polytope
        ``(X_d ∩ S_x) ∩ {x : K x ∈ V}``, inside which X_F was computed.
    """

    design: Design
    horizon: int
    S_e_outer: Polytope
    model: DiscreteModel
    state_rows: np.ndarray
    state_rhs: np.ndarray
    input_rows: np.ndarray
    input_rhs: np.ndarray
    state_support: np.ndarray
    input_support: np.ndarray
    terminal_rows: np.ndarray | None
    terminal_rhs: np.ndarray | None
    empty: tuple
    terminal: RPIResult
    constraint_set: Polytope

    def __getattr__(self, name: str) -> Any:
        """A field of :attr:`model` (read through; called only for names not found here)."""
        if name in _MODEL_FIELDS and "model" in self.__dict__:
            return getattr(self.__dict__["model"], name)
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")

    @property
    def terminal_status(self) -> str:
        """The terminal set's status (``"converged"`` when X_F exists)."""
        return self.terminal.status

    @property
    def terminal_reason(self) -> str:
        """Why there is no terminal set ("" when there is one)."""
        return "" if self.terminal_rows is not None else self.terminal.reason

    @property
    def feasible(self) -> bool:
        """True when no tightened set is empty."""
        return not self.empty

    @property
    def spectral_radius(self) -> float:
        """Spectral radius of ``A_K``."""
        return self.model.spectral_radius

    def tube_table(self) -> dict:
        """The ``tube`` object of ``mrverify sets --format json`` (docs/cli.md): supports of E_k along ±e_i and of K E_k along +e_j."""
        m = self.model
        return tube_interface(m.A_K, m.W, m.K, self.horizon)


def error_set_outer(design: Design) -> Polytope:
    """S_e_bar, a polytope containing S_e (sound outer bound; see :mod:`mrverify.sets`).

    For ``kind = "exact"`` this is the bounding box (as for ``"box"``); the tube does not use it.
    """
    spec = design.S_e_outer
    if spec.kind == "given":
        return spec.given.to_polytope()
    E = Ellipsoid(design.S_e.Q_e)
    return E.outer_polytope(facets=spec.facets if spec.kind == "polytope" else None)


def disturbance_source(design: Design, S_bar: Polytope) -> Polytope | Ellipsoid:
    """The set whose reset image is W: S_e itself for ``kind = "exact"``, else S_e_bar.

    With the ellipsoid, every support the tube, the tightening and the terminal set's
    iteration use is the ellipsoid's exact one, ``sqrt(c' M Q_e^{-1} M' c)``, bounded
    from above soundly by :meth:`mrverify.sets.Ellipsoid.support_bounds`.
    """
    if design.S_e_outer.kind == "exact":
        return Ellipsoid(design.S_e.Q_e)
    return S_bar


def _state_constraints(design: Design) -> HalfSpaces:
    """X_d ∩ S_x as half-spaces (S_x must be affine to be tightened exactly)."""
    X = design.X_d
    if design.h_x is None:
        return X
    if design.h_x_affine is None:
        raise UnsupportedDesign("sets.h_x", "the tube tightening needs an affine h_x (S_x a half-space); "
                                f"got the nonlinear expression {excerpt(str(design.h_x))}")
    c, c0 = design.h_x_affine
    if not any(c):  # a constant h_x >= 0 (the loader refuses a negative one): S_x = R^n
        return X
    row = np.array([-float(v) for v in c])
    return HalfSpaces(np.vstack([X.A, row]), np.concatenate([X.b, [float(c0)]]))


def resolve_gain(design: Design, A_bar: np.ndarray, B_bar: np.ndarray) -> np.ndarray:
    """K in the paper's convention: given, or the discrete LQR the design asks for."""
    g = design.gain
    if g.K is not None:
        return np.array(g.K, dtype=float)
    return lqr_gain(A_bar, B_bar, g.lqr_Q, g.lqr_R, states=list(g.lqr_states))


#: Most recent results, {(id(design), period, N, max_iter): (design, DesignSets)}.
_RECENT: OrderedDict = OrderedDict()
_RECENT_SIZE = 8


def compute_sets(design: Design, *, period: float | None = None,
                 horizon: int | None = None, max_iter: int = 200) -> DesignSets:
    """Outer bound, discrete model, tube, tightening and terminal set of ``design``.

    The result is immutable, so the last few are kept and returned again for the
    same design object (``is``, not equality) and arguments: a command that needs
    the sets for its table, its planner and its baseline computes them (and logs
    the terminal set's outcome) once.

    Parameters
    ----------
    design : Design
    period : float, optional
        Planner period (default: the design's). Baselines at other rates pass theirs.
    horizon : int, optional
        Planner horizon (default: the design's).
    max_iter : int
        Iteration limit of the maximal-RPI computation.
    """
    period = design.planner_period if period is None else float(period)
    N = design.horizon if horizon is None else int(horizon)
    key = (id(design), period, N, int(max_iter))
    hit = _RECENT.get(key)
    if hit is not None and hit[0] is design:
        _RECENT.move_to_end(key)
        return hit[1]
    ds = _compute(design, period, N, max_iter)
    _RECENT[key] = (design, ds)   # the design is held, so its id is not reused meanwhile
    while len(_RECENT) > _RECENT_SIZE:
        _RECENT.popitem(last=False)
    return ds


def _compute(design: Design, period: float, N: int, max_iter: int) -> DesignSets:
    S_bar = error_set_outer(design)
    A_bar, B_bar = discretise(design.A, design.B, period)
    K = resolve_gain(design, A_bar, B_bar)
    identity_reset = np.array_equal(design.reset_T, np.eye(design.n))
    source = disturbance_source(design, S_bar)
    model = DiscreteModel.build(design.A, design.B, period, K, source,
                                reset_T=None if identity_reset else design.reset_T,
                                reset_p=design.reset_p)
    Xh = _state_constraints(design)
    X = Xh.to_polytope()
    V = design.V.to_polytope()
    VK = HalfSpaces(design.V.A @ model.K, design.V.b)
    C = HalfSpaces(np.vstack([Xh.A, VK.A]), np.concatenate([Xh.b, VK.b])).to_polytope()
    logger.info("%s: T = %g s, N = %d, spectral radius of A_K %.4g; computing the terminal set",
                design.name, period, N, spectral_radius(model.A_K))
    rpi = maximal_rpi(model.A_K, model.W, C, max_iter=max_iter, state_names=list(design.states))
    converged = rpi.result is SetResult.CONVERGED
    # the record carries the outcome; the commands say it once (sets table, planner build)
    logger.debug("terminal set X_F: %s (%s)", rpi.status, rpi.reason)
    terminal = rpi.set if converged else None
    tc = tightened_constraints(X, V, model.K, model.A_K, model.W, N, terminal=terminal)
    return DesignSets(
        design=design, horizon=N, S_e_outer=S_bar, model=model,
        state_rows=tc.state_A, state_rhs=tc.state_b, input_rows=tc.input_A, input_rhs=tc.input_b,
        state_support=tc.state_support, input_support=tc.input_support,
        terminal_rows=tc.terminal_A, terminal_rhs=tc.terminal_b, empty=tc.empty,
        terminal=rpi, constraint_set=C)
