"""Infeasibility proved by a Farkas certificate: only where Clarabel agrees.

The agreement on random starts of every design is in ``test_qp_dense``
(``certified`` there); here: that a certificate which is not one proves
nothing, the input bounds the test rests on, and the planner's use of it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mrverify.control.planner import qp_infeasible
from mrverify.control.planner._qp_mpc import ClarabelMpcQp, MpcWeights
from mrverify.control.planner.mpc_sets import MpcSets
from mrverify.control.planner.qp_infeasible import FarkasTest, input_bounds
from mrverify.design import load_design
from mrverify.tube.sets_for_design import compute_sets

pytest.importorskip("daqp")
from mrverify.control.planner.qp_dense import DenseMpcQp  # noqa: E402

EX2 = Path(__file__).resolve().parents[2] / "examples" / "segway" / "published-code" / "example2.toml"


@pytest.fixture(scope="module")
def ex2():
    d = load_design(EX2)
    s = MpcSets.coerce(compute_sets(d))
    w = MpcWeights.checked(d.Q, d.R, d.Q_F, d.goal, n=s.n, d=s.d, convention=d.cost_convention)
    return d, s, w


def _starts(sets, seed=5, count=300):
    rng = np.random.default_rng(seed)
    return rng.uniform(-1.0, 1.0, (count, sets.n)) * np.array([3.0, 3.0, 0.8, 3.0])


def test_the_planner_proves_what_clarabel_calls_infeasible_and_nothing_else(ex2):
    _, sets, weights = ex2
    clar, dense = ClarabelMpcQp(sets, weights), DenseMpcQp(sets, weights)
    proved = flagged = 0
    for x in _starts(sets):
        ours, theirs = dense.solve(x), clar.solve(x)
        if ours.solver == "certificate":
            assert not theirs.ok and ours.status == "PrimalInfeasible" and ours.v is None
            proved += ours.note.startswith("daqp exit flag -1 (infeasible); infeasible by a Farkas")
        flagged += ours.note.startswith("daqp exit flag -1")
    # DAQP's infeasible starts are (nearly) all proved without Clarabel
    assert flagged >= 20 and proved >= 0.9 * flagged, (proved, flagged)


def test_without_fallback_no_proof_is_sought(ex2):
    _, sets, weights = ex2
    dense = DenseMpcQp(sets, weights)
    for x in _starts(sets, count=60):
        sol = dense.solve(x, fallback=False)
        assert sol.solver == "daqp" or sol.solver == "certificate" and \
            sol.note.startswith("a constraint on x_0 alone"), sol.note


def test_a_feasible_start_is_never_proved_infeasible(ex2):
    design, sets, weights = ex2
    dense = DenseMpcQp(sets, weights)
    G, E, b = dense._rows_in
    x = np.array(design.initial_state, dtype=float)
    assert ClarabelMpcQp(sets, weights).solve(x).ok
    bu = (dense._FE @ x + dense._fb0)[dense._nV:]
    assert dense.infeasibility_margin(x, bu) is None
    # nor by any nonnegative y at all: random ones
    test = FarkasTest(G, E, b, input_bounds(G, E, b))
    rng = np.random.default_rng(0)
    assert all(test.margin(rng.exponential(size=len(b)) * (rng.random(len(b)) < p), x) is None
               for p in (0.01, 0.1, 1.0) for _ in range(50))


# rows: V <= 1, -V <= 1, V - x <= -3 and x <= 10: feasible iff 2 <= x <= 10
_G = np.array([[1.0], [-1.0], [1.0], [0.0]])
_E = np.array([[0.0], [0.0], [-1.0], [1.0]])
_B = np.array([1.0, 1.0, -3.0, 10.0])


@pytest.mark.parametrize("label, y, x, proved", [
    # y = (0, 1, 1, 0): G'y = 0, y'(b - E x) = 1 - 3 + x = x - 2 < 0 for x < 2
    ("a Farkas certificate, x = 0", [0, 1, 1, 0], [0.0], True),
    ("a Farkas certificate, x = 1.9", [0, 1, 1, 0], [1.9], True),
    ("within the margin, x = 2 - 1e-9", [0, 1, 1, 0], [2.0 - 1e-9], False),
    ("feasible there, x = 2.5", [0, 1, 1, 0], [2.5], False),
    # y = (0, 0, 1, 0): G'y = 1 != 0, so the bound |V| <= 1 is added: -3 + x + 1
    ("G'y not zero, within the bound: proved", [0, 0, 1, 0], [0.0], True),
    ("G'y not zero: y'(b - E x) < 0 alone proves nothing", [0, 0, 1, 0], [2.5], False),
    ("negative entries are clipped", [-5, 1, 1, 0], [0.0], True),
    ("all zero", [0, 0, 0, 0], [0.0], False),
    ("NaN", [np.nan, 1, 1, 0], [0.0], False),
    ("wrong length", [1, 1], [0.0], False),
    ("x of the wrong length", [0, 1, 1, 0], [0.0, 0.0], False),
])
def test_what_a_certificate_proves(label, y, x, proved):
    test = FarkasTest(_G, _E, _B, np.array([1.0]))
    assert (test.margin(np.array(y, dtype=float), np.array(x)) is not None) is proved, label


def test_without_input_bounds_nothing_is_proved():
    assert FarkasTest(_G, _E, _B, None).margin(np.array([0.0, 1.0, 1.0, 0.0]), np.zeros(1)) is None


def test_the_margin_is_relative_and_above_rounding():
    test = FarkasTest(_G, _E, _B, np.array([1.0]))
    y = np.array([0.0, 1.0, 1.0, 0.0])
    # value x - 2 over the scale 1 + 3 + |x| (about 6): just beyond MARGIN proves, within not
    for x, proved in ((2.0 - 7 * qp_infeasible.MARGIN, True), (2.0 - 5 * qp_infeasible.MARGIN, False)):
        assert (test.margin(y, np.array([x])) is not None) is proved, x


def test_input_bounds():
    # |V| <= 2 and x free: bounded; V - x <= 0 alone: V unbounded above with x
    np.testing.assert_allclose(input_bounds(np.array([[1.0], [-1.0]]), np.zeros((2, 1)),
                                            np.array([2.0, 2.0])), [2.0 * 1.001 + 1e-3])
    assert input_bounds(np.array([[1.0]]), np.array([[-1.0]]), np.array([0.0])) is None


def test_the_segway_bounds_hold_every_solved_plan(ex2):
    design, sets, weights = ex2
    dense = DenseMpcQp(sets, weights)
    bounds = input_bounds(*dense._rows_in)
    assert bounds is not None and bounds.shape == (dense.size[0],)
    solved = [dense.solve(x, warm=False) for x in _starts(sets, seed=9, count=80)]
    solved = [s for s in solved if s.ok]
    assert len(solved) >= 10
    assert all(np.all(np.abs(s.v.ravel()) <= bounds) for s in solved)
