"""The closed loop and the trial evaluator dispatch on the low-level protocol only.

Read from the source with :mod:`ast`: no module of ``mrverify.loop`` and not
``mrverify.falsify.evaluate`` imports a concrete low level (only its protocol and the
code generator ``lie``), names the class ``CbfQp`` in code, or compares with a
strategy name; what a low level can do is found by the attributes it declares.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import mrverify

PACKAGE = Path(mrverify.__file__).resolve().parent
FILES = sorted((PACKAGE / "loop").glob("*.py")) + [PACKAGE / "falsify" / "evaluate.py"]
#: What of mrverify.control the loop and the evaluator may import.
ALLOWED = ("mrverify.control.low_level.protocol", "mrverify.control.low_level.lie",
           "mrverify.control.planner.protocol", "mrverify.control.registry",
           # the planner side: the evaluator's clones and DAQP tests of the tube MPC
           "mrverify.control.planner.tube_mpc", "mrverify.control.planner.baselines")
STRATEGIES = ("proposed", "linear-mpc", "nonlinear-mpc")


def _imports(tree: ast.AST) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            out.add(node.module)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def offences(source: str) -> list[str]:
    """What in ``source`` names a low level or a strategy instead of using the protocol."""
    tree = ast.parse(source)
    found = [f"imports {m}" for m in sorted(_imports(tree))
             if m.startswith("mrverify.control") and m not in ALLOWED]
    for node in ast.walk(tree):
        if isinstance(node, ast.Name) and node.id == "CbfQp":
            found.append("names CbfQp")
        elif isinstance(node, ast.Attribute) and node.attr == "CbfQp":
            found.append("names CbfQp")
        elif isinstance(node, ast.Compare):
            for side in [node.left, *node.comparators]:
                if isinstance(side, ast.Constant) and side.value in STRATEGIES:
                    found.append(f"compares with {side.value!r}")
    return found


def test_the_checker_finds_what_it_looks_for():
    bad = ("from mrverify.control.low_level.cbf_qp import CbfQp\n"
           "ok = isinstance(low, CbfQp)\n"
           "attacked = controller == 'proposed'\n")
    assert sorted(offences(bad)) == ["compares with 'proposed'",
                                     "imports mrverify.control.low_level.cbf_qp", "names CbfQp"]
    assert offences("from mrverify.control.low_level.protocol import STATUS_TABLE\n") == []


@pytest.mark.parametrize("path", FILES, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_no_dispatch_on_a_class_or_a_name(path):
    assert offences(path.read_text(encoding="utf-8")) == []
