"""Properties 1-4 as quantitative checks: signed margins, per planner segment and per run.

The margins are those of the monitors in :mod:`mrverify.loop.properties`
(negative = violated; the constraint evaluation is theirs, imported, not
re-done). On top of them this module adds what a falsifier needs:

* one number to minimise, :attr:`Robustness.objective` (the smallest margin
  over the properties attacked);
* Property 3's "the MPC is feasible": a reset whose planner returned no
  optimal solution is a violation of Property 3 (``mpc_infeasible_at``), even
  when every state and input margin is positive;
* per-segment margins (segment k = ``[t_k, t_{k+1})`` and its reset),
  computed from the same constraint functions, for reports and plots;
* each property as a Signal Temporal Logic formula (:data:`STL`) over named
  constraint signals, evaluated with ``rtamt`` when it is installed
  (:func:`stl_robustness`), as an independent cross-check of the monitors'
  aggregation (min over constraints, times and resets).

These are margins of simulated runs: evidence, not proof.
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass

import numpy as np

from mrverify.design.schema import Design, HalfSpaces
from mrverify.io import json_float
from mrverify.loop.barriers import h_e_function, h_x_function, halfspace_margins
from mrverify.loop.properties import DEFAULT_TOL, monitor_properties
from mrverify.loop.trajectory import Trajectory

__all__ = ["PROPERTIES", "STL", "PropertyMargin", "Robustness", "json_float", "robustness", "rtamt_installed",
           "segment_margins", "stl_robustness", "stl_signals"]

PROPERTIES = ("property_1", "property_2", "property_3", "property_4")

#: Each property as STL over the signals of :func:`stl_signals` (rtamt syntax). ``p1_*`` and
#: ``p2_*`` are sampled every low-level period; ``p3_*``/``p4_*`` once per reset (step = one reset).
STL = {
    "property_1": "always (p1_min >= 0)    # p1_min = min(X_c rows of x, U rows of u, h_x(x))",
    "property_2": "always (h_e >= 0)        # h_e = h_e(x - x_bar)",
    "property_3": "always (p3_min >= 0)    # p3_min = min(X_d rows of x^+, h_x(x^+), V rows of v)",
    "property_4": "always (h_e_plus >= 0)   # h_e_plus = h_e(x^+ - x_bar^+)",
}


def rtamt_installed() -> bool:
    """Whether the optional STL library ``rtamt`` (extra ``falsify``) can be imported."""
    return importlib.util.find_spec("rtamt") is not None


@dataclass(frozen=True)
class PropertyMargin:
    """One property over one run: its signed margin and where it was met."""

    name: str
    margin: float
    passed: bool
    t: float | None
    where: str
    first_t: float | None
    first_where: str | None
    mpc_infeasible_at: float | None = None

    def to_json(self) -> dict:
        """A JSON-ready dict (non-finite margins as the strings ``"inf"``, ``"-inf"``)."""
        return {k: json_float(v) if isinstance(v, float) else v for k, v in self.__dict__.items()}


@dataclass(frozen=True)
class Robustness:
    """The margins of Properties 1-4 along one run."""

    properties: dict[str, PropertyMargin]
    attacked: tuple[str, ...] = PROPERTIES

    @property
    def objective(self) -> float:
        """The smallest margin over the attacked properties (what a falsifier minimises)."""
        return min(self.properties[p].margin for p in self.attacked)

    @property
    def violated(self) -> tuple[str, ...]:
        return tuple(p for p in self.attacked if not self.properties[p].passed)

    def first_violation(self) -> PropertyMargin | None:
        """The violated property whose first crossing is earliest (None when all pass)."""
        bad = [self.properties[p] for p in self.violated]
        if not bad:
            return None
        return min(bad, key=lambda r: (math.inf if r.first_t is None else r.first_t))


def robustness(traj: Trajectory, design: Design, *, tol: float = DEFAULT_TOL,
               attacked: tuple[str, ...] = PROPERTIES) -> Robustness:
    """The margins of Properties 1-4 along ``traj`` (see the module docstring).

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
    >>> rob = robustness(simulate(design, Hold(), duration=1.0), design)
    >>> rob.violated, rob.properties["property_4"].margin
    ((), 1.0)
    """
    unknown = [p for p in attacked if p not in PROPERTIES]
    if unknown or not attacked:
        raise ValueError(f"attacked: expected a non-empty subset of {PROPERTIES}, got {attacked}")
    mon = monitor_properties(traj, design, tol=tol, every_sample=False)
    out = {}
    for name in PROPERTIES:
        r = mon[name]
        first_t = getattr(r, "first_t", None)
        first_where = getattr(r, "first_where", None)
        if first_t is None and not r.passed:
            first_t, first_where = r.t, r.where
        passed, infeasible = bool(r.passed), None
        if name == "property_3":
            bad = np.flatnonzero(~np.asarray(traj.plan_ok, dtype=bool))
            if bad.size:
                infeasible = float(traj.plan_t[bad[0]])
                if passed or (first_t is not None and infeasible < first_t):
                    first_t = infeasible
                    first_where = f"MPC infeasible at reset: {traj.plan_status[bad[0]]}"
                passed = False
        out[name] = PropertyMargin(name, float(r.worst_margin), passed, r.t, str(r.where),
                                   first_t, first_where, infeasible)
    return Robustness(out, tuple(attacked))


def _rows_min(H: HalfSpaces, P: np.ndarray) -> np.ndarray:
    M = halfspace_margins(H, P)
    finite = np.isfinite(P).all(axis=1)
    m = np.full(P.shape[0], math.inf) if M.shape[1] == 0 else np.min(np.where(np.isnan(M), -math.inf, M),
                                                                       axis=1)
    return np.where(finite, m, -math.inf)


def stl_signals(traj: Trajectory, design: Design) -> dict[str, np.ndarray]:
    """The signals of :data:`STL`: per sample ``p1_min``, ``h_e``; per reset ``p3_min``, ``h_e_plus``."""
    h_e, h_x = h_e_function(design), h_x_function(design)
    p1 = np.minimum(_rows_min(design.X_c, traj.x), _rows_min(design.U, traj.u))
    p3 = np.minimum(_rows_min(design.X_d, traj.x_plus), _rows_min(design.V, traj.v_plan))
    if h_x is not None:
        p1 = np.minimum(p1, np.nan_to_num(h_x(traj.x), nan=-math.inf))
        p3 = np.minimum(p3, np.nan_to_num(h_x(traj.x_plus), nan=-math.inf))
    return {"p1_min": p1, "h_e": np.nan_to_num(np.asarray(traj.h_e, float), nan=-math.inf),
            "p3_min": p3,
            "h_e_plus": np.nan_to_num(h_e(traj.x_plus - traj.xbar_plus), nan=-math.inf)}


def segment_margins(traj: Trajectory, design: Design) -> dict[str, np.ndarray]:
    """Per planner segment k: the smallest margin of each property on ``[t_k, t_{k+1})``.

    Properties 1 and 2 over the samples of the segment, 3 and 4 at its reset
    (shape (K,) each; ``inf`` where a segment has no sample).
    """
    sig = stl_signals(traj, design)
    idx = np.asarray(traj.plan_index, dtype=int)
    M = len(traj.t)
    out = {"property_3": sig["p3_min"], "property_4": sig["h_e_plus"]}
    for name, key in (("property_1", "p1_min"), ("property_2", "h_e")):
        seg = np.full(len(idx), math.inf)
        for k, i0 in enumerate(idx):
            i1 = idx[k + 1] if k + 1 < len(idx) else M
            if i1 > i0:
                seg[k] = float(np.min(sig[key][i0:i1]))
        out[name] = seg
    return {p: out[p] for p in PROPERTIES}


def stl_robustness(traj: Trajectory, design: Design) -> dict[str, float]:
    """Robustness of each :data:`STL` formula at time 0, computed by ``rtamt``.

    Raises
    ------
    ImportError
        When rtamt is not installed (``pip install mrverify[falsify]``).
    """
    import rtamt

    sig = stl_signals(traj, design)
    out = {}
    for name, text in STL.items():
        formula = text.split("#")[0].strip()
        var = formula.split("(")[1].split(">=")[0].strip()
        values = np.clip(sig[var], -1e300, 1e300)    # rtamt does not take inf
        spec = rtamt.StlDiscreteTimeSpecification()
        spec.declare_var(var, "float")
        spec.declare_var("rob", "float")
        spec.spec = f"rob = {formula}"
        spec.parse()
        if values.size == 0:
            out[name] = math.inf
            continue
        rob = spec.evaluate({"time": list(range(values.size)), var: values.tolist()})
        out[name] = float(rob[0][1])
    return out
