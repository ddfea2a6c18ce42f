"""Discretisation, LQR gain and the discrete model against the published code."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mrverify.errors import SetError
from mrverify.tube.discretise import (
    DiscreteModel,
    convert_gain,
    discretise,
    lqr_gain,
    spectral_radius,
)
from tests.tube._reference import A_CT, B_CT, load

PERIODS = [0.5, 0.1]


@pytest.mark.parametrize("period", PERIODS)
def test_zoh_matches_published_mpc_a_b(period):
    Ab, Bb = discretise(A_CT, B_CT, period)
    ref = load(period, "MPC_A_B")
    got = np.hstack([Ab, Bb])
    # printed with 5 significant digits: relative 1e-4, absolute 1e-5 for tiny entries
    np.testing.assert_allclose(got, ref, rtol=1e-4, atol=1e-5)


def test_zoh_at_1ms_matches_int_a_b():
    Ab, Bb = discretise(A_CT, B_CT, 0.001)
    np.testing.assert_allclose(np.hstack([Ab, Bb]), load(0.5, "int_A_B"), rtol=1e-4, atol=1e-9)


@pytest.mark.parametrize("period", PERIODS)
def test_lqr_on_subsystem_reproduces_published_gain(period):
    Ab, Bb = discretise(A_CT, B_CT, period)
    K = lqr_gain(Ab, Bb, np.eye(3), 1.0, states=[1, 2, 3])
    K_pub = load(period, "K")
    assert K[0, 0] == 0.0
    np.testing.assert_allclose(K, convert_gain(K_pub, convention="minus"), rtol=1e-4, atol=1e-4)


def test_full_state_lqr_differs_from_published_gain():
    Ab, Bb = discretise(A_CT, B_CT, 0.5)
    K = lqr_gain(Ab, Bb, np.eye(4), 1.0)
    assert abs(K[0, 0]) > 0.1            # the published gain is the sub-system one


@pytest.mark.parametrize("period, rho_plus", [(0.5, 7.9288), (0.1, 1.9063)])
def test_sign_convention_of_the_printed_gain(period, rho_plus):
    Ab, Bb = discretise(A_CT, B_CT, period)
    K_pub = load(period, "K")[None, :]
    # taken literally with the paper's "+": unstable
    assert spectral_radius(Ab + Bb @ convert_gain(K_pub, convention="plus")) == pytest.approx(
        rho_plus, abs=1e-3)
    # the published "-" convention: Schur except the position integrator (exactly 1)
    eig = np.abs(np.linalg.eigvals(Ab + Bb @ convert_gain(K_pub, convention="minus")))
    eig.sort()
    assert eig[-1] == pytest.approx(1.0, abs=1e-12)
    assert eig[-2] < 0.81


def test_discrete_model_build_and_immutability():
    from mrverify.sets import Polytope
    S = Polytope.from_box(lower=-np.array([0.2, 0.1, 0.01, 0.1]),
                          upper=np.array([0.2, 0.1, 0.01, 0.1]))
    K = -load(0.5, "K")[None, :]
    m = DiscreteModel.build(A_CT, B_CT, 0.5, K, S)
    np.testing.assert_array_equal(m.A_K, m.A_bar + m.B_bar @ K)
    np.testing.assert_array_equal(m.A_K[:, 0], [1.0, 0.0, 0.0, 0.0])   # exact integrator
    assert m.spectral_radius == pytest.approx(1.0, abs=1e-12)
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.K = K
    with pytest.raises(ValueError):
        m.A_K[0, 0] = 2.0
    T = np.diag([1.0, 1.0, 1.0, 0.5])
    m2 = DiscreteModel.build(A_CT, B_CT, 0.5, K, S, reset_T=T, reset_p=[0.0, 0.0, 0.0, 0.01])
    np.testing.assert_allclose(m2.A_K, T @ (m.A_bar + m.B_bar @ K))
    assert m2.W.support(np.array([0.0, 0.0, 0.0, 1.0])) == pytest.approx(0.06)
    assert m2.W.support(np.array([0.0, 0.0, 0.0, -1.0])) == pytest.approx(0.04)


def _box():
    from mrverify.sets import Polytope
    return Polytope.from_box(lower=[-1.0, -1.0], upper=[1.0, 1.0])


BAD = [
    (lambda: discretise([[0.0, 1.0]], [[0.0]], 0.5), SetError, r"A must be a non-empty square array of shape \(n, n\); got shape \(1, 2\)"),
    (lambda: discretise(np.eye(2), np.ones((3, 1)), 0.5), SetError, r"B must have shape \(2, n\) with 2 rows; got shape \(3, 1\)"),
    (lambda: discretise(np.eye(2), np.ones((2, 1)), 0.0), ValueError, "period must be a positive"),
    (lambda: discretise(np.eye(2), np.ones((2, 1)), -1), ValueError, "period must be a positive"),
    (lambda: discretise(np.eye(2), np.ones((2, 1)), "x"), TypeError, "period must be a positive"),
    (lambda: discretise([[np.nan]], [[1.0]], 1.0), SetError, "A must not contain NaN; got 1 NaN"),
    (lambda: discretise([[np.inf]], [[1.0]], 1.0), SetError, "A must be finite; got 1 infinite"),
    (lambda: discretise("ab", [[1.0]], 1.0), SetError, r"A must be a numeric array of shape \(n, n\)"),
    (lambda: convert_gain([1.0], convention="paper"), ValueError, "accepted: 'plus', 'minus'"),
    (lambda: lqr_gain(np.eye(2), np.ones((2, 1)), np.eye(2), 1.0, states=[0, 5]), ValueError,
     "states must be distinct"),
    (lambda: lqr_gain(np.eye(2), np.ones((2, 1)), np.eye(3), 1.0), SetError, r"Q must have shape \(2, 2\) with 2 rows; got shape \(3, 3\)"),
    (lambda: DiscreteModel.build(np.eye(2), np.ones(2), 0.5, [[1.0, 2.0, 3.0]], _box()),
     SetError, r"K must have shape \(1, 2\) with 2 columns; got shape \(1, 3\)"),
    (lambda: DiscreteModel.build(np.eye(3), np.ones(3), 0.5, [[1.0, 2.0, 3.0]], _box()),
     ValueError, "S_e_outer must be a set of dimension 3"),
    (lambda: DiscreteModel.build(np.eye(2), np.ones(2), 0.5, [[1.0, 2.0]], _box(), reset_p=[1.0]),
     ValueError, r"reset_p must have shape \(2,\)"),
]


@pytest.mark.parametrize("call, exc, match", BAD)
def test_bad_input(call, exc, match):
    with pytest.raises(exc, match=match):
        call()
