"""Hostile certificates: every one is exit 2 or 3, in bounded time and memory, with no traceback.

Each case writes a file (or names a device, a FIFO, a directory), runs ``mrverify check`` in
its own process limited to 1 GiB of address space and a wall-clock timeout (forked from one
started interpreter, :func:`tests.hostile.run_forked`), and requires exit
2 (unreadable: the file as a whole is beyond the reader's limits or not JSON) or 3 (rejected,
naming the key). The limits are ``mrverify.format.LIMITS`` and the schema's ``maxItems`` /
``maxLength`` (SPEC.md, "Limits").
"""

from __future__ import annotations

import copy
import json
import os
import subprocess
from pathlib import Path

import pytest

from mrverify.format import (
    LIMITS,
    CertificateInvalid,
    CertificateUnreadable,
    FileRefused,
    dumps,
    parse_certificate_bytes,
    read_design_file,
    read_regular_file,
    validate,
)
from tests.hostile import run_forked

ROOT = Path(__file__).resolve().parents[2]
CERTS = ROOT / "certificates"
GIB = 1 << 30
TIMEOUT = 30          # seconds of wall clock; the limit the brief sets is 10 s on an idle machine
FAST = 10             # the measured time must be below this (seconds, subprocess start included)


def run_check(*args: str, cwd: Path | None = None) -> tuple[subprocess.CompletedProcess, float]:
    """``mrverify check ARGS`` in its own process under 1 GiB (forked from a started driver:
    the seconds include the driver's start-up, imports of the check command included)."""
    return run_forked(["check", *args], cwd or ROOT, TIMEOUT, modules=("mrverify.commands.check",))


def base() -> dict:
    """A shipped certificate (small) whose design path is absolute, so tmp files check."""
    cert = json.loads((CERTS / "scalar.json").read_text())
    cert["design"]["path"] = str(ROOT / cert["design"]["path"])
    return cert


def claim(cert: dict, cid: str) -> dict:
    return next(c for c in cert["claims"] if c["id"] == cid)


# -- the hostile files: each returns the path to check (and may set up a design path) ---------------

def deep_arrays(tmp: Path) -> Path:
    p = tmp / "c.json"
    p.write_text('{"schema": "mrverify-certificate/1", "x": ' + "[" * 100_000 + "]" * 100_000 + "}")
    return p


def deep_objects(tmp: Path) -> Path:
    p = tmp / "c.json"
    p.write_text('{"schema": "mrverify-certificate/1", "x": ' + '{"a": ' * 100_000 + "1"
                 + "}" * 100_000 + "}")
    return p


def deep_65(tmp: Path) -> Path:
    p = tmp / "c.json"
    p.write_text('{"schema": "mrverify-certificate/1", "x": ' + "[" * 64 + "]" * 64 + "}")
    return p


def deep_inside_a_claim(tmp: Path) -> Path:
    cert = base()
    nested: list = []
    for _ in range(200):
        nested = [nested]
    cert["claims"][0]["evidence"]["x"] = nested
    p = tmp / "c.json"
    p.write_text(json.dumps(cert))
    return p


def duplicate_top_level(tmp: Path) -> Path:
    p = tmp / "c.json"
    text = dumps(base())
    p.write_text(text.replace('{\n  "claims"', '{\n  "created": "again",\n  "claims"', 1))
    return p


def _claim_status_at(text: str) -> int:
    """Where the first claim's own "status" key is (keys are sorted: after "statement")."""
    return text.index('"status": ', text.index('"statement": '))


def duplicate_in_claim(tmp: Path) -> Path:
    p = tmp / "c.json"
    text = dumps(base())
    i = _claim_status_at(text)
    p.write_text(text[:i] + '"status": "proved",\n      ' + text[i:])
    return p


def dev_zero_certificate(tmp: Path) -> Path:
    return Path("/dev/zero")


def _with_design(tmp: Path, design: str) -> Path:
    cert = base()
    cert["design"]["path"] = design
    p = tmp / "c.json"
    p.write_text(dumps(cert))
    return p


def dev_zero_design(tmp: Path) -> Path:
    return _with_design(tmp, "/dev/zero")


