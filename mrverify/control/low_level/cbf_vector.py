"""The one-input CLF-CBF QP in closed form over arrays of trials (the batched simulator's form).

The rows are the very code object :func:`~mrverify.control.low_level.lie.compile_rows`
generates for the scalar controller, re-bound to numpy functions
(:func:`~mrverify.control.low_level.lie.vectorise_scalar_code`); the QP is the closed
form of :mod:`mrverify.control.low_level.cbf_closed_form` written over arrays
(interval, clip). A trial whose QP is not feasible there (infeasible, non-finite) is
solved by the controller's own scalar ``solve_flat``, so its fallback is the
single-trial one exactly.
"""

from __future__ import annotations

import numpy as np

from mrverify.control.low_level.cbf_closed_form import interval
from mrverify.control.low_level.lie import compile_rows, vectorise_scalar_code

__all__ = ["VectorClosedForm"]


class VectorClosedForm:
    """``f(cols, lanes) -> (u (B, 1), gamma (B,), code (B,))`` of a closed-form CbfQp.

    Examples
    --------
    >>> from mrverify.control.low_level.cbf_qp import CbfQp
    >>> from mrverify.design import load_embedded
    >>> low = CbfQp.from_design(load_embedded())
    >>> cols = tuple(np.zeros(3) for _ in range(9))
    >>> u, gamma, code = VectorClosedForm(low)(cols, np.arange(3))
    >>> u.shape, code.tolist()
    ((3, 1), [0, 0, 0])
    """

    def __init__(self, low_level) -> None:
        self.scalar = low_level.solve_flat
        self.m, self.c1 = low_level.m, low_level.c1
        self.ev = vectorise_scalar_code(compile_rows(low_level.rows))
        lo, hi, _ = interval(list(zip(low_level.A_U[:, 0].tolist(), low_level.b_U.tolist(),
                                      strict=True)))
        self.ulo, self.uhi = lo, hi

    def __call__(self, cols: tuple, lanes: np.ndarray):
        B = lanes.size
        with np.errstate(all="ignore"):
            vals = np.array(np.broadcast_arrays(*self.ev(*cols)), dtype=float).reshape(-1, B)
            a_V, b_V = vals[0], vals[1]
            lo, hi = np.full(B, self.ulo), np.full(B, self.uhi)
            ok = np.isfinite(vals.sum(axis=0))
            for i in range(self.m):
                a, b = vals[2 + 2 * i], vals[3 + 2 * i]
                r = b / a
                hi = np.where(a > 0.0, np.minimum(hi, r), hi)
                lo = np.where(a < 0.0, np.maximum(lo, r), lo)
                ok &= ~((a == 0.0) & (b < 0.0))
            ok &= lo <= hi
            u0 = self.c1 * a_V * np.minimum(b_V, 0.0) / (1.0 + self.c1 * a_V * a_V)
            u = np.minimum(np.maximum(u0, lo), hi)
            gamma = np.maximum(0.0, a_V * u - b_V)
        code = np.zeros(B, dtype=int)
        for j in np.flatnonzero(~ok):
            uj, gj, cj = self.scalar(tuple(float(c[j]) for c in cols))
            u[j], gamma[j], code[j] = uj[0], gj, cj
        return u[:, None], gamma, code
