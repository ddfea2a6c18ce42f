"""The Python export: one module, ``mrverify_cert.py``, that needs numpy only.

The same data, monitor, fallback and low level as the C library (:mod:`mrverify.export.c_lang`),
for users without a C toolchain. Doubles are written as ``float.fromhex`` literals (bit for bit);
the monitor uses ``math.nextafter`` after every operation as ``mrverify/runtime/MONITOR.md``
states; the low level's row evaluator is the controller's own generated text
(:func:`mrverify.export.evaluator.python_rows`) and its closed form the very source of
:mod:`mrverify.control.low_level.cbf_closed_form`, so it returns what
:class:`~mrverify.control.low_level.cbf_qp.CbfQp` returns, bit for bit. The module imports
nothing of mrverify.
"""

from __future__ import annotations

import inspect

from mrverify.control.low_level import cbf_closed_form
from mrverify.export.certified import ExportInputs
from mrverify.export.evaluator import python_rows

__all__ = ["python_module"]


def _f(value: float) -> str:
    """A literal of exactly ``value`` (``float.fromhex`` also reads 'inf', '-inf' and 'nan')."""
    return f"float.fromhex({float(value).hex()!r})"


def _tuple(values) -> str:
    items = [_f(v) for v in values]
    return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"


def _tuple2(rows) -> str:
    items = [_tuple(r) for r in rows]
    return "(" + ", ".join(items) + ("," if len(items) == 1 else "") + ")"


_DOC = '''\
"""A certified multi-rate safety controller, exported by mrverify {version} (numpy only).

Design {design_name}; certificate SHA-256 {cert_sha}; design SHA-256 {design_sha}.

At each planner period any QP solver proposes a plan ``v`` (shape (INPUTS, D): the tube MPC's
nominal inputs v_0..v_N) from the measured state ``x``. :func:`monitor` decides whether the
certified constraints hold for it, for every A_K, B_K, K in their certified intervals, in
interval arithmetic (each operation rounded to nearest, then one ``math.nextafter`` step outward
on each end). A plan it refuses is never applied: :func:`fallback` gives the certified shifted
plan. The planner input ``v_0 + K x`` is held for one period, during which :func:`low_level`
(the one-input CLF-CBF QP in closed form) runs at the low-level rate; the plant receives
``v + u``.

Data (all doubles, bit for bit those of the C export):

* ``A_K_LO``/``A_K_HI`` (N x N), ``B_K_LO``/``B_K_HI`` (N x D), ``K_LO``/``K_HI`` (D x N): the
  certified model as intervals; ``K`` the gain rounded to nearest;
* ``ROWS``: the monitor's rows in checking order, each ``(k, kind, index, lo, hi, rhs)``: at
  step k, ``kind`` "state" (a row of X = X_d and S_x, on x_bar_k), "input" (a row of V, on
  v_k + K x_bar_k) or "terminal" (a row of X_F, on x_bar_N); ``index`` its row in the
  certificate's set; ``lo``/``hi`` the coefficient intervals; ``rhs`` the exact certified
  right-hand side ``b - s_k(c)`` rounded down;
* ``V_ROWS``, ``V_RHS``: V as ``V_ROWS[i] * v <= V_RHS[i]``;
* ``U_LO``, ``U_HI``, ``C1``, ``MARGIN``: the low level's input set, CLF slack weight and the
  sampled-data margin nu subtracted from every CBF row.
"""
'''

