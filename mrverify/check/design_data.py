"""The exact quantities a design file determines, re-derived by the checker, and ``data``.

The checker reads the design file with :mod:`mrverify.design` (the loader
validates it and keeps the numbers as written, ``Design.exact``; the
expressions f, g, h_x hold exact sympy rationals) and derives A, B (exact
Jacobians at ``linearize_at``), T, the reset, Q_e, the constraint rows of
X_d ∩ S_x and V, K (paper convention) and, for ``kind = "given"``, S_e_bar.
Nothing computed by the generator is used. :func:`parse_data` reads the
certificate's ``data`` to Fractions; :func:`compare` rejects any mismatch,
naming ``data.<key>``. See ``mrverify/format/SPEC.md``.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import sympy

from mrverify.check._exact import (
    CheckFailure,
    Mat,
    Vec,
    dot,
    fmt,
    matmul,
    matvec,
    qmat,
    qvec,
    within,
)
from mrverify.design.exact import inverse_pd, is_symmetric

__all__ = ["ExactData", "parse_data", "derive", "compare", "state_rows_complete", "exact_number",
           "exact_set", "planning_model", "outer_form_problem", "outer_containment_problem",
           "q_e_inverse_exact"]

_INF = float("inf")
_OUTER = "data.S_e_outer"


@dataclass(frozen=True)
class ExactData:
    """The certificate's ``data`` as exact rationals (see SPEC.md, section ``data``)."""

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    T: Fraction
    N: int
    A: Mat
    B: Mat
    reset_T: Mat
    reset_p: Vec
    Q_e: Mat | None
    K: Mat
    G: Mat            # S_e_bar = {e : G e <= g}
    g: Vec
    X_A: Mat
    X_b: Vec
    V_A: Mat
    V_b: Vec
    XF_A: Mat | None
    XF_b: Vec | None
    x0: Vec
    dom_lo: Vec
    dom_hi: Vec
    AK_center: Mat
    AK_radius: Mat

    @property
    def n(self) -> int:
        return len(self.states)

    @property
    def d(self) -> int:
        return len(self.inputs)

    @property
    def VK(self) -> Mat:
        """Rows of V mapped to state directions: (V.A K)_i = K' V.A_i."""
        return matmul(self.V_A, self.K) if self.V_A else ()

    @property
    def C(self) -> tuple[Mat, Vec]:
        """C = X ∩ {x : K x ∈ V}: the rows of X, then those of V.A K."""
        return self.X_A + self.VK, self.X_b + self.V_b


def _hs(obj: Any, key: str, cols: int) -> tuple[Mat, Vec]:
    A = qmat(obj["A"], f"data.{key}.A", (None, cols))
    b = qvec(obj["b"], f"data.{key}.b", len(A))
    return A, b


def parse_data(data: dict) -> ExactData:
    """The certificate's ``data`` (already schema-valid) as :class:`ExactData`; shapes checked."""
    states, inputs = tuple(data["states"]), tuple(data["inputs"])
    n, d = len(states), len(inputs)
    G, g = _hs(data["S_e_outer"], "S_e_outer", n)
    X_A, X_b = _hs(data["X"], "X", n)
    V_A, V_b = _hs(data["V"], "V", d)
    XF = data["X_F"]
    XF_A, XF_b = (None, None) if XF is None else _hs(XF, "X_F", n)
    return ExactData(
        states=states, inputs=inputs,
        T=qvec([data["period"]], "data.period")[0], N=int(data["horizon"]),
        A=qmat(data["A"], "data.A", (n, n)), B=qmat(data["B"], "data.B", (n, d)),
        reset_T=qmat(data["reset"]["T"], "data.reset.T", (n, n)),
        reset_p=qvec(data["reset"]["p"], "data.reset.p", n),
        Q_e=None if data["Q_e"] is None else qmat(data["Q_e"], "data.Q_e", (n, n)),
        K=qmat(data["K"], "data.K", (d, n)), G=G, g=g, X_A=X_A, X_b=X_b, V_A=V_A, V_b=V_b,
        XF_A=XF_A, XF_b=XF_b,
        x0=qvec(data["initial_state"], "data.initial_state", n),
        dom_lo=qvec(data["domain"]["lower"], "data.domain.lower", n),
        dom_hi=qvec(data["domain"]["upper"], "data.domain.upper", n),
        AK_center=qmat(data["A_K"]["center"], "data.A_K.center", (n, n)),
        AK_radius=qmat(data["A_K"]["radius"], "data.A_K.radius", (n, n)),
    )


