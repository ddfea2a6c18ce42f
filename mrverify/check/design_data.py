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

from mrverify.check._exact import CheckFailure, Mat, Vec, matmul, qmat, qvec

__all__ = ["ExactData", "parse_data", "derive", "compare", "state_rows_complete"]

_INF = float("inf")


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
    if not expr.is_Rational:
        expr = sympy.simplify(expr)  # an exact rewrite only; never a numerical approximation
    if not (expr.is_Rational and expr.is_finite):
        raise CheckFailure(f"{what}: {str(expr)[:60]} is not rational; the checker needs a "
                           "rational planning model")
    return Fraction(int(expr.p), int(expr.q))


def _halfspaces(exact: Any, key: str, names: tuple[str, ...]) -> tuple[Mat, Vec]:
    """Rows of a set spec, as the loader reads it ("unbounded", lower/upper, bounds, A/b)."""
    n = len(names)
    if f"{key}.A" in exact or f"{key}.b" in exact:
        A = tuple(tuple(_rational(v, f"{key}.A") for v in row) for row in exact.get(f"{key}.A", ()))
        b = tuple(_rational(v, f"{key}.b") for v in exact.get(f"{key}.b", ()))
        return A, b
    lower, upper = [-_INF] * n, [_INF] * n
    if f"{key}.lower" in exact or f"{key}.upper" in exact:
        lower, upper = list(exact[f"{key}.lower"]), list(exact[f"{key}.upper"])
    for i, s in enumerate(names):
        if f"{key}.bounds.{s}" in exact:
            lower[i], upper[i] = exact[f"{key}.bounds.{s}"]
    rows, rhs = [], []
    for i in range(n):
        for sign, bound in ((1, upper[i]), (-1, lower[i])):
            if bound in (_INF, -_INF):
                continue
            rows.append(tuple(Fraction(sign if j == i else 0) for j in range(n)))
            rhs.append(sign * _rational(bound, key))
    return tuple(rows), tuple(rhs)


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


def derive(design: Any) -> dict[str, Any]:
    """Every ``data`` entry marked "derived" in SPEC.md, from the design file, exactly."""
    exact = design.exact
    n, d = design.n, design.d
    states, inputs = tuple(design.states), tuple(design.inputs)
    out: dict[str, Any] = {"states": states, "inputs": inputs}
    out["period"] = _rational(_get(exact, "timing.planner_period"), "timing.planner_period")
    out["horizon"] = int(design.horizon)
    out["A"], out["B"] = _planning_model(design, exact)
    eye = tuple(tuple(Fraction(int(i == j)) for j in range(n)) for i in range(n))
    out["reset.T"] = (_matrix_or_diag(exact["reset.T"], n, "reset.T") if "reset.T" in exact
                      else eye)
    out["reset.p"] = tuple(_rational(v, "reset.p") for v in exact.get("reset.p", (0,) * n))
    if "sets.S_e.ellipsoid.semi_axes" in exact:
        axes = [_rational(v, "sets.S_e.ellipsoid.semi_axes")
                for v in exact["sets.S_e.ellipsoid.semi_axes"]]
        out["Q_e"] = tuple(tuple(1 / axes[i] ** 2 if i == j else Fraction(0) for j in range(n))
                           for i in range(n))
    elif "sets.S_e.ellipsoid.Q" in exact:
        out["Q_e"] = _matrix_or_diag(exact["sets.S_e.ellipsoid.Q"], n, "sets.S_e.ellipsoid.Q")
    else:
        out["Q_e"] = None
    if "planner.K.gain" in exact:
        K = tuple(tuple(_rational(v, "planner.K.gain") for v in r) for r in exact["planner.K.gain"])
        # the loader stores the paper convention: equal to the file's gain ("plus") or minus it
        minus = any(float(K[i][j]) != 0 and float(K[i][j]) == -float(design.gain.K[i][j])
                    for i in range(d) for j in range(n))
        out["K"] = tuple(tuple(-v if minus else v for v in r) for r in K)
    X_A, X_b = _halfspaces(exact, "sets.X_d", states)
    if design.h_x is not None and design.h_x_affine is not None:
        c, c0 = design.h_x_affine
        X_A, X_b = X_A + (tuple(-Fraction(v) for v in c),), X_b + (Fraction(c0),)
    # a nonlinear h_x has no row: X is then X_d alone (see state_rows_complete)
    out["X"] = (X_A, X_b)
    out["V"] = _halfspaces(exact, "sets.V", inputs)
    if design.S_e_outer.kind == "given":
        out["S_e_outer"] = _halfspaces(exact, "sets.S_e_outer.set", states)
    out["initial_state"] = tuple(_rational(v, "simulation.initial_state")
                                 for v in _get(exact, "simulation.initial_state"))
    out["domain.lower"] = tuple(_rational(v, "verification.domain.lower")
                                for v in _get(exact, "verification.domain.lower"))
    out["domain.upper"] = tuple(_rational(v, "verification.domain.upper")
                                for v in _get(exact, "verification.domain.upper"))
    return out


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
        if key in ("X", "V", "S_e_outer"):
            A, b = {"X": (data.X_A, data.X_b), "V": (data.V_A, data.V_b),
                    "S_e_outer": (data.G, data.g)}[key]
            if _rows_multiset(*value) != _rows_multiset(A, b):
                raise CheckFailure(f"data.{key}: the rows differ from the design file's "
                                   f"({len(value[0])} rows derived, {len(A)} stated)")
        elif stated[key] != value:
            raise CheckFailure(f"data.{key}: differs from the value the design file gives")
