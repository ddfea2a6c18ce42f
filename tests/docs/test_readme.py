"""The README is a front page: short, with set-up commands that work and a true transcript."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text()

DEMO = "python3 -m venv .venv && . .venv/bin/activate && pip install -e . && mrverify demo"
TESTS = ('python3 -m venv .venv && . .venv/bin/activate && pip install -e ".[test]" '
         "&& python -m pytest")


def _setup_commands() -> list[str]:
    section = README[README.index("## Set-up"):]
    section = section[: section.index("\n## ", 3)]
    return [line.strip() for line in section.splitlines() if line.startswith("    ")]


def test_the_readme_is_a_front_page():
    assert len(README.splitlines()) <= 220
    assert README.count("docs/") >= 10          # it links into the documentation


def test_the_two_setup_commands_are_the_ones_ci_and_the_tests_rely_on():
    assert _setup_commands() == [DEMO, TESTS]
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert ci[-1] == "python -m pytest"          # CI runs the README's test command, last
    assert 'python -m pip install --quiet -e ".[test]"' in ci
    pyproject = (ROOT / "pyproject.toml").read_text()
    assert 'mrverify = "mrverify.cli:entry"' in pyproject      # `pip install -e .` gives `mrverify`
    assert re.search(r"^test = \[", pyproject, re.M)
    assert re.search(r'^testpaths = \["tests"', pyproject, re.M)   # plain `python -m pytest`


def test_the_demo_command_exists():
    from mrverify.cli import build_parser

    args = build_parser().parse_args(["demo"])
    assert args.command == "demo"


def _transcript() -> list[tuple[list[str], list[str], int]]:
    """(argv, the output lines shown, the exit code shown) per command of the transcript."""
    block = re.search(r"```console\n(.*?)```", README, re.S).group(1).splitlines()
    out, i = [], 0
    while i < len(block):
        assert block[i].startswith("$ mrverify "), block[i]
        argv = shlex.split(block[i][len("$ mrverify "):])
        j = block.index("$ echo $?", i)
        out.append((argv, block[i + 1:j], int(block[j + 1])))
        i = j + 2
    return out


def test_the_transcript_has_certify_and_check_with_their_codes():
    got = [(argv[0], code) for argv, _, code in _transcript()]
    assert got == [("certify", 0), ("check", 0), ("check", 1)]


def test_the_transcript_is_what_the_commands_do(tmp_path, monkeypatch, capsys):
    """Run the README's commands as written (in a copy's working directory): the exit codes
    and the lines shown, timings aside, are what they print."""
    from mrverify.cli import main

    for name in ("examples", "certificates"):
        (tmp_path / name).symlink_to(ROOT / name)
    monkeypatch.chdir(tmp_path)
    for argv, shown, code in _transcript():
        capsys.readouterr()
        assert main(argv) == code, argv
        printed = {_timeless(line) for line in capsys.readouterr().out.splitlines()}
        kept = [line for line in shown if not line.startswith("[...")]
        assert kept and printed >= {_timeless(line) for line in kept}, argv


def _timeless(line: str) -> str:
    """A line with its timings (seconds such as 0.08 or 0.001) blanked and spaces collapsed."""
    return " ".join(re.sub(r"(?<![\w.])\d+\.\d+(?![\w.])", "#", line).split())


def test_timeless_blanks_timings_only():
    assert _timeless("tube       proved   0.08") == _timeless("tube proved 0.16") == "tube proved #"
    assert _timeless("tube failed 0.08") != _timeless("tube proved 0.08")


@pytest.mark.parametrize("link", sorted(set(re.findall(r"\]\(([^)#]+)", README))))
def test_the_readmes_links_name_files_of_the_repository(link):
    assert (ROOT / link).exists(), link
