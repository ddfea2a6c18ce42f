"""Expressions of a design file, parsed by a whitelist over Python's :mod:`ast`.

A design file is input from someone else, so its expressions are never given
to ``eval``, :func:`sympy.parse_expr` or :func:`sympy.sympify`. The text is
parsed by :func:`ast.parse` (which only builds a tree) and the sympy
expression is built node by node from a fixed grammar:

- numbers (``2``, ``11.5``, ``1e-3``), which become EXACT sympy rationals
  from their decimal text (``"11.5"`` -> 23/2, ``"1e-3"`` -> 1/1000);
- the design's own names (states, or ``e_<state>`` for S_e) and the
  constants ``pi`` and ``E``;
- ``+ - * / **``, unary ``-`` and ``+``, parentheses;
- calls of the functions in :data:`FUNCTIONS`, positional arguments only.

Anything else (attributes, subscripts, lambdas, comprehensions, keywords,
strings, comparisons, ...) is an :class:`ExpressionError` naming the
construct. The limits in :data:`LIMITS` bound the text length, the number
of nodes, the nesting depth, exponents and literal sizes, so that building
an expression never allocates without bound or runs without end.

Examples
--------
>>> import sympy
>>> x = sympy.Symbol("x", real=True)
>>> parse_expression("11.5*x + 1e-3", [x])
23*x/2 + 1/1000
>>> try:
...     parse_expression("().__class__", [x])
... except ExpressionError as exc:
...     print(str(exc)[:50])
'().__class__' uses an attribute access ('.'), whi
"""

from __future__ import annotations

import ast
from collections.abc import Sequence
from fractions import Fraction

import sympy

from mrverify.errors import BadInput, excerpt

__all__ = ["ExpressionError", "FUNCTIONS", "CONSTANTS", "LIMITS", "RESERVED_NAMES", "parse_expression",
           "check_name"]


class ExpressionError(BadInput):
    """An expression is outside the grammar, over a limit, or uses unknown names."""


#: Functions an expression may call, with their number of arguments.
FUNCTIONS: dict[str, tuple[object, int]] = {
    "sin": (sympy.sin, 1), "cos": (sympy.cos, 1), "tan": (sympy.tan, 1),
    "asin": (sympy.asin, 1), "acos": (sympy.acos, 1), "atan": (sympy.atan, 1),
    "atan2": (sympy.atan2, 2),
    "sinh": (sympy.sinh, 1), "cosh": (sympy.cosh, 1), "tanh": (sympy.tanh, 1),
    "exp": (sympy.exp, 1), "log": (sympy.log, 1), "sqrt": (sympy.sqrt, 1),
    "abs": (sympy.Abs, 1), "Abs": (sympy.Abs, 1), "sign": (sympy.sign, 1),
    "Min": (sympy.Min, 2), "Max": (sympy.Max, 2),
}

#: Named constants an expression may use.
CONSTANTS: dict[str, sympy.Expr] = {"pi": sympy.pi, "E": sympy.E}

#: Resource limits of one expression (documented in docs/design-files.md).
LIMITS = {
    "characters": 10_000,      # length of the text
    "nodes": 2_000,            # syntax-tree nodes
    "depth": 60,               # nesting depth of the syntax tree
    "exponent": 64,            # |p/q| of a constant exponent, and q <= 64
    "literal_digits": 40,      # characters of one numeric literal
    "literal_magnitude": 10**30,  # |value| of a numeric literal (and 1/|value| when nonzero)
    "constant_bits": 20_000,   # bits of an exact numeric power computed while building
}

# Names that would silently become a sympy/Python object or a constant, or that
# read as a keyword: a state, input or error symbol may not be called this.
RESERVED_NAMES = frozenset(FUNCTIONS) | frozenset(CONSTANTS) | frozenset({
    "I", "oo", "zoo", "nan", "inf", "S", "N", "O", "Q", "Integer", "Float", "Rational", "Symbol",
    "Function", "Lambda", "Matrix", "lambda", "None", "True", "False", "and", "or", "not", "if",
    "else", "for", "in", "is", "import", "from", "def", "class", "return", "yield", "exec", "eval",
    "print", "e", "i", "j",
})

_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_CHAIN = (ast.Add, ast.Sub, ast.Mult, ast.Div)

_DESCRIBE = {
    ast.Attribute: "an attribute access ('.')", ast.Subscript: "a subscript ('[...]')",
    ast.Lambda: "a lambda", ast.ListComp: "a comprehension", ast.SetComp: "a comprehension",
    ast.DictComp: "a comprehension", ast.GeneratorExp: "a comprehension", ast.List: "a list",
    ast.Tuple: "a tuple", ast.Dict: "a dict", ast.Set: "a set", ast.Compare: "a comparison",
    ast.BoolOp: "'and'/'or'", ast.IfExp: "an 'if' expression", ast.Starred: "a '*' argument",
    ast.NamedExpr: "an assignment (':=')", ast.JoinedStr: "a string", ast.Await: "'await'",
    ast.Yield: "'yield'", ast.YieldFrom: "'yield'", ast.Slice: "a slice",
}


