"""Checker: arb enclosures of sympy expressions over rational boxes (its own code).

Expressions are flattened once into a tape (a list of operations on slots,
shared subexpressions evaluated once) and run over python-flint balls built
from exact ``fmpq``. Over a box the enclosure is the natural extension
intersected with the mean-value form ``F(c) + grad F(X) . (X - c)``; both are
sound. Even powers of a ball around 0 are enclosed by ``[0, max|x|^k]``.
"""

from __future__ import annotations

from fractions import Fraction

import sympy
from flint import arb, fmpq

__all__ = ["Tape", "q_ball", "q_hull"]


def q_ball(q: Fraction) -> arb:
    return arb(fmpq(q.numerator, q.denominator))


def q_hull(lo: Fraction, hi: Fraction) -> arb:
    return q_ball(lo).union(q_ball(hi))


def _pow(x: arb, k: int) -> arb:
    if k < 0:
        return 1 / _pow(x, -k)
    if k == 0:
        return arb(1)
    if k % 2 == 0 and x.contains(0):
        m = arb(x.abs_upper())
        out = m
        for _ in range(k - 1):
            out = out * m
        return arb(0).union(out)
    out = x
    for _ in range(k - 1):
        out = out * x
    return out


_FUNCS = {sympy.sin: arb.sin, sympy.cos: arb.cos, sympy.tan: arb.tan, sympy.exp: arb.exp,
          sympy.log: arb.log, sympy.atan: arb.atan, sympy.sqrt: arb.sqrt, sympy.sinh: arb.sinh,
          sympy.cosh: arb.cosh, sympy.tanh: arb.tanh, sympy.Abs: abs}


class Tape:
    """A list of expressions over ``symbols`` as one operation tape."""

    def __init__(self, symbols, exprs) -> None:
        self.nvars = len(symbols)
        self.ops: list = []          # (kind, payload) appended in evaluation order
        self.slot: dict = {}
        for i, s in enumerate(symbols):
            self.slot[s] = i
        self.nslots = self.nvars
        self.outputs = [self._emit(sympy.sympify(e)) for e in exprs]

    def _new(self, kind, payload) -> int:
        self.ops.append((kind, payload))
        self.nslots += 1
        return self.nslots - 1

    def _emit(self, e) -> int:
        if e in self.slot:
            return self.slot[e]
        if isinstance(e, sympy.Rational):
            idx = self._new("const", arb(fmpq(int(e.p), int(e.q))))
        elif e is sympy.pi:
            idx = self._new("const", arb.pi())
        elif isinstance(e, sympy.Float):
            raise ValueError(f"a float {e} in an exact expression")
        elif isinstance(e, sympy.Add):
            idx = self._new("add", [self._emit(t) for t in e.args])
        elif isinstance(e, sympy.Mul):
            idx = self._new("mul", [self._emit(t) for t in e.args])
        elif isinstance(e, sympy.Pow) and isinstance(e.exp, sympy.Integer):
            idx = self._new("pow", (self._emit(e.base), int(e.exp)))
        elif isinstance(e, sympy.Pow) and e.exp == sympy.Rational(1, 2):
            idx = self._new("fn", (arb.sqrt, self._emit(e.base)))
        elif e.func in _FUNCS and len(e.args) == 1:
            idx = self._new("fn", (_FUNCS[e.func], self._emit(e.args[0])))
        else:
            raise ValueError(f"the checker cannot enclose {e.func.__name__}")
        self.slot[e] = idx
        return idx

    def run(self, args: list) -> list:
        vals = list(args)
        for kind, p in self.ops:
            if kind == "const":
                vals.append(p)
            elif kind == "add":
                acc = vals[p[0]]
                for j in p[1:]:
                    acc = acc + vals[j]
                vals.append(acc)
            elif kind == "mul":
                acc = vals[p[0]]
                for j in p[1:]:
                    acc = acc * vals[j]
                vals.append(acc)
            elif kind == "pow":
                vals.append(_pow(vals[p[0]], p[1]))
            else:
                vals.append(p[0](vals[p[1]]))
        return [vals[i] for i in self.outputs]
