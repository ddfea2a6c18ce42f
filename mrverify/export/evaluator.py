"""The low level's row evaluator as C99 and as plain Python text, operation for operation.

The CLF-CBF rows of the low level (:class:`~mrverify.control.low_level.lie.QpRows`, the CLF and
CBF rows built from the design's ``f``, ``g``, ``h_x``, ``h_e`` and their gradients, margin
included) are compiled once by :func:`mrverify.control.low_level.lie.compile_rows` into a
Python function of scalars (sympy's printer, common subexpressions eliminated). The export
starts from that very text, as :mod:`mrverify.loop._kernel_source` does:

* :func:`python_rows` renames its arguments by position (``_a0, _a1, ..``), so that the
  exported module evaluates exactly what the Python controller evaluates;
* :func:`c_rows` translates its syntax tree into C99, fully parenthesised, so every sum,
  product and quotient is done in the same order on the same doubles (numbers become hex
  float literals; ``**`` becomes libm's ``pow``, which CPython calls for ``float ** number``;
  ``min``/``max`` keep Python's tie rule). Re-printing the sympy expressions with
  :func:`sympy.ccode` would order the terms of a sum by the printer's own sort of the symbol
  names, which differs from the Python evaluator's, and the results would differ in the last
  bits; translating the evaluator's own text does not.

Only the node types the row printer emits are accepted; anything else is an
:class:`ExportUnsupported` naming the construct.
"""

from __future__ import annotations

import ast
import inspect
import math
import re
from collections.abc import Callable

from mrverify.errors import UnsupportedDesign

__all__ = ["ExportUnsupported", "c_double", "c_rows", "python_rows"]

#: Functions of C99's <math.h> with the same meaning as Python's ``math`` function of that name.
_LIBM = {"sin", "cos", "tan", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh", "exp",
         "log", "sqrt", "copysign", "fabs", "floor", "ceil", "hypot", "expm1", "log1p", "pow"}
_RENAME = {"abs": "fabs"}
#: Constants the printer may name.
_CONSTANTS = {"pi": math.pi, "e": math.e, "E": math.e, "inf": math.inf, "nan": math.nan}
_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/"}
_CMPOPS = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!="}


class ExportUnsupported(UnsupportedDesign):
    """The low level's evaluator uses a construct the C translation does not handle."""

    def __init__(self, what: str):
        super().__init__("low_level", f"cannot be exported to C: the row evaluator uses {what}")


def c_double(value: float) -> str:
    """A C99 double literal equal to ``value`` bit for bit (hex float, or INFINITY/NAN).

    Examples
    --------
    >>> c_double(0.1)
    '0x1.999999999999ap-4'
    >>> c_double(-math.inf), c_double(-0.0)
    ('(-INFINITY)', '-0x0.0p+0')
    """
    value = float(value)
    if math.isnan(value):
        return "NAN"
    if math.isinf(value):
        return "INFINITY" if value > 0 else "(-INFINITY)"
    return value.hex()


def _source(evaluator: Callable) -> tuple[list[str], list[str], str]:
    """(parameters, body lines, returned list) of a generated ``def f(..): ..; return [..]``."""
    lines = inspect.getsource(evaluator).rstrip("\n").split("\n")
    head = re.fullmatch(r"def \w+\((.*)\):", lines[0])
    ret = re.fullmatch(r"    return \[(.*)\]", lines[-1])
    if head is None or ret is None:
        raise ExportUnsupported("a function of an unexpected form")
    params = [a.strip() for a in head.group(1).split(",")]
    if any(not re.fullmatch(r"[A-Za-z_]\w*", p) for p in params):
        raise ExportUnsupported("arguments that are not plain names")
    return params, lines[1:-1], ret.group(1)


def python_rows(evaluator: Callable, name: str = "qp_rows") -> str:
    """The evaluator's text as ``def name(_a0, ..): ...; return (..)`` (arguments by position).

    ``evaluator`` is :attr:`CbfQp._eval` (a :func:`~mrverify.control.low_level.lie.compile_rows`
    function); the text needs ``from math import *``.
    """
    params, body, outs = _source(evaluator)
    if re.search(r"\b_a\d", "\n".join(body) + outs):
        raise ExportUnsupported("names that clash with the renamed arguments")
    pattern = re.compile(r"\b(" + "|".join(re.escape(p) for p in params) + r")\b")
    rename = {p: f"_a{i}" for i, p in enumerate(params)}
    sub = lambda text: pattern.sub(lambda m: rename[m.group(1)], text)  # noqa: E731
    return "\n".join([f"def {name}({', '.join(rename.values())}):", *map(sub, body),
                      f"    return ({sub(outs)},)"]) + "\n"


