"""The generator has one home of exact arithmetic, :mod:`mrverify.exact` (its module docstring).

Over the AST of every module of ``mrverify`` except the independent checker
(``mrverify/check/**``, which keeps its own core) and the design reader's documented copy
(``mrverify/design/exact.py``), no function outside ``mrverify/exact/`` defines a PD or PSD
test, an LDL', an inverse, or a rational writer or reader. Functions are found by name
(``pd``, ``psd``, ``inverse``, ``inv``, ``ldl``, ``qs``, ``_q``, ``to_fraction``,
``parse_q``, ``rational`` as name parts) and by shape, where a name may lie:

* a rational writer: returns an f-string (or ``str``) of ``.numerator`` / ``.denominator``;
* a rational reader: splits a string at ``"/"`` and builds a ``Fraction``;
* a pivot test: elimination that reads a diagonal entry ``M[k][k]``, compares a pivot with 0
  and divides by it (a PD / PSD test, an LDL', a Gauss-Jordan inverse);
* a symbolic one: sympy's ``.inv()``, ``.cholesky()``, ``.LDLdecomposition()``,
  ``.is_positive_definite`` or ``.is_positive_semidefinite`` on a matrix.

A few functions have a matching name but are float numerics or thin wrappers; each is in
:data:`ALLOWED` with its reason, and an entry that no longer matches fails the test.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "mrverify"

#: The exact home, and what is outside the generator's rule (see the module docstring).
HOME = "mrverify/exact/"
EXEMPT = ("mrverify/check/", "mrverify/design/exact.py")

#: Name parts that mark an exact-arithmetic routine (matched on ``_``-separated parts).
NAME_PARTS = re.compile(r"(?:^|_)(pd|psd|inverse|inv|ldl|qs|q|to_fraction|to_fractions|parse_q|"
                        r"rational|rationals|fraction|fractions|qinv)(?:_|$)")

#: (path, function) -> why a matching function is not an exact-arithmetic routine.
ALLOWED: dict[tuple[str, str], str] = {
    ("mrverify/control/planner/_qp_mpc.py", "_psd"):
        "a float validator of a QP weight (numpy eigenvalues), not an exact decision",
    ("mrverify/control/planner/_qp_mpc.py", "_sqrt_psd"):
        "a float matrix square root for the QP (numpy), not an exact decision",
    ("mrverify/sets/ellipsoid.py", "_exact_qinv"):
        "a cached accessor that calls mrverify.exact's inverse_pd (via mrverify.sets.exact)",
    ("mrverify/certify/assumption2/witness.py", "rational_point"):
        "a rational proposal near a float point, clipped to a box (mrverify.exact's "
        "bounded_denominator); not a conversion, writer or reader",
}

_SYMBOLIC = {"inv", "cholesky", "LDLdecomposition", "inverse_GE", "inverse_LU", "inverse_ADJ"}
_SYMBOLIC_ATTRS = {"is_positive_definite", "is_positive_semidefinite"}


def _is_diagonal(node: ast.AST) -> bool:
    """``M[k][k]`` with the same simple index twice."""
    if not (isinstance(node, ast.Subscript) and isinstance(node.value, ast.Subscript)):
        return False
    a, b = node.slice, node.value.slice
    return ast.dump(a) == ast.dump(b) and isinstance(a, ast.Name | ast.Constant)


def _zero(node: ast.AST) -> bool:
    return isinstance(node, ast.Constant) and node.value == 0 and not isinstance(node.value, bool)


def _float_linalg(node: ast.AST) -> bool:
    """``np.linalg`` / ``numpy.linalg`` / ``scipy.linalg``: float numerics, not exact arithmetic."""
    return isinstance(node, ast.Attribute) and node.attr == "linalg" or \
        isinstance(node, ast.Name) and node.id == "linalg"


def shape_of(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> str | None:
    """What the body of ``fn`` is, by shape: a rational writer or reader, a pivot test, a
    symbolic inverse or definiteness test; None for anything else."""
    nodes = list(ast.walk(fn))
    attrs = {n.attr for n in nodes if isinstance(n, ast.Attribute)}
    for n in nodes:
        if isinstance(n, ast.Return) and n.value is not None:
            inner = list(ast.walk(n.value))
            used = {m.attr for m in inner if isinstance(m, ast.Attribute)}
            texty = any(isinstance(m, ast.JoinedStr) or (isinstance(m, ast.Call) and isinstance(
                m.func, ast.Name) and m.func.id == "str") for m in inner)
            if {"numerator", "denominator"} <= used and texty:
                return "rational writer"
    split_slash = any(isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute)
                      and n.func.attr in ("partition", "split", "rpartition")
                      and any(isinstance(a, ast.Constant) and a.value == "/" for a in n.args)
                      for n in nodes)
    builds_fraction = any(isinstance(n, ast.Call) and isinstance(n.func, ast.Name)
                          and n.func.id == "Fraction" for n in nodes)
    if split_slash and builds_fraction:
        return "rational reader"
    diagonal = any(_is_diagonal(n) for n in nodes)
    pivots = {t.id for n in nodes if isinstance(n, ast.Assign) and _is_diagonal(n.value)
              for t in n.targets if isinstance(t, ast.Name)}
    compares_zero = any(isinstance(n, ast.Compare) and len(n.ops) == 1
                        and isinstance(n.ops[0], ast.Lt | ast.LtE | ast.Gt | ast.GtE | ast.Eq)
                        and (_zero(n.comparators[0]) or _zero(n.left))
                        and (_is_diagonal(n.left) or _is_diagonal(n.comparators[0])
                             or (isinstance(n.left, ast.Name) and n.left.id in pivots))
                        for n in nodes)
    divides = any(isinstance(n, ast.BinOp) and isinstance(n.op, ast.Div) for n in nodes)
    if diagonal and compares_zero and divides:
        return "pivot test (PD / PSD test, LDL' or inverse)"
    calls = {n.func.attr for n in nodes if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute)
             and not _float_linalg(n.func.value)}
    if calls & _SYMBOLIC or attrs & _SYMBOLIC_ATTRS:
        return "symbolic inverse or definiteness test"
    return None


def _functions(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            yield node


def offenders(root: Path = PKG) -> dict[tuple[str, str], str]:
    """(path relative to the repository, function name) -> why it looks like exact arithmetic,
    for every function outside the exact home (and the exemptions)."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent).as_posix()
        if rel.startswith(HOME) or rel.startswith(EXEMPT):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
        for fn in _functions(tree):
            why = shape_of(fn)
            if why is None and NAME_PARTS.search(fn.name):
                why = f"name {fn.name!r}"
            if why is not None:
                out[(rel, fn.name)] = why
    return out


