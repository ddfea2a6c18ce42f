"""Terminal set for Assumption 3: the maximal robust positive invariant (RPI) set.

System ``x+ = A_K x + w``, ``w ∈ W`` (paper convention, see
:mod:`mrverify.tube.discretise`).  Every set returned is *verified*: the
maximal RPI set is computed for ``W`` inflated by ``tol`` and then proved
invariant for ``W`` with LP duals re-solved exactly in rationals (see
:mod:`mrverify.tube.mrpi` for the minimal-RPI outer approximation).  When no set
is produced the result says why, naming the eigenvalue, the mode and the
constraint rows.

Cases when ``A_K`` is not Schur (eigenvalues ``|λ| >= 1``):

(a) the modes are unobservable from the constraint rows (their coordinates have
    exactly zero columns in ``F`` and do not drive the other states): the
    maximal RPI set of the observable part is computed and returned as a
    cylinder, ``bounded=False`` (Segway Example 1: only ``|K x| <= 20``, the
    position integrator is invisible to it);
(b) a real ``λ``, ``|λ| >= 1``, whose left eigenvector ``l`` is bounded on both
    sides by ``X`` and excited by ``W`` (``h(W,l) + h(W,-l) > 0``): no nonempty
    RPI set exists inside ``X`` (status ``"empty"``; published-code Segway:
    ``|p| <= 10`` and the position error half-width 0.2);
(c) otherwise: ``"unbounded-mode"``, inconclusive (e.g. an unobservable mode
    that is not aligned with coordinate axes: the float Kalman decomposition is
    reported, but a cylinder along it could only be invariant in exact arithmetic).

With ``A_K`` Schur (on the observable part), ``"empty"`` is returned only with a
Farkas certificate re-checked in rationals (rows ``F_i A^j`` recomputed exactly,
disturbance supports bounded from below by points of ``W``); a floating-point
emptiness that cannot be certified is ``"unverified"``.
``"suspected-not-finitely-determined"`` means: no convergence within
``max_iter`` while the floating-point margins of ``X ⊖ F_t`` shrink to
``10 tol``; that suggests, but does not prove, that the minimal RPI set touches
the boundary of ``X`` (a float margin decides nothing a user reads as proved);
``"iteration-limit"`` otherwise. Statuses are the values of
:class:`mrverify.errors.SetResult` (:attr:`RPIResult.result`).  ``X`` is used through its inner
H-representation (equal to ``X`` for a polytope given by inequalities).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

import numpy as np
from scipy.optimize import linprog

from mrverify.errors import SetError, SetResult
from mrverify.exact import to_fractions
from mrverify.sets import Polytope
from mrverify.sets.core import U, sub_down
from mrverify.sets.core.outcomes import LINPROG_INFEASIBLE, LINPROG_OPTIMAL, LINPROG_UNBOUNDED
from mrverify.tube._arrays import as_square, inner_hrep, product_error
from mrverify.tube._certify import HPolyCert, SupportOracle, nonneg_null

__all__ = ["RPIResult", "maximal_rpi"]

logger = logging.getLogger(__name__)
#: The statuses :func:`maximal_rpi` returns (values of :class:`~mrverify.errors.SetResult`).
STATUSES = tuple(r.value for r in (
    SetResult.CONVERGED, SetResult.EMPTY, SetResult.UNBOUNDED_MODE,
    SetResult.SUSPECTED_NOT_FINITELY_DETERMINED, SetResult.ITERATION_LIMIT, SetResult.UNVERIFIED))


@dataclass(frozen=True)
class RPIResult:
    """Outcome of :func:`maximal_rpi`.

    Attributes
    ----------
    status : str
        One of :data:`STATUSES`: ``"converged"``, ``"empty"``, ``"unbounded-mode"``,
        ``"suspected-not-finitely-determined"``, ``"iteration-limit"``, ``"unverified"``.
    set : Polytope or None
        The verified RPI set (only when ``status == "converged"``).
    iterations : int
    bounded : bool
    reason : str
    modes : tuple of dict
        Eigenvalues with ``|λ| >= 1``: ``eigenvalue``, ``right``, ``left``, ``observable``.
    rows : tuple of int
        Constraint rows of ``X`` named by the reason (case (b)).
    """

    status: str
    set: Polytope | None
    iterations: int
    bounded: bool
    reason: str
    modes: tuple = field(default=())
    rows: tuple = field(default=())

    def __post_init__(self) -> None:
        if self.status not in STATUSES:
            raise SetError(f"RPIResult status must be one of {', '.join(STATUSES)}; "
                             f"got {self.status!r}")

    @property
    def result(self) -> SetResult:
        """The status as a :class:`~mrverify.errors.SetResult`."""
        return SetResult(self.status)


def _modes(A: np.ndarray) -> list[dict]:
    lam, Vr = np.linalg.eig(A)
    lamL, Vl = np.linalg.eig(A.T)
    out = []
    for i in np.flatnonzero(np.abs(lam) >= 1 - 1e-9):
        j = int(np.argmin(np.abs(lamL - lam[i])))
        r, l_ = Vr[:, i], Vl[:, j]
        if abs(lam[i].imag) <= 1e-12 * max(1.0, abs(lam[i])):
            r, l_ = np.real(r) / np.max(np.abs(r)), np.real(l_) / np.max(np.abs(l_))
        out.append({"eigenvalue": complex(lam[i]), "right": r, "left": l_})
    return out


def _unobservable_coords(A: np.ndarray, F: np.ndarray) -> np.ndarray:
    """Largest coordinate set ``J`` with ``F[:, J] == 0`` and ``A[notJ, J] == 0`` (exactly)."""
    J = set(np.flatnonzero(np.all(F == 0, axis=0)).tolist())
    changed = True
    while changed:
        changed = False
        for j in sorted(J):
            if any(A[i, j] != 0 for i in range(A.shape[0]) if i not in J):
                J.discard(j)
                changed = True
    return np.array(sorted(J), dtype=int)


def _names(v: np.ndarray, names: list[str]) -> str:
    v = np.real_if_close(v)
    return "[" + ", ".join(f"{n}: {x:.4g}" for n, x in zip(names, v, strict=True)
                           if abs(x) > 1e-9) + "]"


def _lp_rows(H: np.ndarray, k: np.ndarray, c: np.ndarray) -> tuple[float, tuple]:
    res = linprog(-c, A_ub=H, b_ub=k, bounds=[(None, None)] * H.shape[1], method="highs")
    if res.status != LINPROG_OPTIMAL:
        return (np.inf if res.status == LINPROG_UNBOUNDED else -np.inf), ()
    y = -np.asarray(res.ineqlin.marginals)
    return -res.fun, tuple(int(i) for i in np.flatnonzero(y > 1e-9 * max(1.0, y.max())))


def maximal_rpi(A_K: Any, W: Any, X: Polytope, *, max_iter: int = 200, tol: float = 1e-9,
                state_names: list[str] | None = None) -> RPIResult:
    """Maximal robust positive invariant set of ``x+ = A_K x + w`` inside ``X``.

    ``O = {x : F A_K^j x <= g - Σ_{i<j} h(W, (F A_K^i)')}``, ``j = 0..t``, stopping
    at the first ``t`` whose new rows are all redundant (LP).

    Parameters
    ----------
    A_K : array_like (n, n)
    W : Polytope or Ellipsoid
    X : Polytope
        Constraints ``{F x <= g}``; pass ``X_d ∩ S_x ∩ {x : K x ∈ V}``.
    max_iter : int
    tol : float
        Relative inflation of ``W`` used in the computation so that the result
        is provably invariant for ``W`` despite rounding.
    state_names : list of str, optional
        Used in the reasons.

    Examples
    --------
    >>> from mrverify.sets import Polytope
    >>> X = Polytope.from_box(lower=[-3.0], upper=[3.0])
    >>> W = Polytope.from_box(lower=[-1.0], upper=[1.0])
    >>> r = maximal_rpi([[0.5]], W, X)
    >>> r.status, r.bounded, float(r.set.support(np.array([1.0])))
    ('converged', True, 3.0)
    """
    A = as_square(A_K, "A_K")
    n = A.shape[0]
    if X.dim != n:
        raise SetError(f"X must have dimension {n}, got {X.dim}")
    names = state_names or [f"x{i}" for i in range(n)]
    if len(names) != n:
        raise SetError(f"state_names must have {n} entries, got {len(names)}")
    if int(max_iter) < 1:
        raise SetError(f"max_iter must be >= 1, got {max_iter!r}")
    oracle = SupportOracle(W, n)
    F, g = inner_hrep(X)             # {F x <= g} ⊆ X (equal for an H-polytope)
    modes = _modes(A)
    if np.any(np.isneginf(g)):
        return RPIResult(SetResult.UNVERIFIED.value, None, 0, False, "the inner H-representation of X is not "
                         "certified (right-hand side -inf); no set computed", tuple(modes))
    keep = np.isfinite(g)                # +inf rows constrain nothing
    F, g = F[keep], g[keep]
    if F.shape[0] == 0:
        return RPIResult(SetResult.CONVERGED.value, Polytope.universe(n), 0, False,
                         "X = R^n is itself robust positive invariant", tuple(modes))
    J = _unobservable_coords(A, F)
    o = np.setdiff1d(np.arange(n), J)
    P = np.eye(n)[o]                      # x_o = P x (exact selection)
    for m in modes:
        m["observable"] = bool(np.any(np.abs(m["right"][o]) > 1e-9))
    note = ""
    if J.size:
        hidden = [m for m in modes if not m["observable"]]
        note = (f" The set is a cylinder, unbounded along {[names[j] for j in J]}: these "
                f"coordinates have zero columns in the constraint rows and do not drive the "
                f"others" + (", and carry the mode(s) " + "; ".join(
                    f"λ = {m['eigenvalue'].real:.6g} along {_names(m['right'], names)}"
                    for m in hidden) if hidden else "") + ".")
    Ao = A[np.ix_(o, o)]
    if np.max(np.abs(np.linalg.eigvals(Ao))) >= 1 - 1e-12:
        res = _diagnose(A, oracle, F, g, [m for m in modes if m["observable"]], names, modes)
    else:
        res = _iterate(Ao, P, oracle, F[:, o], g, max_iter, tol, note, tuple(modes), names)
    logger.debug("maximal_rpi: %s after %d iterations: %s", res.status, res.iterations,
                res.reason[:120])
    return res


def _diagnose(A, oracle, F, g, modes, names, all_modes) -> RPIResult:
    cert = HPolyCert(F, g)
    R = cert.radius()
    for m in modes:
        lam = m["eigenvalue"]
        if abs(lam.imag) > 1e-12 * max(1.0, abs(lam)):
            continue
        lam_hat = float(np.sign(lam.real) * max(1.0, abs(lam.real)))
        l_ = m["left"]
        hi, hi_rows = cert.upper(l_), _lp_rows(F, g, l_)[1]
        lo, lo_rows = cert.upper(-l_), _lp_rows(F, g, -l_)[1]
        if not (np.isfinite(hi) and np.isfinite(lo)):
            continue
        lq = to_fractions(l_)[0]
        delta = [sum((Fraction(A[i, j]) * lq[i] for i in range(len(lq))), Fraction(0))
                 - Fraction(lam_hat) * lq[j] for j in range(len(lq))]
        if any(d != 0 and not np.isfinite(R[j]) for j, d in enumerate(delta)):
            continue
        eta = float(sum((abs(d) * Fraction(R[j]) for j, d in enumerate(delta) if d), Fraction(0)))
        eta = eta * (1 + 4 * U) + 1e-300
        excite = oracle.lower(np.vstack([l_, -l_])).sum()
        if excite > 2 * eta:
            rows = tuple(sorted(set(hi_rows) | set(lo_rows)))
            reason = (f"no nonempty robust positive invariant set exists inside X: A_K has the "
                      f"real eigenvalue λ = {lam.real:.6g} (|λ| >= 1) with mode (right "
                      f"eigenvector) {_names(m['right'], names)} and left eigenvector l = "
                      f"{_names(l_, names)}; the constraint rows {list(rows)} bound l'x to "
                      f"[{-lo:.6g}, {hi:.6g}], while each step W can move l'x by up to "
                      f"{oracle.value(l_[None])[0]:.6g} (h(W,l) + h(W,-l) >= {excite:.6g} > 0), "
                      f"so l'x_k can be driven arbitrarily far (by about k·h(W,l)) and leaves X "
                      f"(the residual of the float eigenvector is accounted for: {2 * eta:.2g})")
            return RPIResult(SetResult.EMPTY.value, None, 0, False, reason, tuple(all_modes), rows)
    desc = "; ".join(f"λ = {m['eigenvalue']:.6g} along {_names(m['right'], names)}" for m in modes)
    # float Kalman decomposition: which of these modes the rows F see at all
    Ob = np.vstack([F @ np.linalg.matrix_power(A, j) for j in range(A.shape[0])])
    sv = np.linalg.svd(Ob, compute_uv=False)
    rank = int(np.sum(sv > 1e-9 * max(1.0, sv[0])))
    hidden = [f"{m['eigenvalue']:.6g}" for m in modes
              if np.linalg.norm(Ob @ m["right"]) <= 1e-9 * max(1.0, sv[0])]
    extra = (f"; numerically unobservable from F (observability rank {rank} of {A.shape[0]}): "
             f"λ = {', '.join(hidden)}, but not along coordinate axes exactly, so an unbounded "
             f"cylinder could be proved invariant only in exact arithmetic" if hidden else
             f"; observability rank {rank} of {A.shape[0]}")
    return RPIResult(SetResult.UNBOUNDED_MODE.value, None, 0, False,
                     f"inconclusive: A_K has observable eigenvalue(s) with |λ| >= 1 ({desc}) that "
                     f"are not both bounded by X and excited by W in a way that proves emptiness"
                     f"{extra}; no invariant set was computed", tuple(all_modes))


def _iterate(Ao, P, oracle, Fo, g, max_iter, tol, note, modes, names) -> RPIResult:
    """The recursion in the observable coordinates; ``origin[r] = (row of X, power j)``."""
    no = Ao.shape[0]
    H, k = Fo.copy(), g.copy()
    origin = [(i, 0) for i in range(Fo.shape[0])]
    rows, rhs = Fo.copy(), g.copy()
    for t in range(1, int(max_iter) + 1):
        lift = rows @ P
        # W inflated by tol: the result is then invariant with slack, proved in _finish
        wsup = oracle.upper(lift) + tol * (1.0 + np.abs(g)) * np.any(lift != 0, axis=1)
        rhs = sub_down(rhs, wsup)
        rows = rows @ Ao
        new, new_vals = [], {}
        for i in range(rows.shape[0]):
            val, _ = _lp_rows(H, k, rows[i]) if np.any(rows[i]) else (0.0, ())
            if val == -np.inf or val > rhs[i] - 1e-12 * (1 + abs(rhs[i])):
                new.append(i)
                new_vals[i] = val
        if not new:
            return _finish(Ao, P, oracle, H, k, t, note, modes)
        if all(v <= rhs[i] + 1e2 * tol * (1 + abs(rhs[i])) for i, v in new_vals.items()):
            done = _finish(Ao, P, oracle, H, k, t, note, modes)   # exact RPI, tight rows
            if done.result is SetResult.CONVERGED:
                return done
        H, k = np.vstack([H, rows[new]]), np.r_[k, rhs[new]]
        origin += [(i, t) for i in new]
        if linprog(np.zeros(no), A_ub=H, b_ub=k, bounds=[(None, None)] * no,
                   method="highs").status == LINPROG_INFEASIBLE:
            return _empty_at(t, Ao, P, oracle, Fo, g, H, k, origin, modes, names)
    margin = np.min(rhs / (1.0 + np.abs(g)))
    if margin <= 10 * tol:
        return RPIResult(SetResult.SUSPECTED_NOT_FINITELY_DETERMINED.value, None, int(max_iter),
                         False,
                         f"no convergence in {max_iter} iterations, and the floating-point "
                         f"constraint margins of X ⊖ F_t shrank to {margin:.3g} (relative). "
                         f"This suggests, without proving it, that the minimal RPI set touches "
                         f"the boundary of X, in which case O_∞ need not be finitely determined; "
                         f"no set returned", modes)
    return RPIResult(SetResult.ITERATION_LIMIT.value, None, int(max_iter), False,
                     f"the new constraint rows were still not redundant after {max_iter} "
                     f"iterations ({H.shape[0]} rows); no set returned", modes)


def _exact_row(Fo, Ao_q, P, Vin, i, j) -> tuple[list, Fraction]:
    """Exact row ``F_i A^j`` and ``-Σ_{t<j} h_low(W, (F_i A^t)')`` in rationals.

    ``h_low`` is the maximum over vertices that lie in ``W`` exactly, a lower bound,
    so ``g_i`` plus the second output bounds the exact right-hand side from above.
    """
    cols = [int(c) for c in np.argmax(P, axis=1)]      # x_o = P x selects these coordinates
    Vq = [[Fraction(v[c]) for c in cols] for v in Vin]
    q = to_fractions(Fo[i])[0]
    acc = Fraction(0)
    for _ in range(j):
        acc -= max(sum((a * b for a, b in zip(q, v, strict=True) if a), Fraction(0)) for v in Vq)
        q = [sum((q[r] * Ao_q[r][c] for r in range(len(q)) if q[r]), Fraction(0))
             for c in range(len(q))]
    return q, acc


def _empty_at(t, Ao, P, oracle, Fo, g, H, k, origin, modes, names) -> RPIResult:
    """Certify that the *exact* ``O_t`` is empty: Farkas ``y >= 0``, ``y'Q = 0``, ``y'r < 0``.

    An LP on the float rows picks the support of ``y``; the rows ``Q = F_i A^j`` and
    right-hand sides are then recomputed in rationals and ``y`` is re-solved exactly
    in the null space of ``Q'``.
    """
    m, no = H.shape
    res = linprog(k, A_eq=np.vstack([H.T, np.ones((1, m))]), b_eq=np.r_[np.zeros(no), 1.0],
                  bounds=[(0, None)] * m, method="highs")
    Vin = oracle.inside_vertices()
    if res.status == LINPROG_OPTIMAL and res.fun < 0 and len(Vin):
        S = [int(s) for s in np.flatnonzero(res.x > 1e-9)]
        Ao_q = to_fractions(Ao)
        exact = [_exact_row(Fo, Ao_q, P, Vin, *origin[s]) for s in S]
        rhs = [g_i for _, g_i in exact]
        rhs = [Fraction(g[origin[s][0]]) + r for s, r in zip(S, rhs, strict=True)]
        y = nonneg_null(([q for q, _ in exact]), [float(res.x[s]) for s in S])
        if y is not None and sum((a * b for a, b in zip(y, rhs, strict=True)), Fraction(0)) < 0:
            used = sorted({origin[s][0] for s in S})
            steps = sorted({origin[s][1] for s in S})
            return RPIResult(SetResult.EMPTY.value, None, t, False,
                             f"no robust positive invariant set exists inside X: the rows "
                             f"{used} of X, pushed through A_K^j (j in {steps}) and tightened by "
                             f"the worst-case disturbance, are inconsistent (e.g. the minimal "
                             f"RPI set is wider than X along them); certified by a Farkas "
                             f"multiplier checked in exact arithmetic", modes, tuple(used))
    return RPIResult(SetResult.UNVERIFIED.value, None, t, False,
                     f"O_{t} became empty in floating point, but emptiness could not be certified "
                     f"in exact arithmetic; no set returned", modes)


def _finish(Ao, P, oracle, H, k, t, note, modes) -> RPIResult:
    """Prove ``H(A_o x + P w) <= k`` on ``{H x <= k}`` with exact LP certificates."""
    cert = HPolyCert(H, k)
    C = H @ Ao
    E = product_error(H, Ao, C)
    up1, up2 = cert.uppers(C, E), oracle.upper_exact(H @ P)
    ok = np.array([Fraction(a) + Fraction(b) <= Fraction(c) if np.isfinite(a + b) else False
                   for a, b, c in zip(up1, up2, k, strict=True)])
    full = Polytope(H @ P, k)
    bounded = bool(np.all(np.isfinite(cert.radius()))) and P.shape[0] == P.shape[1]
    if not np.all(ok):
        bad = np.flatnonzero(~ok).tolist()
        return RPIResult(SetResult.UNVERIFIED.value, None, t, bounded,
                         f"converged after {t} iterations but invariance could not be proved "
                         f"for rows {bad[:10]} (certified bound exceeds the right-hand side)",
                         modes, tuple(bad))
    return RPIResult(SetResult.CONVERGED.value, full, t, bounded,
                     f"converged after {t} iterations ({H.shape[0]} rows); robust invariance "
                     f"proved with exact LP certificates." + note, modes)