class _C:
    """Python expression nodes -> fully parenthesised C99 (see the module docstring)."""

    def __init__(self, names: dict[str, str]):
        self.names = names

    def expr(self, node: ast.AST) -> str:
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise ExportUnsupported(f"the constant {node.value!r}")
            return c_double(float(node.value))
        if isinstance(node, ast.Name):
            if node.id in self.names:
                return self.names[node.id]
            if node.id in _CONSTANTS:
                return c_double(_CONSTANTS[node.id])
            raise ExportUnsupported(f"the name {node.id!r}")
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) \
                and node.value.id == "math" and node.attr in _CONSTANTS:
            return c_double(_CONSTANTS[node.attr])
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return f"(-{self.expr(node.operand)})"
            if isinstance(node.op, ast.UAdd):
                return self.expr(node.operand)
            if isinstance(node.op, ast.Not):
                return f"(!{self.expr(node.operand)})"
        if isinstance(node, ast.BinOp):
            left, right = self.expr(node.left), self.expr(node.right)
            if isinstance(node.op, ast.Pow):
                return f"pow({left}, {right})"
            op = _BINOPS.get(type(node.op))
            if op is not None:
                return f"({left} {op} {right})"
        if isinstance(node, ast.BoolOp):
            op = " && " if isinstance(node.op, ast.And) else " || "
            return "(" + op.join(self.expr(v) for v in node.values) + ")"
        if isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in _CMPOPS:
            op = _CMPOPS[type(node.ops[0])]
            return f"({self.expr(node.left)} {op} {self.expr(node.comparators[0])})"
        if isinstance(node, ast.IfExp):
            return f"({self.expr(node.test)} ? {self.expr(node.body)} : {self.expr(node.orelse)})"
        if isinstance(node, ast.Call) and not node.keywords:
            return self.call(node)
        raise ExportUnsupported(f"the construct {ast.unparse(node)!r}")

    def call(self, node: ast.Call) -> str:
        func = node.func
        if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name) \
                and func.value.id == "math":
            name = func.attr
        elif isinstance(func, ast.Name):
            name = func.id
        else:
            raise ExportUnsupported(f"the call {ast.unparse(node)!r}")
        args = [self.expr(a) for a in node.args]
        if name in ("min", "max") and len(args) >= 2:
            # Python's min keeps the first of equal items: fold left with "b < a ? b : a"
            out = args[0]
            for a in args[1:]:
                out = f"mrv_py{name}({out}, {a})"
            return out
        name = _RENAME.get(name, name)
        if name in _LIBM:
            return f"{name}({', '.join(args)})"
        raise ExportUnsupported(f"the function {name!r}")


def c_rows(evaluator: Callable, name: str = "mrv_qp_rows") -> tuple[str, int]:
    """C99 ``void name(const double x[], const double xbar[], const double v[], double out[])``.

    Returns the function's text and the number of values it writes (the evaluator's layout,
    :attr:`~mrverify.control.low_level.lie.QpRows.layout`). The arguments are passed as the
    evaluator's in order: ``x`` (n), then ``xbar`` (n), then ``v`` (d); ``n`` and ``d`` are
    read from the caller's split ``sizes``.
    """
    params, body, outs = _source(evaluator)
    return _c_function(params, body, outs, name)


def _c_function(params: list[str], body: list[str], outs: str, name: str) -> tuple[str, int]:
    names = {p: f"a[{i}]" for i, p in enumerate(params)}
    lines = [f"static void {name}(const double a[{len(params)}], double out[])", "{"]
    tree = ast.parse("\n".join(line[4:] for line in body)) if body else ast.Module(body=[])
    conv = _C(names)
    for stmt in tree.body:
        if not (isinstance(stmt, ast.Assign) and len(stmt.targets) == 1
                and isinstance(stmt.targets[0], ast.Name)):
            raise ExportUnsupported(f"the statement {ast.unparse(stmt)!r}")
        target = stmt.targets[0].id
        if not re.fullmatch(r"_c\d+", target) or target in names:
            raise ExportUnsupported(f"the assignment to {target!r}")
        value = conv.expr(stmt.value)
        names[target] = target
        lines.append(f"    const double {target} = {value};")
    results = ast.parse(f"({outs},)", mode="eval").body.elts
    for i, node in enumerate(results):
        lines.append(f"    out[{i}] = {conv.expr(node)};")
    lines.append("}")
    return "\n".join(lines) + "\n", len(results)
