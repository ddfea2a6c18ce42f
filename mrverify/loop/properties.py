"""Monitors of Properties 1-4 (Rosolia & Ames, Section III-B) along one run.

These are monitors of one simulated run: evidence, not proofs. They look at
the logged low-level samples (every ``dt``), at the left limits before each
reset and at the end, and at the reset states; the flow between samples is
not examined, and no other initial state, disturbance or plan is covered.
Proofs are the certificate's business (Theorem 1).

Margins are "how far inside" (negative = violated): ``h_x``, ``h_e`` as they
are, half-space rows as signed distances ``(b_i - a_i . p) / |a_i|`` to the
facet (:func:`~mrverify.loop.barriers.halfspace_margins`). A monitor passes
when its worst margin is ``>= -tol``. A margin that is not a number (a NaN
state, input or barrier value) counts as ``-inf``: a violation, never a
pass; a non-finite point is outside every set, R^n included.

* Property 1 (low-level safety): on the flow, ``x in X_c``, ``h_x(x) >= 0``
  (``x in S_x``, when the design has h_x) and ``u in U``. The inclusion
  ``S_x ⊆ X_c`` is a fact about sets, not about a run; it is not checked here.
* Property 2 (low-level tracking): on the flow, ``h_e(x - x_bar) >= 0``.
* Property 3 (high-level safety): at every reset, ``x^+ in X_d``,
  ``h_x(x^+) >= 0`` and the planner's ``v in V``.
* Property 4 (high-level tracking): at every reset, ``e^+ = x^+ - x_bar^+ in
  S_e`` (``h_e(e^+) >= 0``; the paper's reset gives ``e^+ = 0``).
* ``X_d_every_sample``: ``x in X_d`` and ``h_x(x) >= 0`` at every low-level
  sample. The paper asks X_d only at resets (Property 3; on the flow it asks
  X_c), so this monitor does not decide :func:`all_passed`; it reports where
  a run first leaves X_d between resets (``first_t``), which is what a bound
  such as ``abs(theta) <= 0.78`` in X_d means to most readers.

"On the flow" means the samples, the left limits ``x^-(t_k)`` before each
reset and the state at the end of the run.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mrverify.design.schema import Design, HalfSpaces
from mrverify.loop.barriers import (
    constraint_labels,
    h_e_function,
    h_x_function,
    halfspace_margins,
)
from mrverify.loop.trajectory import Trajectory

__all__ = ["DEFAULT_TOL", "TITLES", "PropertyResult", "all_passed", "monitor_properties"]

#: Default tolerance on margins (units of h and of distance in state/input space).
DEFAULT_TOL = 1e-6

#: Each monitor's name in words (said once, in :meth:`PropertyResult.summary`).
TITLES = {
    "property_1": "Property 1 (low-level safety)",
    "property_2": "Property 2 (low-level tracking)",
    "property_3": "Property 3 (high-level safety)",
    "property_4": "Property 4 (high-level tracking)",
    "X_d_every_sample": "X_d at every sample (not one of the paper's properties)",
}


@dataclass(frozen=True)
class PropertyResult:
    """Outcome of one monitor.

    Attributes
    ----------
    name : str
        ``"property_1"`` .. ``"property_4"`` or ``"X_d_every_sample"``.
    statement : str
    passed : bool
        ``worst_margin >= -tolerance``.
    worst_margin : float
        The signed robustness margin of the run (negative = violated; ``-inf``
        at a non-finite value; ``inf`` when there is nothing to check, e.g.
        X_c = R^n and U = R^d, no h_x, and every point finite).
    t : float or None
        Time of the worst margin.
    index : int or None
        Where the worst margin is: a sample index i (``traj.t``), a reset index k
        (``traj.plan_t``) for left limits and resets, ``len(traj.t)`` for the end.
    where : str
        The constraint that gave the worst margin and the point it was met at,
        e.g. ``"theta <= 0.78 (x^+ in X_d at reset)"``.
    tolerance : float
    checked : int
        Number of points examined.
    first_t, first_index, first_where, first_margin :
        The first point (in time) whose margin is below ``-tolerance``, its
        index, constraint and margin; None when the monitor passed.
    decides : bool
        Whether the monitor is one of the paper's Properties 1-4 (and so enters
        :func:`all_passed`).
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
    first_t: float | None = None
    first_index: int | None = None
    first_where: str | None = None
    first_margin: float | None = None
    decides: bool = True

    @property
    def margin(self) -> float:
        """The signed robustness margin (``worst_margin``): negative means violated."""
        return self.worst_margin

    @property
    def title(self) -> str:
        return TITLES.get(self.name, self.name)

    def summary(self) -> str:
        """One line: the monitor in words, the verdict, the first crossing and the worst margin."""
        if self.worst_margin == math.inf:
            return f"{self.title}: ok, no constraint to check; all {self.checked} points finite"
        worst = f"worst margin {self.worst_margin:.4g} at t = {self.t:.3f} s: {self.where}"
        if self.passed:
            return f"{self.title}: ok, {worst}"
        verdict = "VIOLATED" if self.decides else "crossed"
        return (f"{self.title}: {verdict}, first at t = {self.first_t:.3f} s: {self.first_where} "
                f"(margin {self.first_margin:.4g}); {worst}")