@functools.cache
def package_offenders() -> dict[tuple[str, str], str]:
    """:func:`offenders` of the package, parsed once for the two tests that read them."""
    return offenders()


def test_no_exact_arithmetic_outside_its_home():
    found = {k: v for k, v in package_offenders().items() if k not in ALLOWED}
    assert found == {}, "exact arithmetic outside mrverify/exact/ (use mrverify.exact): " + \
        "; ".join(f"{p}:{f} ({why})" for (p, f), why in sorted(found.items()))


def test_every_allowance_is_still_needed():
    found = package_offenders()
    assert sorted(k for k in ALLOWED if k not in found) == []


def test_the_home_has_what_the_rule_sends_there():
    import mrverify.exact as home

    for name in ("is_pd", "is_psd", "ldl", "inverse_pd", "inverse", "qs", "parse_q", "to_fraction",
                 "to_fractions", "from_sympy", "to_sympy", "to_arb", "arb_to_fraction"):
        assert callable(getattr(home, name)), name
    # and the home itself is caught by the rule (so the rule is not vacuous)
    hits = {}
    for path in sorted((PKG / "exact").rglob("*.py")):
        for fn in _functions(ast.parse(path.read_text(encoding="utf-8"))):
            why = shape_of(fn) or (f"name {fn.name!r}" if NAME_PARTS.search(fn.name) else None)
            if why:
                hits[fn.name] = why
    assert hits["qs"] == "rational writer"
    assert hits["parse_q"] == "rational reader"
    assert "inverse_pd" in hits                # by name; its pivots are is_pd's (_pivots)
    assert hits["_pivots"].startswith("pivot test")
    assert {"is_pd", "is_psd", "ldl", "inverse", "to_fraction"} <= set(hits)