def fifo_design(tmp: Path) -> Path:
    os.mkfifo(tmp / "design.toml")
    return _with_design(tmp, str(tmp / "design.toml"))


def fifo_certificate(tmp: Path) -> Path:
    os.mkfifo(tmp / "c.json")
    return tmp / "c.json"


def symlink_to_dev_zero_design(tmp: Path) -> Path:
    (tmp / "design.toml").symlink_to("/dev/zero")
    return _with_design(tmp, str(tmp / "design.toml"))


def symlink_to_dev_zero_certificate(tmp: Path) -> Path:
    (tmp / "c.json").symlink_to("/dev/zero")
    return tmp / "c.json"


def directory_design(tmp: Path) -> Path:
    (tmp / "d").mkdir()
    return _with_design(tmp, str(tmp / "d"))


def directory_certificate(tmp: Path) -> Path:
    (tmp / "d").mkdir()
    return tmp / "d"


def nul_in_design_path(tmp: Path) -> Path:
    return _with_design(tmp, "design\u0000.toml")


def large_design(tmp: Path) -> Path:
    (tmp / "design.toml").write_bytes(b"#" * (LIMITS["design_bytes"] + 1))
    return _with_design(tmp, str(tmp / "design.toml"))


def file_70_mb(tmp: Path) -> Path:
    p = tmp / "c.json"
    with p.open("wb") as fh:
        fh.write(b'{"schema": "mrverify-certificate/1", "x": "')
        fh.truncate(70 * 1024 * 1024)
    return p


def many_values(tmp: Path) -> Path:
    p = tmp / "c.json"
    p.write_text('{"schema": "mrverify-certificate/1", "x": [' + "[]," * 3_000_000 + "[]]}")
    return p


def huge_tree(tmp: Path) -> Path:
    """1,000,001 split nodes in an assumption_2 tree (about 21 MB; beyond the value count)."""
    cert = base()
    a2 = claim(cert, "assumption_2")
    a2["evidence"]["tree"] = []
    text = dumps(cert).replace('"tree": []', '"tree": [' + ",".join(['{"split":0,"at":"1"}'] * 1_000_001) + "]")
    p = tmp / "c.json"
    p.write_text(text)
    return p


def trusted_60000(tmp: Path) -> Path:
    cert = base()
    cert["claims"][0]["trusted"] = [f"side condition {i}" for i in range(60_000)]
    p = tmp / "c.json"
    p.write_text(json.dumps(cert))
    return p


def rational_1e6_digits(tmp: Path) -> Path:
    cert = base()
    cert["data"]["period"] = "1" * 1_000_000
    p = tmp / "c.json"
    p.write_text(json.dumps(cert))
    return p


def integer_1e6_digits(tmp: Path) -> Path:
    p = tmp / "c.json"
    text = dumps(base())
    i = text.index('"seconds": ') + len('"seconds": ')
    j = text.index(",", i)
    p.write_text(text[:i] + "7" * 1_000_000 + text[j:])
    return p


def _literal(value: str):
    def make(tmp: Path) -> Path:
        p = tmp / "c.json"
        text = dumps(base())
        i = text.index('"seconds": ') + len('"seconds": ')
        j = text.index(",", i)
        p.write_text(text[:i] + value + text[j:])
        return p
    make.__name__ = f"literal_{value}"
    return make


def gram_600(tmp: Path) -> Path:
    cert = json.loads((CERTS / "pendulum-gain.json").read_text())
    cert["design"]["path"] = str(ROOT / cert["design"]["path"])
    sos = next(c["evidence"]["sos"] for c in cert["claims"] if "sos" in c.get("evidence", {}))
    row = sos["rows"][0]
    row["sigma0"]["basis"] = [[0] * len(row["sigma0"]["basis"][0])] * 600
    row["sigma0"]["gram"] = [["0"] * 600 for _ in range(600)]
    p = tmp / "c.json"
    p.write_text(json.dumps(cert))
    return p


def claims_65(tmp: Path) -> Path:
    cert = base()
    cert["claims"] = (cert["claims"] * 6)[:65]
    p = tmp / "c.json"
    p.write_text(json.dumps(cert))
    return p