_CODE = '''
#: Low-level status codes (positions as in the C export).
OPTIMAL, INFEASIBLE, NONFINITE = 0, 1, 2
INF = math.inf


class Decision:
    """A monitor decision: ``accepted``; else ``row`` (index into ROWS, None for a plan of the
    wrong shape or with a non-finite entry), ``upper`` (the row's proved upper bound) and
    ``rhs``; ``label`` names the row ("k=3 state row 1")."""

    __slots__ = ("accepted", "row", "upper", "rhs")

    def __init__(self, accepted, row=None, upper=None, rhs=None):
        self.accepted, self.row, self.upper, self.rhs = accepted, row, upper, rhs

    @property
    def label(self):
        if self.accepted:
            return "accepted"
        if self.row is None:
            return "not a finite plan of shape (INPUTS, D)"
        k, kind, index = ROWS[self.row][:3]
        return f"k={{k}} {{kind}} row {{index}}"

    def __repr__(self):
        return (f"Decision(accepted={{self.accepted}}, row={{self.row}}, label={{self.label!r}}, "
                f"upper={{self.upper!r}}, rhs={{self.rhs!r}})")


def _add(a, b):
    return (math.nextafter(a[0] + b[0], -INF), math.nextafter(a[1] + b[1], INF))


def _mul(x, y):
    p = (x[0] * y[0], x[0] * y[1], x[1] * y[0], x[1] * y[1])
    return (math.nextafter(min(p), -INF), math.nextafter(max(p), INF))


def _dot(lo, hi, vec):
    s = (0.0, 0.0)
    for j in range(len(lo)):
        s = _add(s, _mul((lo[j], hi[j]), vec[j]))
    return s


def monitor(x, v):
    """Decide the plan ``v`` (INPUTS x D nominal inputs) from the measured state ``x`` (N,).

    Returns a :class:`Decision`: accepted when every row of ROWS is proved along the roll-out
    x_bar_0 = x, x_bar_(k+1) = A_K x_bar_k + B_K v_k for every A_K, B_K, K in their intervals;
    otherwise the first failing row.
    """
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    if x.shape != (N,) or v.shape != (INPUTS, D) \\
            or not (np.isfinite(x).all() and np.isfinite(v).all()):
        return Decision(False)
    xs = [[(float(c), float(c)) for c in x]]
    us = []
    for k in range(INPUTS):
        vk = [(float(c), float(c)) for c in v[k]]
        us.append([_add(vk[i], _dot(K_LO[i], K_HI[i], xs[k])) for i in range(D)])
        if k < HORIZON:
            xs.append([_add(_dot(A_K_LO[i], A_K_HI[i], xs[k]), _dot(B_K_LO[i], B_K_HI[i], vk))
                       for i in range(N)])
    for r, (k, kind, _index, lo, hi, rhs) in enumerate(ROWS):
        upper = _dot(lo, hi, us[k] if kind == "input" else xs[k])[1]
        if not upper <= rhs:
            return Decision(False, r, upper, rhs)
    return Decision(True)


def fallback(prev, j, x):
    """The certified shifted plan: ``(tail, v, flags)``.

    ``prev`` is the last accepted plan (INPUTS x D) or None, ``j`` the whole planner periods
    since it was accepted, ``x`` the measured state. ``tail`` is prev[j..N] padded with zeros
    (the plan to monitor from x), ``v = tail[0] + K x`` the planner input to apply (projected
    onto V's interval when it leaves V). ``flags``: 1 no previous plan (v = 0), 2 plan exhausted
    (j > N, v = K x), plus 4 when v was projected onto V; 0 otherwise.
    """
    tail = np.zeros((INPUTS, D))
    if prev is None or j < 0:
        return tail, np.zeros(D), 1
    flags = 0
    if j > HORIZON:
        flags = 2
    else:
        tail[: INPUTS - j] = np.asarray(prev, dtype=float).reshape(INPUTS, D)[j:]
    x = [float(c) for c in np.asarray(x, dtype=float).reshape(N)]
    v = []
    for i in range(D):
        s = 0.0
        for c in range(N):
            s += K[i][c] * x[c]
        v.append(float(tail[0, i]) + s)
    out, lo, hi = False, -INF, INF
    for a, b in zip(V_ROWS, V_RHS):
        if a * v[0] > b:
            out = True
        if a > 0.0:
            q = b / a
            if q < hi:
                hi = q
        elif a < 0.0:
            q = b / a
            if q > lo:
                lo = q
    if out:
        if lo > v[0]:
            v[0] = lo
        if hi < v[0]:
            v[0] = hi
        flags += 4
    return tail, np.array(v), flags

'''