# ---------------------------------------------------------------- re-derivation from the design
def _get(exact: Any, key: str, default: Any = None) -> Any:
    value = exact.get(key, default)
    if value is None:
        raise CheckFailure(f"design: no exact value for key {key!r}")
    return value


def _rational(value: Any, key: str) -> Fraction:
    if isinstance(value, Fraction):
        return value
    if isinstance(value, int) and not isinstance(value, bool):
        return Fraction(value)
    raise CheckFailure(f"design: key {key!r} is not a finite rational")


def _sym_rational(expr: Any, what: str) -> Fraction:
    if not (expr.is_Rational and expr.is_finite):      # sympy's own evaluation; no simplify
        raise CheckFailure(f"{what}: {str(expr)[:60]} is not rational; the checker needs a "
                           "rational planning model")
    return Fraction(int(expr.p), int(expr.q))


def halfspaces(exact: Any, key: str, names: tuple[str, ...]) -> tuple[Mat, Vec]:
    """Rows of a set spec, as the loader reads it ("unbounded", lower/upper, bounds, A/b).

    A set read from a sets file (``{file, set}``) has its rows under ``<key>.A`` / ``<key>.b``
    too: the loader puts the file's exact values there (every entry the double stored, as a
    Fraction; ``mrverify/design/load.py``).
    """
    n = len(names)
    if f"{key}.A" in exact or f"{key}.b" in exact:
        A = tuple(tuple(_rational(v, f"{key}.A") for v in row) for row in _get(exact, f"{key}.A"))
        b = tuple(_rational(v, f"{key}.b") for v in _get(exact, f"{key}.b"))
        if len(A) != len(b) or any(len(row) != n for row in A):
            raise CheckFailure(f"design: {key}.A and {key}.b do not have matching shapes")
        return A, b
    lower, upper = [-_INF] * n, [_INF] * n
    if f"{key}.lower" in exact or f"{key}.upper" in exact:
        lower, upper = list(_get(exact, f"{key}.lower")), list(_get(exact, f"{key}.upper"))
    for i, s in enumerate(names):
        if f"{key}.bounds.{s}" in exact:
            lower[i], upper[i] = exact[f"{key}.bounds.{s}"]
    if len(lower) != n or len(upper) != n:
        raise CheckFailure(f"design: {key} does not have one bound per name")
    rows, rhs = [], []
    for i in range(n):
        for sign, bound in ((1, upper[i]), (-1, lower[i])):
            if bound in (_INF, -_INF):
                continue
            rows.append(tuple(Fraction(sign if j == i else 0) for j in range(n)))
            rhs.append(sign * _rational(bound, key))
    return tuple(rows), tuple(rhs)


_SETS = {"sets.X_c": ("X_c", "states"), "sets.X_d": ("X_d", "states"), "sets.U": ("U", "inputs"),
         "sets.V": ("V", "inputs"), "sets.S_e_outer.set": ("S_e_outer.given", "states")}


def exact_set(design: Any, key: str) -> tuple[Mat, Vec]:
    """The exact rows of the design's set ``key`` (``"sets.X_d"``, ``"sets.U"``, ...).

    Read from ``Design.exact`` only. The loaded float set is used solely to detect a missing
    exact value: the exact rows must be as many as the loaded ones and round to them, else
    :class:`CheckFailure` (never a fallback to the floats).
    """
    attr, which = _SETS[key]
    names = tuple(getattr(design, which))
    A, b = halfspaces(design.exact, key, names)
    loaded = design
    for part in attr.split("."):
        loaded = getattr(loaded, part)
    if loaded is not None:
        LA, Lb = loaded.A.tolist(), loaded.b.tolist()
        if len(LA) != len(A) or any(
                float(x) != y for row, lrow in zip(A, LA, strict=True)
                for x, y in zip(row, lrow, strict=True)) or any(
                float(x) != y for x, y in zip(b, Lb, strict=True)):
            raise CheckFailure(f"design: no exact value for the set {key!r} ({len(LA)} rows loaded, "
                               f"{len(A)} read exactly)")
    return A, b


