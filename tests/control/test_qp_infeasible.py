"""Infeasibility proved by a kept Clarabel certificate: only where Clarabel agrees.

The agreement on random starts of every design is in ``test_qp_dense``
(``certified`` there); here: what the pool keeps and forgets, that a certificate
which is not one proves nothing, and the input bounds it rests on.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mrverify.control import qp_infeasible
from mrverify.control._qp_mpc import ClarabelMpcQp, MpcWeights
from mrverify.control.mpc_sets import MpcSets
from mrverify.control.qp_dense import DenseMpcQp
from mrverify.control.qp_infeasible import CertificatePool, input_bounds
from mrverify.design import load_design
from mrverify.tube.sets_for_design import compute_sets

pytest.importorskip("daqp")

EX2 = Path(__file__).resolve().parents[2] / "examples" / "segway" / "published-code" / "example2.toml"


@pytest.fixture(scope="module")
def ex2():
    d = load_design(EX2)
    s = MpcSets.coerce(compute_sets(d))
    w = MpcWeights.checked(d.Q, d.R, d.Q_F, d.goal, n=s.n, d=s.d, convention=d.cost_convention)
    return d, s, w


def _infeasible_pair(sets, weights, seed=5):
    """Two starts DAQP calls infeasible (exit flag -1) and Clarabel proves infeasible."""
    clar = ClarabelMpcQp(sets, weights)
    dense = DenseMpcQp(sets, weights)
    rng = np.random.default_rng(seed)
    found = []
    while len(found) < 2:
        x = rng.uniform(-1.0, 1.0, sets.n) * np.array([3.0, 3.0, 0.8, 3.0])
        sol = dense.solve(x, warm=False)
        if sol.note.startswith("daqp exit flag -1") and not clar.solve(x).ok:
            found.append(x)
    return found


def test_a_kept_certificate_proves_the_next_start_and_cold_forgets_it(ex2):
    _, sets, weights = ex2
    x1, x2 = _infeasible_pair(sets, weights)
    dense = DenseMpcQp(sets, weights)
    first = dense.solve(x1)
    assert first.solver == "clarabel" and first.status == "PrimalInfeasible"
    assert len(dense.pool) == 1
    second = dense.solve(x1)                        # the same start: proved by its own certificate
    assert second.solver == "certificate" and second.status == "PrimalInfeasible"
    assert not second.ok and second.v is None
    margin = dense.pool.proves(x1)
    assert margin is not None and margin > qp_infeasible.MARGIN
    dense.cold()
    assert len(dense.pool) == 0 and dense.pool.proves(x1) is None
    assert dense.solve(x1).solver == "clarabel"     # asked again after cold()
    del x2


def test_cold_solves_neither_use_nor_keep_certificates(ex2):
    _, sets, weights = ex2
    x1, _ = _infeasible_pair(sets, weights)
    dense = DenseMpcQp(sets, weights)
    for _ in range(2):
        assert dense.solve(x1, warm=False).solver == "clarabel"
    assert len(dense.pool) == 0


def test_a_feasible_start_is_never_proved_infeasible(ex2):
    design, sets, weights = ex2
    x1, x2 = _infeasible_pair(sets, weights)
    dense = DenseMpcQp(sets, weights)
    dense.solve(x1)
    dense.solve(x2)
    x = np.array(design.initial_state, dtype=float)
    assert ClarabelMpcQp(sets, weights).solve(x).ok
    assert dense.pool.proves(x) is None
    assert dense.solve(x).solver == "daqp"


def _pool(G, E, b, w):
    return CertificatePool(np.asarray(G, float), np.asarray(E, float), np.asarray(b, float),
                           None if w is None else np.asarray(w, float))


# rows: V <= 1, -V <= 1, V - x <= -3 and x <= 10: feasible iff 2 <= x <= 10
_G = [[1.0], [-1.0], [1.0], [0.0]]
_E = [[0.0], [0.0], [-1.0], [1.0]]
_B = [1.0, 1.0, -3.0, 10.0]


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
])
def test_what_a_certificate_proves(label, y, x, proved):
    pool = _pool(_G, _E, _B, [1.0])
    pool.add(np.array(y, dtype=float))
    assert (pool.proves(np.array(x)) is not None) is proved, label


def test_without_input_bounds_nothing_is_kept():
    pool = _pool(_G, _E, _B, None)
    pool.add(np.array([0.0, 1.0, 1.0, 0.0]))
    assert len(pool) == 0 and pool.proves(np.zeros(1)) is None


def test_input_bounds():
    # |V| <= 2 and x free: bounded; V - x <= 0 alone: V unbounded above with x
    np.testing.assert_allclose(input_bounds(np.array([[1.0], [-1.0]]), np.zeros((2, 1)),
                                            np.array([2.0, 2.0])), [2.0 * 1.001 + 1e-3])
    assert input_bounds(np.array([[1.0]]), np.array([[-1.0]]), np.array([0.0])) is None
    # the Segway's condensed rows bound every input (the LP bound is above every input
    # of a solved plan)
    design = load_design(EX2)
    s = MpcSets.coerce(compute_sets(design))
    w = MpcWeights.checked(design.Q, design.R, design.Q_F, design.goal, n=s.n, d=s.d,
                           convention=design.cost_convention)
    dense = DenseMpcQp(s, w)
    G, E, b = dense._pool_rows
    bounds = input_bounds(G, E, b)
    assert bounds is not None and bounds.shape == (G.shape[1],)
    sol = dense.solve(np.array(design.initial_state, dtype=float), warm=False)
    assert sol.ok and np.all(np.abs(sol.v.ravel()) <= bounds)


def test_the_pool_keeps_the_newest(monkeypatch):
    monkeypatch.setattr(qp_infeasible, "CAPACITY", 2)
    pool = _pool(_G, _E, _B, [1.0])
    for scale in (1.0, 2.0, 3.0):
        pool.add(scale * np.array([0.0, 1.0, 1.0, 0.0]))
    assert len(pool) == 2