def all_passed(results: dict[str, PropertyResult]) -> bool:
    """Whether every deciding monitor (Properties 1-4) passed."""
    return all(r.passed for r in results.values() if r.decides)


@dataclass(frozen=True)
class _Points:
    """``P`` points (rows of ``values``) at ``times``, their ``indices`` and what they are."""

    values: np.ndarray
    times: np.ndarray
    indices: np.ndarray
    when: str


@dataclass(frozen=True)
class _Part:
    """Margins ``(P, r)`` of ``r`` constraints at the points ``at``."""

    labels: tuple[str, ...]
    margins: np.ndarray
    at: _Points


def _set_part(H: HalfSpaces, names, at: _Points, context: str) -> _Part:
    """One column per row of ``H``; a universe gives one column, ``inf`` where finite."""
    P = np.asarray(at.values, dtype=float).reshape(len(at.times), H.dim)
    finite = np.isfinite(P).all(axis=1)
    if H.is_universe:
        M = np.where(finite, math.inf, -math.inf)[:, None]
        return _Part((f"finite ({context}{at.when})",), M, at)
    M = np.where(finite[:, None], halfspace_margins(H, P), -math.inf)
    return _Part(tuple(f"{c} ({context}{at.when})" for c in constraint_labels(H, names)), M, at)


def _part(label: str, fn, at: _Points, context: str = "") -> _Part:
    values = fn(at.values) if len(at.times) else np.zeros(0)
    name = f"{label} ({context}{at.when})" if context else f"{label}{at.when}"
    return _Part((name,), np.asarray(values, dtype=float).reshape(-1, 1), at)


def _h_x_label(design: Design) -> str:
    """``h_x(x) = 1521/2500 - theta**2 >= 0``; the expression left out when it is long."""
    text = str(design.h_x)
    return f"h_x(x) = {text} >= 0" if len(text) <= 60 else "h_x(x) >= 0"


def _flow(traj: Trajectory, values, left, end) -> list[_Points]:
    """Samples, left limits before the resets k >= 1 (k = 0 has none) and the end of the run."""
    K = len(traj.plan_t)
    return [_Points(values, traj.t, np.arange(len(traj.t)), ""),
            _Points(left, traj.plan_t[1:], np.arange(1, K), ", left limit before reset"),
            _Points(end[None, :], np.array([traj.t_end]), np.array([len(traj.t)]), ", at the end")]


def _worst(name: str, statement: str, tol: float, parts: list[_Part], *,
           decides: bool = True) -> PropertyResult:
    """The minimum margin over all parts (NaN counts as ``-inf``) and the first one below ``-tol``."""
    best = (math.inf, None, None, "nothing to check")
    first = (math.inf, None, None, None)        # (t, index, where, margin)
    checked = 0
    for part in parts:
        times = part.at.times
        if len(times) == 0 or part.margins.size == 0:
            continue
        checked += len(times)
        M = np.where(np.isnan(part.margins), -math.inf, part.margins)
        i, r = np.unravel_index(int(np.argmin(M)), M.shape)
        if M[i, r] < best[0]:
            best = (float(M[i, r]), float(times[i]), int(part.at.indices[i]), part.labels[r])
        bad = np.flatnonzero((M < -tol).any(axis=1))
        if bad.size:
            j = int(bad[np.argmin(times[bad])])     # the first of the earliest
            if times[j] < first[0]:
                r = int(np.argmin(M[j]))
                first = (float(times[j]), int(part.at.indices[j]), part.labels[r], float(M[j, r]))
    margin, t, index, where = best
    passed = bool(margin >= -tol)
    ft, fi, fw, fm = first if not passed else (None, None, None, None)
    return PropertyResult(name, statement, passed, margin, t, index, where, tol, checked,
                          ft, fi, fw, fm, decides)


