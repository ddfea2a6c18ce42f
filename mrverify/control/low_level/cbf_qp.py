"""The low-level controller: the CLF-CBF QP of Rosolia & Ames, eq. (CLF-CBF-QP).

With ``z = (x, x_bar)``, ``e = x - x_bar`` and ``V(z) = e' Q_v e``:

    min_{u in U, gamma}  |u|^2 + c1 gamma^2
    s.t.  dV/dz     (f^a + g^a (v + u)) <= -c2 V + gamma
          dh_x/dx   (f + g (v + u))     >= -alpha_x h_x        (if the design has h_x)
          dh_e/dz   (f^a + g^a (v + u)) >= -alpha_e h_e

(the class-K functions are linear, ``alpha(h) = alpha h``). With the design's
``low_level.sampled_data_margin`` nu every CBF row's right-hand side is
``-alpha h + nu`` (the zero-order hold; :func:`mrverify.control.low_level.lie.derive_rows`). The Lie
derivatives are derived once (:mod:`mrverify.control.low_level.lie`) and compiled into
one scalar evaluator. With one input the QP is solved exactly in closed form
(:mod:`mrverify.control.low_level.cbf_closed_form`); with several, by OSQP set up once
(:mod:`mrverify.control.low_level.cbf_osqp`).

Infeasibility is never hidden: the result has ``ok=False``,
``status="infeasible"`` and ``u`` is the least-violation input (the smallest
common relaxation of the CBF rows, with U kept). The authors' published code
skipped the QP and applied u = 0 whenever V <= 1e-4 or h_e >= 1 - 1e-4; that
shortcut is not part of the paper's controller and is not done here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from mrverify.control.low_level.cbf_closed_form import interval, least_violation, solve_1d
from mrverify.control.low_level.cbf_osqp import OsqpCbf
from mrverify.control.low_level.lie import QpRows, compile_rows, derive_rows
from mrverify.control.low_level.protocol import KernelForm, LowLevelResult, status_code
from mrverify.design.schema import Design
from mrverify.errors import LowLevelStatus, UnsupportedDesign

__all__ = ["CbfQp", "QpData"]

#: The codes :meth:`CbfQp.solve_flat` returns: positions in :class:`~mrverify.errors.LowLevelStatus`.
OPTIMAL, INFEASIBLE, NONFINITE, SOLVER_ERROR = (status_code(s) for s in (
    LowLevelStatus.OPTIMAL, LowLevelStatus.INFEASIBLE, LowLevelStatus.NONFINITE,
    LowLevelStatus.SOLVER_ERROR))
_STATUS = tuple(LowLevelStatus)


@dataclass(frozen=True)
class QpData:
    """The numeric QP at one ``(x, x_bar, v)``: CLF row, hard rows, U, c1 and values."""

    a_V: np.ndarray
    b_V: float
    A_hard: np.ndarray
    b_hard: np.ndarray
    names: tuple[str, ...]
    A_U: np.ndarray
    b_U: np.ndarray
    c1: float
    V: float
    h_e: float
    h_x: float | None

    def cost(self, u: np.ndarray, gamma: float) -> float:
        """``|u|^2 + c1 gamma^2``."""
        u = np.asarray(u, dtype=float)
        return float(u @ u + self.c1 * gamma**2)


class CbfQp:
    """CLF-CBF QP low-level controller ``u = pi^u(x, x_bar, v)``.

    Build it with :meth:`from_design`. :meth:`solve` follows the
    :class:`~mrverify.control.low_level.protocol.LowLevel` protocol; :meth:`solve_flat` is the
    allocation-free path the simulator uses (same numbers), :meth:`batch_solver` its form
    over arrays of trials (one input) and :meth:`kernel_form` what the compiled flow
    generates (one input).

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> qp = CbfQp.from_design(load_embedded())
    >>> r = qp.solve(np.array([0.0, 0.05, 0.0, 0.0]), np.zeros(4), np.array([1.0]))
    >>> r.ok, str(r.status), r.u.shape
    (True, 'optimal', (1,))
    """

    #: Properties 1-4: the planner's tube rests on this QP keeping e = x - x_bar in S_e.
    properties = ("property_1", "property_2", "property_3", "property_4")
    #: It has an error state e = x - x_bar (a campaign attacks e(0) and resets).
    error_state = True
    #: ``solve_flat((*x, *x_bar, *v)) -> (u, gamma, status code)``; codes are positions in
    #: :class:`~mrverify.errors.LowLevelStatus`.
    solve_flat: Callable[[Sequence[float]], tuple[tuple[float, ...], float, int]]

    def __init__(self, rows: QpRows, evaluator: Callable[..., Sequence[float]], *,
                 c1: float, A_U: np.ndarray, b_U: np.ndarray, solver: str) -> None:
        self.rows = rows
        self.n, self.d, self.m = len(rows.x), len(rows.v), len(rows.names)
        self.c1 = float(c1)
        self.A_U = np.array(A_U, dtype=float).reshape(-1, self.d)
        self.b_U = np.array(b_U, dtype=float).reshape(-1)
        self.solver = solver
        self.margin = rows.margin   # the sampled-data margin nu of the CBF rows
        self._eval = evaluator
        if solver == "closed_form":
            if self.d != 1:
                raise ValueError(f"solver 'closed_form' needs one input, the design has d = {self.d}")
            lo, hi, ok = interval(list(zip(self.A_U[:, 0].tolist(), self.b_U.tolist(), strict=True)))
            if not ok:
                raise ValueError(f"input set U is empty (rows A_U = {self.A_U.tolist()}, b_U = {self.b_U.tolist()})")
            self._ulo, self._uhi = lo, hi
            self.solve_flat = self._solve_closed_form
        elif solver == "osqp":
            self._osqp = OsqpCbf(self.d, self.m, self.A_U, self.b_U, self.c1)
            if not self._osqp.u_nonempty():
                raise ValueError(f"input set U is empty (rows A_U = {self.A_U.tolist()}, b_U = {self.b_U.tolist()})")
            self.solve_flat = self._solve_osqp
        else:
            raise ValueError(f"solver must be 'auto', 'closed_form' or 'osqp', got {solver!r}")

    @classmethod
    def from_design(cls, design: Design, *, solver: str = "auto", margin: float | None = None) -> CbfQp:
        """Derive, compile and set up the QP of ``design``.

        ``solver="auto"`` is the closed form for one input and OSQP otherwise.
        ``margin`` is the sampled-data margin nu of the CBF rows; None takes the
        design's ``low_level.sampled_data_margin``. For ``"auto"`` the caller passes
        the certified nu (the control floor does not import the certificate code).
        """
        if solver == "auto":
            solver = "closed_form" if design.d == 1 else "osqp"
        if margin is None:
            margin = design.low_level.sampled_data_margin
            if margin == "auto":
                raise UnsupportedDesign("low_level.sampled_data_margin",
                                        '"auto" needs the certified margin nu passed in (margin=...)')
        rows = derive_rows(design, float(margin))
        return cls(rows, compile_rows(rows), c1=design.low_level.c1,
                   A_U=design.U.A, b_U=design.U.b, solver=solver)

    def __repr__(self) -> str:
        return (f"CbfQp(n={self.n}, d={self.d}, hard rows={list(self.rows.names)}, "
                f"U rows={self.A_U.shape[0]}, solver={self.solver!r}, margin={self.margin:g})")

    # -- faster forms (the LowLevel protocol's optional capabilities) -------------------------
    def batch_solver(self):
        """The closed form over arrays of trials (:mod:`~mrverify.control.low_level.cbf_vector`),
        built once per controller; None for OSQP (the batched loop then solves trial by trial)."""
        if self.solver != "closed_form":
            return None
        vqp = self.__dict__.get("_batch")
        if vqp is None:
            from mrverify.control.low_level.cbf_vector import VectorClosedForm

            vqp = self._batch = VectorClosedForm(self)
        return vqp

    def kernel_form(self) -> tuple[KernelForm | None, str]:
        """``(KernelForm, "")`` for the one-input closed form, else ``(None, reason)``."""
        if self.solver != "closed_form":
            return None, (f"low level solver {self.solver!r} (d = {self.d}): only the "
                          "one-input closed form is compiled")
        return KernelForm(self.rows, self._eval, self.c1, self._ulo, self._uhi), ""

    # -- numeric data -------------------------------------------------------------------------
    def data(self, x: np.ndarray, xbar: np.ndarray, v: np.ndarray) -> QpData:
        """The QP's numeric data at ``(x, x_bar, v)`` (for checks and reference solvers)."""
        vals = self._eval(*self._args(x, xbar, v))
        d, m = self.d, self.m
        hard = np.array(vals[d + 1:d + 1 + m * (d + 1)], dtype=float).reshape(m, d + 1)
        tail = vals[d + 1 + m * (d + 1):]
        return QpData(a_V=np.array(vals[:d], dtype=float), b_V=float(vals[d]),
                      A_hard=hard[:, :d], b_hard=hard[:, d], names=self.rows.names,
                      A_U=self.A_U, b_U=self.b_U, c1=self.c1, V=float(tail[0]),
                      h_e=float(tail[1]), h_x=float(tail[2]) if len(tail) > 2 else None)

    def _args(self, x, xbar, v) -> tuple[float, ...]:
        x, xbar, v = (np.asarray(a, dtype=float).reshape(-1) for a in (x, xbar, v))
        for name, arr, size in (("x", x, self.n), ("xbar", xbar, self.n), ("v", v, self.d)):
            if arr.shape != (size,):
                raise ValueError(f"{name} must have shape ({size},), got {arr.shape}")
        return tuple(x.tolist() + xbar.tolist() + v.tolist())

    # -- solving ------------------------------------------------------------------------------
    def solve(self, x: np.ndarray, xbar: np.ndarray, v: np.ndarray) -> LowLevelResult:
        """Solve the QP at ``(x, x_bar, v)``; see the module docstring for the fallback."""
        args = self._args(x, xbar, v)
        start = time.perf_counter()
        u, gamma, code = self.solve_flat(args)
        elapsed = time.perf_counter() - start
        return LowLevelResult(u=np.array(u, dtype=float), gamma=float(gamma),
                              status=_STATUS[code], ok=code == OPTIMAL, solve_time=elapsed)

    def _solve_closed_form(self, args: Sequence[float]) -> tuple[tuple[float, ...], float, int]:
        """``(u, gamma, status code)`` from the flat arguments ``(*x, *x_bar, *v)``."""
        try:
            vals = self._eval(*args)
        except (ArithmeticError, ValueError):   # math-module overflow or domain error
            return (0.0,), math.nan, NONFINITE
        if not math.isfinite(sum(vals)):
            return (0.0,), math.nan, NONFINITE
        a_V, b_V = vals[0], vals[1]
        rows = [(vals[2 + 2 * i], vals[3 + 2 * i]) for i in range(self.m)]
        lo, hi, ok = interval(rows, self._ulo, self._uhi)
        if ok:
            u, gamma = solve_1d(a_V, b_V, self.c1, lo, hi)
            return (u,), gamma, OPTIMAL
        t, u_lv = least_violation(rows, self._ulo, self._uhi)
        lo, hi, ok = interval(rows, self._ulo, self._uhi, relax=t + 1e-12 * (1.0 + abs(t)))
        u = solve_1d(a_V, b_V, self.c1, lo, hi)[0] if ok else u_lv
        return (u,), max(0.0, a_V * u - b_V), INFEASIBLE

    def _solve_osqp(self, args: Sequence[float]) -> tuple[tuple[float, ...], float, int]:
        d, m = self.d, self.m
        try:
            vals = np.asarray(self._eval(*args), dtype=float)
        except (ArithmeticError, ValueError):
            return (0.0,) * d, math.nan, NONFINITE
        if not np.all(np.isfinite(vals)):
            return (0.0,) * d, math.nan, NONFINITE
        hard = vals[d + 1:d + 1 + m * (d + 1)].reshape(m, d + 1)
        u, gamma, status = self._osqp.solve(vals[:d], float(vals[d]), hard[:, :d], hard[:, d])
        code = {LowLevelStatus.OPTIMAL: OPTIMAL,
                LowLevelStatus.INFEASIBLE: INFEASIBLE}.get(status, SOLVER_ERROR)
        return tuple(u.tolist()), gamma, code
