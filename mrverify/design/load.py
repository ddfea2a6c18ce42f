"""TOML design file -> validated :class:`~mrverify.design.schema.Design`.

Validation is strict: unknown keys, wrong shapes, non-numeric entries,
non-symmetric or indefinite weights, expressions with unknown symbols and
inconsistent timing are :class:`DesignError` naming the file and the key.
"""

from __future__ import annotations

import hashlib
import tomllib
from importlib import resources
from pathlib import Path

import numpy as np
import sympy

from mrverify.design.errors import DesignError
from mrverify.design.reader import Table, as_matrix, as_vector
from mrverify.design.schema import (
    Design,
    ErrorSetSpec,
    GainSpec,
    HalfSpaces,
    LowLevelSpec,
    OuterBoundSpec,
    frozen_array,
)
from mrverify.design.symbolic import ExpressionError, linearize, make_symbols, parse

EMBEDDED_DEFAULT = "segway-example1"


def load_design(path: str | Path) -> Design:
    """Read and validate a design file.

    Raises
    ------
    DesignError
        If the file cannot be read, is not TOML, or any key is invalid.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise DesignError(str(path), "<file>", f"cannot be read: {exc.strerror or exc}") from None
    return load_design_bytes(raw, str(path))


def load_embedded(name: str = EMBEDDED_DEFAULT) -> Design:
    """The design shipped inside the package (the paper's Segway by default)."""
    data = resources.files("mrverify.data").joinpath(f"{name}.toml").read_bytes()
    return load_design_bytes(data, f"<embedded {name}>")


def load_design_bytes(raw: bytes, file: str) -> Design:
    """Validate design-file bytes; ``file`` is used in error messages."""
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise DesignError(file, "<file>", "expected UTF-8 text") from None
    except tomllib.TOMLDecodeError as exc:
        raise DesignError(file, "<file>", f"is not valid TOML: {exc}") from None
    top = Table(data, file)
    design = _build(top, file, hashlib.sha256(raw).hexdigest())
    top.finish()
    return design


def _weight(t: Table, name: str, n: int, *, definite: bool, default=None) -> np.ndarray:
    """A symmetric weight: a list of n diagonal entries or an n x n matrix."""
    value = t.raw(name, default) if default is not None else t.raw(name)
    err = t.error_for(name)
    if isinstance(value, list) and value and all(isinstance(v, list) for v in value):
        M = as_matrix(value, (n, n), err)
    else:
        M = np.diag(as_vector(value, n, err))
    if not np.allclose(M, M.T, rtol=0, atol=1e-12 * max(1.0, np.abs(M).max())):
        raise err("expected a symmetric matrix")
    eig = np.linalg.eigvalsh((M + M.T) / 2)
    scale = max(1.0, np.abs(eig).max())
    if definite and eig.min() <= 1e-12 * scale:
        raise err(f"expected a positive definite matrix; smallest eigenvalue {eig.min():.3g}")
    if not definite and eig.min() < -1e-12 * scale:
        raise err(f"expected a positive semidefinite matrix; smallest eigenvalue {eig.min():.3g}")
    return frozen_array(M)


def _set(t: Table, name: str, states: tuple[str, ...], default=None) -> HalfSpaces:
    """'unbounded', {lower, upper}, {bounds = {name = [lo, hi]}} or {A, b}."""
    n = len(states)
    value = t.raw(name, default) if default is not None else t.raw(name)
    err = t.error_for(name)
    if value == "unbounded":
        return HalfSpaces.universe(n)
    if not isinstance(value, dict):
        raise err(f"expected \"unbounded\" or a table with lower/upper, bounds, or A/b; got {value!r}")
    sub = Table(value, t.file, t.key(name))
    if sub.has("A") or sub.has("b"):
        A = sub.matrix("A", (-1, n))
        b = sub.vector("b", A.shape[0])
        sub.finish()
        if A.shape[0] and np.any(np.all(A == 0, axis=1)):
            raise sub.error("A", "has an all-zero row")
        return HalfSpaces(frozen_array(A), frozen_array(b))
    lower = np.full(n, -np.inf)
    upper = np.full(n, np.inf)
    if sub.has("bounds"):
        bounds = sub.table("bounds")
        for s in list(bounds.data):
            if s not in states:
                raise bounds.error(s, f"unknown name; expected one of {', '.join(states)}")
            lo_hi = bounds.vector(s, 2, allow_inf=True)
            lower[states.index(s)], upper[states.index(s)] = lo_hi
        bounds.finish()
    else:
        lower = sub.vector("lower", n, allow_inf=True)
        upper = sub.vector("upper", n, allow_inf=True)
    sub.finish()
    if np.any(lower > upper):
        i = int(np.argmax(lower > upper))
        raise err(f"lower bound {lower[i]} exceeds upper bound {upper[i]} for {states[i]!r}")
    return HalfSpaces.from_box(lower, upper)


def _expr(t: Table, name: str, syms, value=None) -> sympy.Expr:
    value = t.raw(name) if value is None else value
    try:
        return parse(value, syms)
    except ExpressionError as exc:
        raise t.error(name, str(exc)) from None


def _build(top: Table, file: str, sha: str) -> Design:
    name = top.string("name")
    description = top.string("description", "")

    sysT = top.table("system")
    states = sysT.names("states")
    inputs = sysT.names("inputs")
    if set(states) & set(inputs):
        raise sysT.error("inputs", "input names must differ from state names")
    n, d = len(states), len(inputs)
    x_syms = make_symbols(states)
    f_raw = sysT.raw("f")
    if not isinstance(f_raw, list) or len(f_raw) != n:
        raise sysT.error("f", f"expected a list of {n} expressions (one per state), got {f_raw!r}")
    f = sympy.Matrix([_expr(sysT, "f", x_syms, v) for v in f_raw])
    g_raw = sysT.raw("g")
    if not isinstance(g_raw, list) or len(g_raw) != n or not all(
            isinstance(r, list) and len(r) == d for r in g_raw):
        raise sysT.error("g", f"expected a {n} x {d} matrix of expressions (list of {n} rows of {d})")
    g = sympy.Matrix([[_expr(sysT, "g", x_syms, v) for v in row] for row in g_raw])
    sysT.finish()

    pm = top.table("planning_model")
    if pm.has("linearize_at"):
        if pm.has("A") or pm.has("B"):
            raise pm.error("linearize_at", "give either linearize_at or A and B, not both")
        lin = pm.table("linearize_at")
        x0 = lin.vector("x", n)
        u0 = lin.vector("u", d, np.zeros(d).tolist())
        lin.finish()
        A, B, residual = linearize(f, g, x_syms, x0, u0)
        if np.abs(residual).max() > 1e-9:
            raise lin.error("x", f"is not an equilibrium: f(x) + g(x) u = {residual.tolist()}")
        source = f"linearised at x = {x0.tolist()}, u = {u0.tolist()}"
    else:
        A = pm.matrix("A", (n, n))
        B = pm.matrix("B", (n, d))
        source = "given"
    pm.finish()

    tm = top.table("timing")
    T = tm.number("planner_period", positive=True)
    dt = tm.number("low_level_period", positive=True)
    ratio = T / dt
    if dt > T or abs(ratio - round(ratio)) > 1e-9 * ratio:
        raise tm.error("planner_period",
                       f"expected a whole multiple of low_level_period = {dt}; got {T} (ratio {ratio:.6g})")
    tm.finish()

    reset = top.table("reset", optional=True)
    if reset is None:
        reset_T, reset_p = np.eye(n), np.zeros(n)
    else:
        reset_T = reset.matrix("T", (n, n), np.eye(n).tolist())
        reset_p = reset.vector("p", n, np.zeros(n).tolist())
        reset.finish()

    st = top.table("sets")
    X_c = _set(st, "X_c", states)
    X_d = _set(st, "X_d", states)
    U = _set(st, "U", inputs)
    V = _set(st, "V", inputs)
    h_x = _expr(st, "h_x", x_syms) if st.has("h_x") else None
    se = st.table("S_e")
    e_syms = make_symbols([f"e_{s}" for s in states])
    if se.has("ellipsoid") == se.has("h"):
        raise se.error("ellipsoid", "give exactly one of 'ellipsoid' (semi_axes or Q) or 'h' (expression)")
    if se.has("ellipsoid"):
        el = se.table("ellipsoid")
        if el.has("semi_axes") == el.has("Q"):
            raise el.error("semi_axes", "give exactly one of semi_axes or Q")
        if el.has("semi_axes"):
            axes = el.vector("semi_axes", n)
            if np.any(axes <= 0):
                raise el.error("semi_axes", f"expected positive semi-axes, got {axes.tolist()}")
            Q_e = frozen_array(np.diag(1.0 / axes**2))
        else:
            Q_e = _weight(el, "Q", n, definite=True)
        el.finish()
        e_vec = sympy.Matrix(e_syms)
        Q_rat = sympy.Matrix(n, n, lambda i, j: sympy.nsimplify(Q_e[i, j], rational=True))
        h_e = sympy.Integer(1) - (e_vec.T * Q_rat * e_vec)[0, 0]
        S_e = ErrorSetSpec("ellipsoid", sympy.expand(h_e), Q_e)
    else:
        S_e = ErrorSetSpec("expression", _expr(se, "h", e_syms))
    se.finish()
    so = st.table("S_e_outer")
    kind = so.string("kind", choices=("box", "polytope", "given"))
    facets, given = None, None
    if kind == "polytope":
        facets = so.integer("facets", minimum=2 * n)
        if facets % 2:
            raise so.error("facets", f"expected an even number (± pairs), got {facets}")
    elif kind == "given":
        given = _set(so, "set", states)
        if given.is_universe:
            raise so.error("set", "S_e_outer must be a bounded polytope")
    if kind != "given" and S_e.kind != "ellipsoid":
        raise so.error("kind", "an S_e given by an expression needs kind = \"given\" with its outer polytope")
    so.finish()
    st.finish()

    pl = top.table("planner")
    N = pl.integer("horizon", minimum=1)
    Q = _weight(pl, "Q", n, definite=False)
    R = _weight(pl, "R", d, definite=True)
    Q_F = _weight(pl, "Q_F", n, definite=False)
    goal = frozen_array(pl.vector("goal", n))
    cost_convention = pl.string("cost_convention", "paper", choices=("paper", "published"))
    kt = pl.table("K")
    if kt.has("gain") == kt.has("lqr"):
        raise kt.error("gain", "give exactly one of 'gain' (with 'convention') or 'lqr'")
    if kt.has("gain"):
        K = kt.matrix("gain", (d, n))
        conv = kt.string("convention", choices=("plus", "minus"))
        gain = GainSpec(frozen_array(K if conv == "plus" else -K + 0.0),
                        f"given, convention '{conv}' ({'v = v_bar + K x' if conv == 'plus' else 'v = v_bar - K x, converted'})")
    else:
        lq = kt.table("lqr")
        sub_names = lq.raw("states", list(states))
        if not isinstance(sub_names, list) or not sub_names or any(s not in states for s in sub_names):
            raise lq.error("states", f"expected a non-empty list of state names from {list(states)}")
        idx = tuple(states.index(s) for s in sub_names)
        lqQ = _weight(lq, "Q", len(idx), definite=False)
        lqR = _weight(lq, "R", d, definite=True)
        lq.finish()
        gain = GainSpec(None, f"discrete LQR on states {sub_names}", lqQ, lqR, idx)
    kt.finish()
    pl.finish()

    ll = top.table("low_level")
    low = LowLevelSpec(
        c1=ll.number("c1", positive=True),
        c2=ll.number("c2", positive=True),
        Q_v=_weight(ll, "Q_v", n, definite=True),
        alpha_x=ll.number("alpha_x", 1.0, positive=True),
        alpha_e=ll.number("alpha_e", 1.0, positive=True),
    )
    ll.finish()

    sim = top.table("simulation")
    x_init = frozen_array(sim.vector("initial_state", n))
    duration = sim.number("duration", positive=True)
    sim.finish()

    ver = top.table("verification")
    dom = ver.table("domain")
    lo = dom.vector("lower", n)
    hi = dom.vector("upper", n)
    if np.any(lo >= hi):
        raise dom.error("lower", "expected lower < upper componentwise (a bounded box with interior)")
    dom.finish()
    ver.finish()

    return Design(
        name=name, description=description, path=file, sha256=sha,
        states=states, inputs=inputs, f=f, g=g,
        A=frozen_array(A), B=frozen_array(B), planning_model_source=source,
        planner_period=T, low_level_period=dt,
        reset_T=frozen_array(reset_T), reset_p=frozen_array(reset_p),
        X_c=X_c, X_d=X_d, U=U, V=V, h_x=h_x, S_e=S_e,
        S_e_outer=OuterBoundSpec(kind, facets, given),
        horizon=N, Q=Q, R=R, Q_F=Q_F, goal=goal, gain=gain, cost_convention=cost_convention, low_level=low,
        initial_state=x_init, duration=duration,
        domain_lower=frozen_array(lo), domain_upper=frozen_array(hi),
    )