def _exact_tree(value: Any, key: str) -> Any:
    if isinstance(value, tuple):
        return tuple(_exact_tree(v, key) for v in value)
    return _rational(value, key)


def exact_number(design: Any, key: str) -> Any:
    """``Design.exact[key]`` as a Fraction (or nested tuple of them); a missing or infinite
    value is a :class:`CheckFailure`."""
    return _exact_tree(_get(design.exact, key), key)


def planning_model(design: Any) -> tuple[Mat, Mat]:
    """A, B exactly: ``planning_model.A``/``B`` as written, or the exact Jacobians of f + g u at
    ``planning_model.linearize_at`` (``exact["planning_model.linearize_at.x"]``, ``.u``)."""
    return _planning_model(design, design.exact)


def _matrix_or_diag(value: Any, n: int, key: str) -> Mat:
    if value and isinstance(value[0], tuple):
        return tuple(tuple(_rational(v, key) for v in row) for row in value)
    diag = [_rational(v, key) for v in value]
    return tuple(tuple(diag[i] if i == j else Fraction(0) for j in range(n)) for i in range(n))


def _planning_model(design: Any, exact: Any) -> tuple[Mat, Mat]:
    n, d = design.n, design.d
    if "planning_model.A" in exact:
        A = tuple(tuple(_rational(v, "planning_model.A") for v in r) for r in exact["planning_model.A"])
        B = tuple(tuple(_rational(v, "planning_model.B") for v in r) for r in exact["planning_model.B"])
        return A, B
    x0 = [_rational(v, "planning_model.linearize_at.x")
          for v in _get(exact, "planning_model.linearize_at.x")]
    if len(x0) != n:
        raise CheckFailure("design: planning_model.linearize_at.x does not have one entry per state")
    u0 = [_rational(v, "planning_model.linearize_at.u")
          for v in exact.get("planning_model.linearize_at.u", (0,) * d)]
    xs = [sympy.Symbol(s, real=True) for s in design.states]
    point = {s: sympy.Rational(v.numerator, v.denominator) for s, v in zip(xs, x0, strict=True)}
    u = sympy.Matrix([sympy.Rational(v.numerator, v.denominator) for v in u0])
    rhs = design.f + design.g * u
    J = rhs.jacobian(sympy.Matrix(xs)).subs(point)
    A = tuple(tuple(_sym_rational(J[i, j], f"data.A[{i}][{j}]") for j in range(n)) for i in range(n))
    G0 = design.g.subs(point)
    B = tuple(tuple(_sym_rational(G0[i, j], f"data.B[{i}][{j}]") for j in range(d)) for i in range(n))
    return A, B


def _gain_convention(design: Any) -> str:
    """``planner.K.convention`` as the design file writes it (read from the design's own text)."""
    import tomllib

    try:
        conv = tomllib.loads(design.toml)["planner"]["K"]["convention"]
    except (tomllib.TOMLDecodeError, KeyError, TypeError):
        raise CheckFailure("design: no value for key 'planner.K.convention'") from None
    if conv not in ("plus", "minus"):
        raise CheckFailure(f"design: planner.K.convention {str(conv)[:20]!r} is not plus or minus")
    return conv


