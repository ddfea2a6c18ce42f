"""``mrverify export``: what it refuses (exit 2, file named, nothing written) and how it writes."""

from __future__ import annotations

import hashlib
import json
import subprocess

import pytest

from mrverify.cli import main
from tests.export.conftest import CFLAGS, ROOT, compiler

CERT = ROOT / "certificates" / "scalar-floor.json"
DESIGN = ROOT / "examples" / "scalar" / "scalar-floor.toml"


def _leftovers(parent):
    return sorted(p.name for p in parent.iterdir() if p.name.startswith("."))


def test_writes_the_c_library_and_its_header(tmp_path, capsys):
    out = tmp_path / "lib"
    assert main(["export", str(CERT), "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["mrverify_cert.c", "mrverify_cert.h"]
    header = (out / "mrverify_cert.h").read_text()
    source = (out / "mrverify_cert.c").read_text()
    cert = json.loads(CERT.read_text())
    assert hashlib.sha256(CERT.read_bytes()).hexdigest() in source
    assert cert["design"]["sha256"] in source and cert["design"]["sha256"] in header
    for fn in ("mrv_monitor", "mrv_fallback", "mrv_low_level", "mrv_qp_rows"):
        assert f"{fn}(" in header and f"{fn}(" in source
    assert "#include <math.h>" in source and "#include <stdio.h>" not in source
    assert "0x1.0000000000000p+0" in source          # hex float literals
    assert _leftovers(tmp_path) == []
    assert "35 monitor rows" in capsys.readouterr().out


def test_writes_the_python_module(tmp_path):
    out = tmp_path / "py"
    assert main(["export", str(CERT), "-o", str(out), "--lang", "python"]) == 0
    assert [p.name for p in out.iterdir()] == ["mrverify_cert.py"]
    text = (out / "mrverify_cert.py").read_text()
    assert "mrverify." not in text.replace("mrverify.control.low_level.cbf_closed_form", "")
    assert "import numpy as np" in text


def _tampered(tmp_path):
    bad = json.loads(CERT.read_text())
    bad["data"]["X_F"]["b"][0] = "2"               # X_F no longer the certified one
    path = tmp_path / "tampered.json"
    path.write_text(json.dumps(bad))
    return path


@pytest.mark.parametrize("which, match", [
    ("not-proved", "theorem_1 is failed"),
    ("rejected", "rejects"),
    ("missing", "cannot"),
    ("design-changed", "SHA-256"),
])
def test_refuses_what_is_not_verified_with_theorem_1_proved(tmp_path, capsys, which, match):
    design = DESIGN
    if which == "not-proved":
        cert = ROOT / "certificates" / "scalar.json"
        design = ROOT / "examples" / "scalar" / "scalar.toml"
    elif which == "rejected":
        cert = _tampered(tmp_path)
    elif which == "missing":
        cert = tmp_path / "absent.json"
    else:
        cert = CERT
        design = tmp_path / "changed.toml"
        design.write_text(DESIGN.read_text() + "\n# edited\n")
    out = tmp_path / "out"
    code = main(["export", str(cert), "-o", str(out), "--design", str(design)])
    err = capsys.readouterr().err
    assert code == 2
    assert str(cert) in err or str(design) in err
    assert match in err
    assert not out.exists() and _leftovers(tmp_path) == []


def test_refuses_an_output_that_is_a_file_or_holds_other_files(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("keep")
    assert main(["export", str(CERT), "-o", str(f)]) == 2
    assert f.read_text() == "keep"
    d = tmp_path / "dir"
    d.mkdir()
    (d / "notes.txt").write_text("keep")
    assert main(["export", str(CERT), "-o", str(d)]) == 2
    assert [p.name for p in d.iterdir()] == ["notes.txt"]
    assert "other files" in capsys.readouterr().err


def test_an_earlier_export_is_replaced_whole_and_a_failed_one_leaves_it(tmp_path, monkeypatch):
    out = tmp_path / "out"
    assert main(["export", str(CERT), "-o", str(out), "--lang", "python"]) == 0
    assert main(["export", str(CERT), "-o", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["mrverify_cert.c", "mrverify_cert.h"]
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    import mrverify.export.c_lang as c_lang

    def broken(inp):
        raise RuntimeError("disk full")

    monkeypatch.setattr(c_lang, "c_source", broken)
    assert main(["export", str(CERT), "-o", str(out)]) == 4
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert _leftovers(tmp_path) == []
    assert main(["export", str(CERT), "-o", str(tmp_path / "new")]) == 4
    assert not (tmp_path / "new").exists() and _leftovers(tmp_path) == []


def test_the_header_compiles_alone_and_with_a_harness(tmp_path):
    """A caller's translation unit that includes only the header compiles and links."""
    cc = compiler()
    if cc is None:
        pytest.skip("no C compiler (cc or gcc) on this machine")
    out = tmp_path / "lib"
    assert main(["export", str(CERT), "-o", str(out)]) == 0
    harness = tmp_path / "main.c"
    harness.write_text(
        '#include <stdio.h>\n#include "mrverify_cert.h"\n'
        "int main(void)\n{\n    double x[MRV_N] = {0.5}, v[MRV_INPUTS * MRV_D] = {0.0}, up = 0.0;\n"
        "    double u, g, far[MRV_INPUTS * MRV_D] = {2.0};\n"
        "    long a = mrv_monitor(x, v, &up), r = mrv_monitor(x, far, &up);\n"
        "    int s = mrv_low_level(x, x, v, &u, &g);\n"
        '    printf("%ld %ld %d %d %d %s\\n", a, r, mrv_row_k[r], mrv_row_kind[r], s,\n'
        "           mrv_certificate_sha256);\n    return 0;\n}\n")
    exe = tmp_path / "harness"
    subprocess.run([cc, *CFLAGS, f"-I{out}", "-o", str(exe), str(harness),
                    str(out / "mrverify_cert.c"), "-lm"], check=True, capture_output=True)
    got = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split()
    # accept; a first input of 2 fails the k = 0 input row 0 (|v_0 + K x| <= 1); optimal
    assert got == ["-1", "3", "0", "1", "0", hashlib.sha256(CERT.read_bytes()).hexdigest()]

