"""Everything the claims share: the design's sets (floats, from the tube floor), the exact
model and its enclosure, and the rational polytopes the certificate states (its ``data``).

Built once per certificate (:func:`build_context`); the claim modules read it and never
change it. ``data`` is the certificate's ``data`` section (SPEC.md) as rational strings.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np
import sympy

from mrverify.certify.duals import QPoly, box_radius
from mrverify.certify.error_set import exact_Q_e
from mrverify.certify.exact import ExactValueMissing, design_array
from mrverify.certify.model import ExactModel, exact_expr, exact_model
from mrverify.exact import from_sympy, mat_mul, qs, round_row, row_times, to_fraction

__all__ = ["CertContext", "build_context", "box_json", "bound_json", "shift_row"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class CertContext:
    """Shared, immutable inputs of every claim."""

    design: Any
    sets: Any                 # DesignSets (tube floor), or None when the floor refused the design
    sets_error: str | None
    model: ExactModel
    Q_e: list | None
    S_bar: QPoly              # S_e_bar = {G e <= g}
    S_box: list               # certified |e_i| bounds on S_e_bar (None: unbounded)
    S_box_ev: list
    X: QPoly                  # X_d ∩ S_x
    V: QPoly
    C: QPoly                  # X ∩ {x : K x ∈ V}
    X_F: QPoly | None
    x0: list
    data: dict
    S_vertices: Any = None   # float vertices of S_e_bar (to propose points of it)

    @property
    def n(self) -> int:
        return self.model.n

    @property
    def N(self) -> int:
        return int(self.design.horizon)

    def input_direction(self, i: int) -> list:
        """K' V.A_i (state direction of input row i), exact."""
        a = self.V.H[i]
        return [sum((a[r] * self.model.K[r][c] for r in range(len(a))), Fraction(0))
                for c in range(self.n)]


def halfspaces(H: Any, design: Any = None, key: str | None = None,
                names: tuple = ()) -> QPoly:
    """A set of the design as exact rows, from ``design.exact`` at ``key`` (``lower``/``upper``,
    ``bounds.<name>`` or ``A``/``b``, rows in the loader's order), checked against the loaded
    rows.

    Raises
    ------
    ExactValueMissing
        No exact rows at ``key``, or rows that are not the loaded ones (never the decimals
        of the loaded floats instead).
    """
    A, b = np.asarray(H.A, dtype=float), np.asarray(H.b, float)
    exact = getattr(design, "exact", None)
    if exact is None or key is None:
        raise ExactValueMissing(str(key), design)
    n = A.shape[1]
    if f"{key}.A" in exact and f"{key}.b" in exact:
        P = QPoly([[Fraction(v) for v in row] for row in exact[f"{key}.A"]],
                  [Fraction(v) for v in exact[f"{key}.b"]])
    else:
        lower, upper = [None] * n, [None] * n
        if f"{key}.lower" in exact or f"{key}.upper" in exact:
            lower = list(exact.get(f"{key}.lower", lower))
            upper = list(exact.get(f"{key}.upper", upper))
        for i, name in enumerate(names):
            lo_hi = exact.get(f"{key}.bounds.{name}")
            if lo_hi is not None:
                lower[i], upper[i] = lo_hi
        rows, rhs = [], []
        for i in range(n):
            for sign, v in ((1, upper[i]), (-1, lower[i])):
                if isinstance(v, Fraction | int):
                    rows.append([Fraction(sign if j == i else 0) for j in range(n)])
                    rhs.append(sign * Fraction(v))
        P = QPoly(rows, rhs)
    if P.m != A.shape[0] or (P.m and not np.allclose(P.floats()[0], A, rtol=1e-12, atol=0)
                             or P.m and not np.allclose(P.floats()[1], b, rtol=1e-12, atol=0)):
        raise ExactValueMissing(key, design)
    return P