def check_name(name: str) -> str | None:
    """Why ``name`` may not name a state, input or error symbol (None when it may).

    Examples
    --------
    >>> check_name("theta") is None
    True
    >>> check_name("pi")
    "'pi' is reserved (a function, constant or keyword of the expression language)"
    """
    if not name.isidentifier():
        return f"{excerpt(name)} is not an identifier"
    if len(name) > 64:
        return f"{excerpt(name)} is longer than 64 characters (the limit)"
    if name in RESERVED_NAMES or name.startswith("_"):
        return f"{name!r} is reserved (a function, constant or keyword of the expression language)"
    return None


def parse_expression(text: object, symbols: Sequence[sympy.Symbol]) -> sympy.Expr:
    """Build the sympy expression of ``text`` allowing only ``symbols`` and the whitelist.

    Parameters
    ----------
    text : str, int or float read from TOML
        The expression. A bare TOML number is accepted: an integer, or a float
        read by the design reader, which keeps its decimal text; any other
        float is refused, because its decimal text is gone.
    symbols : sequence of sympy.Symbol
        The names the expression may use.

    Raises
    ------
    ExpressionError
        Outside the grammar, over a limit, an unknown name, or not a finite
        real constant where a constant is computed.
    """
    exact = getattr(text, "exact", None)  # a TOML float read with its decimal text (design.reader)
    if isinstance(text, float) and exact is not None:
        text = str(exact.numerator) if exact.denominator == 1 else f"{exact.numerator}/{exact.denominator}"
        if len(text) > LIMITS["literal_digits"] or not (exact == 0 or Fraction(1, 10**30) <= abs(exact)
                                                        <= 10**30):
            raise ExpressionError(f"the number {excerpt(float(exact), 30)} is outside the range "
                                  "1e-30 <= |x| <= 1e30 (or 0)")
        return sympy.Rational(exact.numerator, exact.denominator)
    if isinstance(text, bool) or not isinstance(text, (str, int)):
        kind = "a float (write it as a string, e.g. \"0.1\", so its decimal value is exact)" \
            if isinstance(text, float) else type(text).__name__
        raise ExpressionError(f"expected an expression string or a number, got {kind}")
    if isinstance(text, int):
        if abs(text) > LIMITS["literal_magnitude"]:
            raise ExpressionError(f"the number {excerpt(text, 30)} is outside the range |x| <= 1e30")
        text = str(text)
    if len(text) > LIMITS["characters"]:
        raise ExpressionError(f"expression of {len(text)} characters; the limit is {LIMITS['characters']}")
    if not text.strip():
        raise ExpressionError("expected an expression, got an empty string")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError) as exc:
        detail = exc.msg if isinstance(exc, SyntaxError) else "nested too deeply for the parser"
        raise ExpressionError(f"cannot parse {excerpt(text)}: {detail}") from None
    _check_size(tree, text)
    names = {s.name: s for s in symbols}
    builder = _Builder(text, names)
    expr = builder.build(tree.body, 0)
    if not isinstance(expr, sympy.Expr):
        raise ExpressionError(f"{excerpt(text)} is not a scalar expression")
    if expr.has(sympy.zoo, sympy.nan, sympy.oo, -sympy.oo):
        raise ExpressionError(f"{excerpt(text)} is not finite (it contains a division by zero or an "
                              "infinite constant)")
    if expr.has(sympy.I) or any(a.is_number and a.is_real is False for a in sympy.preorder_traversal(expr)):
        raise ExpressionError(f"{excerpt(text)} is not real (it contains a complex constant, e.g. "
                              "sqrt(-1) or log(-1))")
    return expr


