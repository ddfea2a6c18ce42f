"""The ``mpc_initial_feasibility`` claim: a plan at the design's initial state.

The plan (nominal inputs v_0..v_N, rational) is proposed by an LP on the centre
model with every constraint tightened by a small margin, rounded to dyadic
rationals, and re-checked on this side exactly: the predicted states
``x_{k+1} = A_K x_k + B_K v_k`` are propagated as rational balls over the whole
stated enclosure, and every tightened constraint of the ``tube`` claim
(``a'x_k <= b - s_k(a)``, ``a'(v_k + K x_k) <= b - s_k(K'a)``,
``H_i'x_N <= h_i - s_N(H_i)``) must hold at the upper end of its ball.
"""

from __future__ import annotations

import logging
from typing import Any

import numpy as np
from scipy.optimize import linprog

from mrverify.certify.record import claim
from mrverify.errors import ClaimStatus
from mrverify.exact import ZERO, dot, dyadic, mat_abs, qs

__all__ = ["claim_mpc_initial_feasibility"]

logger = logging.getLogger(__name__)

WORDS = ("the tube MPC problem (eq. ftocp, as mrverify's planner states it) is feasible at the "
         "design's initial state")
SYMBOLS = ("∃ v_0..v_N: x_0 = x(0), x_{k+1} = A_K x_k + B_K v_k, a'x_k <= b - s_k(a), "
           "a'(v_k + K x_k) <= b - s_k(K'a), x_N ∈ X_F ⊖ E_N")


def _rows(ctx: Any, supports: dict) -> list:
    """(k, kind, row vector, rhs) of every tightened constraint, exact."""
    N, out = ctx.N, []
    for k in range(N + 1):
        for i, (a, b) in enumerate(zip(ctx.X.H, ctx.X.b, strict=True)):
            out.append((k, "X", i, list(a), b - supports[("X", i)][k]))
        for i, (a, b) in enumerate(zip(ctx.V.H, ctx.V.b, strict=True)):
            out.append((k, "V", i, list(a), b - supports[("V", i)][k]))
    if ctx.X_F is not None:
        for i, (a, b) in enumerate(zip(ctx.X_F.H, ctx.X_F.b, strict=True)):
            out.append((N, "X_F", i, list(a), b - supports[("X_F", i)][N]))
    return out


def _propose(ctx: Any, rows: list, margin: float) -> np.ndarray | None:
    n, d, N = ctx.n, ctx.model.d, ctx.N
    A = ctx.model.A_K.float_centre()
    B = ctx.model.B_K.float_centre()
    K = np.array([[float(v) for v in r] for r in ctx.model.K])
    nx, nv = n * (N + 1), d * (N + 1)
    Aeq = np.zeros((n * (N + 1), nx + nv))
    beq = np.zeros(n * (N + 1))
    Aeq[:n, :n] = np.eye(n)
    beq[:n] = [float(v) for v in ctx.x0]
    for k in range(N):
        r = slice(n * (k + 1), n * (k + 2))
        Aeq[r, n * (k + 1): n * (k + 2)] = np.eye(n)
        Aeq[r, n * k: n * (k + 1)] = -A
        Aeq[r, nx + d * k: nx + d * (k + 1)] = -B
    Aub, bub = [], []
    for k, kind, _, a, b in rows:
        row = np.zeros(nx + nv)
        af = np.array([float(v) for v in a])
        if kind == "V":
            row[nx + d * k: nx + d * (k + 1)] = af
            row[n * k: n * (k + 1)] = af @ K
        else:
            row[n * k: n * (k + 1)] = af
        Aub.append(row)
        bub.append(float(b) - margin * (1.0 + abs(float(b))))
    res = linprog(np.zeros(nx + nv), A_ub=np.array(Aub) if Aub else None,
                  b_ub=np.array(bub) if bub else None, A_eq=Aeq, b_eq=beq,
                  bounds=[(None, None)] * (nx + nv), method="highs")
    if res.status != 0:
        return None
    return np.asarray(res.x[nx:], float).reshape(N + 1, d)


def check_plan(ctx: Any, rows: list, v: list) -> tuple | None:
    """The first violated constraint (k, kind, row) of plan ``v`` over the enclosure, or None."""
    AK, BK, K = ctx.model.A_K, ctx.model.B_K, ctx.model.K
    absK = mat_abs(K)
    xs = [(list(ctx.x0), [ZERO] * ctx.n)]
    for k in range(ctx.N):
        m1, r1 = AK.col_image(*xs[-1])
        m2, r2 = BK.col_image(v[k], [ZERO] * len(v[k]))
        xs.append(([a + b for a, b in zip(m1, m2, strict=True)],
                   [a + b for a, b in zip(r1, r2, strict=True)]))
    for k, kind, i, a, b in rows:
        xm, xr = xs[k]
        if kind == "V":
            um = [v[k][j] + dot(K[j], xm) for j in range(len(v[k]))]
            ur = [dot(absK[j], xr) for j in range(len(v[k]))]
            hi = dot(a, um) + dot([abs(t) for t in a], ur)
        else:
            hi = dot(a, xm) + dot([abs(t) for t in a], xr)
        if hi > b:
            return k, kind, i
    return None


def claim_mpc_initial_feasibility(ctx: Any, tube: dict, supports: dict) -> dict:
    kw = {"words": WORDS, "symbols": SYMBOLS, "depends_on": ["tube"],
          "trusted": ["the planner's problem is the one stated: the tightened constraints of "
                      "the tube claim with the terminal set X_F of the certificate"]}
    for i, (a, b) in enumerate(zip(ctx.X.H, ctx.X.b, strict=True)):
        if dot(a, ctx.x0) > b:
            return claim("mpc_initial_feasibility", status=ClaimStatus.FAILED, **kw,
                         evidence={"refutation": {"kind": "initial_state",
                                                  "violates": {"set": "X", "row": i}}},
                         method=f"the initial state violates row {i} of X_d ∩ S_x (E_0 = {{0}})")
    if ctx.X_F is None:
        return claim("mpc_initial_feasibility", status=ClaimStatus.INCONCLUSIVE, method="none", **kw,
                     remaining="there is no terminal set X_F, so the terminal constraint "
                               "x_N ∈ X_F ⊖ E_N is undefined")
    if tube["status"] != ClaimStatus.PROVED or not supports:
        return claim("mpc_initial_feasibility", status=ClaimStatus.INCONCLUSIVE, method="none", **kw,
                     remaining="the tube supports are not proved, so the tightened constraints "
                               "are not defined")
    rows = _rows(ctx, supports)
    for margin in (1e-6, 1e-9, 0.0):
        plan = _propose(ctx, rows, margin)
        if plan is None:
            continue
        v = [[dyadic(float(x), 52) for x in row] for row in plan]
        bad = check_plan(ctx, rows, v)
        if bad is None:
            return claim("mpc_initial_feasibility", status=ClaimStatus.PROVED, **kw,
                         evidence={"inputs": [[qs(x) for x in row] for row in v]},
                         method=f"LP (HiGHS) with constraints tightened by {margin:g} relative, "
                                "inputs rounded to dyadic rationals, predicted states checked "
                                "exactly as balls over the enclosure of A_K, B_K")
        logger.info("plan with margin %g violates %s after rounding", margin, bad)
    return claim("mpc_initial_feasibility", status=ClaimStatus.INCONCLUSIVE, method="LP (HiGHS)", **kw,
                 remaining="no plan was found whose exact check passes: the FTOCP looks "
                           "infeasible (or only marginally feasible) at the initial state in "
                           "floating point; no exact refutation of that kind is available")