def _state_set(design: Any) -> QPoly:
    X = halfspaces(design.X_d, design, "sets.X_d", tuple(design.states))
    if design.h_x is None or getattr(design, "h_x_affine", True) is None:
        return X            # a nonlinear h_x: X_d only (the tube floor refuses such a design)
    from mrverify.design.symbolic import make_symbols

    xs = make_symbols(design.states)
    h = sympy.expand(exact_expr(design.h_x))
    row, zero = [], {s: 0 for s in xs}
    for s in xs:
        c = sympy.diff(h, s)
        if not c.is_Rational:
            raise ValueError("sets.h_x: the certificate needs an affine h_x with rational "
                             f"coefficients, got d h_x / d {s} = {c}")
        row.append(-from_sympy(c))
    r0 = h.subs(zero)
    return QPoly(X.H + [row], X.b + [from_sympy(r0)])


def _outer_polytope(design: Any, sets: Any) -> QPoly:
    if design.S_e_outer.kind == "given":
        return halfspaces(design.S_e_outer.given, design, "sets.S_e_outer.set",
                           tuple(design.states))
    if sets is None:
        from mrverify.tube.sets_for_design import error_set_outer

        P = error_set_outer(design)
    else:
        P = sets.S_e_outer
    return QPoly([[to_fraction(v) for v in row] for row in np.asarray(P.A, float)],
                 [to_fraction(v) for v in np.asarray(P.b, float)])


#: Bits of a stated X_F row below its largest entry, once rounded (:func:`shift_row`).
ROW_BITS = 48
#: A shifted row is kept exact while every numerator and denominator fits in this many bits.
EXACT_ROW_BITS = 64


def shift_row(row: list, AKc: list) -> list:
    """The stated successor of an X_F row: ``row Ã`` exactly while its numbers fit in
    :data:`EXACT_ROW_BITS` bits, else ``round_row(row Ã, ROW_BITS)`` (one definition, for the
    rows :func:`_terminal` states and for the terminal claim that looks them up).

    Examples
    --------
    >>> from fractions import Fraction as F
    >>> shift_row([F(1), F(0)], [[F(7, 8), F(5, 16)], [F(-1, 2), F(1, 4)]])
    [Fraction(7, 8), Fraction(5, 16)]
    >>> long = [[F(1, 3**200), F(0)], [F(0), F(1)]]
    >>> shift_row([F(1), F(1)], long)[0].denominator.bit_length() <= 2 * ROW_BITS
    True
    """
    out = row_times(row, AKc)
    if all(abs(v.numerator).bit_length() <= EXACT_ROW_BITS
           and v.denominator.bit_length() <= EXACT_ROW_BITS for v in out):
        return out
    return round_row(out, ROW_BITS)


def _terminal(sets: Any, C: QPoly, AKc: list) -> QPoly | None:
    """X_F as the certificate states it: each row of the tube floor's X_F recognised as
    ``C_i A_K^j`` is restated as ``R_ij``, ``R_i0 = C_i`` and ``R_ij = shift_row(R_i,j-1, Ã)``
    (Ã the stated centre: exact while short, else rounded), so that a shifted row's
    invariance multiplier is a unit vector plus the exact correction of that one rounding,
    and no row grows digits with j; other rows are taken as their binary values. Right-hand
    sides are the floor's (rows with j = 0: C's own)."""
    if sets is None or sets.terminal.status != "converged" or sets.terminal.set is None:
        return None
    P = sets.terminal.set
    A, b = np.asarray(P.A, float), np.asarray(P.b, float)
    Cf = np.array([[float(v) for v in r] for r in C.H]).reshape(C.m, -1)
    AKf = np.array([[float(v) for v in r] for r in AKc])
    powers, exact = [Cf], {0: [list(r) for r in C.H]}
    for _ in range(int(sets.terminal.iterations) + 1):
        powers.append(powers[-1] @ AKf)
    H, h = [], []
    for r, rhs in zip(A, b, strict=True):
        scale = 1e-8 * (1.0 + np.abs(r).max())
        hit = None
        for j, Pj in enumerate(powers):
            i = np.flatnonzero(np.abs(Pj - r).max(axis=1) <= scale)
            if i.size:
                hit = (int(i[0]), j)
                break
        if hit is None:
            H.append([to_fraction(v) for v in r])
            h.append(to_fraction(rhs))
            continue
        i, j = hit
        for t in range(1, j + 1):
            if t not in exact:
                exact[t] = [None] * C.m
            if exact[t][i] is None:
                exact[t][i] = shift_row(exact[t - 1][i], AKc)
        H.append(list(exact[j][i]))
        h.append(C.b[i] if j == 0 else to_fraction(rhs))
    return QPoly(H, h)


