"""Float search for the worst point of Assumption 2, whose result :mod:`.witness` then proves.

For each row, SLSQP from several starts minimises

* U = R: ``psi`` subject to ``a = 0``, ``h_e >= 0`` (and ``h_x >= 0``);
* U a box: ``psi + a u`` with u at the end of U that helps most (``a >= 0``:
  upper end, ``a <= 0``: lower end), subject to that sign of ``a`` and ``h_e >= 0``,

over the condition's box. A negative minimum is only a proposal: the point is
pulled slightly into the interior of S_e, rationalised, and certified with arb
as a point witness (bounded U) or as a segment crossing ``a = 0`` (U = R).
Nothing here decides a status.
"""

from __future__ import annotations

import logging
import math

import numpy as np
import sympy
from scipy.optimize import minimize

from mrverify.certify.assumption2.arbeval import Enclosure
from mrverify.certify.assumption2.condition import Condition
from mrverify.certify.assumption2.witness import (
    Witness,
    certify_point,
    certify_segment,
    rational_point,
)
from mrverify.exact import to_sympy

__all__ = ["Proposal", "propose_witness"]

log = logging.getLogger(__name__)


class Proposal:
    """The float minimum found for one row: value, point, and the witness proved from it."""

    __slots__ = ("row", "value", "z", "witness")

    def __init__(self, row: str, value: float, z: np.ndarray, witness: Witness | None) -> None:
        self.row, self.value, self.z, self.witness = row, value, z, witness

    def __repr__(self) -> str:
        return f"Proposal(row={self.row!r}, value={self.value:.4g}, witness={self.witness is not None})"


def _lamb(cond: Condition, expr: sympy.Expr):
    """``expr`` and its gradient in the scaled variables t in [-1, 1]: z = mid + half * t."""
    f = sympy.lambdify([cond.symbols], expr, modules="numpy")
    g = sympy.lambdify([cond.symbols], [sympy.diff(expr, s) for s in cond.symbols], modules="numpy")
    mid = np.array([float((a + b) / 2) for a, b in zip(cond.lower, cond.upper, strict=True)])
    half = np.array([float((b - a) / 2) for a, b in zip(cond.lower, cond.upper, strict=True)])
    return ((lambda t: float(f(mid + half * t))),
            (lambda t: np.array(g(mid + half * t), dtype=float) * half))


def _minimise(obj, cons, bounds, starts):
    best = None
    for z0 in starts:
        try:
            res = minimize(obj[0], z0, jac=obj[1], method="SLSQP", bounds=bounds, constraints=cons,
                           options={"maxiter": 200, "ftol": 1e-12})
        except (ValueError, ArithmeticError, np.linalg.LinAlgError):
            continue
        ok_cons = all((c["fun"](res.x) >= -1e-9 if c["type"] == "ineq" else abs(c["fun"](res.x)) <= 1e-7)
                      for c in cons)
        if ok_cons and math.isfinite(res.fun) and (best is None or res.fun < best[0]):
            best = (float(res.fun), res.x)
    return best


def _inward(cond: Condition, z: np.ndarray, shrink: float) -> np.ndarray:
    out = z.copy()
    for i, name in enumerate(cond.names):
        if name.startswith("e_"):
            out[i] *= 1.0 - shrink
    return out


def propose_witness(cond: Condition, enc: Enclosure, *, starts: int = 12, seed: int = 0) -> list[Proposal]:
    """Per row, the float minimum of the feasibility margin and, when negative, a proved witness."""
    rng = np.random.default_rng(seed)
    mid = np.array([float((a + b) / 2) for a, b in zip(cond.lower, cond.upper, strict=True)])
    half = np.array([float((b - a) / 2) for a, b in zip(cond.lower, cond.upper, strict=True)])
    bounds = [(-1.0, 1.0)] * cond.dim
    pts = [rng.uniform(-0.7, 0.7, cond.dim) for _ in range(starts)]
    he = _lamb(cond, cond.h_e)
    cons_i = [{"type": "ineq", "fun": he[0], "jac": he[1]}]
    if cond.h_x is not None:
        hx = _lamb(cond, cond.h_x)
        cons_i.append({"type": "ineq", "fun": hx[0], "jac": hx[1]})
    out = []
    for k, row in enumerate(cond.rows):
        a = _lamb(cond, row.a[0])
        if cond.u_unbounded:
            cases = [(_lamb(cond, row.psi), [{"type": "eq", "fun": a[0], "jac": a[1]}])]
        else:
            cases = []
            for end, sign in ((cond.u_upper[0], 1.0), (cond.u_lower[0], -1.0)):
                if end is not None:
                    cases.append((_lamb(cond, row.psi + to_sympy(end) * row.a[0]),
                                  [{"type": "ineq", "fun": (lambda z, s=sign, fa=a: s * fa[0](z)),
                                    "jac": (lambda z, s=sign, fa=a: s * fa[1](z))}]))
        best = None
        for obj, extra in cases:
            found = _minimise(obj, cons_i + extra, bounds, pts)
            if found is not None and (best is None or found[0] < best[0]):
                best = found
        if best is None:
            continue
        value, z = best[0], mid + half * best[1]
        witness = None
        if value < 0:
            witness = _certify_near(cond, enc, z, k)
        log.debug("row %s: float minimum %.4g, witness %s", row.name, value, witness is not None)
        out.append(Proposal(row.name, value, z, witness))
    return out


def _certify_near(cond: Condition, enc: Enclosure, z: np.ndarray, k: int) -> Witness | None:
    base = 2 if cond.h_x is not None else 1
    for shrink in (1e-6, 1e-4, 1e-3, 1e-2, 3e-2):
        zi = _inward(cond, z, shrink)
        if not cond.u_unbounded or len(cond.rows) > 1:
            q = rational_point(zi, cond.lower, cond.upper)
            if certify_point(cond, enc, q):
                return Witness("point", q)
        if not cond.u_unbounded:
            continue
        grad = np.array([float(g.mid()) for g in enc.gradient_at(rational_point(zi, cond.lower, cond.upper),
                                                                  base + 2 * k)])
        norm = float(np.linalg.norm(grad))
        if norm == 0.0:
            continue
        width = float(min(b - a for a, b in zip(cond.lower, cond.upper, strict=True) if b > a))
        for frac in (1e-3, 1e-4, 1e-5, 1e-6):
            step = frac * width * grad / norm
            z0 = rational_point(zi - step, cond.lower, cond.upper)
            z1 = rational_point(zi + step, cond.lower, cond.upper)
            pieces = certify_segment(cond, enc, z0, z1, k)
            if pieces:
                return Witness("segment", z0, z1, row=cond.rows[k].name, pieces=pieces)
    return None
