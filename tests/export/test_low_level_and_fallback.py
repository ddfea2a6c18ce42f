"""The exported low level is the certified runtime's CLF-CBF QP; the fallback is the shifted plan.

The C low level and the Python export are driven along a recorded closed-loop trajectory of the
certified runtime (its states x, nominal states x_bar and held inputs v at every low-level
sample) and at random points where the CBF rows conflict; u is compared with
:meth:`CbfQp.solve_flat` of the runtime's low level to 1e-12 (in practice the translation keeps
the operation order, and the numbers agree bit for bit, which is asserted for the Python export).
"""

from __future__ import annotations

import ctypes

import numpy as np

from tests.export.conftest import as_c

TOL = 1e-12


def _c_low_level(lib, x, xbar, v):
    u, g = ctypes.c_double(), ctypes.c_double()
    code = lib.mrv_low_level(as_c(x), as_c(xbar), as_c(v), ctypes.byref(u), ctypes.byref(g))
    return u.value, g.value, code


def _agree(case, x, xbar, v, worst):
    low = case.runtime.low_level
    (u_ref,), g_ref, code_ref = low.solve_flat(tuple(map(float, (*x, *xbar, *v))))
    u_c, g_c, code_c = _c_low_level(case.c, x, xbar, v)
    u_p, g_p, code_p = case.py.low_level(x, xbar, v)
    assert code_c == code_p == code_ref, (case.name, x, xbar, v)
    assert u_p == u_ref and (g_p == g_ref or (np.isnan(g_p) and np.isnan(g_ref)))
    worst[0] = max(worst[0], abs(u_c - u_ref))
    assert abs(u_c - u_ref) <= TOL * max(1.0, abs(u_ref)), (case.name, u_c, u_ref)
    assert abs(g_c - g_ref) <= TOL * max(1.0, abs(g_ref)) or (np.isnan(g_c) and np.isnan(g_ref))
    return code_ref


def test_low_level_agrees_along_a_whole_certified_trajectory(cases):
    for case in cases:
        traj = case.runtime.simulate()
        worst = [0.0]
        n = len(traj.t)
        assert n >= 1000
        for j in range(n):
            _agree(case, traj.x[j], traj.xbar[j], traj.v[j], worst)
        # the runtime applied the same low level: its recorded u is what the export computes
        u_c = [_c_low_level(case.c, traj.x[j], traj.xbar[j], traj.v[j])[0] for j in range(0, n, 97)]
        assert np.allclose(u_c, traj.u[::97, 0], rtol=0, atol=1e-12)
        assert worst[0] <= TOL


def test_low_level_agrees_where_the_rows_conflict_or_overflow(cases):
    rng = np.random.default_rng(7)
    for case in cases:
        n = case.runtime.table.n
        codes = set()
        worst = [0.0]
        for _ in range(3000):
            x = rng.uniform(-3, 3, n)
            xbar = x - rng.uniform(-0.3, 0.3, n) * rng.choice([0.1, 1.0, 3.0])
            v = rng.uniform(-3, 3, 1)
            codes.add(_agree(case, x, xbar, v, worst))
        huge = np.full(n, 1e200)
        codes.add(_agree(case, huge, -huge, np.array([1e200]), worst))
        assert codes == {0, 1, 2}, (case.name, codes)   # optimal, infeasible, non-finite


def test_qp_rows_are_the_controllers_rows(cases):
    for case in cases:
        low, n = case.runtime.low_level, case.runtime.table.n
        m = len(low.rows.layout)
        x, xbar, v = np.linspace(0.1, 0.3, n), np.linspace(0.05, 0.2, n), np.array([0.4])
        out = (ctypes.c_double * m)()
        case.c.mrv_qp_rows(as_c(x), as_c(xbar), as_c(v), out)
        ref = low._eval(*x, *xbar, *v)
        assert np.allclose(list(out), ref, rtol=1e-13, atol=1e-15)
        assert case.py.qp_rows(*x, *xbar, *v) == tuple(ref)
        assert case.py.QP_LAYOUT == low.rows.layout


def _c_fallback(lib, prev, j, x, t):
    tail = (ctypes.c_double * (t.inputs * t.d))()
    v = (ctypes.c_double * t.d)()
    flags = lib.mrv_fallback(None if prev is None else as_c(prev), j, as_c(x), tail, v)
    return np.array(list(tail)).reshape(t.inputs, t.d), np.array(list(v)), flags


def test_fallback_is_the_shifted_plan_with_the_tube_feedback(cases):
    for case in cases:
        t = case.runtime.table
        x = np.full(t.n, 0.3)
        sol = case.runtime.planner.solve(x)
        assert sol.ok
        prev = np.asarray(sol.v, dtype=float)
        K = np.array([[float(k) for k in row] for row in t.K_exact])
        for j in (0, 1, t.horizon, t.horizon + 1):
            tail_c, v_c, flags_c = _c_fallback(case.c, prev, j, x, t)
            tail_p, v_p, flags_p = case.py.fallback(prev, j, x)
            want = np.zeros_like(prev)
            if j <= t.horizon:
                want[: t.inputs - j] = prev[j:]
            assert np.array_equal(tail_c, want) and np.array_equal(tail_p, want)
            assert np.array_equal(v_c, v_p) and flags_c == flags_p
            assert flags_c == (2 if j > t.horizon else 0)
            assert np.allclose(v_c, want[0] + K @ x, rtol=0, atol=1e-15)
        assert _c_fallback(case.c, None, 0, x, t)[2] == 1 == case.py.fallback(None, 0, x)[2]
        # an input outside V is projected onto V's interval (flag 4)
        far = prev.copy()
        far[1] = 50.0
        _, v_c, flags_c = _c_fallback(case.c, far, 1, x, t)
        _, v_p, flags_p = case.py.fallback(far, 1, x)
        bounds = [b / a for a, b in zip(case.py.V_ROWS, case.py.V_RHS, strict=True) if a > 0]
        assert flags_c == flags_p == 4 and v_c[0] == v_p[0] == min(bounds)
