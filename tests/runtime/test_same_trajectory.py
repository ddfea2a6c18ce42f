"""On every shipped design with theorem_1 proved, the certified runtime and the controller built
from the design file give the same trajectory, and the monitor refuses no plan.

Tolerance: the two planners differ (a) in data, the certificate's exact model, rows and
supports rounded to doubles against the tube floor's float computation (differences of ~1e-16
relative, and supports stated to ~1e-12), and (b) in the runtime's back-off of every right-hand
side by BACKOFF (1 + |rhs|) <= 2e-7 (data.BACKOFF = 1e-7 on rhs <= 1), which moves a plan with an
active row by at most that much times the QP's sensitivity. 1e-6 bounds both on the scalar
design (a stable closed loop, |A_K| < 0.6); where no row is active the runs agree to ~1e-15.
"""

from __future__ import annotations

import numpy as np
import pytest

from mrverify.runtime import load_certified, monitor_counts
from mrverify.studies import run_one

from ._shipped import certificates_with_terminal_set, proved_certificates

CASES = proved_certificates()
TOL = 1e-6


def test_there_is_a_shipped_design_with_theorem_1_proved():
    assert "scalar-floor.json" in [c.name for c, _ in CASES]


@pytest.mark.parametrize(("cert", "design_file"), CASES, ids=[c.stem for c, _ in CASES])
def test_certified_runtime_matches_todays_controller(cert, design_file):
    rt = load_certified(cert, design_file)
    certified = rt.simulate(engine="python")
    today, _ = run_one(rt.design, "proposed")
    assert certified.x.shape == today.x.shape and len(certified.plan_t) == len(today.plan_t)
    for name in ("x", "xbar", "u", "v", "x_plus", "v_plan"):
        diff = np.max(np.abs(getattr(certified, name) - getattr(today, name)))
        assert diff < TOL, (name, diff)
    counts = monitor_counts(certified)
    assert counts.refused == 0 and counts.checked == len(certified.plan_t)
    assert rt.planner.checked == len(certified.plan_t) and rt.planner.refused == 0
    assert list(certified.plan_status) == list(today.plan_status)


DATA_CASES = certificates_with_terminal_set()


@pytest.mark.parametrize(("cert", "design_file"), DATA_CASES, ids=[c.stem for c, _ in DATA_CASES])
def test_the_certificates_planner_is_todays_planner(cert, design_file):
    """On every shipped certificate with a terminal set (theorem_1 proved or not), the planner
    built from the certificate's data alone, without back-off, proposes today's plans at the
    reset states of the design's scenario (to 1e-9: the two differ by the supports, stated
    rounded up to ~1e-12, and the float model); with the default back-off the monitor accepts
    every plan of that run, and the applied inputs move by at most the back-off's order."""
    from mrverify.certify.assumption2.sampled import controller_margin
    from mrverify.control.registry import build_controller
    from mrverify.design import load_design
    from mrverify.loop.hybrid import simulate
    from mrverify.runtime import CertifiedPlanner, check_plan
    from mrverify.runtime.data import BACKOFF, certificate_data, monitor_table, planner_data

    design = load_design(design_file)
    cd = certificate_data(cert)
    table = monitor_table(cd)
    planner, low, _ = build_controller(design, "proposed",
                                       sampled_data_margin=controller_margin(design, "proposed"))
    today = simulate(design, planner, low, duration=min(design.duration, 10.0), engine="python")

    def certified(backoff):
        return CertifiedPlanner(table, planner_data(cd, backoff=backoff), Q=design.Q, R=design.R,
                                Q_F=design.Q_F, goal=design.goal,
                                convention=design.cost_convention, solver=planner.solver)

    exact, backed = certified(0.0), certified(BACKOFF)
    for x in today.x_plus:
        mine, theirs = exact.solve(x), planner.solve(x)
        assert mine.ok == theirs.ok
        if mine.ok:
            assert np.max(np.abs(mine.v - theirs.v)) < 1e-9
            sol = backed.solve(x)
            assert sol.ok and check_plan(table, x, sol.v).accepted
            assert np.max(np.abs(sol.v - theirs.v)) < 100 * BACKOFF
