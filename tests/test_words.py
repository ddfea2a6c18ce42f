"""Nothing a user reads speaks of how the project is run.

Certificates, the package's text (messages, docstrings, schemas, specs), the README and the
docs must not mention issue numbers, work sessions, helpers, commit history or a path of the
machine something was measured on.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: what must not appear (case-insensitive)
PATTERNS = {
    "an issue number": re.compile(r"\bissues? \d+", re.I),
    "an issue's item": re.compile(r"\bthe (assumption 2|trust-anchor|falsification) issue\b", re.I),
    "a work session": re.compile(r"\b(this|a|other|earlier|previous) sessions?\b", re.I),
    "a helper's name": re.compile(r"\b(by|from|of|and) H[1-9]\b|\bH[1-9]('s| after| and|:)"),
    "commit history": re.compile(r"\b(until|since) commit [0-9a-f]{7}", re.I),
    "a machine path": re.compile(r"/work/|/root/|/tmp/bash_jobs"),
}


def _files() -> list[Path]:
    out = [ROOT / "README.md", ROOT / "mkdocs.yml"]
    out += sorted((ROOT / "certificates").glob("*.json")) + sorted((ROOT / "certificates").glob("*.md"))
    for ext in ("py", "md", "json", "toml"):
        out += sorted((ROOT / "mrverify").rglob(f"*.{ext}"))
    docs = ROOT / "docs"
    if docs.is_dir():
        out += sorted(p for p in docs.rglob("*") if p.suffix in (".md", ".rst", ".txt", ".yml", ".html"))
    out += sorted((ROOT / "tools").glob("*.py"))
    return out


def test_the_scan_sees_the_user_facing_files():
    files = _files()
    names = {p.name for p in files}
    assert {"README.md", "SPEC.md", "scalar.json", "cli.py", "mkdocs.yml", "cli.md", "index.md",
            "assumption-2.md", "figures.py"} <= names
    assert len(files) > 150


@pytest.mark.parametrize("what", sorted(PATTERNS))
def test_no_words_about_the_process(what):
    pattern = PATTERNS[what]
    hits = []
    for path in _files():
        text = path.read_text(encoding="utf-8", errors="replace")
        for m in pattern.finditer(text):
            line = text.count("\n", 0, m.start()) + 1
            hits.append(f"{path.relative_to(ROOT)}:{line}: {m.group(0)!r}")
    assert hits == [], f"{what} in user-facing text:\n" + "\n".join(hits[:40])


@pytest.mark.parametrize("text, what", [
    ("see issue 10 item 7", "an issue number"),
    ("measured in this session", "a work session"),
    ("extended by H3 after", "a helper's name"),
    ("Until commit a572d5b the tree", "commit history"),
    ("at /work/coord/bench.txt", "a machine path"),
])
def test_the_patterns_catch_what_they_name(text, what):
    assert PATTERNS[what].search(text)
    others = [k for k, p in PATTERNS.items() if k != what and p.search(text)]
    assert others == []
