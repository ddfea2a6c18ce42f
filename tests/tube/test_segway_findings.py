"""What the tool says about the paper's own Segway examples (README, 'Findings'): the numbers."""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from mrverify.design import load_design
from mrverify.design.schema import GainSpec, OuterBoundSpec
from mrverify.sets import Ellipsoid, Polytope
from mrverify.tube.discretise import discretise
from mrverify.tube.invariant import maximal_rpi
from mrverify.tube.sets_for_design import compute_sets
from mrverify.tube.tube import tube_support
from tests.tube._reference import A_CT, B_CT, STATES, load

SEGWAY = Path(__file__).resolve().parents[2] / "examples" / "segway"
THETA = np.array([0.0, 0.0, 1.0, 0.0])


def _half_width(A_K, W, c=THETA, N=400) -> float:
    """h(F_N, c) = sum_{j<N} h(W, (A_K^j)' c), a lower bound of h(F_inf, c) (A_K's stable part
    contracts by < 0.34 per step along theta, so N = 400 reaches F_inf to the last digit)."""
    return float(tube_support(A_K, W, c, N)[-1, 0])


def test_paper_K_read_literally_is_unstable():
    """Finding 1: the paper prints K = [0, -7.3989, -10.435, -3.7039] with A_bar + B_bar K."""
    design = load_design(SEGWAY / "example1.toml")
    literal = dataclasses.replace(design, gain=GainSpec(-np.asarray(design.gain.K), "literal"))
    ds = compute_sets(literal, horizon=2)
    assert ds.spectral_radius == pytest.approx(7.963, abs=5e-4)
    assert ds.terminal.status != "converged"
    # with the published code's B (12.8/23.7 instead of 12.7/23.7): 7.929
    Ab, Bb = discretise(A_CT, B_CT, 0.5)
    K = load(0.5, "K")[None, :]
    assert max(abs(np.linalg.eigvals(Ab + Bb @ K))) == pytest.approx(7.929, abs=5e-4)


@pytest.mark.parametrize("name, others", [
    ("example1.toml", [0.0810, 0.3237, 0.3237]),
    ("published-code/example1.toml", [0.0876, 0.3383, 0.3383]),      # T = 0.5: below 0.34
    ("example2.toml", [0.6122, 0.7997, 0.7997]),
    ("published-code/example2.toml", [0.6135, 0.8017, 0.8017]),      # T = 0.1
])
def test_the_used_K_has_eigenvalue_one_from_the_position_integrator(name, others):
    """Finding 1: A_K = A_bar - B_bar K_printed has the eigenvalue 1 exactly; the moduli of
    the others."""
    ds = compute_sets(load_design(SEGWAY / name), horizon=2)
    lam = np.linalg.eigvals(ds.A_K)
    one = int(np.argmin(abs(lam - 1.0)))
    assert lam[one] == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(sorted(abs(np.delete(lam, one))), others, atol=5e-5)
    assert ds.spectral_radius == pytest.approx(1.0, abs=1e-12)


def test_example1_terminal_set_is_a_cylinder_along_position():
    """Finding 4: 3 iterations, 6 facets, no position column, invariance proved."""
    ds = compute_sets(load_design(SEGWAY / "example1.toml"))
    t = ds.terminal
    assert (t.status, t.iterations, t.bounded) == ("converged", 3, False)
    A = np.asarray(t.set.A)
    assert A.shape == (6, 4) and np.all(A[:, 0] == 0)
    assert ds.terminal_rows is not None


