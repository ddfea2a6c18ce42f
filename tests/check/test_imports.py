"""The checker imports nothing of the generator (issue 8, "the checker's import test").

Parsed with :mod:`ast`, never imported: every ``import`` and ``from ... import``
anywhere in ``mrverify/check/**`` (module level or inside functions) must name
the standard library, python-flint, sympy, jsonschema, or ``mrverify.check``,
``mrverify.format``, ``mrverify.design``; Dask's ``distributed`` only inside a function
(``check --dask``, imported when asked for).
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

import mrverify

CHECK = Path(mrverify.__file__).parent / "check"
THIRD_PARTY = {"flint", "sympy", "jsonschema", "referencing"}
OURS = ("mrverify.check", "mrverify.format", "mrverify.design")


def imported_names(path: Path) -> list[tuple[int, str]]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    package = ".".join(path.relative_to(CHECK.parent.parent).with_suffix("").parts[:-1])
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                name = ".".join(base + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            out.append((node.lineno, name))
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "import_module":
            arg = node.args[0] if node.args else None
            if isinstance(arg, ast.Constant) and isinstance(arg.value, str):
                out.append((node.lineno, arg.value))
    return out


def allowed(name: str) -> bool:
    top = name.split(".")[0]
    if top == "mrverify":
        return any(name == p or name.startswith(p + ".") for p in OURS)
    return top in sys.stdlib_module_names or top in THIRD_PARTY


FILES = sorted(CHECK.rglob("*.py"))


def test_the_checker_has_modules():
    assert len(FILES) >= 15


#: Optional packages a checker module may import inside a function only (never at module
#: level): Dask's scheduler, for ``check --dask`` (mrverify/check/leaf_pool.py).
LAZY = {"distributed"}


def module_level(path: Path) -> set[str]:
    """Top names imported by the module's own statements (not inside functions)."""
    out = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Import):
            out |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and not node.level:
            out.add((node.module or "").split(".")[0])
    return out


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(CHECK)))
def test_checker_module_imports_only_what_it_may(path):
    bad = [(line, name) for line, name in imported_names(path)
           if not allowed(name) and name.split(".")[0] not in LAZY]
    assert bad == [], f"{path.relative_to(CHECK)} imports {bad}"
    assert not module_level(path) & LAZY, f"{path.relative_to(CHECK)} imports Dask at module level"


@pytest.mark.parametrize("name, ok", [
    ("fractions", True), ("flint", True), ("sympy", True), ("mrverify.format", True),
    ("mrverify.design.load", True), ("mrverify.check._exact", True),
    ("numpy", False), ("scipy.optimize", False), ("mrverify.certify", False),
    ("mrverify.tube.tube", False), ("mrverify.sets", False), ("mrverify.errors", False),
    ("mrverify.formatting", False),
])
def test_the_rule_itself(name, ok):
    assert allowed(name) is ok


def test_a_forbidden_import_is_found(tmp_path, monkeypatch):
    fake = tmp_path / "mrverify" / "check"
    fake.mkdir(parents=True)
    (fake / "bad.py").write_text("def f():\n    from mrverify.certify import claims\n"
                                 "    import numpy as np\n")
    monkeypatch.setattr(sys.modules[__name__], "CHECK", fake)
    names = [n for _, n in imported_names(fake / "bad.py")]
    assert names == ["mrverify.certify", "numpy"]
    assert not any(allowed(n) for n in names)
