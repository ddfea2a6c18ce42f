"""SPEC.md states the size of the checker's trusted base; the statement stays true.

A reviewer reads "the checker is N lines" and decides how much to read: the numbers in
SPEC.md's section "The trusted base" must be within 10 % of the code's line counts.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PKG = ROOT / "mrverify"
SPEC = PKG / "format" / "SPEC.md"

#: the part of the trusted base -> its files
PARTS = {
    "mrverify/check/": sorted((PKG / "check").rglob("*.py")),
    "mrverify/format/": sorted((PKG / "format").rglob("*.py")),
    "mrverify/design/": sorted((PKG / "design").rglob("*.py")),
    "mrverify/io.py": [PKG / "io.py"],
}


def lines(files: list[Path]) -> int:
    """Non-blank lines of Python."""
    return sum(1 for f in files for line in f.read_text().splitlines() if line.strip())


def stated() -> dict[str, int]:
    text = SPEC.read_text()
    section = text[text.index("## The trusted base"):]
    section = section[:section.index("\n## ", 3)]
    out = {}
    for part in PARTS:
        m = re.search(re.escape(f"`{part}`") + r"\s*\(([0-9,]+) (?:non-blank )?lines", section)
        assert m, f"SPEC.md's trusted base does not state the lines of {part}"
        out[part] = int(m.group(1).replace(",", ""))
    return out


@pytest.mark.parametrize("part", sorted(PARTS))
def test_spec_states_the_size_of_the_trusted_base(part):
    got, said = lines(PARTS[part]), stated()[part]
    assert abs(got - said) <= 0.1 * got, f"{part}: SPEC.md says {said} lines, the code has {got}"


def test_the_count_is_of_real_code():
    assert lines(PARTS["mrverify/check/"]) > 2000
    assert lines([SPEC]) > 100
