"""The checker reads every number of the design exactly (``Design.exact``), never through a float.

* ``data/exact_reading/twenty-digits.toml`` writes 20-digit decimals in every table; the
  checker's derived numbers (``check/design_data.py``, ``check/assumption2/derive.py``) must be
  the exact Fractions, where a float reading would round them (U.upper = 0.99999999999999999999
  to 1, the linearisation point p0 = 1.00000000000000000001 to 1, ...), and a statement made
  with the rounded numbers is rejected.
* A missing exact value is refused, never replaced by the loaded floats.
* A design reading X_d from a sets file (``mrverify sets --export``) is certified and checked:
  the checker derives the file's exact rows as the loader does (exit code = certify's verdict),
  and a tampered copy is rejected.
* Long rationals (4,000 digits) in the evidence are exact: a true one verifies, a false one is
  rejected, and the messages print them without float overflow.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import shutil
import subprocess
import sys
from fractions import Fraction as F
from pathlib import Path
from types import MappingProxyType

import pytest
import sympy

from mrverify.check import check_certificate
from mrverify.check._exact import CheckFailure, fmt, short
from mrverify.check.assumption2.condition import condition_problem
from mrverify.check.assumption2.derive import derive as derive_condition
from mrverify.check.design_data import compare, exact_set, parse_data, planning_model
from mrverify.check.design_data import derive as derive_data
from mrverify.design import load_design
from mrverify.format import dumps

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(__file__).parent / "data" / "exact_reading"
DESIGN = DATA / "twenty-digits.toml"


def q(text: str) -> F:
    return F(text)


@pytest.fixture(scope="module")
def design():
    return load_design(DESIGN)


# ------------------------------------------------------------------ 1. the exact reading
def test_data_entries_are_the_exact_decimals(design):
    got = derive_data(design)
    p0 = q("1.00000000000000000001")
    assert got["period"] == q("0.10000000000000000001") != F(1, 10)
    assert got["A"] == ((F(0), F(1)), (1 - 3 * p0**2, F(0)))          # exact Jacobian at p0
    assert got["A"][1][0] != F(-2)                                      # what p0 = 1.0 gives
    assert got["B"] == ((F(0),), (q("1.00000000000000000001"),))
    axes = (q("0.10000000000000000001"), q("0.20000000000000000001"))
    assert got["Q_e"] == ((1 / axes[0] ** 2, F(0)), (F(0), 1 / axes[1] ** 2))
    # convention "minus": the paper's K is minus the file's gain
    assert got["K"] == ((-q("1.00000000000000000001"), -q("1.50000000000000000001")),)
    X_A, X_b = got["X"]
    assert X_A == ((1, 0), (-1, 0), (0, 1), (0, -1))                   # h_x is not affine: X_d only
    assert X_b == (q("1.00000000000000000001"), q("1.00000000000000000001"),
                   q("3.00000000000000000001"), q("3.00000000000000000001"))
    assert got["V"] == (((F(1),), (F(-1),)), (q("1.00000000000000000001"), q("1.00000000000000000001")))
    assert got["initial_state"] == (q("0.50000000000000000001"), F(0))
    assert got["domain.lower"] == (q("-2.0000000000000000001"), q("-3.0000000000000000001"))
    assert got["domain.upper"] == (q("2.0000000000000000001"), q("3.0000000000000000001"))
    assert exact_set(design, "sets.U") == (((F(1),), (F(-1),)),
                                           (q("0.99999999999999999999"), q("5.00000000000000000001")))


def test_linearisation_point_is_read_exactly(design):
    assert design.exact["planning_model.linearize_at.x"] == (q("1.00000000000000000001"), F(0))
    A, _ = planning_model(design)
    assert A[1][0] == F(-20000000000000000000600000000000000000003, 10**40)


def test_assumption_2_derivation_uses_the_exact_numbers(design):
    der = derive_condition(design)
    assert der.u_upper == q("0.99999999999999999999") != 1            # float: 1.0
    assert der.u_lower == q("-5.00000000000000000001")
    assert der.names == ("x_p", "x_v", "e_p", "e_v")
    assert der.lower[:2] == (q("-2.0000000000000000001"), q("-3.0000000000000000001"))
    assert der.upper[:2] == (q("2.0000000000000000001"), q("3.0000000000000000001"))
    assert der.half_sq[2:] == (q("0.10000000000000000001") ** 2, q("0.20000000000000000001") ** 2)
    assert der.low_level_period == q("0.0010000000000000000001")
    zero = {s: 0 for s in der.symbols}
    alpha_x, alpha_e = q("5.00000000000000000001"), q("10.000000000000000000001")
    h_x0 = q("1.00000000000000000001")
    # at x = e = 0 the Lie derivatives vanish: psi is alpha h(0)
    assert der.row_names == ("h_x", "h_e")
    assert sympy.Rational(der.row_psi[0].xreplace(zero)) == sympy.Rational(
        (alpha_x * h_x0).numerator, (alpha_x * h_x0).denominator)
    assert sympy.Rational(der.row_psi[1].xreplace(zero)) == sympy.Rational(alpha_e.numerator,
                                                                           alpha_e.denominator)
    # A_21 enters the error flow as the coefficient of e_p (e_dot_v = ... + A_21 e_p)
    e_p = next(s for s in der.symbols if s.name == "e_p")
    a21 = sympy.Poly(der.flow["e_v"], e_p).coeff_monomial(e_p)
    assert a21 == sympy.Rational(-20000000000000000000600000000000000000003, 10**40)
    # the row a of h_e: dh_e/de . g, with g's exact 1.00000000000000000001
    e_v = next(s for s in der.symbols if s.name == "e_v")
    b = q("1.00000000000000000001") * -2 / q("0.20000000000000000001") ** 2
    assert sympy.expand(der.row_a[1] - sympy.Rational(b.numerator, b.denominator) * e_v) == 0


def test_a_condition_stated_with_the_rounded_U_is_rejected(design):
    der = derive_condition(design)
    rows = [{"name": n, "a": [str(a)], "psi": str(p)}
            for n, a, p in zip(der.row_names, der.row_a, der.row_psi, strict=True)]
    cond = {"variables": list(der.names), "rows": rows, "h_e": str(der.h_e), "h_x": str(der.h_x),
            "U": [["-500000000000000000001/100000000000000000000", "99999999999999999999/100000000000000000000"]]}
    condition_problem(cond, der)                                       # no CheckFailure
    cond["U"] = [["-5", "1"]]                                          # the float reading of U
    with pytest.raises(CheckFailure, match="condition.U"):
        condition_problem(cond, der)


def _data_text(derived) -> dict:
    """A certificate ``data`` block stating exactly what the checker derives."""
    def r(x):
        x = F(x)
        return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"

    def mat(M):
        return [[r(v) for v in row] for row in M]

    return {
        "states": list(derived["states"]), "inputs": list(derived["inputs"]),
        "period": r(derived["period"]), "horizon": derived["horizon"],
        "A": mat(derived["A"]), "B": mat(derived["B"]),
        "reset": {"T": mat(derived["reset.T"]), "p": [r(v) for v in derived["reset.p"]]},
        "Q_e": mat(derived["Q_e"]), "K": mat(derived["K"]),
        "S_e_outer": {"A": [["1", "0"], ["-1", "0"], ["0", "1"], ["0", "-1"]],
                      "b": ["1/5", "1/5", "1/2", "1/2"]},
        "X": {"A": mat(derived["X"][0]), "b": [r(v) for v in derived["X"][1]]},
        "V": {"A": mat(derived["V"][0]), "b": [r(v) for v in derived["V"][1]]},
        "X_F": None, "initial_state": [r(v) for v in derived["initial_state"]],
        "domain": {"lower": [r(v) for v in derived["domain.lower"]],
                   "upper": [r(v) for v in derived["domain.upper"]]},
        "A_K": {"center": [["1", "0"], ["0", "1"]], "radius": [["1", "0"], ["0", "1"]]},
    }


ROUNDED = [
    ("period", lambda d: d.__setitem__("period", "1/10"), "data.period"),
    ("A", lambda d: d["A"][1].__setitem__(0, "-2"), "data.A"),
    ("B", lambda d: d["B"][1].__setitem__(0, "1"), "data.B"),
    ("Q_e", lambda d: d["Q_e"][0].__setitem__(0, "100"), "data.Q_e"),
    ("K", lambda d: d["K"][0].__setitem__(0, "-1"), "data.K"),
    ("X", lambda d: d["X"]["b"].__setitem__(0, "1"), "data.X"),
    ("V", lambda d: d["V"]["b"].__setitem__(1, "1"), "data.V"),
    ("initial_state", lambda d: d["initial_state"].__setitem__(0, "1/2"), "data.initial_state"),
    ("domain", lambda d: d["domain"]["upper"].__setitem__(0, "2"), "data.domain.upper"),
]


@pytest.mark.parametrize("key, rounded, named", ROUNDED, ids=[r[0] for r in ROUNDED])
def test_data_stated_with_float_rounded_numbers_is_rejected(design, key, rounded, named):
    derived = derive_data(design)
    text = _data_text(derived)
    compare(derived, parse_data(text))                     # the exact statement is accepted
    bad = copy.deepcopy(text)
    rounded(bad)
    with pytest.raises(CheckFailure, match=named.replace(".", r"\.")):
        compare(derived, parse_data(bad))


def test_a_missing_exact_value_is_refused_not_read_from_floats(design):
    bare = dataclasses.replace(design, exact=MappingProxyType({}))
    with pytest.raises(CheckFailure, match="no exact value"):
        derive_data(bare)
    with pytest.raises(ValueError, match="no exact value"):
        derive_condition(bare)
    partial = dict(design.exact)
    del partial["sets.U.upper"], partial["sets.U.lower"]                # U read as unbounded?
    with pytest.raises(ValueError, match="sets.U"):
        derive_condition(dataclasses.replace(design, exact=MappingProxyType(partial)))
    partial = dict(design.exact)
    del partial["low_level.alpha_e"]                                    # not the default 1
    with pytest.raises(ValueError, match="alpha_e"):
        derive_condition(dataclasses.replace(design, exact=MappingProxyType(partial)))
    partial = dict(design.exact)
    del partial["planning_model.linearize_at.x"]
    with pytest.raises(CheckFailure, match="linearize_at"):
        planning_model(dataclasses.replace(design, exact=MappingProxyType(partial)))


# ------------------------------------------------------------------ 3. sets files
def _run(*args, cwd):
    return subprocess.run([sys.executable, "-c", "from mrverify.cli import entry; import sys; "
                           "sys.exit(entry())", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=600)


@pytest.fixture(scope="module")
def set_file_certificate(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("set_file")
    shutil.copy(ROOT / "examples" / "scalar" / "scalar-floor.toml", tmp / "scalar.toml")
    out = _run("sets", "scalar.toml", "--export", "sets.json", cwd=tmp)
    assert out.returncode == 0, out.stderr
    text = (tmp / "scalar.toml").read_text()
    text = text.replace('name = "scalar-floor"', 'name = "scalar-set-file"')
    text = text.replace('X_d = { lower = [-1.0], upper = [1.0] }',
                        'X_d = { file = "sets.json", set = "X_tightened/1" }')
    (tmp / "design.toml").write_text(text)
    out = _run("certify", "design.toml", "-o", "cert.json", cwd=tmp)
    assert out.returncode in (0, 1), out.stdout + out.stderr
    return tmp, out.returncode


def test_sets_file_design_is_checked_with_certify_verdict(set_file_certificate):
    tmp, verdict = set_file_certificate
    design = load_design(tmp / "design.toml")
    # the loader's exact rows: each entry the double the file stores, as a Fraction
    stored = json.loads((tmp / "sets.json").read_text())["X_tightened"][1]
    assert exact_set(design, "sets.X_d") == (
        tuple(tuple(F(x) for x in row) for row in stored["A"]), tuple(F(x) for x in stored["b"]))
    assert design.exact["sets.X_d.b"] == tuple(F(x) for x in stored["b"])
    cert = json.loads((tmp / "cert.json").read_text())
    rows = len(stored["b"])                 # X_d's rows, then the row of the affine h_x
    assert [F(x) for x in cert["data"]["X"]["b"][:rows]] == [F(x) for x in stored["b"]]
    report = check_certificate(tmp / "cert.json", tmp / "design.toml")
    assert report.exit_code == verdict, report.table()
    assert verdict == 0                # scalar-floor proves theorem_1; the sets file keeps it


def test_sets_file_design_tampered_is_rejected(set_file_certificate):
    tmp, _ = set_file_certificate
    cert = json.loads((tmp / "cert.json").read_text())
    bad = copy.deepcopy(cert)
    b = F(bad["data"]["X"]["b"][0])
    decimal = F(repr(float(b)))              # the decimal of the double, not the double
    assert decimal != b
    bad["data"]["X"]["b"][0] = f"{decimal.numerator}/{decimal.denominator}"
    (tmp / "bad.json").write_text(dumps(bad))
    report = check_certificate(tmp / "bad.json", tmp / "design.toml")
    assert report.exit_code == 3
    assert "data.X" in report.rejected


# ------------------------------------------------------------------ 4. long rationals
def _scalar_with(tmp: Path, edit) -> Path:
    cert = json.loads((ROOT / "certificates" / "scalar-floor.json").read_text())   # theorem_1 proved
    cert["design"]["path"] = str(ROOT / cert["design"]["path"])
    edit(next(c for c in cert["claims"] if c["id"] == "tube")["evidence"]["directions"])
    path = tmp / "scalar.json"
    path.write_text(dumps(cert))
    return path


def _text(x: F) -> str:
    return f"{x.numerator}/{x.denominator}" if x.denominator != 1 else str(x.numerator)


def test_a_true_4000_digit_support_verifies(tmp_path):
    def edit(dirs):
        for d in dirs:
            d["support"] = [_text(F(s) + F(1, 10**4000)) for s in d["support"]]

    report = check_certificate(_scalar_with(tmp_path, edit))
    assert report.exit_code == 0, report.table()


def test_a_huge_true_support_verifies_the_tube_and_prints(tmp_path):
    def edit(dirs):
        dirs[0]["support"][-1] = str(10**3999)          # a true (loose) upper bound

    report = check_certificate(_scalar_with(tmp_path, edit))
    tube = next(r for r in report.results if r.id == "tube")
    assert tube.verdict.ok, tube.verdict.message
    # the plan cannot meet a bound tightened by 10^3999: rejected, and the message prints
    assert report.exit_code == 3
    assert "mpc_initial_feasibility" in report.rejected and "e+3999" in report.rejected


def test_a_false_4000_digit_support_is_rejected(tmp_path):
    def edit(dirs):
        dirs[0]["support"][1] = _text(F(1, 10**4000))   # h(E_1, c) = 1/10 is far above

    report = check_certificate(_scalar_with(tmp_path, edit))
    assert report.exit_code == 3
    assert "'tube'" in report.rejected and "stated support ~1e-4000" in report.rejected


def test_messages_print_long_numbers_without_floats():
    assert short(F(10**5000 + 1, 3)) == "3.33333e+4999"
    assert short(F(-1, 7 * 10**4000), 3) == "-1.43e-4001"
    assert fmt(F(2**20000 + 1, 2**20000)) == "~1"