def derive(design: Any) -> dict[str, Any]:
    """Every ``data`` entry marked "derived" in SPEC.md, from the design file, exactly."""
    exact = design.exact
    n = design.n
    states, inputs = tuple(design.states), tuple(design.inputs)
    out: dict[str, Any] = {"states": states, "inputs": inputs}
    out["period"] = _rational(_get(exact, "timing.planner_period"), "timing.planner_period")
    out["horizon"] = int(design.horizon)
    out["A"], out["B"] = _planning_model(design, exact)
    eye = tuple(tuple(Fraction(int(i == j)) for j in range(n)) for i in range(n))
    out["reset.T"] = (_matrix_or_diag(exact["reset.T"], n, "reset.T") if "reset.T" in exact
                      else eye)
    out["reset.p"] = tuple(_rational(v, "reset.p") for v in exact.get("reset.p", (0,) * n))
    # the defaults (identity, zero) hold only when the file wrote no reset: a loaded reset that
    # is not the default with no exact value is refused, never read from its floats
    if ("reset.T" not in exact and design.reset_T.tolist() != [[float(v) for v in r] for r in eye]) \
            or ("reset.p" not in exact and any(v != 0 for v in design.reset_p.tolist())):
        raise CheckFailure("design: no exact value for key 'reset'")
    if "sets.S_e.ellipsoid.semi_axes" in exact:
        axes = [_rational(v, "sets.S_e.ellipsoid.semi_axes")
                for v in exact["sets.S_e.ellipsoid.semi_axes"]]
        out["Q_e"] = tuple(tuple(1 / axes[i] ** 2 if i == j else Fraction(0) for j in range(n))
                           for i in range(n))
    elif "sets.S_e.ellipsoid.Q" in exact:
        out["Q_e"] = _matrix_or_diag(exact["sets.S_e.ellipsoid.Q"], n, "sets.S_e.ellipsoid.Q")
    elif design.S_e.kind == "ellipsoid":
        raise CheckFailure("design: no exact value for key 'sets.S_e.ellipsoid'")
    else:
        out["Q_e"] = None
    if "planner.K.gain" not in exact and design.gain.K is not None and design.gain.lqr_Q is None:
        raise CheckFailure("design: no exact value for key 'planner.K.gain'")
    if "planner.K.gain" in exact:
        K = tuple(tuple(_rational(v, "planner.K.gain") for v in r) for r in exact["planner.K.gain"])
        # the paper convention v = v_bar + K x: the file's gain ("plus") or minus it ("minus")
        out["K"] = tuple(tuple(-v if _gain_convention(design) == "minus" else v for v in r) for r in K)
    X_A, X_b = exact_set(design, "sets.X_d")
    if design.h_x is not None and design.h_x_affine is not None:
        c, c0 = design.h_x_affine
        X_A, X_b = X_A + (tuple(-Fraction(v) for v in c),), X_b + (Fraction(c0),)
    # a nonlinear h_x has no row: X is then X_d alone (see state_rows_complete)
    out["X"] = (X_A, X_b)
    out["V"] = exact_set(design, "sets.V")
    if design.S_e_outer.kind == "given":
        out["S_e_outer"] = exact_set(design, "sets.S_e_outer.set")
    else:
        out["S_e_outer.form"] = (design.S_e_outer.kind, design.S_e_outer.facets)
    out["initial_state"] = tuple(_rational(v, "simulation.initial_state")
                                 for v in _get(exact, "simulation.initial_state"))
    out["domain.lower"] = tuple(_rational(v, "verification.domain.lower")
                                for v in _get(exact, "verification.domain.lower"))
    out["domain.upper"] = tuple(_rational(v, "verification.domain.upper")
                                for v in _get(exact, "verification.domain.upper"))
    return out


def outer_form_problem(kind: str, facets: int | None, G: Mat, n: int) -> None:
    """Check that the stated rows of S_e_bar have the form the design's ``S_e_outer.kind`` gives
    (a :class:`CheckFailure` at ``data.S_e_outer`` when not).

    ``box`` and ``exact`` (whose S_e_bar is the bounding box): exactly the rows e_i and -e_i,
    once each. ``polytope``: ``facets`` rows, in ± pairs (the rows negated are the same rows).
    The right-hand sides are stated (the ``S_e_outer`` claim proves S_e inside).
    """
    rows = Counter(tuple(r) for r in G)
    if kind in ("box", "exact"):
        unit = Counter(tuple(Fraction(s if j == i else 0) for j in range(n))
                       for i in range(n) for s in (1, -1))
        if rows != unit:
            raise CheckFailure(f"S_e_outer.kind = {kind!r} gives the box rows e_i, -e_i ({2 * n} rows); "
                               f"the certificate states {len(G)} other rows", key=_OUTER)
        return
    if kind == "polytope":
        if len(G) != facets:
            raise CheckFailure(f"S_e_outer.kind = 'polytope' with facets = {facets}; the certificate "
                               f"states {len(G)} rows", key=_OUTER)
        if rows != Counter(tuple(-v for v in r) for r in G):
            raise CheckFailure("S_e_outer.kind = 'polytope': the rows are not in ± pairs", key=_OUTER)
        return
    raise CheckFailure(f"S_e_outer.kind = {kind!r}: unknown kind", key=_OUTER)