@pytest.mark.parametrize("name, left, bound, step", [
    ("example1.toml", [0.8608, 1.0, 0.9844, 0.3610], 12.6437, 0.318101),
    ("example2.toml", [0.9534, 1.0, 0.9325, 0.3429], 12.7868, 0.334305),
])
def test_published_code_terminal_set_is_provably_empty(name, left, bound, step):
    """Finding 5: the position mode (lambda = 1, left eigenvector l) is bounded by the state box
    (|l'x| <= bound) and W moves l'x by up to ``step`` each step: no RPI set."""
    ds = compute_sets(load_design(SEGWAY / "published-code" / name))
    t = ds.terminal
    assert t.status == "empty" and t.set is None and ds.terminal_rows is None
    (mode,) = t.modes
    assert mode["eigenvalue"] == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(mode["right"], [1.0, 0.0, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(mode["left"], left, atol=5e-5)
    assert t.rows == (0, 1, 2, 3, 4, 5, 8, 9)
    l_ = np.asarray(mode["left"])
    W = ds.W
    assert float(W.support(l_)) == pytest.approx(step, abs=5e-6)
    assert float(W.support(-l_)) == pytest.approx(step, abs=5e-6)
    # the rows t.rows of X (the state box and |K x| <= 25) bound l'x to [-bound, bound]
    H = ds.constraint_set
    A, b = np.asarray(H.A)[list(t.rows)], np.asarray(H.b)[list(t.rows)]
    for sign in (1.0, -1.0):
        lp = linprog(-sign * l_, A_ub=A, b_ub=b, bounds=[(None, None)] * 4, method="highs")
        assert lp.status == 0 and -lp.fun == pytest.approx(bound, abs=5e-5)


# Finding 6: the half-width h(F_inf, e_theta) of the minimal RPI set of Example 2 (T = 0.1,
# paper error ellipsoid), for S_e_bar a box and 16, 32, 64 facets, with two planning models.
PUBLISHED_MODEL = {None: 0.8046, 16: 0.7934, 32: 0.7821, 64: 0.7576}   # B_2 = 12.8/23.7
PAPER_MODEL = {None: 0.7900, 16: 0.7793, 32: 0.7680, 64: 0.7438}       # linearised, 12.7/23.7


@pytest.mark.parametrize("facets", [None, 16, 32, 64])
def test_example2_minimal_rpi_width_decides_the_terminal_set(facets):
    """With the published code's model, box, 16 and 32 facets are too wide for |theta| <= 0.78
    (0.805, 0.793, 0.782): no RPI set, certified in exact arithmetic; 64 facets (0.758) fit."""
    Ab, Bb = discretise(A_CT, B_CT, 0.1)
    K = -load(0.1, "K")[None, :]
    A_K = Ab + Bb @ K
    E = Ellipsoid(np.diag(1.0 / np.array([0.2, 0.1, 0.05, 0.01]) ** 2))
    W = E.outer_polytope() if facets is None else E.outer_polytope(facets=facets)
    width = _half_width(A_K, W)
    assert width == pytest.approx(PUBLISHED_MODEL[facets], abs=5e-5)
    X = Polytope(np.vstack([K, -K, THETA, -THETA]), [20.0, 20.0, 0.78, 0.78])
    r = maximal_rpi(A_K, W, X, state_names=STATES)
    if width > 0.78:
        assert r.status == "empty" and r.rows == (2, 3) and "exact arithmetic" in r.reason
    else:
        assert r.status == "converged" and not r.bounded


@functools.cache
def _example2_sets(facets):
    design = load_design(SEGWAY / "example2.toml")
    if facets is not None:
        design = dataclasses.replace(design, S_e_outer=OuterBoundSpec("polytope", facets))
    return compute_sets(design)


@pytest.mark.parametrize("facets, status, iterations, rows", [
    (None, "empty", 31, None),
    (16, "converged", 34, 72),
    (32, "converged", 22, 48),
    (64, "converged", 18, 40),
])
def test_example2_shipped_design_terminal_set(facets, status, iterations, rows):
    """The shipped example2.toml linearises the paper's equations (B_2 = 12.7/23.7): the box is
    too wide (0.790), 16 facets already fit (0.779 < 0.78)."""
    ds = _example2_sets(facets)
    assert _half_width(ds.A_K, ds.W) == pytest.approx(PAPER_MODEL[facets], abs=5e-5)
    t = ds.terminal
    assert (t.status, t.iterations) == (status, iterations)
    if rows is None:
        assert t.set is None and "exact arithmetic" in t.reason
    else:
        assert np.asarray(t.set.A).shape == (rows, 4) and not t.bounded
        assert np.all(np.asarray(t.set.A)[:, 0] == 0)                # a cylinder along p_x


def test_example2_finer_outer_bound_gives_a_smaller_tube():
    box, fine = _example2_sets(None), _example2_sets(64)
    assert np.all(fine.state_support <= box.state_support + 1e-12)


def test_published_tube_position_row_at_k10():
    """Finding 2: our support of E_10 along +p_x is 3.37 where x_tightening.txt has 2.78
    (the reference README warns the position row is computed differently)."""
    ds = compute_sets(load_design(SEGWAY / "published-code" / "example1.toml"))
    row = int(np.flatnonzero(np.all(ds.state_rows == np.eye(4)[0], axis=1))[0])
    assert ds.state_support[10, row] == pytest.approx(3.37, abs=5e-3)
    assert abs(load(0.5, "x_tightening")[0, 10]) == pytest.approx(2.78, abs=5e-3)


@pytest.mark.parametrize("name, period, ab, x, u", [
    ("example1.toml", 0.5, 4.19e-5, 1.205e-5, 5.35e-5),
    ("example2.toml", 0.1, 2.55e-5, 8.13e-5, 3.81e-4),
])
def test_published_model_and_tube_match_the_published_code(name, period, ab, x, u):
    """Finding 2: A_bar, B_bar against MPC_A_B.txt (largest relative error) and the supports of
    E_k along v, theta, omega and along K against x_tightening.txt, u_tightening.txt (largest
    absolute error; the files keep 5 significant digits)."""
    ds = compute_sets(load_design(SEGWAY / "published-code" / name))
    ref = load(period, "MPC_A_B")
    err = np.abs(np.hstack([ds.A_bar, ds.B_bar]) - ref)[ref != 0] / np.abs(ref[ref != 0])
    assert err.max() == pytest.approx(ab, rel=0.01)
    rows = [int(np.flatnonzero(np.all(ds.state_rows == np.eye(4)[i], axis=1))[0]) for i in (1, 2, 3)]
    x_err = np.abs(ds.state_support[:, rows].T + load(period, "x_tightening")[1:]).max()
    assert x_err == pytest.approx(x, rel=0.01)
    r = int(np.flatnonzero(ds.input_rows[:, 0] > 0)[0])
    u_err = np.abs(ds.input_support[:, r] + load(period, "u_tightening")).max()
    assert u_err == pytest.approx(u, rel=0.01)
