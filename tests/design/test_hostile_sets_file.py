"""Hostile sets files read by a design (``X_d = { file = "...", set = "X_F" }``).

A sets file travels like a design file, so it is read on the design reader's
terms (``mrverify/design/set_file.py``): what ``{A, b}`` written inline refuses
(strings, booleans, a misshapen ``b``, non-finite or huge entries, zero rows,
too many rows) is refused from the file too, as are duplicate keys, unknown
keys, deep nesting, files that are not regular (``/dev/zero`` through a
symlink, a FIFO, a directory), files beyond the size limit and ``.mat`` files
whose variables are not real numeric structs or inflate beyond the limit. Each
row is ``mrverify sets DESIGN``: exit 2, one line naming the design file and
``sets.X_d``, no traceback, within :data:`REFUSAL_SECONDS`; the rows that attack
resources run in a process of their own with 1 GiB of address space and a
timeout, forked from one started interpreter (:func:`tests.hostile.run_forked`;
their budget adds the measured start-up of a ``python -m mrverify.cli``
subprocess, and their seconds count the driver's start-up), the others in this
process under an alarm.
"""

from __future__ import annotations

import io
import json
import os
import struct
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.io import savemat

from mrverify.cli import main
from mrverify.design import load_design
from tests.hostile import REFUSAL_SECONDS, run_cli, run_forked, run_main

ROOT = Path(__file__).resolve().parents[2]
SCALAR = ROOT / "examples" / "scalar" / "scalar.toml"
X_D = 'X_d = { lower = [-1.0], upper = [1.0] }'
#: What the driver of :func:`tests.hostile.run_forked` imports before it forks a run: the
#: command and the modules its reading of a sets file imports.
SETS_MODULES = ("mrverify.commands.sets", "mrverify.design.set_file", "mrverify.tube.sets_for_design")


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """The scalar design, its exported sets (.json and .mat) and the CLI's start-up time."""
    tmp = tmp_path_factory.mktemp("hostile-sets")
    design = tmp / "scalar.toml"
    design.write_bytes(SCALAR.read_bytes())
    assert main(["-q", "sets", str(design), "--export", str(tmp / "sets.json"),
                 "-o", str(tmp / "o.json")]) == 0
    assert main(["-q", "sets", str(design), "--export", str(tmp / "sets.mat"),
                 "-o", str(tmp / "o2.json")]) == 0
    js = json.loads((tmp / "sets.json").read_text())
    assert js["X_F"] is not None
    proc, startup = run_cli(["sets", str(tmp / "absent.toml")], tmp, timeout=120)
    assert proc.returncode == 2
    return {"tmp": tmp, "json": js, "mat": (tmp / "sets.mat").read_bytes(), "startup": startup}


def _design(tmp: Path, name: str, which: str = "X_F") -> Path:
    path = tmp / f"{Path(name).stem}.toml"
    text = SCALAR.read_text()
    assert X_D in text
    path.write_text(text.replace(X_D, f'X_d = {{ file = "{name}", set = "{which}" }}'))
    return path


def _set(js: dict, key: str, value) -> dict:
    out = json.loads(json.dumps(js))
    node = out
    *parents, last = key.split(".")
    for k in parents:
        node = node[int(k)] if isinstance(node, list) else node[k]
    node[last] = value
    return out


def _json(js) -> str:
    return json.dumps(js)


def _mat(variables: dict, **kw) -> bytes:
    fh = io.BytesIO()
    savemat(fh, variables, oned_as="column", **kw)
    return fh.getvalue()


def _hs(A, b) -> dict:
    return {"A": np.asarray(A), "b": np.asarray(b)}


GOOD_A, GOOD_B = [[1.0], [-1.0]], [0.5, 0.5]


def _mat_duplicate(_b) -> bytes:
    one = _mat({"X_F": _hs(GOOD_A, GOOD_B)})
    return one + one[128:]


def _mat_bomb(_b) -> bytes:          # 48 MB of zeros in a few tens of kB
    return _mat({"X_F": _hs(np.zeros((6_000_000, 1)), np.zeros(6_000_000))}, do_compression=True)


def _fifo(path: Path) -> None:
    os.mkfifo(path)


def _big(path: Path, b) -> None:
    with open(path, "wb") as fh:
        fh.write(_json(b["json"]).encode())
        fh.truncate(200 * 1024 * 1024)


def _deep(b) -> str:
    return _json(b["json"]).replace('"E": [', '"E": [' + "[" * 100_000 + "]" * 100_000 + ",", 1)


