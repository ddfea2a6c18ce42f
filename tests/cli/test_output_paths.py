"""Every output path option of every command is checked before any work: exit 2 naming it.

Locations no file can be written to, whoever runs the test (root included, for whom
permission bits do not count): ``/proc`` (no new files there, even for root), below an
existing regular file, an existing directory where a file is expected (or a file where
a directory is), a character device (``/dev/null``: the atomic writer would rename a
file over it). Was: ``simulate -o /proc/t.csv`` ran the simulation, then exit 4.
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from mrverify.cli import main

ROOT = Path(__file__).resolve().parents[2]
SCALAR = str(ROOT / "examples" / "scalar" / "scalar.toml")
CERT = str(ROOT / "certificates" / "scalar.json")

#: (command argv before the option, the option, extra argv after it, "file" or "dir")
OPTIONS = [
    (["simulate", SCALAR], "-o", [], "file"),
    (["simulate", SCALAR], "--plot", [], "dir"),
    (["simulate", SCALAR, "--replay", "CEX"], "-o", [], "file"),
    (["simulate", SCALAR, "--replay", "CEX"], "--plot", [], "dir"),
    (["sets", SCALAR], "-o", [], "file"),
    (["sets", SCALAR], "--export", [], "file"),
    (["certify", SCALAR], "-o", [], "file"),
    (["check", CERT], "--json", [], "file"),
    (["check", CERT, "--falsify", "1"], "--junit", [], "file"),
    (["check", CERT, "--falsify", "1"], "--falsify-json", [], "file"),
    (["check", CERT, "--falsify", "1"], "--counterexamples", [], "dir"),
    (["repair", SCALAR], "-o", [], "file"),
    (["repair", SCALAR, "-o", "OK/r.toml"], "--certificate", [], "file"),
    (["sweep", SCALAR, "--planner-periods", "0.5"], "-o", [], "file"),
    (["sweep", SCALAR, "--planner-periods", "0.5"], "--plot", [], "file"),
    (["demo"], "--out", [], "dir"),
    (["report", CERT], "-o", [], "file"),
    (["export", CERT], "-o", [], "dir"),
]
#: where -> (path template, applies to "file", "dir" or both, a part of the message)
WHERE = {
    "in /proc": ("/proc/mrverify-out{ext}", ("file", "dir"), "no file can be created in /proc"),
    "below a regular file": ("{file}/sub/out{ext}", ("file", "dir"), "is an existing file, not a directory"),
    "an existing directory": ("{dir}", ("file",), "it is an existing directory"),
    "an existing file": ("{file}", ("dir",), "it is an existing file"),
    "a character device": ("/dev/null", ("file",), "character device"),
}
_EXT = {"--export": ".json", "-o": ".json", "--plot": ".png", "--json": ".json", "--junit": ".xml",
        "--falsify-json": ".json", "--certificate": ".json"}

CASES = [(i, where) for i, (_, _, _, kind) in enumerate(OPTIONS) for where, (_, kinds, _) in WHERE.items()
         if kind in kinds]


def _id(case) -> str:
    i, where = case
    argv, option, _, _ = OPTIONS[i]
    return f"{argv[0]} {' '.join(a for a in argv[2:] if not a.startswith('/'))} {option} {where}".replace("  ", " ")


@pytest.mark.parametrize("case", CASES, ids=[_id(c) for c in CASES])
def test_unwritable_output_is_exit_2_naming_the_option_before_any_work(case, tmp_path, capsys,
                                                                       monkeypatch):
    i, where = case
    argv, option, extra, kind = OPTIONS[i]
    monkeypatch.chdir(tmp_path)                  # nothing is written anywhere else
    existing = tmp_path / "existing.txt"
    existing.write_text("a file\n")
    (tmp_path / "a-dir").mkdir()
    ext = _EXT.get(option, "") if kind == "file" else ""
    if argv[:1] == ["simulate"] and option == "-o":
        ext = ".csv"
    template, _, needle = WHERE[where]
    target = template.format(ext=ext, file=existing, dir=tmp_path / "a-dir")
    cex = tmp_path / "cex.json"
    cex.write_text("{}")
    argv = [str(cex) if a == "CEX" else str(tmp_path / "r.toml") if a == "OK/r.toml" else a for a in argv]
    before = sorted(p.name for p in tmp_path.rglob("*"))
    start = time.monotonic()
    try:
        code = main([*argv, option, target, *extra])
    except SystemExit as exc:                     # argparse's own usage errors
        code = exc.code
    seconds = time.monotonic() - start
    err = capsys.readouterr().err
    assert code == 2, err
    assert "Traceback" not in err and "internal error" not in err
    if option == "--export" and not target.endswith(".json"):   # its extension is refused first
        needle = "expected a file ending in .mat or .json"
    assert f"{option} {target}" in err and needle in err, err
    assert len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.rglob("*")) == before      # nothing written
    assert seconds < 10, f"{seconds:.1f} s: work started before the outputs were checked"


def test_every_output_option_of_the_parser_is_in_the_table():
    """A new output option must join the table (options whose metavar names a file or a dir)."""
    import argparse

    from mrverify.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    outputs = {(name, opt) for name, p in sub.choices.items() for a in p._actions
               for opt in a.option_strings[:1]
               if a.dest in ("output", "plot", "out", "json", "export", "junit", "falsify_json",
                             "counterexamples", "certificate") and opt.startswith("-")}
    tabled = {(argv[0], {"--output": "-o"}.get(option, option)) for argv, option, _, _ in OPTIONS}
    outputs -= {("simulate", "--certificate")}     # an input there: the certificate to run
    assert {(n, {"--output": "-o"}.get(o, o)) for n, o in outputs} <= tabled


def test_a_writable_output_is_accepted(tmp_path):
    """The check itself creates nothing (its probe file is removed at once)."""
    from mrverify.commands._outputs import check_output_dir, check_output_file

    check_output_file(tmp_path / "new" / "deeper" / "t.csv", "-o")
    check_output_dir(tmp_path / "figs", "--plot")
    assert list(tmp_path.iterdir()) == []
