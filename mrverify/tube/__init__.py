"""Discrete uncertain model, tube, tightening and terminal sets (Section IV, Assumption 3).

Gain convention everywhere: the paper's, planner input ``v = v_bar + K x`` and
``A_K = T_reset (A_bar + B_bar K)``; the published code's gain is ``-K``
(:func:`convert_gain`).  ``W = T_reset S_e_bar + p``.

Modules: :mod:`.discretise` (ZOH, LQR, :class:`DiscreteModel`), :mod:`.tube`
(support sums, polytopes ``E_k``, interface dict), :mod:`.tighten`
(``X ⊖ E_k``, ``V ⊖ K E_k``, ``X_F ⊖ E_N``), :mod:`.invariant` (maximal RPI set
and diagnostics), :mod:`.mrpi` (minimal-RPI outer approximation),
:mod:`.sets_for_design` (design -> :class:`~.sets_for_design.DesignSets`, the one
record the planner and the certificate read; imported on its own, as it needs
the design floor).
"""

from mrverify.tube.discretise import (
    DiscreteModel,
    convert_gain,
    discretise,
    lqr_gain,
    spectral_radius,
)
from mrverify.tube.invariant import RPIResult, maximal_rpi
from mrverify.tube.mrpi import MRPIResult, mrpi_outer
from mrverify.tube.tighten import (
    Emptiness,
    TightenedConstraints,
    tighten,
    tightened_constraints,
)
from mrverify.tube.tube import (
    PolytopeTube,
    interface_dict,
    outer_bound_ratios,
    tube_interface,
    tube_polytopes,
    tube_support,
)

__all__ = [
    "DiscreteModel", "Emptiness", "MRPIResult", "PolytopeTube", "RPIResult",
    "TightenedConstraints", "convert_gain", "discretise", "interface_dict", "lqr_gain",
    "maximal_rpi", "mrpi_outer", "outer_bound_ratios", "spectral_radius", "tighten",
    "tightened_constraints", "tube_interface", "tube_polytopes", "tube_support",
]
