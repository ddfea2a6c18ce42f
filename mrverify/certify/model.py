"""The exact data of a design and the rigorous enclosure of its discrete model.

The certificate's model: rational ``A``, ``B``, ``T`` (planner period), ``K``,
reset ``(T_r, p)`` from the design file, and balls ``A_bar ∈ Ā ± ρ_A``,
``B_bar ∈ B̄ ± ρ_B`` (elementwise, rational centre and radius) that contain the
irrational ``e^{AT}`` and ``∫_0^T e^{As} ds B``. The balls are obtained from
``arb_mat.exp`` of the Van Loan block matrix built from exact rationals (never
from decimal strings) and then widened to short radii; the widened ball is
checked to contain the arb enclosure (both are exact objects, so the check is
exact). ``A_K = T_r (A_bar + B_bar K)`` and ``B_K = T_r B_bar`` follow as exact
ball arithmetic.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
import sympy
from flint import arb_mat, ctx

from mrverify.certify.exact import design_array, design_number
from mrverify.exact import (
    Ball,
    arb_to_fraction,
    from_sympy,
    mat_abs,
    mat_add,
    mat_mul,
    round_bits,
    shortest_decimal,
    to_arb,
    to_fractions,
    to_sympy,
)

__all__ = ["ExactModel", "exact_expr", "exact_model"]

logger = logging.getLogger(__name__)

_PREC = 160            # bits for the arb enclosure of e^{AT}
_RHO_REL = Fraction(1, 2**60)   # the stated radius: 2^-60 relative (far above arb's)
_CENTRE_BITS = 64


def exact_expr(e: Any) -> sympy.Expr:
    """``e`` with every float literal replaced by the rational of its decimal text."""
    e = sympy.sympify(e)
    if not e.atoms(sympy.Float):
        return e
    return e.xreplace({fl: to_sympy(shortest_decimal(fl)) for fl in e.atoms(sympy.Float)})


def _jacobian_entry(v: Any) -> Fraction:
    """A Jacobian entry at the linearisation point, which must simplify to a rational."""
    r = sympy.simplify(v)
    if not r.is_Rational:
        from mrverify.errors import UnsupportedDesign

        raise UnsupportedDesign("planning_model.linearize_at",
                                f"the certificate needs rational Jacobians at the linearisation "
                                f"point (give planning_model.A and B); got the entry {v}")
    return from_sympy(r)


@dataclass(frozen=True)
class ExactModel:
    """Exact data and enclosures of one design (every entry a Fraction)."""

    A: list
    B: list
    T: Fraction
    K: list
    K_source: str
    reset_T: list
    reset_p: list
    A_bar: Ball
    B_bar: Ball
    A_K: Ball
    B_K: Ball
    arb_radius: Fraction          # largest radius of the arb enclosure itself
    planning_source: str

    @property
    def n(self) -> int:
        return len(self.A)

    @property
    def d(self) -> int:
        return len(self.B[0])


def planning_AB(design: Any) -> tuple[list, list, str]:
    """Exact A, B: the design's matrices, or the exact Jacobians at the linearisation point
    (:attr:`mrverify.design.schema.Design.linearize_at`, exact as the file wrote it)."""
    at = design.linearize_at
    if at is None:
        return (design_array(design, "planning_model.A", design.A),
                design_array(design, "planning_model.B", design.B), "given in the design file")
    from mrverify.design.symbolic import make_symbols

    xs = make_symbols(design.states)
    us = sympy.symbols([f"_u{j}" for j in range(design.d)])
    F = exact_expr(design.f) + exact_expr(design.g) * sympy.Matrix(us)
    sub = {**{s: to_sympy(v) for s, v in zip(xs, at.x, strict=True)},
           **{s: to_sympy(v) for s, v in zip(us, at.u, strict=True)}}
    A = F.jacobian(list(xs)).subs(sub)
    B = F.jacobian(list(us)).subs(sub)
    A = [[_jacobian_entry(A[i, j]) for j in range(design.n)] for i in range(design.n)]
    B = [[_jacobian_entry(B[i, j]) for j in range(design.d)] for i in range(design.n)]
    return A, B, "exact Jacobians of f + g u at the design's linearisation point"


def _gain(design: Any, A_bar_float: np.ndarray, B_bar_float: np.ndarray) -> tuple[list, str]:
    g = design.gain
    if g.K is not None:
        if "minus" in g.source:
            raw = design_array(design, "planner.K.gain", -np.asarray(g.K))
            return [[-v for v in row] for row in raw], "given in the design file (convention minus)"
        return design_array(design, "planner.K.gain", g.K), "given in the design file"
    from mrverify.tube.discretise import lqr_gain

    K = lqr_gain(A_bar_float, B_bar_float, g.lqr_Q, g.lqr_R, states=list(g.lqr_states))
    return to_fractions(K), "discrete LQR computed in floating point, used exactly as these binary numbers"


def _widen(M: arb_mat, rows: range, cols: range) -> tuple[list, list, Fraction]:
    """Rational centre and short radius of a block of an arb matrix (containing it exactly)."""
    C, R, worst = [], [], Fraction(0)
    for i in rows:
        crow, rrow = [], []
        for j in cols:
            e = M[i, j]
            c, r = arb_to_fraction(e.mid()), arb_to_fraction(e.rad())
            worst = max(worst, r)
            if r == 0:
                crow.append(c)
                rrow.append(Fraction(0))
                continue
            cq = round_bits(c, _CENTRE_BITS)         # a short centre ...
            need = abs(cq - c) + r                   # ... and the radius that keeps the ball inside
            rho = max(_RHO_REL * max(1, abs(cq)), need)
            crow.append(cq)
            rrow.append(rho)
        C.append(crow)
        R.append(rrow)
    return C, R, worst


def exact_model(design: Any) -> ExactModel:
    """Exact A, B, T, K, reset and the balls of A_bar, B_bar, A_K, B_K."""
    A, B, src = planning_AB(design)
    n, d = len(A), len(B[0])
    T = design_number(design, "timing.planner_period", design.planner_period)
    old = ctx.prec
    try:
        ctx.prec = _PREC
        M = arb_mat(n + d, n + d)
        for i in range(n):
            for j in range(n):
                M[i, j] = to_arb(A[i][j] * T)
            for j in range(d):
                M[i, n + j] = to_arb(B[i][j] * T)
        E = M.exp()
        Ac, Ar, w1 = _widen(E, range(n), range(n))
        Bc, Br, w2 = _widen(E, range(n), range(n, n + d))
    finally:
        ctx.prec = old
    A_bar, B_bar = Ball(Ac, Ar), Ball(Bc, Br)
    K, ksrc = _gain(design, A_bar.float_centre(), B_bar.float_centre())
    Tr = design_array(design, "reset.T", design.reset_T)
    p = design_array(design, "reset.p", design.reset_p)
    # A_K = T_r (A_bar + B_bar K): exact ball arithmetic (centre and radius separately)
    inner_c = mat_add(Ac, mat_mul(Bc, K))
    inner_r = mat_add(Ar, mat_mul(Br, mat_abs(K)))
    # an entry is exact only when no product with a non-zero entry of K enters it: other
    # enclosures (the checker's) put a radius on arb(p/q) for non-dyadic K, so give those a floor
    for i in range(n):
        for j in range(n):
            mixed = any(K[k][j] != 0 and (Bc[i][k] != 0 or Br[i][k] != 0) for k in range(d))
            if mixed or Ar[i][j] != 0:
                inner_r[i][j] = max(inner_r[i][j], _RHO_REL * max(1, abs(inner_c[i][j])))
    A_K = Ball(mat_mul(Tr, inner_c), mat_mul(mat_abs(Tr), inner_r))
    B_K = Ball(mat_mul(Tr, Bc), mat_mul(mat_abs(Tr), Br))
    logger.debug("exact model: arb radius %.3g; A_K centre spectral radius %.6g", float(max(w1, w2)),
                 float(np.max(np.abs(np.linalg.eigvals(A_K.float_centre())))))
    return ExactModel(A, B, T, K, ksrc, Tr, p, A_bar, B_bar, A_K, B_K, max(w1, w2), src)
