"""The import graph of ``mrverify`` keeps its floors (shared/docs/ARCHITECTURE.md).

The graph is built from the source with :mod:`ast` (module-level and
function-level imports, relative imports resolved), not by importing anything.
Floors, bottom up::

    0  errors, exact (the generator's exact arithmetic), io, progress, timing (low
       utilities), the package root, data
    1  design, sets
    2  tube
    3  control, certify, format
    4  loop, check, runtime
    5  falsify, testing, studies, plots
    6  commands, cli

No module imports one on a higher floor, and the graph has no cycle except
among the modules of ``mrverify.sets`` (the Polytope mixins). The independent
checker ``mrverify.check`` imports nothing of ``mrverify`` except
``mrverify.check``, ``mrverify.format`` and ``mrverify.design``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import mrverify

FLOORS = {
    "mrverify": 0, "errors": 0, "exact": 0, "io": 0, "progress": 0, "timing": 0, "parallel": 0, "data": 0,
    "design": 1, "sets": 1,
    "tube": 2,
    "control": 3, "certify": 3, "format": 3,
    "loop": 4, "check": 4, "runtime": 4,
    "falsify": 5, "export": 5, "testing": 5, "studies": 5, "plots": 5, "sweep": 5, "report": 5,
    "commands": 6, "cli": 6,
}
#: Packages whose modules may import each other in a cycle.
CYCLES_ALLOWED = ("mrverify.sets",)
#: What the independent checker may import of mrverify.
CHECK_MAY_IMPORT = ("mrverify.check", "mrverify.format", "mrverify.design")


def module_names(root: Path, package: str = "mrverify") -> dict[str, Path]:
    """Every module of the package under ``root`` (``root / package``), by dotted name."""
    out = {}
    for path in sorted((root / package).rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(name: str, modules: dict[str, Path]) -> str | None:
    """The longest prefix of ``name`` that is a module of the package (None if external)."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in modules:
            return candidate
        parts.pop()
    return None


def import_graph(root: Path, package: str = "mrverify") -> dict[str, set[str]]:
    """{module: modules of ``package`` it imports}, from every import statement in its source."""
    modules = module_names(root, package)
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        is_pkg = path.name == "__init__.py"
        here = name.split(".") if is_pkg else name.split(".")[:-1]
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(path))):
            if isinstance(node, ast.Import):
                found = [_resolve(a.name, modules) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = here[: len(here) - node.level + 1]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module or ""
                # ``from pkg import sub`` imports the submodule when there is one
                found = [_resolve(f"{stem}.{a.name}", modules) for a in node.names]
            else:
                continue
            targets.update(t for t in found if t is not None and t != name)
        graph[name] = targets
    return graph


def floor(module: str) -> int:
    """The floor of a module of ``mrverify`` (KeyError for a room with no floor)."""
    parts = module.split(".")
    return FLOORS["mrverify" if len(parts) == 1 else parts[1]]


def upward_edges(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """(importer, imported) pairs where the imported module is on a higher floor."""
    return sorted((a, b) for a, targets in graph.items() for b in targets if floor(b) > floor(a))


def unplaced(graph: dict[str, set[str]]) -> list[str]:
    """Modules whose room has no floor yet (a new top-level module must be given one)."""
    bad = []
    for m in graph:
        try:
            floor(m)
        except KeyError:
            bad.append(m)
    return sorted(bad)


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    out: list[list[str]] = []
    counter = 0
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(graph.get(start, ()))))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, it = work[-1]
            advanced = False
            for nxt in it:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(graph.get(nxt, ())))))
                    advanced = True
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            if advanced:
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    m = stack.pop()
                    on_stack.discard(m)
                    comp.append(m)
                    if m == node:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))
    return sorted(out)


