"""TOML design file -> validated :class:`~mrverify.design.schema.Design`.

Validation is strict: unknown keys, wrong shapes, non-numeric entries,
non-symmetric or indefinite weights, expressions with unknown symbols and
inconsistent timing are :class:`DesignError` naming the file and the key.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import tomllib
from fractions import Fraction
from importlib import resources
from pathlib import Path
from types import MappingProxyType

import numpy as np
import sympy

from mrverify.design.errors import DesignError
from mrverify.design.limits import LIMITS
from mrverify.design.load_sets import read_error_sets, read_set
from mrverify.design.load_weights import weight
from mrverify.design.reader import Table, exact_of, exact_values, parse_toml
from mrverify.design.schema import (
    Design,
    GainSpec,
    LinearizationPoint,
    LowLevelSpec,
    ModelParameters,
    frozen_array,
)
from mrverify.design.smooth import nonfinite_on_box, singularity_at
from mrverify.design.symbolic import ExpressionError, affine_form, linearize, make_symbols, parse
from mrverify.design.toml_text import dumps
from mrverify.design.uncertainty import read_uncertainty
from mrverify.errors import excerpt
from mrverify.io import FileRefused, read_regular_file

EMBEDDED_DEFAULT = "segway-example1"


def load_design(path: str | Path) -> Design:
    """Read and validate a design file.

    Raises
    ------
    DesignError
        If the file cannot be read, is not TOML, or any key is invalid.
    """
    path = Path(path)
    try:     # a regular file only, at most the limit + 1 bytes read (never /dev/zero or a FIFO)
        raw = read_regular_file(path, limit=LIMITS["file_bytes"], what="the design file")
    except FileRefused as exc:
        raise DesignError(str(path), "<file>", str(exc)) from None
    except OSError as exc:
        raise DesignError(str(path), "<file>", f"cannot be read: {exc.strerror or exc}") from None
    return load_design_bytes(raw, str(path))


def load_embedded(name: str = EMBEDDED_DEFAULT) -> Design:
    """The design shipped inside the package (the paper's Segway by default)."""
    data = resources.files("mrverify.data").joinpath(f"{name}.toml").read_bytes()
    return load_design_bytes(data, f"<embedded {name}>")


def load_design_bytes(raw: bytes, file: str) -> Design:
    """Validate design-file bytes; ``file`` is used in error messages."""
    if len(raw) > LIMITS["file_bytes"]:
        raise DesignError(file, "<file>", f"is {len(raw)} bytes; the limit is {LIMITS['file_bytes']}")
    try:
        data = parse_toml(raw.decode("utf-8"))
    except UnicodeDecodeError:
        raise DesignError(file, "<file>", "expected UTF-8 text") from None
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        detail = exc if isinstance(exc, tomllib.TOMLDecodeError) else "nested too deeply"
        raise DesignError(file, "<file>", f"is not valid TOML: {str(detail)[:200]}") from None
    top = Table(data, file)
    design = _build(top, file, hashlib.sha256(raw).hexdigest(), exact_values(data))
    read_uncertainty(top, design)   # the optional [uncertainty] table (design/uncertainty.py)
    monitor = _runtime(top)
    top.finish()
    return dataclasses.replace(design, toml=dumps(data), runtime_monitor=monitor)


def _runtime(top: Table) -> bool:
    """``[runtime] monitor``: true when the design is run by the certified runtime (default false)."""
    rt = top.table("runtime", optional=True)
    if rt is None:
        return False
    value = rt.raw("monitor", False)
    if not isinstance(value, bool):
        raise rt.error("monitor", f"expected true or false, got {excerpt(value)}")
    rt.finish()
    return value


def _expr(t: Table, name: str, syms, value=None, where: str = "") -> sympy.Expr:
    value = t.raw(name) if value is None else value
    try:
        return parse(value, syms)
    except ExpressionError as exc:
        raise t.error(name, f"{where}{exc}") from None


_MAX_PARAMETERS = 32     # names in [system.parameters]


def _parameters(sysT: Table, taken: tuple[str, ...]):
    """``[system.parameters]``: ``name = number`` constants f and g may use (names, exact values)."""
    from mrverify.design.expr import RESERVED_NAMES, check_name

    pt = sysT.table("parameters", optional=True)
    if pt is None:
        return (), ()
    if len(pt.data) > _MAX_PARAMETERS:
        raise pt.error(next(iter(pt.data)), f"expected at most {_MAX_PARAMETERS} parameters (the limit), "
                                            f"got {len(pt.data)}")
    names, values = [], []
    for name in list(pt.data):
        if not name.isidentifier():
            raise pt.error(name, "a parameter name: an identifier (letters, digits, '_')")
        why = check_name(name)
        if why is not None:
            raise pt.error(name, f"a parameter name: {why}; reserved names: "
                                 f"{', '.join(sorted(RESERVED_NAMES))} and names starting with '_'")
        if name in taken:
            raise pt.error(name, "a parameter name that is not a state or input name")
        pt.number(name)
        names.append(name)
        values.append(exact_of(pt.data[name]))
    pt.finish()
    return tuple(names), tuple(values)


def _system(top: Table):
    """States, inputs, symbols and the nominal f, g; and ModelParameters (or None).

    With ``[system.parameters]`` the expressions are parsed with the parameter
    symbols and the nominal values are substituted as exact rationals at once.
    """
    sysT = top.table("system")
    states = sysT.names("states", LIMITS["states"])
    inputs = sysT.names("inputs", LIMITS["inputs"])
    if set(states) & set(inputs):
        raise sysT.error("inputs", "input names must differ from state names")
    n, d = len(states), len(inputs)
    x_syms = make_symbols(states)
    p_names, p_values = _parameters(sysT, states + inputs)
    p_syms = make_symbols(p_names)
    syms = x_syms + p_syms
    f_raw = sysT.raw("f")
    if not isinstance(f_raw, list) or len(f_raw) != n:
        raise sysT.error("f", f"expected a list of {n} expressions (one per state), got {excerpt(f_raw)}")
    f = sympy.Matrix([_expr(sysT, "f", syms, v, f"entry {i} ({states[i]}): ")
                      for i, v in enumerate(f_raw)])
    g_raw = sysT.raw("g")
    if not isinstance(g_raw, list) or len(g_raw) != n or not all(
            isinstance(r, list) and len(r) == d for r in g_raw):
        raise sysT.error("g", f"expected a {n} x {d} matrix of expressions (list of {n} rows of {d})")
    g = sympy.Matrix([[_expr(sysT, "g", syms, v, f"row {i}, column {j}: ") for j, v in enumerate(row)]
                      for i, row in enumerate(g_raw)])
    sysT.finish()
    params = None
    if p_names:
        params = ModelParameters(p_names, p_values, f, g)
        nominal = {s: sympy.Rational(v.numerator, v.denominator) for s, v in zip(p_syms, p_values, strict=True)}
        f, g = f.xreplace(nominal), g.xreplace(nominal)
        for label, exprs in (("f", list(f)), ("g", list(g))):
            if any(e.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo) for e in exprs):
                raise sysT.error(label, "is not finite at the nominal parameter values "
                                        f"({dict(zip(p_names, map(str, p_values), strict=True))})")
    return states, inputs, x_syms, f, g, params


