"""Maximal RPI sets, mRPI outer approximation and the diagnostics when none exists."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from scipy.optimize import linprog

from mrverify.sets import Polytope
from mrverify.tube.discretise import discretise
from mrverify.tube.invariant import maximal_rpi
from mrverify.tube.mrpi import mrpi_outer
from tests.tube._reference import A_CT, B_CT, STATES, load


def box(*hw):
    hw = np.asarray(hw, float)
    return Polytope.from_box(lower=-hw, upper=hw)


def assert_rpi(S, A, W, *, margin=1e-9):
    """Independent float check: every vertex v and every vertex w give A v + w in S."""
    H, k = np.asarray(S.A), np.asarray(S.b)
    V, VW = np.asarray(S.vertices), np.asarray(W.vertices)
    nxt = (V @ A.T)[:, None, :] + VW[None, :, :]
    assert np.all(nxt.reshape(-1, A.shape[0]) @ H.T <= k + margin * (1 + np.abs(k)))


def test_scalar_known_answer_is_X():
    # x+ = 0.5 x + w, |w| <= 1, |x| <= 3:  0.5 * 3 + 1 = 2.5 <= 3, so X itself is RPI and
    # O_inf = [-3, 3] (every row of O_1 = {|0.5 x| <= 2} is redundant).
    r = maximal_rpi([[0.5]], box(1.0), box(3.0))
    assert (r.status, r.bounded, r.iterations) == ("converged", True, 1)
    assert r.set.support(np.array([1.0])) == 3.0 and r.set.support(np.array([-1.0])) == 3.0


def test_scalar_tight_boundary_is_certified():
    # X = [-2, 2] is exactly F_inf: 0.5 * 2 + 1 = 2, invariant with zero slack
    r = maximal_rpi([[0.5]], box(1.0), box(2.0))
    assert r.status == "converged"
    assert r.set.support(np.array([1.0])) == 2.0


def test_scalar_empty_with_certificate():
    # X = [-3, 1.8] does not contain F_inf = [-2, 2]: O_t = {x <= 1.6, 1.2, 0.4, ...} is empty
    X = Polytope.from_box(lower=[-3.0], upper=[1.8])
    r = maximal_rpi([[0.5]], box(1.0), X)
    assert r.status == "empty" and r.set is None
    assert "Farkas" in r.reason


def test_two_dimensional_set_is_invariant_and_inside_X():
    A = np.array([[0.8, 0.4], [-0.3, 0.7]])
    W = box(0.1, 0.1)
    X = Polytope(np.vstack([np.eye(2), -np.eye(2), [[1.0, 1.0]], [[-1.0, -1.0]]]),
                 np.array([1.0, 1.0, 1.0, 1.0, 1.2, 1.2]))
    r = maximal_rpi(A, W, X)
    assert r.status == "converged" and r.bounded and r.iterations > 1
    assert_rpi(r.set, A, W)
    assert r.set <= X
    assert r.set.n_facets > X.n_facets                  # some rows were really added
    # maximality: just outside each new facet, some disturbance sequence drives x out of X
    F, g = np.asarray(X.A), np.asarray(X.b)
    H, k = np.asarray(r.set.A), np.asarray(r.set.b)
    checked = 0
    for a, _bb in zip(H, k, strict=True):
        res = linprog(-a, A_ub=H, b_ub=k, bounds=[(None, None)] * 2, method="highs")
        x = res.x + 1e-4 * a / np.linalg.norm(a)
        if not np.all(F @ x < g):
            continue
        worst = [max(f @ np.linalg.matrix_power(A, t) @ x + sum(
            W.support(np.linalg.matrix_power(A, i).T @ f) for i in range(t)) - gi
            for f, gi in zip(F, g, strict=True)) for t in range(30)]
        assert max(worst) > 0
        checked += 1
    assert checked >= 2


def test_unstable_scalar_is_empty_by_the_mode_argument():
    r = maximal_rpi([[1.5]], box(0.1), box(1.0))
    assert r.status == "empty"
    assert "λ = 1.5" in r.reason and r.rows == (0, 1)


def test_unstable_scalar_without_disturbance_is_inconclusive():
    r = maximal_rpi([[1.5]], Polytope.from_box(lower=[0.0], upper=[0.0]), box(1.0))
    assert r.status == "unbounded-mode" and r.set is None
    assert "inconclusive" in r.reason


def test_iteration_limit_is_reported():
    th = 0.3
    A = 0.97 * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    r = maximal_rpi(A, box(0.01, 0.01), box(1.0, 0.5), max_iter=2)
    assert r.status == "iteration-limit" and r.set is None and r.iterations == 2


def test_universe_is_invariant():
    r = maximal_rpi([[2.0]], box(1.0), Polytope.universe(1))
    assert r.status == "converged" and not r.bounded


# --- Segway ------------------------------------------------------------------------------
def segway(period):
    Ab, Bb = discretise(A_CT, B_CT, period)
    K = -load(period, "K")[None, :]
    return Ab + Bb @ K, K


@pytest.mark.parametrize("period", [0.5])
def test_segway_example1_unbounded_cylinder(period):
    """Case (a): X_d = R^n, only |K x| <= 20; the position integrator is invisible."""
    A_K, K = segway(period)
    W = box(0.2, 0.1, 0.05, 0.01)           # box outer bound of the paper's ellipsoid
    X = Polytope(np.vstack([K, -K]), np.array([20.0, 20.0]))
    r = maximal_rpi(A_K, W, X, state_names=STATES)
    assert r.status == "converged" and not r.bounded
    assert np.all(np.asarray(r.set.A)[:, 0] == 0.0)           # cylinder along p_x
    assert "p_x" in r.reason and "unbounded" in r.reason
    hidden = [m for m in r.modes if not m["observable"]]
    assert len(hidden) == 1 and hidden[0]["eigenvalue"] == pytest.approx(1.0)
    # invariance of the 3-D cross-section, checked independently
    H, k = np.asarray(r.set.A)[:, 1:], np.asarray(r.set.b)
    Ao = A_K[1:, 1:]
    Wv = np.asarray(W.vertices)[:, 1:]
    for i in range(H.shape[0]):
        res = linprog(-(H[i] @ Ao), A_ub=H, b_ub=k, bounds=[(None, None)] * 3, method="highs")
        assert res.status == 0
        assert -res.fun + np.max(Wv @ H[i]) <= k[i] + 1e-9


@pytest.mark.parametrize("period", [0.5, 0.1])
def test_segway_published_code_has_no_terminal_set(period):
    """Case (b): |p| <= 10 bounds the position mode, W excites it by 0.2 per step."""
    A_K, K = segway(period)
    hw = load(period, "CLF_CBF_parameters")
    W = Polytope.from_box(lower=-hw, upper=hw)
    XC, UC = load(period, "MPC_X_cntr"), load(period, "MPC_U_cntr")
    X = Polytope(np.vstack([XC[:, :4], UC[:, :1] @ K]), np.r_[XC[:, 4], UC[:, 1]])
    r = maximal_rpi(A_K, W, X, state_names=STATES)
    assert r.status == "empty" and r.set is None
    assert "λ = 1" in r.reason and "p_x" in r.reason
    assert 0 in r.rows and 4 in r.rows                     # the rows p <= 10 and -p <= 10


def test_segway_example2_box_bound_has_no_terminal_set_but_64_facets_do():
    """Paper Example 2 (T = 0.1, |theta| <= 0.78, |v| <= 20): with the box outer bound of S_e
    the minimal RPI set is 0.805 wide in theta (> 0.78): certified empty; with a 64-facet
    outer bound it is 0.758 and the maximal RPI set (a cylinder along p_x) exists."""
    from mrverify.sets import Ellipsoid
    A_K, K = segway(0.1)
    E = Ellipsoid(np.diag(1.0 / np.array([0.2, 0.1, 0.05, 0.01]) ** 2))
    X = Polytope(np.vstack([K, -K, [[0, 0, 1, 0]], [[0, 0, -1, 0]]]), [20.0, 20.0, 0.78, 0.78])
    r = maximal_rpi(A_K, E.outer_polytope(), X, state_names=STATES)
    assert r.status == "empty" and r.rows == (2, 3) and "exact arithmetic" in r.reason
    r64 = maximal_rpi(A_K, E.outer_polytope(facets=64), X, state_names=STATES)
    assert r64.status == "converged" and not r64.bounded


def test_non_aligned_unobservable_mode_is_inconclusive():
    # the integrator mode along (1, 1)/sqrt(2) is invisible to F = (1, -1) but not axis-aligned
    R = np.array([[1.0, 1.0], [1.0, -1.0]]) / np.sqrt(2.0)
    A = R @ np.diag([1.0, 0.5]) @ R.T
    X = Polytope(np.array([[1.0, -1.0], [-1.0, 1.0]]), np.array([1.0, 1.0]))
    r = maximal_rpi(A, box(0.01, 0.01), X)
    assert r.status == "unbounded-mode" and r.set is None
    assert "numerically unobservable" in r.reason


# --- Raković et al. 2005, eq. (15) -------------------------------------------------------
def hull_exact(points):
    """Exact 2-D convex hull (monotone chain) of rational points."""
    pts = sorted(set(points))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return lower[:-1] + upper[:-1]


def test_rakovic_2005_example():
    A = np.array([[1.0, 1.0], [0.0, 1.0]])
    B = np.array([[1.0], [1.0]])
    A_K = A - B @ np.array([[1.17, 1.03]])
    np.testing.assert_allclose(A_K, [[-0.17, -0.03], [-1.17, -0.03]], atol=1e-15)
    W = box(1.0, 1.0)
    r = mrpi_outer(A_K, W, eps=5e-5)
    assert r.status == "converged" and r.s == 10
    assert r.alpha == pytest.approx(1.92e-5, rel=0.01)
    assert r.set.n_vertices == 40      # extreme points, not the 66 generators kept
    # exact vertices of F_s = ⊕_{i<s} A^i W (4s = 40 of them)
    Aq = [[Fraction(x) for x in row] for row in A_K]
    sq = [(Fraction(a), Fraction(b)) for a in (-1, 1) for b in (-1, 1)]
    V = [(Fraction(0), Fraction(0))]
    M = [[Fraction(1), Fraction(0)], [Fraction(0), Fraction(1)]]
    for _ in range(r.s):
        img = [(M[0][0] * a + M[0][1] * b, M[1][0] * a + M[1][1] * b) for a, b in sq]
        V = hull_exact([(v[0] + w[0], v[1] + w[1]) for v in V for w in img])
        M = [[sum(M[i][t] * Aq[t][j] for t in range(2)) for j in range(2)] for i in range(2)]
    assert len(V) == 40
    H, k = np.asarray(r.set.A), np.asarray(r.set.b)
    for v in V:
        for row, bi in zip(H, k, strict=True):
            assert Fraction(row[0]) * v[0] + Fraction(row[1]) * v[1] <= Fraction(bi)


BAD = [
    (lambda: maximal_rpi(np.eye(2), box(1.0, 1.0), box(1.0)), ValueError, "X must have dimension 2"),
    (lambda: maximal_rpi([[0.5]], box(1.0), box(1.0), max_iter=0), ValueError, "max_iter must be"),
    (lambda: maximal_rpi([[0.5]], box(1.0), box(1.0), state_names=["a", "b"]), ValueError,
     "state_names must have 1"),
    (lambda: mrpi_outer([[0.5]], box(1.0), eps=0.0), ValueError, "eps must be a positive"),
    (lambda: mrpi_outer([[0.5]], Polytope.from_box(lower=[0.0], upper=[1.0]), eps=1e-3),
     ValueError, "0 in the interior"),
]


@pytest.mark.parametrize("call, exc, match", BAD)
def test_bad_input(call, exc, match):
    with pytest.raises(exc, match=match):
        call()


def test_mrpi_unstable_is_reported():
    r = mrpi_outer([[1.2]], box(1.0), eps=1e-3)
    assert r.status == "unbounded-mode" and r.set is None