# id -> (file name, contents: str | bytes | callable(base) -> str | bytes | callable(path, base),
#        set, a part of the message)
J = "sets-{i}.json"
ROWS = {
    "A has strings": (J, lambda b: _json(_set(b["json"], "X_F.A", [["1"], [-1.0]])), "X_F", "X_F.A row 0"),
    "A has booleans": (J, lambda b: _json(_set(b["json"], "X_F.A", [[True], [-1.0]])), "X_F", "X_F.A row 0"),
    "b has booleans": (J, lambda b: _json(_set(b["json"], "X_F.b", [True, True])), "X_F", "X_F.b"),
    "b has strings": (J, lambda b: _json(_set(b["json"], "X_F.b", ["1", "1"])), "X_F", "X_F.b"),
    "b misshapen (nested)": (J, lambda b: _json(_set(_set(b["json"], "X_F.A", GOOD_A), "X_F.b",
                                                     [[0.5], [0.5]])), "X_F", "X_F.b"),
    "b too short": (J, lambda b: _json(_set(_set(b["json"], "X_F.A", GOOD_A), "X_F.b", [0.5])), "X_F",
                    "but b has 1 entries"),
    "A row too long": (J, lambda b: _json(_set(b["json"], "X_F.A", [[1.0, 0.0], [-1.0]])), "X_F",
                       "expected A with 1 columns"),
    "A not a list": (J, lambda b: _json(_set(b["json"], "X_F.A", "eye(1)")), "X_F", "X_F.A"),
    "NaN literal": (J, lambda b: _json(_set(b["json"], "X_F.b", [0.5, 0.5])).replace("0.5, 0.5", "NaN, 0.5"),
                    "X_F", "NaN is not a JSON number"),
    "1e400": (J, lambda b: _json(_set(b["json"], "X_F.b", [0.5, 0.5])).replace("0.5, 0.5", "1e400, 0.5"),
              "X_F", "finite numbers"),
    "1e13 beyond the magnitude limit": (J, lambda b: _json(_set(b["json"], "X_F.b", [1e13, 0.5])), "X_F",
                                        "finite numbers"),
    "an integer of 400 digits": (J, lambda b: _json(_set(b["json"], "X_F.b", [10**400, 1])), "X_F",
                                 "finite numbers"),
    "all-zero row": (J, lambda b: _json(_set(_set(b["json"], "X_F.A", [[0.0], [-1.0]]), "X_F.b", GOOD_B)),
                     "X_F", "all-zero row"),
    "1001 rows": (J, lambda b: _json(_set(_set(b["json"], "X_F.A", [[1.0]] * 1001), "X_F.b", [1.0] * 1001)),
                  "X_F", "at most 1000 rows"),
    "duplicate top-level key": (J, lambda b: _json(b["json"])[:-1] + ', "X_F": {"A": [[1.0]], "b": [9.0]}}',
                                "X_F", "appears twice"),
    "duplicate key in a set": (J, lambda b: _json(b["json"]).replace('"X_F": {"A": ', '"X_F": {"A": [[5.0]], "A": ', 1),
                               "X_F", "appears twice"),
    "unknown top-level key": (J, lambda b: _json({**b["json"], "X_G": None}), "X_F", "unknown key 'X_G'"),
    "extra key in a set": (J, lambda b: _json(_set(b["json"], "X_F.c", 1)), "X_F", "exactly the keys A and b"),
    "X_F null": (J, lambda b: _json(_set(b["json"], "X_F", None)), "X_F", "holds no set"),
    "E with a null entry": (J, lambda b: _json(_set(b["json"], "E", [None])), "E/0", "got null"),
    "E not a list": (J, lambda b: _json(_set(b["json"], "E", {"A": [], "b": []})), "E/0", "key 'E'"),
    "schema missing": (J, lambda b: _json({k: v for k, v in b["json"].items() if k != "schema"}), "X_F",
                       "mrverify-sets/1"),
    "horizon a string": (J, lambda b: _json(_set(b["json"], "horizon", "5")), "X_F", "key 'horizon'"),
    "states not names": (J, lambda b: _json(_set(b["json"], "states", [1])), "X_F", "key 'states'"),
    "a JSON list": (J, "[1, 2]", "X_F", "mrverify-sets/1"),
    "empty file": (J, "", "X_F", "is not JSON"),
    "not UTF-8": (J, b"\xff\xfe{}", "X_F", "UTF-8"),
    "100,000-deep nesting": (J, _deep, "X_F", "nested 100002 deep"),
    "200 MB file": (J, _big, "X_F", f"the limit is {32 * 1024 * 1024}"),
    "a FIFO": (J, lambda p, b: _fifo(p), "X_F", "FIFO"),
    "a directory": (J, lambda p, b: p.mkdir(), "X_F", "directory"),
    "symlink to /dev/zero": (J, lambda p, b: p.symlink_to("/dev/zero"), "X_F", "character device"),
    "/dev/zero itself": ("/dev/zero", None, "X_F", "expected a .json or .mat file"),
    "mat: logical A": ("sets-{i}.mat", lambda b: _mat({"X_F": _hs([[True], [False]], GOOD_B)}), "X_F",
                       "logical"),
    "mat: integer b": ("sets-{i}.mat", lambda b: _mat({"X_F": _hs(GOOD_A, np.array([1, 1], dtype=np.int32))}),
                       "X_F", "integer"),
    "mat: text b": ("sets-{i}.mat", lambda b: _mat({"X_F": {"A": np.asarray(GOOD_A), "b": "ab"}}), "X_F",
                    "text"),
    "mat: complex A": ("sets-{i}.mat", lambda b: _mat({"X_F": _hs(np.asarray(GOOD_A) * 1j, GOOD_B)}), "X_F",
                       "complex"),
    "mat: b a 2 x 2 matrix": ("sets-{i}.mat", lambda b: _mat({"X_F": _hs(GOOD_A, np.ones((2, 2)))}), "X_F",
                              "X_F.b: expected a vector"),
    "mat: NaN in A": ("sets-{i}.mat", lambda b: _mat({"X_F": _hs([[np.nan], [-1.0]], GOOD_B)}), "X_F",
                      "finite entries"),
    "mat: X_F a cell": ("sets-{i}.mat", lambda b: _mat({"X_F": np.array([[1.0, 2.0]], dtype=object)}),
                        "X_F", "struct with exactly the fields A and b"),
    "mat: extra field": ("sets-{i}.mat", lambda b: _mat({"X_F": {**_hs(GOOD_A, GOOD_B), "c": 1.0}}), "X_F",
                         "struct with exactly the fields A and b"),
    "mat: a variable twice": ("sets-{i}.mat", _mat_duplicate, "X_F", "appears twice"),
    "mat: compressed bomb": ("sets-{i}.mat", _mat_bomb, "X_F", "inflate beyond"),
    "mat: garbage": ("sets-{i}.mat", b"\x00" * 300, "X_F", "expected a MATLAB 5 file"),
    "mat: HDF5 (v7.3) header": ("sets-{i}.mat", b"MATLAB 7.3 MAT-file".ljust(512, b" ") + b"\x89HDF\r\n",
                                "X_F", "expected a MATLAB 5 file"),
    "mat: truncated": ("sets-{i}.mat", lambda b: b["mat"][: len(b["mat"]) // 2], "X_F", "sets.X_d.file"),
    "mat: element larger than the file": (
        "sets-{i}.mat", lambda b: b["mat"][:128] + struct.pack("<II", 14, 2**31) + b"\0" * 16, "X_F",
        "truncated"),
}
RESOURCE_ROWS = ("100,000-deep nesting", "200 MB file", "a FIFO", "a directory", "symlink to /dev/zero",
                 "mat: compressed bomb")


def _make(base: dict, row: str) -> tuple[Path, str]:
    name, what, which, _ = ROWS[row]
    name = name.format(i=list(ROWS).index(row))
    tmp = base["tmp"]
    path = Path(name) if name.startswith("/") else tmp / name
    if not name.startswith("/") and not os.path.lexists(path):
        if callable(what) and what.__code__.co_argcount == 2:
            what(path, base)
        else:
            made = what(base) if callable(what) else what
            path.write_bytes(made if isinstance(made, bytes) else made.encode())
    return _design(tmp, name, which), which


@pytest.mark.parametrize("row", list(ROWS))
def test_hostile_sets_file_is_refused_naming_the_key(base, row, capsys):
    design, _ = _make(base, row)
    needle = ROWS[row][3]
    argv = ["sets", str(design), "--format", "json"]
    if row in RESOURCE_ROWS:
        budget = REFUSAL_SECONDS + base["startup"]
        proc, seconds = run_forked(argv, base["tmp"], timeout=max(60.0, 3 * budget),
                                   modules=SETS_MODULES)
        code, out, err = proc.returncode, proc.stdout, proc.stderr
    else:
        budget = REFUSAL_SECONDS
        code, out, err, seconds = run_main(argv, capsys, REFUSAL_SECONDS)
    assert code == 2, err[-2000:]
    assert "Traceback" not in err and "internal error" not in err
    assert str(design) in err and "sets.X_d" in err and needle in err, err
    assert len(err.strip().splitlines()) == 1 and out == ""
    assert seconds < budget, f"refused after {seconds:.1f} s (budget {budget:.1f} s)"


@pytest.mark.parametrize("ext", [".json", ".mat"])
def test_the_exported_file_is_read_back_exactly(base, ext):
    design = load_design(_design(base["tmp"], "sets" + ext))
    A, b = (np.array(base["json"]["X_F"][k], dtype=float) for k in ("A", "b"))
    np.testing.assert_array_equal(design.X_d.A, A)
    np.testing.assert_array_equal(design.X_d.b, b)


def test_an_inline_set_refuses_what_the_file_refuses(base, capsys):
    """The same {A, b} written inline: booleans and a nested b are refused there as well."""
    for value in ('{ A = [[true], [-1.0]], b = [0.5, 0.5] }', '{ A = [[1.0], [-1.0]], b = [[0.5], [0.5]] }'):
        path = base["tmp"] / "inline.toml"
        path.write_text(SCALAR.read_text().replace(X_D, f"X_d = {value}"))
        assert main(["sets", str(path)]) == 2
        assert "sets.X_d" in capsys.readouterr().err


if sys.platform != "linux":        # pragma: no cover - FIFOs and /dev/zero are POSIX
    pytestmark = pytest.mark.skip("POSIX files")
