"""Fixtures of the export tests: designs with theorem_1 proved, their C and Python exports.

The cases are every shipped certificate whose ``theorem_1`` the checker verifies as proved
(today ``certificates/scalar-floor.json``, one state) and a two-state design of this folder,
``data/two-lags-floor.toml`` (no shipped two-state certificate has theorem_1 proved), certified
here (about 5 s). The C library is compiled with the system compiler as the export documents
(C99, warnings as errors, no floating-point contraction) into a shared library loaded by ctypes.
"""

from __future__ import annotations

import ctypes
import importlib.util
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from tests.runtime._shipped import proved_certificates

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parent / "data"
CFLAGS = ["-Wall", "-Wextra", "-Werror", "-std=c99", "-ffp-contract=off", "-O2"]


def compiler() -> str | None:
    """The system C compiler (``cc``, else ``gcc``), or None."""
    return shutil.which("cc") or shutil.which("gcc")


@dataclass
class Case:
    """One design's exports: the certificate, its runtime, the C library, the Python module."""

    name: str
    certificate: Path
    design: Path
    runtime: object
    c: object            # ctypes.CDLL with the prototypes set
    py: object           # the exported module
    c_dir: Path
    py_dir: Path


def compile_library(c_dir: Path, out: Path) -> ctypes.CDLL:
    cc = compiler()
    if cc is None:
        pytest.skip("no C compiler (cc or gcc) on this machine: the C export is not compiled")
    subprocess.run([cc, *CFLAGS, "-shared", "-fPIC", "-o", str(out), str(c_dir / "mrverify_cert.c"),
                    "-lm"], check=True, capture_output=True, text=True)
    lib = ctypes.CDLL(str(out))
    dp = ctypes.POINTER(ctypes.c_double)
    lib.mrv_monitor.argtypes = [dp, dp, dp]
    lib.mrv_monitor.restype = ctypes.c_long
    lib.mrv_low_level.argtypes = [dp, dp, dp, dp, dp]
    lib.mrv_low_level.restype = ctypes.c_int
    lib.mrv_qp_rows.argtypes = [dp, dp, dp, dp]
    lib.mrv_qp_rows.restype = None
    lib.mrv_fallback.argtypes = [dp, ctypes.c_long, dp, dp, dp]
    lib.mrv_fallback.restype = ctypes.c_int
    return lib


def load_module(path: Path, name: str):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _case(name: str, certificate: Path, design: Path, tmp: Path) -> Case:
    from mrverify.export import export_certificate
    from mrverify.runtime import load_certified

    c_dir, py_dir = tmp / "c", tmp / "py"
    export_certificate(certificate, c_dir, lang="c", design=design)
    export_certificate(certificate, py_dir, lang="python", design=design)
    lib = compile_library(c_dir, tmp / "libmrverify_cert.so")
    py = load_module(py_dir / "mrverify_cert.py", f"mrverify_cert_{name.replace('-', '_')}")
    rt = load_certified(certificate, design)
    return Case(name, certificate, design, rt, lib, py, c_dir, py_dir)


@pytest.fixture(scope="session")
def two_state_certificate(tmp_path_factory) -> tuple[Path, Path]:
    """``data/two-lags-floor.toml`` certified now (theorem_1 must come out proved)."""
    from mrverify.cli import main

    design = DATA / "two-lags-floor.toml"
    cert = tmp_path_factory.mktemp("two-lags") / "two-lags-floor.json"
    code = main(["-q", "certify", str(design), "-o", str(cert)])
    assert code == 0, "the two-state test design's theorem_1 is no longer proved"
    return cert, design


@pytest.fixture(scope="session")
def cases(tmp_path_factory, two_state_certificate) -> list[Case]:
    out = []
    for cert, design in proved_certificates():
        out.append(_case(cert.stem, cert, design, tmp_path_factory.mktemp(cert.stem)))
    cert, design = two_state_certificate
    out.append(_case("two-lags-floor", cert, design, tmp_path_factory.mktemp("two-lags-export")))
    return out


def as_c(a) -> ctypes.Array:
    a = np.ascontiguousarray(np.asarray(a, dtype=float).reshape(-1))
    return (ctypes.c_double * max(a.size, 1))(*a.tolist())


def c_decision(lib, x, v) -> tuple[int, float | None]:
    """``(row index or -1 accept / -2 not finite, upper bound of the failing row)``."""
    upper = ctypes.c_double(np.nan)
    r = lib.mrv_monitor(as_c(x), as_c(v), ctypes.byref(upper))
    return int(r), (upper.value if r >= 0 else None)


def py_decision(module, x, v) -> tuple[int, float | None]:
    d = module.monitor(x, v)
    if d.accepted:
        return -1, None
    return (-2, None) if d.row is None else (d.row, d.upper)


def runtime_decision(table, x, v) -> tuple[int, float | None]:
    from mrverify.runtime.monitor import check_plan

    d = check_plan(table, x, v)
    if d.accepted:
        return -1, None
    return (-2, None) if d.row is None else (table.rows.index(d.row), d.upper)


if sys.platform == "win32":  # pragma: no cover - the shared library is built the POSIX way
    pytest.skip("the C export tests build a POSIX shared library", allow_module_level=True)
