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
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrverify.design import Design
from mrverify.design.schema import HalfSpaces
from mrverify.errors import UnsupportedDesign, excerpt
from mrverify.sets import Ellipsoid, Polytope
from mrverify.tube.discretise import DiscreteModel, discretise, lqr_gain, spectral_radius
from mrverify.tube.invariant import RPIResult, maximal_rpi
from mrverify.tube.tighten import TightenedConstraints, tightened_constraints
from mrverify.tube.tube import tube_interface

logger = logging.getLogger(__name__)

__all__ = ["DesignSets", "UnsupportedDesign", "compute_sets", "error_set_outer", "resolve_gain"]


@dataclass(frozen=True)
class DesignSets:
    """Everything the tube MPC needs, with the evidence of how it was obtained.

    Attributes mirror the names the planner uses: ``A_bar, B_bar, K, A_K,
    B_K``; ``state_rows`` (m_x, n) with ``state_rhs`` (N+1, m_x);
    ``input_rows`` (m_v, d) with ``input_rhs`` (N+1, m_v) constraining
    ``v_bar_k + K x_bar_k``; ``terminal_rows`` / ``terminal_rhs`` for
    X_F ⊖ E_N, or None with ``terminal_reason``.
    """

    design: Design
    period: float
    horizon: int
    S_e_outer: Polytope
    model: DiscreteModel
    tightening: TightenedConstraints
    terminal: RPIResult
    constraint_set: Polytope

    # names used by the planners -------------------------------------------------
    @property
    def A_bar(self) -> np.ndarray:
        return self.model.A_bar

    @property
    def B_bar(self) -> np.ndarray:
        return self.model.B_bar

    @property
    def K(self) -> np.ndarray:
        return self.model.K

    @property
    def A_K(self) -> np.ndarray:
        return self.model.A_K

    @property
    def B_K(self) -> np.ndarray:
        return self.model.B_K

    @property
    def W(self) -> Any:
        return self.model.W

    @property
    def state_rows(self) -> np.ndarray:
        return self.tightening.state_A

    @property
    def state_rhs(self) -> np.ndarray:
        return self.tightening.state_b

    @property
    def input_rows(self) -> np.ndarray:
        return self.tightening.input_A

    @property
    def input_rhs(self) -> np.ndarray:
        return self.tightening.input_b

    @property
    def terminal_rows(self) -> np.ndarray | None:
        return self.tightening.terminal_A

    @property
    def terminal_rhs(self) -> np.ndarray | None:
        return self.tightening.terminal_b

    @property
    def terminal_reason(self) -> str:
        return self.terminal.reason

    @property
    def spectral_radius(self) -> float:
        return spectral_radius(self.model.A_K)

    def tube_table(self) -> dict:
        """The INTERFACE.md ``tube`` object: supports of E_k along ±e_i and of K E_k along +e_j."""
        return tube_interface(self.A_K, self.W, self.K, self.horizon)


def error_set_outer(design: Design) -> Polytope:
    """S_e_bar, a polytope containing S_e (sound outer bound; see :mod:`mrverify.sets`)."""
    spec = design.S_e_outer
    if spec.kind == "given":
        return spec.given.to_polytope()
    E = Ellipsoid(design.S_e.Q_e)
    return E.outer_polytope(facets=spec.facets if spec.kind == "polytope" else None)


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
        return np.asarray(g.K)
    return lqr_gain(A_bar, B_bar, g.lqr_Q, g.lqr_R, states=list(g.lqr_states))


def compute_sets(design: Design, *, period: float | None = None,
                 horizon: int | None = None, max_iter: int = 200) -> DesignSets:
    """Outer bound, discrete model, tube, tightening and terminal set of ``design``.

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
    S_bar = error_set_outer(design)
    A_bar, B_bar = discretise(design.A, design.B, period)
    K = resolve_gain(design, A_bar, B_bar)
    identity_reset = np.array_equal(design.reset_T, np.eye(design.n))
    model = DiscreteModel.build(design.A, design.B, period, K, S_bar,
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
    log = logger.info if rpi.status == "converged" else logger.warning
    log("terminal set X_F: %s%s", rpi.status,
        "" if rpi.status == "converged" else f" ({rpi.reason})")
    terminal = rpi.set if rpi.status == "converged" else None
    tc = tightened_constraints(X, V, model.K, model.A_K, model.W, N, terminal=terminal)
    for e in tc.empty:
        logger.warning("tightened %s set at k = %d is empty: %s", e.kind, e.k, e.reason)
    return DesignSets(design, period, N, S_bar, model, tc, rpi, C)
