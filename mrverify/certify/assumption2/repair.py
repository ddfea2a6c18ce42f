"""Repair of the error set where Assumption 2 fails at rest.

With U = R, at x = 0 and v = 0 the condition on {L_g h_e = 0} needs
``e'(Q_e A + A' Q_e) e < 0`` whenever ``B' Q_e e = 0``. With ``P = Q_e^{-1}`` and
Finsler's lemma that holds iff ``A P + P A' - mu B B' < 0`` for some mu, an LMI
feasible whenever (A, B) is stabilisable. :func:`repair_error_set` solves

    max log det P  s.t.  A P + P A' - mu B B' <= -2 lam P,  P_ii <= r_i^2,  mu >= 0

(cvxpy, Clarabel): the repaired ellipsoid lies in the bounding box of the old one
(semi-axes r), so S_e_outer of kind ``box`` shrinks and the tube's tightening stays
feasible, and ``lam > 0`` leaves a decay margin for the nonlinear terms. The
solution only proposes: the repaired design is then certified like any other.
"""

from __future__ import annotations

import logging
from fractions import Fraction

import cvxpy as cp
import numpy as np

from mrverify.errors import SolverError, SolverStatus, UnsupportedDesign

__all__ = ["repair_error_set", "repaired_toml"]

log = logging.getLogger(__name__)


def repair_error_set(design, *, lam: float = 0.1, digits: int = 6) -> list[list[Fraction]]:
    """A repaired Q_e (rational, ``digits`` significant decimals), see the module docstring."""
    if design.S_e.kind != "ellipsoid":
        raise UnsupportedDesign("sets.S_e", "an ellipsoid to repair")
    A, B, Q0 = np.asarray(design.A), np.asarray(design.B), np.asarray(design.S_e.Q_e)
    n = A.shape[0]
    r = np.sqrt(np.diag(np.linalg.inv(Q0)))
    # scaled coordinates e = diag(r) e~, in which the old bounding box is [-1, 1]^n
    As = A * r[None, :] / r[:, None]
    Bs = B / r[:, None]
    Bs = Bs / np.linalg.norm(Bs)
    P = cp.Variable((n, n), symmetric=True)
    mu = cp.Variable(nonneg=True)
    M = As @ P + P @ As.T - mu * (Bs @ Bs.T) + 2 * lam * P
    cons = [(M + M.T) / 2 << 0, P >> 1e-6 * np.eye(n)] + [P[i, i] <= 1 for i in range(n)]
    prob = cp.Problem(cp.Maximize(cp.log_det(P)), cons)
    status = "not run"
    for solver in (cp.CLARABEL, cp.SCS):     # a status other than optimal is never used
        try:
            prob.solve(solver=solver)
        except cp.SolverError as exc:
            status = str(exc)
            continue
        status = prob.status
        if SolverStatus.parse(status).ok and P.value is not None:
            break
    else:
        raise SolverError("the repair LMI", "clarabel, scs", status)
    Ps = (P.value + P.value.T) / 2 * r[:, None] * r[None, :]
    Q = np.linalg.inv(Ps)
    Q = (Q + Q.T) / 2
    out = [[Fraction(f"{Q[i, j]:.{digits}g}") for j in range(n)] for i in range(n)]
    log.info("repaired Q_e (mu = %.4g): %s", mu.value, Q.tolist())
    return out


def _dec(q: Fraction) -> str:
    s = f"{float(q):.17g}"
    return s if Fraction(s) == q else repr(float(q))


def repaired_toml(text: str, Q: list[list[Fraction]], *, name: str | None = None) -> str:
    """The design file ``text`` with its S_e ellipsoid replaced by ``Q`` (and optionally renamed)."""
    lines = text.splitlines()
    out, in_se = [], False
    q_text = "[" + ", ".join("[" + ", ".join(_dec(x) for x in row) + "]" for row in Q) + "]"
    for line in lines:
        stripped = line.strip()
        if stripped.startswith("["):
            in_se = stripped == "[sets.S_e]"
        if in_se and stripped.startswith("ellipsoid"):
            out.append(f"ellipsoid = {{ Q = {q_text} }}")
            continue
        if name is not None and stripped.startswith("name ="):
            out.append(f'name = "{name}"')
            continue
        out.append(line)
    return "\n".join(out) + "\n"