def _planning_model(top: Table, f, g, x_syms, n: int, d: int):
    pm = top.table("planning_model")
    if pm.has("linearize_at"):
        if pm.has("A") or pm.has("B"):
            raise pm.error("linearize_at", "give either linearize_at or A and B, not both")
        lin = pm.table("linearize_at")
        x0 = lin.vector("x", n)
        u0 = lin.vector("u", d, [0] * d)
        x0_exact = [exact_of(v) for v in lin.data["x"]]
        u0_exact = [exact_of(v) for v in lin.data.get("u", [0] * d)]
        lin.finish()
        point = {s: sympy.Rational(v.numerator, v.denominator) for s, v in zip(x_syms, x0_exact, strict=True)}
        for label, exprs in (("system.f", list(f)), ("system.g", list(g))):
            for i, e in enumerate(exprs):
                why = singularity_at(e, point)
                if why is not None:
                    raise lin.error("x", f"{label} entry {i} is not real, finite and differentiable at "
                                         f"the linearisation point x = {x0.tolist()}: {why}")
        A, B, residual = linearize(f, g, x_syms, x0_exact, u0_exact)
        if not np.all(np.abs(residual) <= 1e-9):
            raise lin.error("x", f"is not an equilibrium: f(x) + g(x) u = {residual.tolist()}")
        source = f"linearised at x = {x0.tolist()}, u = {u0.tolist()}"
        at = LinearizationPoint(tuple(Fraction(v) for v in x0_exact), tuple(Fraction(v) for v in u0_exact))
    else:
        A = pm.matrix("A", (n, n))
        B = pm.matrix("B", (n, d))
        source = "given"
        at = None
    pm.finish()
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))
            and np.abs(A).max(initial=0) <= float(LIMITS["magnitude"])
            and np.abs(B).max(initial=0) <= float(LIMITS["magnitude"])):
        raise pm.error("linearize_at", f"the planning model has entries beyond |x| <= "
                                       f"{float(LIMITS['magnitude']):.0e}")
    return A, B, source, at