def monitor_properties(traj: Trajectory, design: Design, *, tol: float = DEFAULT_TOL,
                       every_sample: bool = True) -> dict[str, PropertyResult]:
    """Check Properties 1-4 and X_d at every sample along ``traj`` (see the module docstring).

    Returns ``{"property_1": ..., "property_4": ..., "X_d_every_sample": ...}``
    (without ``"X_d_every_sample"`` when ``every_sample`` is False: falsification
    reads Properties 1-4 only); :func:`all_passed` says whether Properties 1-4 hold
    in this run.

    Examples
    --------
    >>> from mrverify.design import load_embedded
    >>> from mrverify.control.planner.protocol import PlanResult
    >>> from mrverify.loop.hybrid import simulate
    >>> class Hold:
    ...     period = 0.5
    ...     def plan(self, x, t):
    ...         return PlanResult(np.zeros(1), x.copy(), "optimal", True, 0.0, 0.0)
    >>> design = load_embedded()
    >>> res = monitor_properties(simulate(design, Hold(), duration=1.0), design)
    >>> res["property_2"].passed, res["property_4"].worst_margin
    (True, 1.0)
    >>> res["property_3"].summary()
    'Property 3 (high-level safety): ok, worst margin 20 at t = 0.000 s: w <= 20 (v in V at reset)'
    """
    h_e, h_x = h_e_function(design), h_x_function(design)
    states, inputs = design.states, design.inputs
    x_flow = _flow(traj, traj.x, traj.x_minus[1:], traj.x_end)
    e_flow = _flow(traj, traj.x - traj.xbar, traj.x_minus[1:] - traj.xbar_minus[1:],
                   traj.x_end - traj.xbar_end)
    samples = np.arange(len(traj.t))
    u_at = _Points(traj.u, traj.t, samples, "")
    resets = np.arange(len(traj.plan_t))
    x_plus = _Points(traj.x_plus, traj.plan_t, resets, " at reset")
    v_plus = _Points(traj.v_plan, traj.plan_t, resets, " at reset")
    e_plus = _Points(traj.x_plus - traj.xbar_plus, traj.plan_t, resets, " at reset")
    out: dict[str, PropertyResult] = {}

    parts = [_set_part(design.X_c, states, at, "x in X_c") for at in x_flow]
    parts.append(_set_part(design.U, inputs, u_at, "u in U"))
    hx_label = _h_x_label(design) if h_x is not None else ""
    if h_x is not None:
        parts += [_part(hx_label, h_x, at, "x in S_x") for at in x_flow]
    out["property_1"] = _worst("property_1", "x(t) in S_x ⊆ X_c and u(t) in U on the flow",
                               tol, parts)

    logged = _Part(("h_e(x - x_bar) >= 0",), np.asarray(traj.h_e, dtype=float)[:, None], e_flow[0])
    out["property_2"] = _worst("property_2", "h_e(x(t) - x_bar(t)) >= 0 on the flow", tol,
                               [logged] + [_part("h_e(x - x_bar) >= 0", h_e, at) for at in e_flow[1:]])

    parts = [_set_part(design.X_d, states, x_plus, "x^+ in X_d"),
             _set_part(design.V, inputs, v_plus, "v in V")]
    if h_x is not None:
        parts.append(_part(hx_label, h_x, x_plus, "x^+ in S_x"))
    out["property_3"] = _worst("property_3", "x^+(t_k) in X_d ∩ S_x and v(t_k) in V at every "
                               "reset", tol, parts)

    out["property_4"] = _worst("property_4", "e^+(t_k) = x^+ - x_bar^+ in S_e at every reset",
                               tol, [_part("h_e(e^+) >= 0", h_e, e_plus)])

    if not every_sample:
        return out
    parts = [_set_part(design.X_d, states, at, "x in X_d") for at in x_flow]
    if h_x is not None:
        parts += [_part(hx_label, h_x, at, "x in S_x") for at in x_flow]
    out["X_d_every_sample"] = _worst("X_d_every_sample", "x(t) in X_d ∩ S_x at every low-level "
                                     "sample, left limit and the end", tol, parts, decides=False)
    return out