def _check_size(tree: ast.AST, text: str) -> None:
    """Count nodes and nesting; a left chain ``a + b - c * d / e`` counts as one level."""
    count, stack = 0, [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        count += 1
        if count > LIMITS["nodes"]:
            raise ExpressionError(f"{excerpt(text)} has more than {LIMITS['nodes']} syntax nodes (the limit)")
        if depth > LIMITS["depth"]:
            raise ExpressionError(f"{excerpt(text)} is nested deeper than {LIMITS['depth']} (the limit)")
        for child in ast.iter_child_nodes(node):
            chained = (isinstance(node, ast.BinOp) and child is node.left and isinstance(child, ast.BinOp)
                       and type(node.op) in _CHAIN and type(child.op) in _CHAIN)
            stack.append((child, depth if chained else depth + 1))


class _Builder:
    def __init__(self, text: str, names: dict[str, sympy.Symbol]) -> None:
        self.text = text
        self.names = names

    def fail(self, what: str) -> ExpressionError:
        return ExpressionError(f"{excerpt(self.text)} uses {what}, which is not allowed; expressions may "
                               "use numbers, the design's names, + - * / **, unary -, parentheses and "
                               f"the functions {', '.join(sorted(FUNCTIONS))}")

    def build(self, node: ast.AST, depth: int) -> sympy.Expr:
        if isinstance(node, ast.Constant):
            return self.number(node)
        if isinstance(node, ast.Name):
            return self.name(node.id)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return -self.build(node.operand, depth + 1)
            if isinstance(node.op, ast.UAdd):
                return self.build(node.operand, depth + 1)
            raise self.fail(f"the operator {type(node.op).__name__}")
        if isinstance(node, ast.BinOp):
            if type(node.op) not in _BINOPS:
                raise self.fail(f"the operator {type(node.op).__name__}")
            if isinstance(node.op, ast.Pow):
                return self.power(self.build(node.left, depth + 1), self.build(node.right, depth + 1))
            chain = []  # a left chain a + b - c * d ..., built without recursion along it
            while isinstance(node, ast.BinOp) and isinstance(node.op, _CHAIN):
                chain.append((node.op, node.right))
                node = node.left
            value = self.build(node, depth + 1)
            for op, right in reversed(chain):
                value = self.apply(op, value, self.build(right, depth + 1))
            return value
        if isinstance(node, ast.Call):
            return self.call(node, depth)
        raise self.fail(_DESCRIBE.get(type(node), f"the construct {type(node).__name__}"))

    def apply(self, op: ast.operator, left: sympy.Expr, right: sympy.Expr) -> sympy.Expr:
        if isinstance(op, ast.Add):
            return left + right
        if isinstance(op, ast.Sub):
            return left - right
        if isinstance(op, ast.Mult):
            return left * right
        if right == 0:
            raise ExpressionError(f"{excerpt(self.text)} divides by zero")
        return left / right

    def number(self, node: ast.Constant) -> sympy.Expr:
        value = node.value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail("a string or other non-numeric constant" if not isinstance(value, complex)
                            else "an imaginary number")
        src = ast.get_source_segment(self.text, node) or repr(value)
        if len(src) > LIMITS["literal_digits"]:
            raise ExpressionError(f"{excerpt(self.text)}: the literal {excerpt(src, 30)} has more than "
                                  f"{LIMITS['literal_digits']} characters (the limit)")
        exact = Fraction(value) if isinstance(value, int) else Fraction(src.replace("_", ""))
        big = LIMITS["literal_magnitude"]
        if exact != 0 and not Fraction(1, big) <= abs(exact) <= big:
            raise ExpressionError(f"{excerpt(self.text)}: the literal {src} is outside the range "
                                  f"1e-30 <= |x| <= 1e30 (or 0)")
        return sympy.Rational(exact.numerator, exact.denominator)

    def name(self, name: str) -> sympy.Expr:
        if name in self.names:
            return self.names[name]
        if name in CONSTANTS:
            return CONSTANTS[name]
        allowed = ", ".join(self.names) or "none"
        if name in FUNCTIONS:
            raise ExpressionError(f"{excerpt(self.text)} uses the function {name!r} without calling it")
        raise ExpressionError(f"{excerpt(self.text)} uses unknown symbol(s) {excerpt(name, 40)}; allowed: "
                              f"{allowed}, and the constants {', '.join(CONSTANTS)}")

    def power(self, base: sympy.Expr, exponent: sympy.Expr) -> sympy.Expr:
        if not isinstance(exponent, sympy.Rational):
            raise ExpressionError(f"{excerpt(self.text)}: an exponent must be a constant number "
                                  f"(got {excerpt(str(exponent), 40)}); use exp(...) for a variable one")
        limit = LIMITS["exponent"]
        if abs(exponent) > limit or exponent.q > limit:
            raise ExpressionError(f"{excerpt(self.text)}: the exponent {exponent} is outside the limit "
                                  f"|p/q| <= {limit}, q <= {limit}")
        if base == 0 and exponent < 0:
            raise ExpressionError(f"{excerpt(self.text)} divides by zero")
        if isinstance(base, sympy.Rational):
            bits = max(int(base.p).bit_length(), int(base.q).bit_length()) * abs(int(exponent.p))
            if bits > LIMITS["constant_bits"]:
                raise ExpressionError(f"{excerpt(self.text)}: the constant power has about {bits} bits; "
                                      f"the limit is {LIMITS['constant_bits']}")
        return base ** exponent

    def call(self, node: ast.Call, depth: int) -> sympy.Expr:
        if not isinstance(node.func, ast.Name):
            raise self.fail("a call of something other than a function name" if not isinstance(
                node.func, ast.Attribute) else "an attribute access ('.')")
        entry = FUNCTIONS.get(node.func.id)
        if entry is None:
            raise ExpressionError(f"{excerpt(self.text)} calls {excerpt(node.func.id, 40)}, which is not an "
                                  f"allowed function; allowed: {', '.join(sorted(FUNCTIONS))}")
        if node.keywords:
            raise self.fail("a keyword argument")
        fn, arity = entry
        if len(node.args) != arity:
            raise ExpressionError(f"{excerpt(self.text)}: {node.func.id} takes {arity} argument(s), "
                                  f"got {len(node.args)}")
        args = [self.build(a, depth + 1) for a in node.args]
        return fn(*args)
