"""The exported monitors (C and Python) decide every plan as the runtime's monitor does.

Per design: 10,000 plans (the planner's own optimal plans, the same perturbed at scales from
1e-13 to 1e-2, and uniformly random plans), then boundary plans: from an accepted plan, one
entry is moved by bisection over the doubles to where the decision flips, and every plan from
16 ulps below to 16 ulps above that point is decided (among them plans whose failing row's
upper bound sits exactly at its right-hand side). Decisions are compared as (first failing
row, its upper bound bit for bit) or accept, across the C library, the Python export and
:func:`mrverify.runtime.monitor.check_plan`.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest

from tests.export.conftest import c_decision, py_decision, runtime_decision

N_PLANS = 10_000


def _bits(f: float) -> int:
    """A monotone integer key of a double (negative doubles below positive ones)."""
    i = struct.unpack("<q", struct.pack("<d", f))[0]
    return i if i >= 0 else -(i & 0x7FFFFFFFFFFFFFFF)


def _from_bits(i: int) -> float:
    return struct.unpack("<d", struct.pack("<Q", i if i >= 0 else (-i) | (1 << 63)))[0]


def _planner_plans(case, rng, count):
    """Optimal plans of the certified planner from random states it can plan from."""
    rt = case.runtime
    n = rt.table.n
    out = []
    tries = 0
    while len(out) < count and tries < 20 * count:
        tries += 1
        x = rng.uniform(-1.0, 1.0, n) * rng.choice([0.2, 0.5, 0.9])
        sol = rt.planner.solve(x)
        if sol.ok:
            out.append((x, np.array(sol.v, dtype=float)))
    assert len(out) >= count // 2, "the certified planner found too few plans"
    return out


def _plans(case, rng):
    base = _planner_plans(case, rng, 200)
    t = case.runtime.table
    plans = list(base)
    while len(plans) < N_PLANS * 2 // 3:
        x, v = base[rng.integers(len(base))]
        scale = 10.0 ** rng.uniform(-13, -2)
        plans.append((x + scale * rng.standard_normal(x.shape) * rng.integers(0, 2),
                      v + scale * rng.standard_normal(v.shape)))
    while len(plans) < N_PLANS:
        plans.append((rng.uniform(-1.5, 1.5, t.n), rng.uniform(-1.5, 1.5, (t.inputs, t.d))))
    return base, plans


def _all_agree(case, x, v):
    c = c_decision(case.c, x, v)
    p = py_decision(case.py, x, v)
    r = runtime_decision(case.runtime.table, x, v)
    assert c == p == r, (case.name, x.tolist(), v.tolist(), c, p, r)
    return r


def _row_upper(table, x, v, r):
    """The runtime's interval upper bound of row ``r`` for the plan (accepted or not)."""
    from mrverify.runtime.monitor import add, dot, rollout

    row = table.rows[r]
    xs = rollout(table, [float(c) for c in x], v.tolist())
    if row.kind == "input":
        vec = [add((float(v[row.k][i]), float(v[row.k][i])), dot(table.K[i], xs[row.k]))
               for i in range(table.d)]
    else:
        vec = xs[row.k]
    return dot(row.coeffs, vec)[1]


@pytest.fixture(scope="module")
def outcomes(cases):
    rng = np.random.default_rng(20261222)
    out = {}
    for case in cases:
        base, plans = _plans(case, rng)
        decisions = [_all_agree(case, x, v) for x, v in plans]
        out[case.name] = (base, plans, decisions)
    return out


def test_ten_thousand_plans_per_design_decided_alike(cases, outcomes):
    assert len(cases) >= 2 and {c.runtime.table.n for c in cases} >= {1, 2}
    for case in cases:
        _, plans, decisions = outcomes[case.name]
        assert len(plans) == N_PLANS
        accepted = sum(d[0] == -1 for d in decisions)
        refused_rows = {d[0] for d in decisions if d[0] >= 0}
        # the plans exercise both outcomes and several different failing rows
        assert accepted >= 100 and N_PLANS - accepted >= 100, (case.name, accepted)
        assert len(refused_rows) >= 3, (case.name, refused_rows)


def test_boundary_plans_decided_alike(cases, outcomes):
    at_rhs = 0
    for case in cases:
        base, _, _ = outcomes[case.name]
        table = case.runtime.table
        flips = 0
        for x, v in base[:60]:
            if runtime_decision(table, x, v)[0] != -1:
                continue
            for k in (0, table.horizon // 2, table.horizon):
                for sign in (1.0, -1.0):
                    far = v.copy()
                    far[k, 0] += sign * 10.0
                    if runtime_decision(table, x, far)[0] == -1:
                        continue
                    lo, hi = _bits(float(v[k, 0])), _bits(float(far[k, 0]))
                    while abs(hi - lo) > 1:          # decision: accept at lo, refuse at hi
                        mid = (lo + hi) // 2
                        trial = v.copy()
                        trial[k, 0] = _from_bits(mid)
                        if runtime_decision(table, x, trial)[0] == -1:
                            lo = mid
                        else:
                            hi = mid
                    flips += 1
                    step = 1 if hi > lo else -1
                    trial = v.copy()
                    trial[k, 0] = _from_bits(hi)
                    binding = runtime_decision(table, x, trial)[0]      # the row that flips
                    seen = set()
                    for off in range(-16, 17):
                        trial = v.copy()
                        trial[k, 0] = _from_bits(lo + step * off)
                        row, _ = _all_agree(case, x, trial)
                        seen.add(row == -1)
                        if _row_upper(table, x, trial, binding) == table.rows[binding].rhs:
                            at_rhs += 1
                    assert seen == {True, False}
        assert flips >= 20, (case.name, flips)
    assert at_rhs > 0, "no boundary plan had a row exactly at its right-hand side"


def test_non_finite_and_malformed_plans_refused_without_a_row(cases):
    for case in cases:
        t = case.runtime.table
        x, v = np.zeros(t.n), np.zeros((t.inputs, t.d))
        for bad_x, bad_v in ((x, np.where(np.arange(v.size).reshape(v.shape) == 1, math.nan, v)),
                             (np.full(t.n, math.inf), v), (x, np.full(v.shape, -math.inf))):
            assert c_decision(case.c, bad_x, bad_v) == (-2, None)
            assert py_decision(case.py, bad_x, bad_v) == (-2, None)
            assert runtime_decision(t, bad_x, bad_v) == (-2, None)
        assert py_decision(case.py, x, v[:-1]) == (-2, None)


def test_the_exported_data_are_the_tables_bit_for_bit(cases):
    import ctypes

    for case in cases:
        t, lib, py = case.runtime.table, case.c, case.py
        n_rows = len(t.rows)
        rhs = (ctypes.c_double * n_rows).in_dll(lib, "mrv_row_rhs")
        assert list(rhs) == [r.rhs for r in t.rows] == [r[5] for r in py.ROWS]
        assert [r[:3] for r in py.ROWS] == [(r.k, r.kind, r.index) for r in t.rows]
        assert py.A_K_LO == tuple(tuple(e[0] for e in r) for r in t.A_K)
        assert py.B_K_HI == tuple(tuple(e[1] for e in r) for r in t.B_K)
        cert = (ctypes.c_char * 65).in_dll(lib, "mrv_certificate_sha256").value.decode()
        design = (ctypes.c_char * 65).in_dll(lib, "mrv_design_sha256").value.decode()
        assert cert == py.CERTIFICATE_SHA256 == t.certificate_sha256
        assert design == py.DESIGN_SHA256 == t.design_sha256