def _timing(top: Table, A: np.ndarray):
    tm = top.table("timing")
    T = tm.number("planner_period", positive=True)
    dt = tm.number("low_level_period", positive=True)
    T_q, dt_q = exact_of(tm.data["planner_period"]), exact_of(tm.data["low_level_period"])
    for key, value in (("planner_period", T_q), ("low_level_period", dt_q)):
        lo, hi = LIMITS[key]
        if not lo <= value <= hi:
            raise tm.error(key, f"expected a period in [{float(lo):g}, {float(hi):g}] s, got {float(value):g}")
    ratio = T_q / dt_q
    if ratio.denominator != 1:
        raise tm.error("planner_period", f"expected a whole multiple of low_level_period = {dt}; got {T} "
                                         f"(ratio {float(ratio):.6g}, exactly {ratio})")
    if ratio > LIMITS["steps_per_period"]:
        raise tm.error("planner_period", f"planner_period / low_level_period = {ratio}; the limit is "
                                         f"{LIMITS['steps_per_period']} low-level steps per period")
    try:
        growth = float(np.max(np.linalg.eigvals(A).real)) * T
    except np.linalg.LinAlgError:
        raise top.error("planning_model", "the eigenvalues of A could not be computed") from None
    if growth > math.log(LIMITS["growth"]):
        raise tm.error("planner_period", f"the planning model grows by exp({growth:.3g}) over one period "
                                         f"(max Re eig(A) * T); beyond exp({math.log(LIMITS['growth']):.3g}) "
                                         "= 1e8 the discretisation is not numerically meaningful: use a "
                                         f"period below {math.log(LIMITS['growth']) / growth * T:.3g} s")
    tm.finish()
    return T, dt


def _gain(pl: Table, states, n: int, d: int) -> GainSpec:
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
        if len(set(sub_names)) != len(sub_names):
            raise lq.error("states", f"expected distinct state names, got {excerpt(sub_names)}")
        idx = tuple(states.index(s) for s in sub_names)
        lqQ, _ = weight(lq, "Q", len(idx), definite=False)
        lqR, _ = weight(lq, "R", d, definite=True)
        lq.finish()
        gain = GainSpec(None, f"discrete LQR on states {sub_names}", lqQ, lqR, idx)
    kt.finish()
    return gain


def _margin(ll) -> float | str:
    """``low_level.sampled_data_margin``: a number in [0, the limit] or ``"auto"`` (default 0)."""
    if ll.raw("sampled_data_margin", 0) == "auto":
        return "auto"
    try:
        value = ll.number("sampled_data_margin", 0, nonnegative=True)
    except DesignError:
        raise ll.error("sampled_data_margin", f"expected a number in [0, {LIMITS['sampled_data_margin']}] "
                                              f"or \"auto\", got {excerpt(ll.raw('sampled_data_margin'))}") from None
    if value > LIMITS["sampled_data_margin"]:
        raise ll.error("sampled_data_margin", f"expected a number in [0, {LIMITS['sampled_data_margin']}] "
                                              f"(the limit) or \"auto\", got {excerpt(value)}")
    return value


def _domain_checks(top: Table, f, g, x_syms, h_x, lo, hi) -> None:
    """f, g and h_x finite and real on a sample of the verification domain."""
    for label, exprs in (("system.f", list(f)), ("system.g", list(g)), ("sets.h_x", [h_x])):
        if exprs == [None]:
            continue
        bad = nonfinite_on_box(exprs, x_syms, lo, hi)
        if bad is not None:
            file, (i, point) = top.file, bad
            raise DesignError(file, label, f"entry {i} is not finite and real on the verification domain: "
                                           f"at x = {np.round(point, 6).tolist()} it has no finite real value")


def _with_set_files(exact, sets: dict, read: dict, given) -> MappingProxyType:
    """``exact`` plus ``sets.<name>.A`` / ``.b`` for each set read from a sets file (its exact rows)."""
    out = dict(exact)
    for name, q in read.items():
        if isinstance(sets.get(name), dict) and "file" in sets[name]:
            out[f"sets.{name}.A"], out[f"sets.{name}.b"] = q.A, q.b
    outer = sets.get("S_e_outer", {}).get("set")
    if given is not None and isinstance(outer, dict) and "file" in outer:     # doubles: exact as they are
        out["sets.S_e_outer.set.A"] = tuple(tuple(Fraction(x) for x in r) for r in given.A.tolist())
        out["sets.S_e_outer.set.b"] = tuple(Fraction(x) for x in given.b.tolist())
    return MappingProxyType(out)


