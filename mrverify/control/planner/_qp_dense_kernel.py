"""The arithmetic around one DAQP solve of :mod:`mrverify.control.planner.qp_dense`, one copy.

:func:`data` (the linear term, the bounds and the rows on ``x_0`` alone from the
start) and :func:`recheck` (the products the plan's recheck and result are made
of) are plain numpy. :func:`kernels` returns them compiled by numba when it is
installed (the ``fast`` extra), which takes a planner call's numpy overhead,
most of its time, from about 20 us to 5 us; the compiled functions are the
same code, their products are the same BLAS calls, and the tests run both.
"""

from __future__ import annotations

import functools
import logging

import numpy as np

__all__ = ["data", "kernels", "recheck"]

logger = logging.getLogger(__name__)


def data(x0: np.ndarray, FE: np.ndarray, fb0: np.ndarray, Ec: np.ndarray, bc: np.ndarray,
         nV: int):
    """``(f, bu, worst)``: ``FE x0 + fb0`` split after ``nV`` entries, and the largest
    ``Ec x0 - bc`` (``-inf`` without such rows; NaN propagates)."""
    fb = FE @ x0 + fb0
    worst = -np.inf
    if bc.shape[0]:
        worst = np.max(Ec @ x0 - bc)
    return fb[:nV], fb[nV:], worst


def recheck(V: np.ndarray, lam: np.ndarray, f: np.ndarray, bu: np.ndarray, x0: np.ndarray,
            HG: np.ndarray, Gt: np.ndarray, W2: np.ndarray, w: np.ndarray, Su: np.ndarray,
            Sx: np.ndarray):
    """The products of a DAQP answer's recheck and result (NaN propagates).

    Returns ``(min_slack, stat, dual, comp, quad, HV, slack, GtL, X)``: the smallest
    ``bu - G V``, the largest ``|H V + f + G' lam|``, ``-min(lam)``, the largest
    ``|lam * (bu - G V)|``, ``x0' (W2 x0 + w)``, then ``H V``, ``bu - G V``, ``G' lam``
    and the predicted states ``Su V + Sx x0`` (flat).
    """
    nV = f.shape[0]
    HGV = HG @ V
    HV = HGV[:nV]
    slack = bu - HGV[nV:]
    GtL = Gt @ lam
    stat = np.max(np.abs(HV + f + GtL))
    dual = -np.min(lam)
    comp = np.max(np.abs(lam * slack))
    quad = x0 @ (W2 @ x0 + w)
    X = Su @ V + Sx @ x0
    return np.min(slack), stat, dual, comp, quad, HV, slack, GtL, X


@functools.cache
def kernels(compiled: bool = True):
    """``(data, recheck)``: compiled by numba when ``compiled`` and numba imports (cached on
    disk by numba; compiled here, on small arrays, so that a failure to compile or to cache
    falls back to numpy instead of failing a solve), else the numpy functions themselves."""
    if compiled:
        try:
            import numba
        except ImportError:
            logger.debug("numba not installed: the DAQP recheck runs in numpy")
        else:
            try:
                opts = dict(cache=True, nogil=True)
                fns = numba.njit(**opts)(data), numba.njit(**opts)(recheck)
                _warm(*fns)
                return fns
            except Exception as exc:  # noqa: BLE001 -- numpy computes the same
                logger.info("the DAQP recheck runs in numpy: numba could not compile or cache "
                            "it (%s: %s)", type(exc).__name__, exc)
    return data, recheck


def _warm(data_fn, recheck_fn) -> None:
    """Compile both for the planner's argument types (contiguous float64, an int)."""
    v1, m11 = np.zeros(1), np.zeros((1, 1))
    data_fn(v1, np.zeros((2, 1)), np.zeros(2), np.zeros((0, 1)), np.zeros(0), 1)
    data_fn(v1, np.zeros((2, 1)), np.zeros(2), m11, v1, 1)
    recheck_fn(v1, v1, v1, v1, v1, np.zeros((2, 1)), m11, m11, v1, m11, m11)
