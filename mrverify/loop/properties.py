"""Monitors of Properties 1-4 (Rosolia & Ames, Section III-B) along one run.

These are monitors of one simulated run: evidence, not proofs. They look at
the logged low-level samples (every ``dt``), at the left limits before each
reset and at the end, and at the reset states; the flow between samples is
not examined, and no other initial state, disturbance or plan is covered.
Proofs are the certificate's business (Theorem 1).

Margins are "how far inside" (negative = violated): ``h_x``, ``h_e`` as they
are, half-space rows as signed distances ``(b_i - a_i . p) / |a_i|`` to the
facet (:func:`~mrverify.loop.barriers.halfspace_margins`). A property passes
when its worst margin is ``>= -tol``.

* Property 1 (low-level safety): on the flow, ``x in X_c``, ``h_x(x) >= 0``
  (``x in S_x``, when the design has h_x) and ``u in U``. The inclusion
  ``S_x ⊆ X_c`` is a fact about sets, not about a run; it is not checked here.
* Property 2 (low-level tracking): on the flow, ``h_e(x - x_bar) >= 0``,
  including the left limits ``x^-(t_k) - x_bar^-(t_k)`` and the end.
* Property 3 (high-level safety): at every reset, ``x^+ in X_d``,
  ``h_x(x^+) >= 0`` and the planner's ``v in V``.
* Property 4 (high-level tracking): at every reset, ``e^+ = x^+ - x_bar^+ in
  S_e`` (``h_e(e^+) >= 0``; the paper's reset gives ``e^+ = 0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mrverify.design.schema import Design
from mrverify.loop.barriers import h_e_function, h_x_function, halfspace_margins
from mrverify.loop.trajectory import Trajectory

__all__ = ["PropertyResult", "monitor_properties", "DEFAULT_TOL"]

#: Default tolerance on margins (units of h and of distance in state/input space).
DEFAULT_TOL = 1e-6


@dataclass(frozen=True)
class PropertyResult:
    """Outcome of one monitor.

    Attributes
    ----------
    name : str
        ``"property_1"`` .. ``"property_4"``.
    statement : str
    passed : bool
        ``worst_margin >= -tolerance``.
    worst_margin : float
        ``inf`` when there is nothing to check (e.g. X_c = R^n and no h_x).
    t : float or None
        Time of the worst margin.
    index : int or None
        Sample index (Properties 1, 2) or reset index k (3, 4) of the worst margin.
    where : str
        Which constraint gave the worst margin.
    tolerance : float
    checked : int
        Number of points examined.
    """

    name: str
    statement: str
    passed: bool
    worst_margin: float
    t: float | None
    index: int | None
    where: str
    tolerance: float
    checked: int


def _worst(name: str, statement: str, tol: float, parts: list[tuple[str, np.ndarray, np.ndarray]],
           checked: int) -> PropertyResult:
    """``parts``: (label, margins (P,) or (P, r), times (P,)); the minimum over all."""
    best = (math.inf, None, None, "nothing to check")
    for label, margins, times in parts:
        if len(times) == 0 or np.size(margins) == 0:
            continue
        M = np.asarray(margins, dtype=float).reshape(len(times), -1)
        M = np.where(np.isnan(M), np.inf, M)
        i, r = np.unravel_index(int(np.argmin(M)), M.shape)
        if M[i, r] < best[0]:
            where = label if M.shape[1] == 1 else f"{label} row {r}"
            best = (float(M[i, r]), float(times[i]), int(i), where)
    margin, t, index, where = best
    return PropertyResult(name, statement, bool(margin >= -tol), margin, t, index, where, tol, checked)


def monitor_properties(traj: Trajectory, design: Design, *,
                       tol: float = DEFAULT_TOL) -> dict[str, PropertyResult]:
    """Check Properties 1-4 along ``traj`` (one run; see the module docstring).

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> from mrverify.control.base import PlanResult
    >>> from mrverify.loop.hybrid import simulate
    >>> class Hold:
    ...     period = 0.5
    ...     def plan(self, x, t):
    ...         return PlanResult(np.zeros(1), x.copy(), "optimal", True, 0.0, 0.0)
    >>> design = load_embedded()
    >>> res = monitor_properties(simulate(design, Hold(), duration=1.0), design)
    >>> res["property_2"].passed, res["property_4"].worst_margin
    (True, 1.0)
    """
    h_e, h_x = h_e_function(design), h_x_function(design)
    t = traj.t
    out: dict[str, PropertyResult] = {}

    parts = [("x in X_c", halfspace_margins(design.X_c, traj.x), t),
             ("u in U", halfspace_margins(design.U, traj.u), t)]
    if h_x is not None:
        parts.append(("h_x(x) >= 0", h_x(traj.x), t))
    out["property_1"] = _worst("property_1", "x(t) in S_x ⊆ X_c and u(t) in U on the flow "
                               "(at the low-level samples)", tol, parts, len(t))

    left = ~np.isnan(traj.h_e_minus)
    parts = [("h_e(x - x_bar) at sample", traj.h_e, t),
             ("h_e(x^- - x_bar^-) before reset", traj.h_e_minus[left], traj.plan_t[left]),
             ("h_e(x - x_bar) at the end", np.array([traj.h_e_end]), np.array([traj.t_end]))]
    out["property_2"] = _worst("property_2", "h_e(x(t) - x_bar(t)) >= 0 on the flow (samples, "
                               "left limits and end)", tol, parts, len(t) + int(left.sum()) + 1)

    tk = traj.plan_t
    parts = [("x^+ in X_d", halfspace_margins(design.X_d, traj.x_plus), tk),
             ("v in V", halfspace_margins(design.V, traj.v_plan), tk)]
    if h_x is not None:
        parts.append(("h_x(x^+) >= 0", h_x(traj.x_plus), tk))
    out["property_3"] = _worst("property_3", "x^+(t_k) in X_d ∩ S_x and v(t_k) in V at every reset",
                               tol, parts, len(tk))

    e_plus = traj.x_plus - traj.xbar_plus
    res4 = _worst("property_4", "e^+(t_k) = x^+ - x_bar^+ in S_e at every reset",
                  tol, [("h_e(e^+)", h_e(e_plus), tk)], len(tk))
    max_e = float(np.abs(e_plus).max()) if e_plus.size else 0.0
    out["property_4"] = PropertyResult(**{**res4.__dict__, "where": f"{res4.where}; max |e^+| = {max_e:.3g}"})
    return out
