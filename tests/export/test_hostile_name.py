"""A design's name is free text: in the exported code it cannot close a comment or a docstring."""

from __future__ import annotations

import pytest

from mrverify.cli import main
from tests.export.conftest import ROOT, compile_library, compiler, load_module

#: closes a C comment and a Python docstring, then runs code if it were not neutralised
HOSTILE = 'x */ int mrv_injected = 1; /* """; import sys; sys.exit(7); """ \\\\ y'


@pytest.fixture(scope="module")
def certificate(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("hostile-name")
    text = (ROOT / "examples" / "scalar" / "scalar-floor.toml").read_text()
    design = tmp / "named.toml"
    design.write_text(text.replace('name = "scalar-floor"', f"name = '''{HOSTILE}'''", 1))
    cert = tmp / "named.json"
    assert main(["-q", "certify", str(design), "-o", str(cert)]) == 0
    return cert


def test_the_python_export_imports_and_shows_the_name_neutralised(certificate, tmp_path):
    out = tmp_path / "py"
    assert main(["export", str(certificate), "-o", str(out), "--lang", "python"]) == 0
    module = load_module(out / "mrverify_cert.py", "mrverify_cert_hostile")   # no SystemExit
    assert '"""' not in module.__doc__ and "x __ int mrv_injected _ 1_ __ " in module.__doc__


@pytest.mark.skipif(compiler() is None, reason="no C compiler on this machine")
def test_the_c_export_compiles_and_defines_nothing_from_the_name(certificate, tmp_path):
    out = tmp_path / "c"
    assert main(["export", str(certificate), "-o", str(out)]) == 0
    source = (out / "mrverify_cert.c").read_text() + (out / "mrverify_cert.h").read_text()
    assert "*/ int mrv_injected" not in source and "x __ int mrv_injected _ 1_ __ " in source
    lib = compile_library(out, tmp_path / "libhostile.so")
    assert not hasattr(lib, "mrv_injected")