def depends_on_of_objects(tmp: Path) -> Path:
    cert = base()
    cert["claims"][0]["depends_on"] = [{"k": i} for i in range(50_000)]
    p = tmp / "c.json"
    p.write_text(json.dumps(cert))
    return p


def non_utf8(tmp: Path) -> Path:
    p = tmp / "c.json"
    p.write_bytes(b'{"schema": "mrverify-certificate/1", "x": "\xff\xfe\xc0"}')
    return p


def lone_surrogate(tmp: Path) -> Path:
    cert = base()
    cert["claims"][0]["trusted"] = ["PLACEHOLDER"]
    p = tmp / "c.json"
    p.write_text(dumps(cert).replace("PLACEHOLDER", "\\ud800 lone"))
    return p


def _top(text: str):
    def make(tmp: Path) -> Path:
        p = tmp / "c.json"
        p.write_text(text)
        return p
    make.__name__ = f"top_level_{text[:8]}"
    return make


def empty_file(tmp: Path) -> Path:
    p = tmp / "c.json"
    p.write_text("")
    return p


def bom(tmp: Path) -> Path:
    p = tmp / "c.json"
    p.write_bytes(b"\xef\xbb\xbf" + dumps(base()).encode())
    return p


def long_design_path(tmp: Path) -> Path:
    return _with_design(tmp, "d/" * 3000)


CASES = [
    (deep_arrays, 2, "nested"), (deep_objects, 2, "nested"), (deep_65, 2, "nested 65 deep"),
    (deep_inside_a_claim, 2, "nested"),
    (duplicate_top_level, 3, "'created' appears more than once"),
    (duplicate_in_claim, 3, "'status' appears more than once"),
    (dev_zero_certificate, 2, "character device"), (dev_zero_design, 2, "character device"),
    (fifo_design, 2, "FIFO"), (fifo_certificate, 2, "FIFO"),
    (symlink_to_dev_zero_design, 2, "character device"),
    (symlink_to_dev_zero_certificate, 2, "character device"),
    (directory_design, 2, "directory"), (directory_certificate, 2, "directory"),
    (nul_in_design_path, 2, "not a usable path"), (large_design, 2, "the limit is 1000000"),
    (file_70_mb, 2, "the limit is 67108864"), (many_values, 2, "JSON values"),
    (huge_tree, 2, "JSON values"),
    (trusted_60000, 3, "trusted"), (rational_1e6_digits, 3, "data.period"),
    (integer_1e6_digits, 2, "not valid JSON"),
    (_literal("NaN"), 2, "NaN is not a JSON number"),
    (_literal("Infinity"), 2, "Infinity is not a JSON number"),
    (_literal("-Infinity"), 2, "-Infinity is not a JSON number"),
    (_literal("1e999"), 2, "beyond the range of a double"),
    (gram_600, 3, "sigma0"), (claims_65, 3, "$.claims"), (depends_on_of_objects, 3, "depends_on"),
    (non_utf8, 2, "UTF-8"), (lone_surrogate, 2, "surrogate"),
    (_top("[1, 2, 3]"), 2, "expected a JSON object"), (_top("42"), 2, "expected a JSON object"),
    (_top('"text"'), 2, "expected a JSON object"), (_top("null"), 2, "expected a JSON object"),
    (empty_file, 2, "not valid JSON"), (bom, 2, "not valid JSON"),
    (long_design_path, 3, "design.path"),
]


@pytest.mark.parametrize("make, code, named", CASES, ids=[m.__name__ for m, _, _ in CASES])
def test_hostile_certificate_is_refused(tmp_path, make, code, named):
    path = make(tmp_path)
    proc, seconds = run_check(str(path))
    out = proc.stdout + proc.stderr
    assert "Traceback" not in out, out[-2000:]
    assert proc.returncode == code, (proc.returncode, out[-2000:])
    assert named in out, out[-2000:]
    assert seconds < FAST, seconds


# -- the reader's pieces, in process ------------------------------------------------------------------

