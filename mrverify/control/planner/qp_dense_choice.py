"""Which solver takes a planner's QP: ``solver="auto" | "clarabel" | "daqp"``.

``"clarabel"`` is the sparse QP of :mod:`mrverify.control.planner._qp_mpc` on Clarabel;
``"daqp"`` the condensed QP of :mod:`mrverify.control.planner.qp_dense` on DAQP, with
Clarabel whenever DAQP's answer is not used; ``"auto"`` is ``"daqp"`` when the
``daqp`` package is importable (extra ``fast``) and :func:`~mrverify.control.planner.qp_dense.dense_fit`
accepts the QP for it, else ``"clarabel"``, the reason logged at info.
"""

from __future__ import annotations

import logging

from mrverify.control.planner._qp_mpc import ClarabelMpcQp, CvxpyMpcQp, MpcWeights, make_qp
from mrverify.control.planner.mpc_sets import MpcSets
from mrverify.control.planner.qp_dense import DenseMpcQp, dense_fit

__all__ = ["SOLVERS", "daqp_installed", "make_planner_qp"]

logger = logging.getLogger(__name__)

SOLVERS = ("auto", "clarabel", "daqp")


def daqp_installed() -> bool:
    """True when the ``daqp`` package can be imported (extra ``fast``)."""
    try:
        import daqp  # noqa: F401
    except ImportError:
        return False
    return True


def make_planner_qp(backend: str, solver: str, sets: MpcSets, weights: MpcWeights
                    ) -> DenseMpcQp | ClarabelMpcQp | CvxpyMpcQp:
    """The FTOCP of a planner: ``backend`` ``"clarabel"`` (direct) or ``"cvxpy"``, and ``solver``.

    ``solver="clarabel"`` is the sparse QP on Clarabel; ``"daqp"`` the condensed
    QP on DAQP (:class:`DenseMpcQp`, Clarabel when DAQP's answer is not used);
    ``"auto"`` is ``"daqp"`` when ``daqp`` is importable and :func:`dense_fit`
    accepts the QP, else ``"clarabel"``. The cvxpy backend solves with Clarabel
    through cvxpy and takes ``"auto"`` or ``"clarabel"`` only.

    Raises
    ------
    ValueError
        On an unknown ``backend`` or ``solver``, ``solver="daqp"`` with the cvxpy
        backend, or ``"daqp"`` for a QP :func:`dense_fit` rejects.
    ImportError
        ``solver="daqp"`` without the ``daqp`` package (extra ``fast``).
    """
    if solver not in SOLVERS:
        raise ValueError(f"unknown MPC solver {solver!r}; accepted: {', '.join(SOLVERS)}")
    if backend == "cvxpy":
        if solver == "daqp":
            raise ValueError("solver='daqp' needs backend='clarabel' (the cvxpy backend is "
                             "the cross-check through cvxpy and Clarabel)")
        return make_qp("cvxpy", sets, weights)
    elif backend != "clarabel":
        return make_qp(backend, sets, weights)  # raises with the accepted backends
    if solver == "clarabel":
        return ClarabelMpcQp(sets, weights)
    elif solver == "daqp":
        return DenseMpcQp(sets, weights)
    elif not daqp_installed():
        logger.info("daqp not importable (a dependency of mrverify): the MPC QP is solved by "
                    "Clarabel")
        return ClarabelMpcQp(sets, weights)
    clar = ClarabelMpcQp(sets, weights)
    fits, why = dense_fit(clar.data, sets, auto=True)
    if not fits:
        logger.info("MPC QP solved by Clarabel: %s", why)
        return clar
    return DenseMpcQp(sets, weights, fallback=clar)
