"""LP-duality evidence for supports of rational H-polytopes.

For ``P = {x : H x <= b}`` and any ``y >= 0``, every ``x ∈ P`` and every
direction ``d`` with ``|d - m| <= r`` (elementwise):

    d'x = y'H x + (d - H'y)'x <= b'y + Σ_i (|m - H'y|_i + r_i) R_i,

where ``R_i >= max_{x∈P} |x_i|`` (a certified box, :func:`box_radius`). The
residual term vanishes when ``y`` solves ``H'y = m`` exactly and ``r = 0``;
coordinates where ``P`` is unbounded (``R_i = None``) must have zero residual.
Floats propose ``y`` (an LP); :func:`support_evidence` rounds it to short
dyadic rationals, or re-solves it exactly on the active rows, and returns the
bound it has re-checked exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from scipy.optimize import linprog

from mrverify.exact import ZERO, dot, dyadic, row_times, solve_exact

__all__ = ["QPoly", "Support", "bound_with", "box_radius", "support_evidence"]


@dataclass(frozen=True)
class QPoly:
    """``{x : H x <= b}`` with rational ``H`` (m x n) and ``b``."""

    H: list
    b: list

    @property
    def n(self) -> int:
        return len(self.H[0]) if self.H else 0

    @property
    def m(self) -> int:
        return len(self.H)

    def floats(self) -> tuple[np.ndarray, np.ndarray]:
        n = self.n
        return (np.array([[float(v) for v in r] for r in self.H]).reshape(self.m, n),
                np.array([float(v) for v in self.b]))

    def contains(self, x: list) -> bool:
        """Exact membership of a rational point."""
        return all(dot(r, x) <= bi for r, bi in zip(self.H, self.b, strict=True))


@dataclass(frozen=True)
class Support:
    """A certified upper bound ``value`` of ``sup_{x∈P} d'x`` and its multipliers."""

    value: Fraction
    y: dict            # row index -> multiplier (>= 0)


def bound_with(P: QPoly, y: dict, mid: list, rad: list, box: list) -> Fraction | None:
    """The exact bound the multipliers ``y`` give (None if a residual meets an unbounded axis)."""
    if any(v < 0 for v in y.values()):
        return None
    Hy = [ZERO] * len(mid)
    for i, v in y.items():
        for j, h in enumerate(P.H[i]):
            if h:
                Hy[j] += v * h
    val = sum((v * P.b[i] for i, v in y.items()), ZERO)
    for j in range(len(mid)):
        res = abs(mid[j] - Hy[j]) + rad[j]
        if res:
            if box[j] is None:
                return None
            val += res * box[j]
    return val


def _lp_dual(Hf: np.ndarray, bf: np.ndarray, d: np.ndarray) -> np.ndarray | None:
    res = linprog(-d, A_ub=Hf, b_ub=bf, bounds=[(None, None)] * Hf.shape[1], method="highs")
    if res.status != 0:
        return None
    return np.maximum(-np.asarray(res.ineqlin.marginals, dtype=float), 0.0)


def _exact_on_active(P: QPoly, y: np.ndarray, mid: list) -> dict | None:
    """Solve ``H_S'y_S = mid`` exactly on the rows the float dual uses (y_S >= 0)."""
    order = [int(i) for i in np.argsort(-y) if y[i] > 1e-12 * max(1.0, float(y.max()))]
    if not order:
        return {} if not any(mid) else None
    Hf = np.array([[float(v) for v in P.H[i]] for i in order])
    keep: list[int] = []
    for k in range(len(order)):            # greedy independent subset, largest first
        trial = keep + [k]
        if np.linalg.matrix_rank(Hf[trial], tol=1e-10) == len(trial):
            keep = trial
    rows = [order[k] for k in keep]
    M = [[P.H[i][c] for i in rows] for c in range(P.n)]
    sol = solve_exact(M, list(mid))
    if sol is None or any(v < 0 for v in sol):
        return None
    return {i: v for i, v in zip(rows, sol, strict=True) if v}


def support_evidence(P: QPoly, mid: list, rad: list | None = None, box: list | None = None, *,
                     floats: tuple | None = None, slack_digits: int = 0) -> Support | None:
    """Certified upper bound of ``sup{d'x : x ∈ P, |d - mid| <= rad}`` with its multipliers.

    Parameters
    ----------
    P : QPoly
    mid, rad : list of Fraction
        The direction ball (``rad`` zero by default).
    box : list of Fraction or None
        Certified ``R_i >= max |x_i|`` over ``P`` (``None`` entries: unbounded).
    floats : (H, b) as float arrays, optional (cached by callers)

    Returns ``None`` when the LP fails (e.g. unbounded) or no multiplier is found.

    Examples
    --------
    >>> box = QPoly([[Fraction(1)], [Fraction(-1)]], [Fraction(2), Fraction(1)])
    >>> s = support_evidence(box, [Fraction(3)])
    >>> s.value, s.y
    (Fraction(6, 1), {0: Fraction(3, 1)})
    """
    n = P.n
    rad = rad or [ZERO] * n
    box = box if box is not None else [None] * n
    if not any(mid) and not any(rad):
        return Support(ZERO, {})
    Hf, bf = floats if floats is not None else P.floats()
    yf = _lp_dual(Hf, bf, np.array([float(v) for v in mid]))
    if yf is None:
        return None
    candidates = []
    if all(b is not None for b in box):
        yd = {int(i): dyadic(float(yf[i]), 40) for i in np.flatnonzero(yf > 0)}
        candidates.append({i: v for i, v in yd.items() if v > 0})
    ye = _exact_on_active(P, yf, mid)
    if ye is not None:
        candidates.insert(0, ye)
    best = None
    for y in candidates:
        val = bound_with(P, y, mid, rad, box)
        if val is not None and (best is None or val < best.value):
            best = Support(val, y)
    return best


def box_radius(P: QPoly) -> tuple[list, list]:
    """Certified ``R_i >= max_{x∈P} |x_i|`` (None where unbounded) and the evidence per axis.

    Evidence: for each axis ``i`` the multipliers of ``+e_i`` and ``-e_i`` (exact, no residual).
    """
    n = P.n
    floats = P.floats()
    R, ev = [], []
    for i in range(n):
        e = [Fraction(int(j == i)) for j in range(n)]
        hi = support_evidence(P, e, floats=floats)
        lo = support_evidence(P, [-v for v in e], floats=floats)
        if hi is None or lo is None:
            R.append(None)
            ev.append(None)
            continue
        R.append(max(abs(hi.value), abs(lo.value)))
        ev.append((hi, lo))
    return R, ev


def residual_ok(P: QPoly, y: dict, d: list) -> bool:
    """True when ``H'y = d`` exactly."""
    return row_times([y.get(i, ZERO) for i in range(P.m)], P.H) == list(d)
