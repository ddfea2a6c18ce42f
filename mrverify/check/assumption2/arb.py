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
        return arb(0).union(_power(arb(x.abs_upper()), k))
    return _power(x, k)


#: Up to this exponent x^k is k - 1 products in a row (the enclosures every certificate was
#: checked with); above it, square-and-multiply (a design's exponents are at most 64, but
#: expanded products of powers can reach far higher).
LOOP_POWER = 64


def _power(x: arb, k: int) -> arb:
    """x^k (k >= 1): each ball product is a sound enclosure of the products of its factors'
    values. Above LOOP_POWER by square-and-multiply, O(log k) products, so a large exponent
    costs little. (python-flint's ``x ** k`` goes through exp(k log x): not finite for a ball
    around 0.)"""
    if k <= LOOP_POWER:
        out = x
        for _ in range(k - 1):
            out = out * x
        return out
    out, base = None, x
    while True:
        if k & 1:
            out = base if out is None else out * base
        k >>= 1
        if not k:
            return out
        base = base * base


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

    #: Runs interpreted before the tape is compiled into one Python function (the same
    #: ball operations in the same order, without the dispatch of each operation).
    COMPILE_AFTER = 4
    #: Terms of one sum or product per line of the compiled function (a left fold either way).
    CHUNK = 32

    def run(self, args: list) -> list:
        fn = self.__dict__.get("_fn")
        if fn is not None and len(args) == self.nvars:
            return fn(args)
        runs = self.__dict__.get("_runs", 0) + 1
        self._runs = runs
        if runs > self.COMPILE_AFTER and len(args) == self.nvars:
            self._fn = self._compile()
            return self._fn(args)
        return self._interpret(args)

    def _interpret(self, args: list) -> list:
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

    def _compile(self):
        """:meth:`_interpret` as straight-line Python: slot k is the local ``s<k>``; each
        operation is the same ball operation on the same operands, in the same order."""
        env: dict = {"_pow": _pow}
        lines = ["def _run(args):"]
        if self.nvars:
            lines.append("    " + ", ".join(f"s{i}" for i in range(self.nvars))
                         + (",", "")[self.nvars > 1] + " = args")
        for k, (kind, p) in enumerate(self.ops):
            slot = self.nvars + k
            if kind == "const":
                env[f"c{slot}"] = p
                lines.append(f"    s{slot} = c{slot}")
            elif kind in ("add", "mul"):
                op = " + " if kind == "add" else " * "
                terms = [f"s{j}" for j in p]
                head, rest = terms[: self.CHUNK], terms[self.CHUNK:]
                lines.append(f"    s{slot} = " + op.join(head))
                while rest:
                    head, rest = rest[: self.CHUNK - 1], rest[self.CHUNK - 1:]
                    lines.append(f"    s{slot} = " + op.join([f"s{slot}"] + head))
            elif kind == "pow":
                lines.append(f"    s{slot} = _pow(s{p[0]}, {int(p[1])})")
            else:
                env[f"f{slot}"] = p[0]
                lines.append(f"    s{slot} = f{slot}(s{p[1]})")
        lines.append("    return [" + ", ".join(f"s{i}" for i in self.outputs) + "]")
        exec(compile("\n".join(lines), "<arb tape>", "exec"), env)   # noqa: S102 - our own text
        return env["_run"]

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state.pop("_fn", None)
        return state
