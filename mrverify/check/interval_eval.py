"""Natural interval extension of sympy expressions in arb (for Jacobian bounds).

:func:`compile_arb` turns an expression into a function of a mapping
symbol -> arb ball; the result contains every value of the expression on the
balls. Only smooth elementary functions are supported; anything else raises
:class:`~mrverify.check._exact.CheckFailure` (the claim becomes unverifiable).
A ball containing a pole or a point outside a function's domain comes out
non-finite, which the caller treats as "no bound".

Examples
--------
>>> import sympy
>>> from flint import arb
>>> x = sympy.Symbol("x", real=True)
>>> fn = compile_arb(x**2 - 2*x, [x])
>>> fn({x: arb(1, 1)})      # x in [0, 2]: contains the range [-1, 0], loosely
[+/- 6.01]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import sympy
from flint import arb, fmpq

from mrverify.check._exact import CheckFailure

__all__ = ["compile_arb"]

_UNARY = {
    sympy.sin: lambda a: a.sin(),
    sympy.cos: lambda a: a.cos(),
    sympy.tan: lambda a: a.tan(),
    sympy.exp: lambda a: a.exp(),
    sympy.log: lambda a: a.log(),
    sympy.Abs: lambda a: abs(a),
}


def compile_arb(expr: sympy.Expr, symbols: Sequence[sympy.Symbol]) -> Callable[[dict], arb]:
    allowed = set(symbols)

    def build(e: sympy.Expr) -> Callable[[dict], arb]:
        if e.is_Symbol:
            if e not in allowed:
                raise CheckFailure(f"unknown symbol {e} in an expression")
            return lambda env: env[e]
        if e.is_Rational:
            value = arb(fmpq(int(e.p), int(e.q)))
            return lambda env: value
        if e is sympy.pi:
            value = arb.pi()
            return lambda env: value
        if e is sympy.E:
            value = arb(1).exp()
            return lambda env: value
        if e.is_Add or e.is_Mul:
            parts = [build(a) for a in e.args]
            if e.is_Add:
                def add(env):
                    total = parts[0](env)
                    for p in parts[1:]:
                        total = total + p(env)
                    return total
                return add

            def mul(env):
                total = parts[0](env)
                for p in parts[1:]:
                    total = total * p(env)
                return total
            return mul
        if e.is_Pow:
            base, ex = build(e.base), e.exp
            if ex.is_Integer:
                k = int(ex)
                if k >= 0:
                    return lambda env: base(env) ** k
                return lambda env: 1 / (base(env) ** (-k))
            if ex.is_Rational:
                r = fmpq(int(ex.p), int(ex.q))
                return lambda env: base(env) ** r
            expo = build(ex)
            return lambda env: (expo(env) * base(env).log()).exp()
        fn = _UNARY.get(type(e)) or _UNARY.get(e.func)
        if fn is not None and len(e.args) == 1:
            arg = build(e.args[0])
            return lambda env: fn(arg(env))
        raise CheckFailure(f"unsupported function {e.func} in interval evaluation")

    return build(sympy.sympify(expr))