def test_read_regular_file_refuses_and_reads(tmp_path):
    (tmp_path / "f").write_bytes(b"abc")
    assert read_regular_file(tmp_path / "f", limit=3, what="x") == b"abc"
    with pytest.raises(FileRefused, match="the limit is 2"):
        read_regular_file(tmp_path / "f", limit=2, what="x")
    os.mkfifo(tmp_path / "p")
    for target, kind in ((tmp_path / "p", "FIFO"), (Path("/dev/zero"), "character device"),
                         (tmp_path, "directory")):
        with pytest.raises(FileRefused, match=kind) as info:
            read_regular_file(target, limit=10, what="x")
        assert isinstance(info.value, OSError) and info.value.filename == str(target)
    with pytest.raises(FileNotFoundError):
        read_regular_file(tmp_path / "missing", limit=10)
    with pytest.raises(FileRefused, match="not a usable path"):
        read_regular_file("a\0b", limit=10)


def test_design_limit_is_the_design_loaders():
    from mrverify.design.limits import LIMITS as DESIGN_LIMITS

    assert LIMITS["design_bytes"] == DESIGN_LIMITS["file_bytes"]
    design = Path(base()["design"]["path"])
    assert read_design_file(design) == design.read_bytes()


def test_brackets_and_quotes_inside_strings_do_not_count():
    cert = base()
    cert["claims"][0]["trusted"] = ["[" * 500 + '\\"{,,,' + "\\" * 7, "]]]]" * 100 + '"' * 3]
    raw = dumps(cert).encode()
    assert parse_certificate_bytes(raw, "c.json") == cert


def test_shipped_certificates_are_within_the_limits():
    from mrverify.io import json_structure as _prescan

    for path in CERTS.glob("*.json"):
        if path.name == "schema.json":
            continue
        raw = path.read_bytes()
        depth, values = _prescan(raw)
        assert depth <= LIMITS["depth"] and values <= LIMITS["values"] / 10, (path, depth, values)
        doc = json.loads(raw)
        stack, count, deepest = [(doc, 1)], 0, 0
        while stack:
            node, d = stack.pop()
            count += 1
            if isinstance(node, (dict, list)):
                deepest = max(deepest, d)
            children = node.values() if isinstance(node, dict) else node if isinstance(node, list) else ()
            stack.extend((c, d + 1) for c in children)
        assert deepest == depth and count <= values <= 2 * count, (path, deepest, depth, count, values)


def test_tree_node_limit_through_validate():
    cert = base()
    node = {"split": 0, "at": "1"}
    claim(cert, "assumption_2")["evidence"] = {"tree": [node] * 1_000_001, "condition": {}}
    with pytest.raises(CertificateInvalid, match=r"tree.*too long"):
        validate(cert, "c.json")


@pytest.mark.parametrize("mutate, match", [
    (lambda c: c["data"].__setitem__("period", "1" * 8_603), r"\$\.data\.period.*too long"),
    (lambda c: c["data"].__setitem__("period", "1" * 4_301), r"\$\.data\.period"),
    (lambda c: c["data"].__setitem__("period", "1" * 4_300 + "/" + "1" * 4_300), None),
    (lambda c: c["claims"][0].__setitem__("trusted", ["t"] * 1001), r"trusted.*too long"),
    (lambda c: c["claims"][0].__setitem__("method", "m" * 10_001), r"method.*too long"),
    (lambda c: c["design"].__setitem__("path", "p" * 4097), r"design\.path"),
])
def test_key_limits(mutate, match):
    cert = copy.deepcopy(base())
    mutate(cert)
    if match is None:
        validate(cert, "c.json")
    else:
        with pytest.raises(CertificateInvalid, match=match):
            validate(cert, "c.json")


def test_duplicate_key_names_the_claim():
    text = dumps(base())
    i = _claim_status_at(text)
    with pytest.raises(CertificateInvalid, match=r"claim '\w+' \(\$\.claims\[0\]\).*'status'"):
        parse_certificate_bytes((text[:i] + '"status": "proved", ' + text[i:]).encode(), "c.json")


def test_unreadable_beats_duplicate_and_version_is_checked_first():
    with pytest.raises(CertificateUnreadable, match="schema"):
        parse_certificate_bytes(b'{"schema": "other", "a": 1, "a": 2}', "c.json")