def _build(top: Table, file: str, sha: str, exact) -> Design:
    name = top.string("name")
    description = top.string("description", "")
    states, inputs, x_syms, f, g, params = _system(top)
    n, d = len(states), len(inputs)
    A, B, source, linearize_at = _planning_model(top, f, g, x_syms, n, d)
    T, dt = _timing(top, A)

    reset = top.table("reset", optional=True)
    if reset is None:
        reset_T, reset_p = np.eye(n), np.zeros(n)
    else:
        reset_T = reset.matrix("T", (n, n), np.eye(n).tolist())
        reset_p = reset.vector("p", n, np.zeros(n).tolist())
        reset.finish()

    st = top.table("sets")
    X_c, X_c_q = read_set(st, "X_c", states)
    X_d, X_d_q = read_set(st, "X_d", states)
    U, U_q = read_set(st, "U", inputs)
    V, V_q = read_set(st, "V", inputs)
    h_x = _expr(st, "h_x", x_syms) if st.has("h_x") else None
    h_x_affine = None if h_x is None else affine_form(h_x, x_syms)
    if h_x_affine is not None and not any(h_x_affine[0]) and h_x_affine[1] < 0:
        raise st.error("h_x", f"is the negative constant {h_x}: S_x = {{x : h_x(x) >= 0}} is empty")
    S_e, S_e_outer = read_error_sets(st, states)
    exact = _with_set_files(exact, st.data, {"X_c": X_c_q, "X_d": X_d_q, "U": U_q, "V": V_q},
                            S_e_outer.given)
    st.finish()

    pl = top.table("planner")
    N = pl.integer("horizon", minimum=1, maximum=LIMITS["horizon"])
    Q, _ = weight(pl, "Q", n, definite=False)
    R, _ = weight(pl, "R", d, definite=True)
    Q_F, _ = weight(pl, "Q_F", n, definite=False)
    goal = frozen_array(pl.vector("goal", n))
    cost_convention = pl.string("cost_convention", "paper", choices=("paper", "published"))
    gain = _gain(pl, states, n, d)
    pl.finish()

    ll = top.table("low_level")
    low = LowLevelSpec(
        c1=ll.number("c1", positive=True),
        c2=ll.number("c2", positive=True),
        Q_v=weight(ll, "Q_v", n, definite=True)[0],
        alpha_x=ll.number("alpha_x", 1.0, positive=True),
        alpha_e=ll.number("alpha_e", 1.0, positive=True),
        sampled_data_margin=_margin(ll),
    )
    ll.finish()

    sim = top.table("simulation")
    x_init = frozen_array(sim.vector("initial_state", n))
    duration = sim.number("duration", positive=True)
    steps = exact_of(sim.data["duration"]) / exact_of(top.data["timing"]["low_level_period"])
    if steps < 1 or steps > LIMITS["simulation_steps"]:
        raise sim.error("duration", f"expected between 1 and {LIMITS['simulation_steps']} low-level steps "
                                    f"(duration / low_level_period), got {float(steps):.3g}")
    sim.finish()

    ver = top.table("verification")
    dom = ver.table("domain")
    lo = dom.vector("lower", n)
    hi = dom.vector("upper", n)
    if np.any(lo >= hi):
        raise dom.error("lower", "expected lower < upper componentwise (a bounded box with interior)")
    dom.finish()
    ver.finish()
    _domain_checks(top, f, g, x_syms, h_x, lo, hi)

    return Design(
        name=name, description=description, path=file, sha256=sha,
        states=states, inputs=inputs, f=f, g=g,
        A=frozen_array(A), B=frozen_array(B), planning_model_source=source,
        planner_period=T, low_level_period=dt,
        reset_T=frozen_array(reset_T), reset_p=frozen_array(reset_p),
        X_c=X_c, X_d=X_d, U=U, V=V, h_x=h_x, S_e=S_e, S_e_outer=S_e_outer,
        horizon=N, Q=Q, R=R, Q_F=Q_F, goal=goal, gain=gain, cost_convention=cost_convention, low_level=low,
        initial_state=x_init, duration=duration,
        domain_lower=frozen_array(lo), domain_upper=frozen_array(hi),
        h_x_affine=h_x_affine, linearize_at=linearize_at,
        exact=exact, parameters=params,
    )