def forbidden_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Cycles that leave the packages of :data:`CYCLES_ALLOWED`."""
    def allowed(comp: list[str]) -> bool:
        return any(all(m == p or m.startswith(p + ".") for m in comp) for p in CYCLES_ALLOWED)

    return [c for c in cycles(graph) if not allowed(c)]


def checker_leaks(graph: dict[str, set[str]]) -> list[tuple[str, str]]:
    """Imports of ``mrverify.check.*`` that reach outside check, format and design."""
    def inside(m: str, p: str) -> bool:
        return m == p or m.startswith(p + ".")

    return sorted((a, b) for a, targets in graph.items() if inside(a, "mrverify.check")
                  for b in targets if not any(inside(b, p) for p in CHECK_MAY_IMPORT))


ROOT = Path(mrverify.__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph(ROOT)


def test_graph_sees_known_edges(graph):
    """The builder finds module-level, function-level and ``from pkg import sub`` imports."""
    assert "mrverify.errors" in graph["mrverify.tube.sets_for_design"]
    assert "mrverify.tube.sets_for_design" in graph["mrverify.control.registry"]  # in a function
    assert "mrverify.plots" in graph["mrverify.commands.simulate"]  # from mrverify import plots
    assert len(graph) >= 40


def test_every_module_has_a_floor(graph):
    assert unplaced(graph) == []


def test_no_upward_import(graph):
    assert upward_edges(graph) == []


def test_no_cycle_outside_the_sets_mixins(graph):
    assert forbidden_cycles(graph) == []


def test_checker_imports_only_format_and_design(graph):
    # passes vacuously until mrverify/check exists; bites on its first stray import
    assert checker_leaks(graph) == []


def test_soundness_core_stands_on_errors_and_exact_alone(graph):
    """mrverify.exact is the lowest room of the generator: it imports only the errors; the
    set library's core (directed rounding) imports only the errors and mrverify.exact."""
    exact = {m: t for m, t in graph.items() if m.startswith("mrverify.exact")}
    assert set(exact) >= {"mrverify.exact", "mrverify.exact.rationals", "mrverify.exact.linalg"}
    assert {b for t in exact.values() for b in t if not b.startswith("mrverify.exact")} == \
        {"mrverify.errors"}
    core = {m: t for m, t in graph.items() if m.startswith("mrverify.sets.core")}
    assert set(core) >= {"mrverify.sets.core", "mrverify.sets.core.rounding"}
    outside = {b for t in core.values() for b in t if not b.startswith("mrverify.sets.core")}
    assert outside == {"mrverify.errors", "mrverify.exact"}


# the test of the test: a synthetic package with planted faults ---------------------------

def _plant(tmp_path: Path, files: dict[str, str]) -> dict[str, set[str]]:
    for rel, text in files.items():
        p = tmp_path / "mrverify" / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text, encoding="utf-8")
    return import_graph(tmp_path)


BASE = {"__init__.py": "", "errors.py": "", "cli.py": "", "sets/__init__.py": "",
        "sets/a.py": "from . import b\n", "sets/b.py": "from mrverify.sets import a\n",
        "tube/__init__.py": "", "tube/t.py": "from mrverify.sets import a\n",
        "check/__init__.py": "", "format/__init__.py": "", "design/__init__.py": ""}


@pytest.mark.parametrize("extra,upward,bad_cycles,leaks", [
    ({}, [], [], []),
    ({"tube/t.py": "def f():\n    from mrverify.cli import main\n"},
     [("mrverify.tube.t", "mrverify.cli")], [], []),
    ({"sets/c.py": "import mrverify.tube.t\n"}, [("mrverify.sets.c", "mrverify.tube.t")], [], []),
    ({"tube/u.py": "from .t import x\n", "tube/t.py": "from mrverify.tube.u import y\n"},
     [], [["mrverify.tube.t", "mrverify.tube.u"]], []),
    ({"check/v.py": "from mrverify.errors import BadInput\nfrom mrverify.format import r\n"
                    "from ..design import load\n"},
     [], [], [("mrverify.check.v", "mrverify.errors")]),
])
def test_layering_checks_bite_on_planted_faults(tmp_path, extra, upward, bad_cycles, leaks):
    g = _plant(tmp_path, {**BASE, **extra})
    assert ["mrverify.sets.a", "mrverify.sets.b"] in cycles(g)  # allowed, but seen
    assert upward_edges(g) == upward
    assert forbidden_cycles(g) == bad_cycles
    assert checker_leaks(g) == leaks


def test_unplaced_room_is_reported(tmp_path):
    g = _plant(tmp_path, {**BASE, "newroom.py": ""})
    assert unplaced(g) == ["mrverify.newroom"]
