"""Tube supports, tube polytopes and tightening."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mrverify.sets import Ellipsoid, Polytope
from mrverify.tube.discretise import discretise
from mrverify.tube.tighten import tighten, tightened_constraints
from mrverify.tube.tube import (
    interface_dict,
    outer_bound_ratios,
    tube_interface,
    tube_polytopes,
    tube_support,
)
from tests.tube._reference import A_CT, B_CT, load

N = 10


def published(period):
    Ab, Bb = discretise(A_CT, B_CT, period)
    K = -load(period, "K")[None, :]
    hw = load(period, "CLF_CBF_parameters")
    W = Polytope.from_box(lower=-hw, upper=hw)
    return Ab + Bb @ K, K, W


@pytest.mark.parametrize("period", [0.5, 0.1])
@pytest.mark.parametrize("sound", [False, True])
def test_tube_supports_match_published_tightening(period, sound):
    A_K, K, W = published(period)
    h = tube_support(A_K, W, np.vstack([np.eye(4), K]), N, sound=sound)
    x_t, u_t = load(period, "x_tightening"), load(period, "u_tightening")
    assert h.shape == (N + 1, 5)
    # rows v, theta, omega of x_tightening hold minus the support (row p is not comparable)
    np.testing.assert_allclose(h[:, 1:4].T, -x_t[1:4], atol=1e-3, rtol=0)
    np.testing.assert_allclose(h[:, 4], -u_t, atol=1e-3, rtol=0)


def test_sound_supports_are_upper_and_tight():
    A_K, K, W = published(0.5)
    C = np.vstack([np.eye(4), -np.eye(4), K])
    f, s = tube_support(A_K, W, C, N), tube_support(A_K, W, C, N, sound=True)
    assert np.all(s >= f)
    np.testing.assert_allclose(s, f, rtol=1e-12, atol=1e-15)


def test_input_tightening_matches_published():
    A_K, K, W = published(0.5)
    X = Polytope(load(0.5, "MPC_X_cntr")[:, :4], load(0.5, "MPC_X_cntr")[:, 4])
    V = Polytope(load(0.5, "MPC_U_cntr")[:, :1], load(0.5, "MPC_U_cntr")[:, 1])
    tc = tightened_constraints(X, V, K, A_K, W, N)
    assert tc.feasible
    np.testing.assert_allclose(tc.input_b[:, 0], 25 + load(0.5, "u_tightening"), atol=1e-3)
    np.testing.assert_allclose(tc.state_b[:, 1], 5 + load(0.5, "x_tightening")[1], atol=1e-3)


# --- the paper's ellipsoidal S_e ---------------------------------------------------------
SEMI = np.array([0.2, 0.1, 0.05, 0.01])


def paper_ratio_table():
    A_K, K, _ = published(0.5)
    E = Ellipsoid(np.diag(1.0 / SEMI**2))
    C = np.vstack([np.eye(4), -np.eye(4), K, -K])
    return outer_bound_ratios(A_K, E, C, N, facets=(None, 16, 32)), A_K, E, C


def test_outer_bound_tightening_is_never_smaller_than_ellipsoidal():
    ratios, A_K, E, C = paper_ratio_table()
    # exact ellipsoidal support by hand: Σ_j sqrt(c' A^j Q^-1 A^j' c)
    Sig = np.diag(SEMI**2)
    by_hand = np.zeros((N + 1, C.shape[0]))
    Aj = np.eye(4)
    for k in range(1, N + 1):
        D = C @ Aj
        by_hand[k] = by_hand[k - 1] + np.sqrt(np.einsum("ij,jk,ik->i", D, Sig, D))
        Aj = A_K @ Aj
    np.testing.assert_allclose(tube_support(A_K, E, C, N), by_hand, rtol=1e-12)
    for f, r in ratios.items():
        assert r.shape == (N + 1, C.shape[0])
        assert np.all(r >= 1.0 - 1e-12), f"facets={f}: outer bound smaller than the ellipsoid"


# --- tube polytopes ----------------------------------------------------------------------
def exact_tube_points(A, W_vertices, k, rng, count):
    """Exact rational points of E_k = Σ_{j<k} A^j W (random vertex choices)."""
    Aq = [[Fraction(x) for x in row] for row in A]
    n = len(Aq)
    pts = []
    for _ in range(count):
        e = [Fraction(0)] * n
        for _j in range(k):            # e <- A e + w  (Horner form of Σ A^j w_j)
            w = W_vertices[rng.integers(len(W_vertices))]
            e = [sum((Aq[i][c] * e[c] for c in range(n)), Fraction(0)) + Fraction(w[i])
                 for i in range(n)]
        pts.append(e)
    return pts


def inside_exact(P, pts):
    A, b = np.asarray(P.A), np.asarray(P.b)
    return all(sum((Fraction(a) * x for a, x in zip(row, p, strict=True)), Fraction(0))
               <= Fraction(bi) for p in pts for row, bi in zip(A, b, strict=True))


def test_tube_polytopes_are_outer_and_tight():
    A = np.array([[0.6, 0.3], [-0.2, 0.5]])
    W = Polytope.from_box(lower=[-0.1, -0.05], upper=[0.1, 0.05])
    tube = tube_polytopes(A, W, 6)
    assert len(tube) == 7 and all(tube.exact) and tube.first_outer is None
    rng = np.random.default_rng(0)
    dirs = rng.standard_normal((20, 2))
    h = tube_support(A, W, dirs, 6)
    for k, P in enumerate(tube):
        assert inside_exact(P, exact_tube_points(A, W.vertices, k, rng, 30))
        np.testing.assert_allclose(P.support(dirs), h[k], rtol=1e-9, atol=1e-12)


def test_tube_polytopes_complexity_control_reports_and_stays_outer():
    A = np.array([[0.6, 0.3], [-0.2, 0.5]])
    W = Polytope.from_box(lower=[-0.1, -0.05], upper=[0.1, 0.05])
    full = tube_polytopes(A, W, 8)
    capped = tube_polytopes(A, W, 8, max_vertices=8)
    assert capped.first_outer is not None
    k0 = capped.first_outer
    assert full.n_vertices[k0] > 8
    assert all(capped.exact[:k0]) and not any(capped.exact[k0:])
    rng = np.random.default_rng(1)
    for k in range(k0, 9):
        assert inside_exact(capped[k], exact_tube_points(A, W.vertices, k, rng, 30))
        assert full[k] <= capped[k]


def stable_matrices(n):
    # entries on a grid of 1/16: near-degenerate data (e.g. an entry of 1e-9) makes cdd's float
    # facet enumeration fail with a SetError, which is not what these tests are about
    return st.lists(st.integers(-16, 16).map(lambda i: i / 16), min_size=n * n,
                    max_size=n * n).map(
        lambda v: np.array(v).reshape(n, n)).filter(
        lambda M: np.max(np.abs(np.linalg.eigvals(M))) > 1e-3).map(
        lambda M: M * (0.85 / np.max(np.abs(np.linalg.eigvals(M)))))


@settings(deadline=None, derandomize=True, max_examples=8)
@given(A=stable_matrices(2), hw=st.lists(st.floats(0.01, 1.0), min_size=2, max_size=2))
def test_support_sums_equal_polytope_tube(A, hw):
    W = Polytope.from_box(lower=-np.array(hw), upper=np.array(hw))
    dirs = np.random.default_rng(2).standard_normal((8, 2))
    h = tube_support(A, W, dirs, 5)
    tube = tube_polytopes(A, W, 5)
    for k in range(6):
        np.testing.assert_allclose(tube[k].support(dirs), h[k], rtol=1e-7, atol=1e-9)


@settings(deadline=None, derandomize=True, max_examples=8)
@given(A=stable_matrices(3), seed=st.integers(0, 2**16))
def test_tightened_sets_are_inner(A, seed):
    rng = np.random.default_rng(seed)
    X = Polytope(np.vstack([np.eye(3), -np.eye(3), rng.standard_normal((3, 3))]),
                 np.r_[np.full(6, 2.0), np.full(3, 3.0)])
    V = Polytope.from_box(lower=[-5.0], upper=[5.0])
    W = Polytope.from_box(lower=[-0.1] * 3, upper=[0.1] * 3)
    K = rng.standard_normal((1, 3))
    tc = tightened_constraints(X, V, K, A, W, 4)
    assert tc.feasible
    for k in range(5):
        Xk = tc.state_set(k)
        Vt = np.asarray(Xk.vertices)
        c, _ = Xk.chebyshev_center()
        lam = rng.dirichlet(np.ones(len(Vt)), size=5)
        cand = np.vstack([Vt, c + (1 - 1e-12) * (Vt - c), lam @ Vt])
        xs = [x for x in cand if inside_exact(Xk, [[Fraction(v) for v in x]])]  # exactly inside
        assert len(xs) >= len(Vt)
        for e in exact_tube_points(A, W.vertices, k, rng, 5):
            pts = [[Fraction(x) + ei for x, ei in zip(xv, e, strict=True)] for xv in xs]
            assert inside_exact(X, pts)


def test_tighten_rounds_down_and_detects_empty():
    X = Polytope.from_box(lower=[-1.0, -1.0], upper=[1.0, 1.0])
    Xt = tighten(X, [0.1] * 4)
    assert np.all(np.asarray(Xt.b) <= 0.9) and np.all(np.asarray(Xt.b) >= 0.9 - 1e-15)
    V = Polytope.from_box(lower=[-1.0], upper=[1.0])
    W = Polytope.from_box(lower=[-0.3, -0.3], upper=[0.3, 0.3])
    tc = tightened_constraints(X, V, [[0.0, 1.0]], 0.9 * np.eye(2), W, 5)
    assert not tc.feasible
    first = tc.empty[0]
    # h(E_k, e_1) = 0.3 Σ_{j<k} 0.9^j exceeds 1 at k = 4 (0.3 * 3.439 = 1.03)
    assert (first.kind, first.k) == ("state", 4)
    assert set(first.rows) == {0, 2}
    assert any(e.kind == "input" and e.k == 4 for e in tc.empty)


def test_tightened_constraints_terminal():
    A_K, K, W = published(0.5)
    X = Polytope(load(0.5, "MPC_X_cntr")[:, :4], load(0.5, "MPC_X_cntr")[:, 4])
    V = Polytope.from_box(lower=[-25.0], upper=[25.0])
    XF = Polytope.from_box(lower=[-1.0] * 4, upper=[1.0] * 4)
    tc = tightened_constraints(X, V, K, A_K, W, N, terminal=XF)
    h = tube_support(A_K, W, np.asarray(XF.A), N)[N]
    np.testing.assert_allclose(tc.terminal_b, 1.0 - h, atol=1e-12)
    assert np.all(tc.terminal_b < 1.0 - h + 1e-15)
    assert tc.terminal_set().dim == 4
    with pytest.raises(ValueError):
        tc.state_b[0, 0] = 0.0                       # immutable values
    with pytest.raises(AttributeError):
        tc.N = 3


def test_interface_dict_keys_and_values():
    A_K, K, W = published(0.5)
    d = tube_interface(A_K, W, K, N)
    assert set(d) == {"N", "state_support_pos", "state_support_neg", "input_support"}
    assert d["N"] == N and len(d["state_support_pos"]) == N + 1
    assert np.allclose(np.array(d["input_support"])[:, 0], -load(0.5, "u_tightening"), atol=1e-3)
    assert d["state_support_pos"][0] == [0.0] * 4
    with pytest.raises(ValueError, match="share N\\+1 rows"):
        interface_dict([[0.0]], [[0.0], [1.0]], [[0.0]])


def _W():
    return Polytope.from_box(lower=[-1.0, -1.0], upper=[1.0, 1.0])


BAD = [
    (lambda: tube_support(np.ones((2, 3)), _W(), np.eye(2), 3), ValueError, "A_K must be a non-empty square"),
    (lambda: tube_support(np.eye(2), _W(), np.ones((2, 3)), 3), ValueError,
     r"directions must have shape \(m, 2\) with 2 columns; got shape \(2, 3\)"),
    (lambda: tube_support(np.eye(2), _W(), np.eye(2), -1), ValueError, "horizon N must be"),
    (lambda: tube_support(np.eye(2), _W(), np.eye(2), 2.5), ValueError, "horizon N must be"),
    (lambda: tube_support(np.eye(3), _W(), np.eye(3), 2), ValueError, "W must have dimension 3"),
    (lambda: tube_support(np.eye(2), "W", np.eye(2), 2), TypeError, "W must be a Polytope"),
    (lambda: tube_support(np.eye(2), Polytope.from_box(lower=[-1, -np.inf], upper=[1, 1]),
                          np.eye(2), 2), ValueError, "W must be bounded"),
    (lambda: tighten(_W(), [1.0]), ValueError, "one entry per row"),
]


@pytest.mark.parametrize("call, exc, match", BAD)
def test_bad_input(call, exc, match):
    with pytest.raises(exc, match=match):
        call()
