"""docs/cli.md is the command line: every option of every command, and nothing else.

The reference has one ``## mrverify <command>`` section per subcommand of the real parser
(``mrverify.cli.build_parser``) and a ``## Global options`` section for the top level; each
gives a usage block and a table of options. The option strings a section names are compared
with the parser's, both ways.
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
OPTION = re.compile(r"(?<![\w\-./])(--?[A-Za-z][A-Za-z0-9-]*)(?![\w])")


def _parser() -> argparse.ArgumentParser:
    from mrverify.cli import build_parser

    return build_parser()


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(sub.choices)


def parser_options(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string the parser accepts (subcommands excluded)."""
    return {s for a in parser._actions if not isinstance(a, argparse._SubParsersAction)
            for s in a.option_strings}


def doc_sections(text: str) -> dict[str, str]:
    """``## mrverify <cmd>`` and ``## Global options`` sections of the reference, by name."""
    out: dict[str, str] = {}
    for m in re.finditer(r"^## (mrverify (\S+)|Global options)\s*$(.*?)(?=^## |\Z)", text, re.M | re.S):
        out[m.group(2) or ""] = m.group(3)
    return out


def doc_options(section: str) -> set[str]:
    """Option strings a section names, in its usage block and elsewhere."""
    return set(OPTION.findall(section))


def _reference() -> dict[str, str]:
    return doc_sections((ROOT / "docs" / "cli.md").read_text())


def test_every_command_has_a_section_and_every_section_a_command():
    commands = _subparsers(_parser())
    assert {"sets", "simulate", "certify", "check", "sweep", "repair", "demo"} <= set(commands)
    assert set(_reference()) - {""} == set(commands)


def test_the_global_options_are_the_parsers():
    assert doc_options(_reference()[""]) == parser_options(_parser())


@pytest.mark.parametrize("command", sorted(_subparsers(_parser())))
def test_a_commands_section_names_exactly_its_options(command):
    section = _reference().get(command)
    assert section is not None, f"docs/cli.md has no '## mrverify {command}' section"
    usage = re.search(r"```text\n(.*?)```", section, re.S)
    assert usage and usage.group(1).startswith(f"mrverify {command}")
    want = parser_options(_subparsers(_parser())[command])
    got = doc_options(section)
    assert sorted(want - got) == [], "in the parser, not in docs/cli.md"
    assert sorted(got - want) == [], "in docs/cli.md, not accepted by the parser"
    # every option the parser accepts is in the usage block or the table, not only in prose
    listed = doc_options(usage.group(1)) | doc_options(
        "\n".join(line.split("|")[1] for line in section.splitlines() if line.startswith("| `")))
    assert want <= listed


def test_the_comparison_sees_a_missing_and_an_invented_option():
    p = argparse.ArgumentParser(prog="mrverify x")
    p.add_argument("-o", "--output")
    p.add_argument("--seed")
    section = "```text\nmrverify x [-o FILE] [--sede S]\n```\n| `-o`, `--output` | x |\n1e-3 and -0.5\n"
    assert parser_options(p) - doc_options(section) == {"--seed", "-h", "--help"}
    assert doc_options(section) - parser_options(p) == {"--sede"}