def _mat(M: list) -> list:
    return [[qs(v) for v in row] for row in M]


def _hs(P: QPoly | None) -> dict | None:
    return None if P is None else {"A": _mat(P.H), "b": [qs(v) for v in P.b]}


def bound_json(s: Any, m: int) -> dict:
    """A ``bound`` block (SPEC.md) from a :class:`~mrverify.certify.duals.Support`."""
    return {"value": qs(s.value), "multipliers": [qs(s.y.get(i, Fraction(0))) for i in range(m)]}


def box_json(ev: list, m: int) -> dict:
    """A ``box`` block from :func:`~mrverify.certify.duals.box_radius` evidence."""
    return {"upper": [None if e is None else bound_json(e[0], m) for e in ev],
            "lower": [None if e is None else bound_json(e[1], m) for e in ev]}


def build_context(design: Any) -> CertContext:
    """Compute the tube floor's sets and the exact data of ``design``."""
    from mrverify.errors import UnsupportedDesign
    from mrverify.tube.sets_for_design import compute_sets

    try:
        sets, err = compute_sets(design), None
    except UnsupportedDesign as exc:
        sets, err = None, str(exc)
        logger.warning("%s: the tube floor cannot compute the sets: %s", design.name, exc)
    model = exact_model(design)
    Q_e = exact_Q_e(design)
    S_bar = _outer_polytope(design, sets)
    S_box, S_box_ev = box_radius(S_bar)
    X = _state_set(design)
    V = halfspaces(design.V, design, "sets.V", tuple(design.inputs))
    KV = mat_mul(V.H, model.K) if V.m else []
    C = QPoly(X.H + KV, X.b + V.b)
    X_F = _terminal(sets, C, model.A_K.centre)
    x0 = design_array(design, "simulation.initial_state", design.initial_state)
    lo = design_array(design, "verification.domain.lower", design.domain_lower)
    hi = design_array(design, "verification.domain.upper", design.domain_upper)
    data = {
        "states": list(design.states), "inputs": list(design.inputs),
        "period": qs(model.T), "horizon": int(design.horizon),
        "A": _mat(model.A), "B": _mat(model.B),
        "reset": {"T": _mat(model.reset_T), "p": [qs(v) for v in model.reset_p]},
        "Q_e": None if Q_e is None else _mat(Q_e),
        "K": _mat(model.K),
        "S_e_outer": _hs(S_bar), "X": _hs(X), "V": _hs(V), "X_F": _hs(X_F),
        "initial_state": [qs(v) for v in x0],
        "domain": {"lower": [qs(v) for v in lo], "upper": [qs(v) for v in hi]},
        "A_K": {"center": _mat(model.A_K.centre), "radius": _mat(model.A_K.radius)},
    }
    from mrverify.tube.sets_for_design import error_set_outer

    Sv = np.asarray((sets.S_e_outer if sets is not None else error_set_outer(design)).vertices,
                    dtype=float)
    return CertContext(design, sets, err, model, Q_e, S_bar, S_box, S_box_ev, X, V, C, X_F,
                       x0, data, Sv)
