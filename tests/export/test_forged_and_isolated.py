"""A forged plan is refused by the C and Python exports naming the same row; the Python export
runs with numpy alone."""

from __future__ import annotations

import json
import subprocess
import sys
from fractions import Fraction
from pathlib import Path

import numpy as np

from tests.export.conftest import ROOT, c_decision, py_decision, runtime_decision

VIOLATION = 1e-9


def _forged(case):
    """An accepted plan with its first input row at k = 0 violated by about 1e-9, and the row."""
    t = case.runtime.table
    x = np.full(t.n, 0.2)
    sol = case.runtime.planner.solve(x)
    assert sol.ok
    v = np.array(sol.v, dtype=float)
    assert runtime_decision(t, x, v)[0] == -1
    r, row = next((i, r) for i, r in enumerate(t.rows) if r.kind == "input" and r.k == 0
                  and r.coeffs_exact[0] != 0)
    a = row.coeffs_exact[0]
    Kx = sum((k * Fraction(float(xi)) for k, xi in zip(t.K_exact[0], x, strict=True)), Fraction(0))
    v[0, 0] = float((row.rhs_exact + Fraction(VIOLATION)) / a - Kx)
    excess = a * (Fraction(float(v[0, 0])) + Kx) - row.rhs_exact     # exact, at the exact K
    assert 0.9 * VIOLATION < excess < 1.1 * VIOLATION
    return x, v, r


def test_a_plan_violating_one_row_by_1e_9_is_refused_naming_that_row(cases):
    for case in cases:
        x, v, r = _forged(case)
        c, p, rt = c_decision(case.c, x, v), py_decision(case.py, x, v), runtime_decision(
            case.runtime.table, x, v)
        assert c[0] == p[0] == rt[0] == r, (case.name, c, p, rt, r)
        assert c == p == rt
        assert c[1] > case.runtime.table.rows[r].rhs
        assert case.py.monitor(x, v).label == case.runtime.table.rows[r].label
        # the same plan with the row met by 1e-9 is accepted by all three
        back = v.copy()
        a = float(case.runtime.table.rows[r].coeffs_exact[0])
        back[0, 0] -= 2 * VIOLATION / a
        assert c_decision(case.c, x, back)[0] == py_decision(case.py, x, back)[0] == -1


_PROBE = r"""
import importlib.abc, json, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "mrverify" or name.startswith("mrverify."):
            raise ImportError("the exported module must not import mrverify")
        return None
sys.meta_path.insert(0, Block())
stdlib = list(sys.path)            # with -S -I: the standard library only
sys.path[:0] = [EXPORT, NUMPY]
import numpy as np
import mrverify_cert as m
x = np.full(m.N, 0.2)
v = np.zeros((m.INPUTS, m.D))
d = m.monitor(x, v)
far = v.copy(); far[0, 0] = 10.0
e = m.monitor(x, far)
u = m.low_level(x, x * 0.9, [0.1])
tail, vf, flags = m.fallback(v + 0.25, 1, x)
print(json.dumps({"accepted": d.accepted, "refused_row": e.row, "upper": e.upper, "u": u[0],
                  "code": u[2], "vf": vf.tolist(), "flags": flags,
                  "mrverify": sorted(k for k in sys.modules if k.split(".")[0] == "mrverify"),
                  "stdlib": stdlib, "path": sys.path}))
"""


def test_the_python_export_runs_with_numpy_only(cases):
    for case in cases:
        code = _PROBE.replace("EXPORT", repr(str(case.py_dir))).replace(
            "NUMPY", repr(str(Path(np.__file__).resolve().parents[1])))
        # -S: no site (no .pth files, so no editable-install finder); -I: no cwd, no PYTHON*
        out = subprocess.run([sys.executable, "-S", "-I", "-c", code], capture_output=True,
                             text=True, check=True, timeout=120)
        got = json.loads(out.stdout)
        assert got["mrverify"] == []
        assert got["path"] == [str(case.py_dir), str(Path(np.__file__).resolve().parents[1]),
                               *got["stdlib"]]
        assert not any("site-packages" in p or Path(p).resolve() == ROOT for p in got["stdlib"])
        x = np.full(case.runtime.table.n, 0.2)
        v = np.zeros((case.runtime.table.inputs, 1))
        far = v.copy()
        far[0, 0] = 10.0
        assert got["accepted"] == (runtime_decision(case.runtime.table, x, v)[0] == -1)
        assert (got["refused_row"], got["upper"]) == runtime_decision(case.runtime.table, x, far)
        (u,), _, status = case.runtime.low_level.solve_flat((*x, *(x * 0.9), 0.1))
        assert (got["u"], got["code"]) == (u, status)
        assert got["vf"] == case.py.fallback(v + 0.25, 1, x)[1].tolist()