_LOW_LEVEL = '''

def low_level(x, xbar, v):
    """The CLF-CBF QP for one input at ``(x, x_bar, v)``: ``(u, gamma, status)``.

    status OPTIMAL; INFEASIBLE (u the least-violation input, U kept); NONFINITE (u = 0).
    """
    args = tuple(float(a) for a in np.asarray(x, dtype=float).reshape(N)) \\
        + tuple(float(a) for a in np.asarray(xbar, dtype=float).reshape(N)) \\
        + tuple(float(a) for a in np.asarray(v, dtype=float).reshape(D))
    try:
        vals = qp_rows(*args)
    except (ArithmeticError, ValueError):   # math-module overflow or domain error
        return 0.0, math.nan, NONFINITE
    if not math.isfinite(sum(vals)):
        return 0.0, math.nan, NONFINITE
    a_V, b_V = vals[0], vals[1]
    rows = [(vals[2 + 2 * i], vals[3 + 2 * i]) for i in range(QP_HARD_ROWS)]
    lo, hi, ok = interval(rows, U_LO, U_HI)
    if ok:
        u, gamma = solve_1d(a_V, b_V, C1, lo, hi)
        return u, gamma, OPTIMAL
    t, u_lv = least_violation(rows, U_LO, U_HI)
    lo, hi, ok = interval(rows, U_LO, U_HI, relax=t + 1e-12 * (1.0 + abs(t)))
    u = solve_1d(a_V, b_V, C1, lo, hi)[0] if ok else u_lv
    return u, max(0.0, a_V * u - b_V), INFEASIBLE
'''


def python_module(inp: ExportInputs, version: str) -> str:
    """The text of ``mrverify_cert.py``."""
    t, form = inp.table, inp.form
    rows = "\n    ".join(
        f"({r.k}, {r.kind!r}, {r.index}, {_tuple(c[0] for c in r.coeffs)}, "
        f"{_tuple(c[1] for c in r.coeffs)}, {_f(r.rhs)}),  # rhs = round_down({r.rhs_exact})"
        for r in t.rows)
    closed_form = "\n\n".join(inspect.getsource(fn) for fn in (
        cbf_closed_form.interval, cbf_closed_form.solve_1d, cbf_closed_form.least_violation))
    parts = [
        _DOC.format(version=version, design_name=inp.comment_name, cert_sha=t.certificate_sha256,
                    design_sha=t.design_sha256),
        "# Generated by `mrverify export --lang python`; do not edit.\n",
        "import math\n"
        "from math import *  # noqa: F403 (the row evaluator calls sin, cos, sqrt, ...)\n\n",
        "import numpy as np\n\n",
        f'CERTIFICATE_SHA256 = "{t.certificate_sha256}"\n',
        f'DESIGN_SHA256 = "{t.design_sha256}"\n',
        f"N, D, HORIZON, INPUTS = {t.n}, {t.d}, {t.horizon}, {t.inputs}\n",
        f"A_K_LO = {_tuple2([[e[0] for e in r] for r in t.A_K])}\n",
        f"A_K_HI = {_tuple2([[e[1] for e in r] for r in t.A_K])}\n",
        f"B_K_LO = {_tuple2([[e[0] for e in r] for r in t.B_K])}\n",
        f"B_K_HI = {_tuple2([[e[1] for e in r] for r in t.B_K])}\n",
        f"K_LO = {_tuple2([[e[0] for e in r] for r in t.K])}\n",
        f"K_HI = {_tuple2([[e[1] for e in r] for r in t.K])}\n",
        f"K = {_tuple2([inp.K_nearest])}\n",
        f"ROWS = (\n    {rows}\n)\n",
        f"V_ROWS = {_tuple(inp.V_rows)}\n",
        f"V_RHS = {_tuple(inp.V_rhs)}\n",
        f"U_LO, U_HI = {_f(form.ulo)}, {_f(form.uhi)}\n",
        f"C1, MARGIN = {_f(form.c1)}, {_f(inp.margin)}\n",
        f"QP_HARD_ROWS = {len(form.rows.names)}  # {', '.join(form.rows.names)}\n",
        f"QP_LAYOUT = {tuple(form.rows.layout)!r}\n",
        _CODE.format(),
        "\n# The low level's rows: the controller's own generated code (arguments x, xbar, v).\n",
        python_rows(form.evaluator, "qp_rows"),
        "\n\n# The one-input closed form (mrverify.control.low_level.cbf_closed_form, verbatim).\n",
        closed_form,
        _LOW_LEVEL,
    ]
    return "".join(parts)