# the test of the test: the copies this rule removed are caught again when reintroduced ------

PLANTED = {
    # the old "p/q" writer copied into certify/assumption2 (name and shape)
    "writer.py": 'def _q(x):\n    return f"{x.numerator}/{x.denominator}" if x.denominator != 1 '
                 'else str(x.numerator)\n',
    # the same writer under an innocent name (shape only)
    "writer_renamed.py": 'def label(x):\n    return f"{x.numerator}/{x.denominator}"\n',
    # the old PD test of certify/assumption2/domain.py, renamed (shape only)
    "pd.py": "def check(P):\n    n = len(P)\n    M = [row[:] for row in P]\n    for k in range(n):\n"
             "        if M[k][k] <= 0:\n            return False\n"
             "        for i in range(k + 1, n):\n            f = M[i][k] / M[k][k]\n"
             "            for j in range(k, n):\n                M[i][j] -= f * M[k][j]\n"
             "    return True\n",
    # the old LDL' PSD test of certify/assumption2/sos.py (pivot through a local name)
    "psd.py": "def gram_ok(M):\n    A = [r[:] for r in M]\n    for k in range(len(A)):\n"
              "        piv = A[k][k]\n        if piv < 0:\n            return False\n"
              "        for i in range(k + 1, len(A)):\n            f = A[i][k] / piv\n"
              "    return True\n",
    # the old sympy inverse of certify/error_set.py
    "inv.py": "def _inverse(Q):\n    import sympy\n    return sympy.Matrix(Q).inv()\n",
    "inv_renamed.py": "def helper(Q):\n    import sympy\n    return sympy.Matrix(Q).inv()\n",
    # a reader of "p/q" strings
    "reader.py": "from fractions import Fraction\n\ndef read(s):\n    a, _, b = s.partition('/')\n"
                 "    return Fraction(int(a), int(b or 1))\n",
    # the old float -> Fraction helper of certify/exact.py
    "conv.py": "def q(x):\n    return x\n",
}


@pytest.mark.parametrize("name", sorted(PLANTED))
def test_a_reintroduced_copy_is_caught(tmp_path, name):
    pkg = tmp_path / "mrverify"
    (pkg / "certify").mkdir(parents=True)
    (pkg / "certify" / name).write_text(PLANTED[name], encoding="utf-8")
    (pkg / "exact").mkdir()
    (pkg / "exact" / name).write_text(PLANTED[name], encoding="utf-8")   # at home: allowed
    (pkg / "check").mkdir()
    (pkg / "check" / name).write_text(PLANTED[name], encoding="utf-8")   # the checker: exempt
    found = offenders(pkg)
    assert [p for p, _ in found] == [f"mrverify/certify/{name}"]


def test_innocent_functions_are_not_caught(tmp_path):
    pkg = tmp_path / "mrverify"
    pkg.mkdir()
    (pkg / "ok.py").write_text(
        "import numpy as np\n\ndef trace(M):\n    return sum(M[k][k] for k in range(len(M)))\n\n"
        "def quota(x):\n    return x / 2\n\ndef ratio_text(a, b):\n    return f'{a}:{b}'\n",
        encoding="utf-8")
    assert offenders(pkg) == {}


# typed design fields and the exact accessor that raises --------------------------------------

EXAMPLES = ROOT / "examples"


def test_linearize_at_is_the_files_exact_point():
    from fractions import Fraction

    from mrverify.design import load_design

    seg = load_design(EXAMPLES / "segway" / "example1.toml")
    assert seg.linearize_at is not None
    assert seg.linearize_at.x == tuple(seg.exact["planning_model.linearize_at.x"])
    assert all(type(v) is Fraction for v in seg.linearize_at.x + seg.linearize_at.u)
    assert len(seg.linearize_at.x) == seg.n and len(seg.linearize_at.u) == seg.d
    assert load_design(EXAMPLES / "scalar" / "scalar-floor.toml").linearize_at is None