def q_e_inverse_exact(Q_e: Mat) -> Mat:
    """Q_e^{-1} exactly (Gauss-Jordan in rationals: a derivation, not a search); a Q_e that is
    not symmetric positive definite is a :class:`CheckFailure` (S_e is then no ellipsoid)."""
    P = inverse_pd(Q_e) if is_symmetric(Q_e) else None
    if P is None:
        raise CheckFailure("design: Q_e is not symmetric positive definite")
    return P


def outer_containment_problem(kind: str, Q_e: Mat | None, G: Mat, g: Vec) -> None:
    """Check that every stated row of S_e_bar contains S_e, as the design's kind requires (a
    :class:`CheckFailure` at ``data.S_e_outer`` when not).

    ``box``, ``exact`` (the bounding box of S_e) and ``polytope`` (supporting half-spaces of
    S_e) define an S_e_bar that contains S_e; the generator rounds outward. A stated row
    g_i' e <= b_i that cuts S_e (b_i < 0 or g_i' Q_e^{-1} g_i > b_i^2; for a box row +-e_i:
    b_i^2 < (Q_e^{-1})_ii) is therefore not the design's. ``given`` rows are derived, not
    stated (no test here), and with ``Q_e`` null (S_e an expression) nothing is decided.
    """
    if kind == "given" or Q_e is None:
        return
    P = q_e_inverse_exact(Q_e)
    for i, (a, b) in enumerate(zip(G, g, strict=True)):
        quad = dot(a, matvec(P, a))
        if b < 0 or quad > b * b:
            raise CheckFailure(f"row {i} cuts S_e (g'Q_e^-1 g = {fmt(quad)} > b^2 = {fmt(b * b)}, or "
                               f"b < 0): S_e_outer.kind = {kind!r} defines S_e_bar as a set containing "
                               "S_e, so these are not the design's rows", key=f"{_OUTER}[{i}]")


def state_rows_complete(design: Any) -> bool:
    """Whether ``data.X`` is all of X_d ∩ S_x (False when h_x is not affine: X is X_d only)."""
    return design.h_x is None or design.h_x_affine is not None


def _rows_multiset(A: Mat, b: Vec) -> Counter:
    return Counter(zip(A, b, strict=True))


def compare(derived: dict[str, Any], data: ExactData) -> None:
    """Reject (``CheckFailure`` naming ``data.<key>``) where ``data`` differs from the design."""
    stated = {
        "states": data.states, "inputs": data.inputs, "period": data.T, "horizon": data.N,
        "A": data.A, "B": data.B, "reset.T": data.reset_T, "reset.p": data.reset_p,
        "Q_e": data.Q_e, "K": data.K, "initial_state": data.x0,
        "domain.lower": data.dom_lo, "domain.upper": data.dom_hi,
    }
    for key, value in derived.items():
        if key == "S_e_outer.form":
            with within("data.S_e_outer: "):
                outer_form_problem(*value, data.G, data.n)
                outer_containment_problem(value[0], derived.get("Q_e"), data.G, data.g)
        elif key in ("X", "V", "S_e_outer"):
            A, b = {"X": (data.X_A, data.X_b), "V": (data.V_A, data.V_b),
                    "S_e_outer": (data.G, data.g)}[key]
            if _rows_multiset(*value) != _rows_multiset(A, b):
                raise CheckFailure(f"data.{key}: the rows differ from the design file's "
                                   f"({len(value[0])} rows derived, {len(A)} stated)")
        elif stated[key] != value:
            raise CheckFailure(f"data.{key}: differs from the value the design file gives")
