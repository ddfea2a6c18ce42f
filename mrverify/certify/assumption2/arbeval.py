"""Rigorous enclosures of sympy expressions over rational boxes (python-flint arb).

An expression list is compiled once into plain Python over ``arb`` balls
(common subexpressions shared); rational constants become balls built from
exact ``fmpq``. :class:`Enclosure` evaluates the list over a box two ways and
intersects them: the natural interval extension, and the mean-value form
``F(c) + sum_i dF/dz_i(X) (X_i - c_i)`` with the gradient derived symbolically,
which is much tighter on small boxes. Both are sound, so the intersection is.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from fractions import Fraction

import sympy
from flint import arb

from mrverify.exact import arb_hull, to_arb

__all__ = ["BoxValues", "Enclosure", "compile_arb"]

_UNARY = {sympy.sin: "sin", sympy.cos: "cos", sympy.tan: "tan", sympy.exp: "exp",
          sympy.log: "log", sympy.atan: "atan", sympy.sinh: "sinh", sympy.cosh: "cosh",
          sympy.tanh: "tanh"}


class _Printer:
    def __init__(self, names: dict[sympy.Symbol, str]) -> None:
        self.names = names
        self.consts: dict[str, arb] = {}

    def const(self, q: sympy.Rational) -> str:
        key = f"_k{len(self.consts)}"
        self.consts[key] = to_arb(q)
        return key

    def __call__(self, e: sympy.Expr) -> str:
        if e in self.names:
            return self.names[e]
        if isinstance(e, sympy.Integer):
            return f"({int(e)})"
        if isinstance(e, sympy.Rational):
            return self.const(e)
        if e is sympy.pi:
            return "_pi"
        if isinstance(e, sympy.Float):
            raise ValueError(f"inexact float {e} in an expression to enclose")
        if isinstance(e, sympy.Add):
            return "(" + " + ".join(self(a) for a in e.args) + ")"
        if isinstance(e, sympy.Mul):
            return "(" + "*".join(self(a) for a in e.args) + ")"
        if isinstance(e, sympy.Pow):
            b, k = self(e.base), e.exp
            if isinstance(k, sympy.Integer):
                return f"_ipow({b}, {int(k)})" if k > 0 else f"(1/_ipow({b}, {-int(k)}))"
            if k == sympy.Rational(1, 2):
                return f"({b}).sqrt()"
            return f"(({self(k)})*({b}).log()).exp()"
        if e.func in _UNARY:
            return f"({self(e.args[0])}).{_UNARY[e.func]}()"
        if isinstance(e, sympy.Abs):
            return f"abs({self(e.args[0])})"
        raise ValueError(f"cannot enclose {type(e).__name__} in {e}")


def compile_arb(symbols: Sequence[sympy.Symbol], exprs: Sequence[sympy.Expr]) -> Callable[..., list]:
    """``f(*balls) -> list of balls`` enclosing ``exprs`` (symbols in order).

    Examples
    --------
    >>> x = sympy.Symbol("x")
    >>> f = compile_arb([x], [x**2 - sympy.Rational(1, 3)])
    >>> (f(arb_hull(Fraction(1), Fraction(2)))[0] > 0)
    True
    """
    names = {s: f"_a{i}" for i, s in enumerate(symbols)}
    pr = _Printer(names)
    reps, reduced = sympy.cse(list(exprs), symbols=sympy.numbered_symbols("_c"))
    lines = [f"def _f({', '.join(names[s] for s in symbols)}):"]
    for sym, sub in reps:
        code = pr(sub)
        names[sym] = sym.name
        lines.append(f"    {sym.name} = {code}")
    lines.append("    return [" + ", ".join(pr(r) for r in reduced) + "]")
    ns: dict = {"_pi": arb.pi(), "_ipow": _ipow, **pr.consts}
    exec(compile("\n".join(lines), "<arb-enclosure>", "exec"), ns)   # code built from the sympy tree
    fn = ns["_f"]
    return lambda *args: [v if isinstance(v, arb) else arb(v) for v in fn(*args)]


def _ipow(x: arb, k: int) -> arb:
    """``x**k`` for a whole k >= 1 by products (arb's pow is NaN on balls containing 0).

    Even powers of a ball containing 0 are enclosed by ``[0, |x|_max**k]``.
    """
    if k == 1:
        return x
    if k % 2 == 0 and x.contains(0):
        top = arb(x.abs_upper())
        p = top
        for _ in range(k - 1):
            p = p * top
        return arb(0).union(p)
    r = x
    for _ in range(k - 1):
        r = r * x
    return r


class Enclosure:
    """Enclosures of ``exprs`` over boxes: natural extension meet mean-value form."""

    def __init__(self, symbols: Sequence[sympy.Symbol], exprs: Sequence[sympy.Expr]) -> None:
        self.symbols = tuple(symbols)
        self.m = len(exprs)
        self.n = len(self.symbols)
        self._f = compile_arb(self.symbols, exprs)
        grads = [sympy.diff(ex, s) for ex in exprs for s in self.symbols]
        self._g = compile_arb(self.symbols, grads)

    def at_point(self, z: Sequence[Fraction]) -> list:
        """Enclosures at a rational point."""
        return self._f(*[to_arb(q) for q in z])

    def gradient_at(self, z: Sequence[Fraction], k: int) -> list:
        """Enclosure of the gradient of expression ``k`` at a rational point."""
        G = self._g(*[to_arb(q) for q in z])
        return G[k * self.n:(k + 1) * self.n]

    def over(self, lo: Sequence[Fraction], hi: Sequence[Fraction]) -> BoxValues:
        """Natural, centre and gradient enclosures over the box ``[lo, hi]``."""
        X = [arb_hull(a, b) for a, b in zip(lo, hi, strict=True)]
        C = [to_arb((a + b) / 2) for a, b in zip(lo, hi, strict=True)]
        return BoxValues(X, C, self._f(*X), self._f(*C), self._g(*X), self.n)


class BoxValues:
    """Enclosures of an expression list over one box, and of linear combinations of it."""

    __slots__ = ("X", "C", "nat", "centre", "G", "n", "dX")

    def __init__(self, X, C, nat, centre, G, n) -> None:
        self.X, self.C, self.nat, self.centre, self.G, self.n = X, C, nat, centre, G, n
        self.dX = [x - c for x, c in zip(X, C, strict=True)]

    def value(self, k: int) -> arb:
        """Enclosure of expression ``k``: natural extension meet mean-value form."""
        n = self.n
        mv = self.centre[k]
        for i in range(n):
            mv = mv + self.G[k * n + i] * self.dX[i]
        return _meet(self.nat[k], mv)

    def combo(self, coeffs: dict[int, arb]) -> arb:
        """Enclosure of ``sum_k coeffs[k] * expr_k`` (constant coefficients)."""
        n = self.n
        nat = sum((c * self.nat[k] for k, c in coeffs.items()), arb(0))
        mv = sum((c * self.centre[k] for k, c in coeffs.items()), arb(0))
        for i in range(n):
            gi = sum((c * self.G[k * n + i] for k, c in coeffs.items()), arb(0))
            mv = mv + gi * self.dX[i]
        return _meet(nat, mv)

    def with_gain(self, kp: int, ka: int, kj: int, gain: arb, mu: arb) -> arb:
        """Enclosure of ``psi + a * (gain * a_j) - mu h_e`` (expressions kp, ka, kj; h_e is 0)."""
        n = self.n
        nat = self.nat[kp] + gain * self.nat[ka] * self.nat[kj] - mu * self.nat[0]
        mv = self.centre[kp] + gain * self.centre[ka] * self.centre[kj] - mu * self.centre[0]
        a, aj = self.value(ka), self.value(kj)
        for i in range(n):
            gi = (self.G[kp * n + i] + gain * (self.G[ka * n + i] * aj + a * self.G[kj * n + i])
                  - mu * self.G[i])
            mv = mv + gi * self.dX[i]
        return _meet(nat, mv)

    def smear(self, k: int) -> list[float]:
        """``|dF_k/dz_i| * width_i`` per variable (which split helps expression k most)."""
        n = self.n
        return [float(abs(self.G[k * n + i]).upper()) * float(self.dX[i].rad()) for i in range(n)]


def _meet(a: arb, b: arb) -> arb:
    if not a.is_finite():
        return b
    if not b.is_finite():
        return a
    return a.intersection(b)