def test_a_python_design_records_the_point_and_its_numbers_exactly():
    from fractions import Fraction

    from mrverify.design.api import make_design

    d = make_design(
        name="lag", states=["x"], inputs=["w"], f=["-x + x**2"], g=[["1"]],
        planning_model={"linearize_at": {"x": [0.0], "u": [0.0]}},
        timing={"planner_period": 0.1, "low_level_period": 0.001},
        sets={"X_c": "unbounded", "X_d": {"lower": [-1.0], "upper": [1.0]}, "U": "unbounded",
              "V": {"lower": [-1.0], "upper": [1.0]}, "S_e": {"ellipsoid": {"semi_axes": [0.1]}},
              "S_e_outer": {"kind": "box"}},
        planner={"horizon": 5, "Q": [1.0], "R": [1.0], "Q_F": [1.0], "goal": [0.0],
                 "K": {"gain": [[0.0]], "convention": "plus"}},
        low_level={"c1": 0.01, "c2": 10.0, "Q_v": [1.0]},
        simulation={"initial_state": [0.5], "duration": 1.0},
        verification={"domain": {"lower": [-2.0], "upper": [2.0]}})
    assert d.linearize_at.x == (Fraction(0),) and d.linearize_at.u == (Fraction(0),)
    assert d.exact["timing.planner_period"] == Fraction(1, 10)      # the float's decimal, 1/10


def test_planning_model_is_read_from_the_typed_field_not_the_display_text():
    import dataclasses

    from mrverify.certify.exact import ExactValueMissing
    from mrverify.certify.model import planning_AB
    from mrverify.design import load_design

    seg = load_design(EXAMPLES / "segway" / "example1.toml")
    A, B, how = planning_AB(seg)
    assert planning_AB(dataclasses.replace(seg, planning_model_source="anything")) == (A, B, how)
    assert how.startswith("exact Jacobians")
    # without the typed point the design is one with A and B given, whose exact values it lacks
    with pytest.raises(ExactValueMissing, match="planning_model.A"):
        planning_AB(dataclasses.replace(seg, linearize_at=None))


def test_no_generator_module_reads_the_display_text():
    readers = []
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel.startswith(("mrverify/check/", "mrverify/design/")):
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        if any(isinstance(n, ast.Attribute) and n.attr == "planning_model_source"
               for n in ast.walk(tree)):
            readers.append(rel)
    assert readers == []


def test_the_exact_accessor_raises_naming_the_key():
    from fractions import Fraction
    from types import SimpleNamespace

    import numpy as np

    from mrverify.certify.exact import ExactValueMissing, design_array, design_number

    d = SimpleNamespace(name="t", exact={"a": (Fraction(1, 10),), "b": Fraction(3, 7)})
    assert design_number(d, "b", 0.42) == Fraction(3, 7)            # the exact value, not 0.42
    assert design_array(d, "a", [0.1]) == [Fraction(1, 10)]
    with pytest.raises(ExactValueMissing, match=r"^timing\.planner_period: .*design 't'"):
        design_number(d, "timing.planner_period", 0.5)
    with pytest.raises(ExactValueMissing, match=r"^a\.1: "):
        design_array(d, "a", [0.1, 0.2])
    # a key the file may leave out: the format's default, only while the loaded value is it
    assert design_array(d, "reset.T", np.eye(2)) == [[1, 0], [0, 1]]
    assert design_number(d, "low_level.alpha_x", 1.0) == 1
    with pytest.raises(ExactValueMissing, match=r"^reset\.T: "):
        design_array(d, "reset.T", 2 * np.eye(2))
    with pytest.raises(ExactValueMissing, match=r"^low_level\.alpha_e: "):
        design_number(d, "low_level.alpha_e", 0.5)
