"""SOS through denominators (issue 10 item 3): rows with a proved-sign denominator, both ways."""

from __future__ import annotations

import copy
import json
import math
from fractions import Fraction
from pathlib import Path

import pytest

from mrverify.certify.assumption2.condition import derive_condition
from mrverify.certify.assumption2.sos import sos_certificate
from mrverify.certify.assumption2.sos_poly import polynomial_rows
from mrverify.check.claims.assumption_2 import check as _check
from mrverify.cli import main
from mrverify.design import load_design
from mrverify.format import write_certificate

from .conftest import DESIGNS
from .outcome import outcome

check = outcome(_check)

ROOT = Path(__file__).resolve().parents[2]
SEGWAY = ["example1.toml", "example2.toml", "published-code/example1.toml", "published-code/example2.toml"]


@pytest.fixture(scope="module")
def gain_cert(tmp_path_factory):
    """The certificate of the pendulum with input gain 1/(2 + cos theta), by ``mrverify certify``."""
    path = tmp_path_factory.mktemp("sosr") / "pendulum-gain.json"
    assert main(["certify", str(DESIGNS / "pendulum-gain.toml"), "-o", str(path)]) in (0, 1)
    return load_design(DESIGNS / "pendulum-gain.toml"), json.loads(path.read_text())


def _a2(cert):
    return next(c for c in cert["claims"] if c["id"] == "assumption_2")


def test_the_split_clears_the_denominator_with_its_sign_proved():
    cond = derive_condition(load_design(DESIGNS / "pendulum-gain.toml"))
    got, why = polynomial_rows(cond)
    assert got is not None, why
    assert [s.name for s in got.gens] == ["x_theta", "e_theta", "e_omega", "v_w", "s_theta", "c_theta"]
    (den,) = got.denominators
    assert den["row"] == "h_e" and den["sign"] == 1
    assert den["q"] == {(0, 0, 0, 0, 0, 1): 1, (0, 0, 0, 0, 0, 0): 2}            # q = c_theta + 2
    lo, hi = den["enclosure"]
    assert 0 < lo <= 2 + math.cos(1.5) and hi >= 3 and hi - lo < Fraction(2)    # cos over [-1.5, 1.5]
    # a = -(2 e_theta + 4 e_omega)/(2 + c) times q: polynomial
    assert den["a"] == {(0, 1, 0, 0, 0, 0): -2, (0, 0, 1, 0, 0, 0): -4}
    # the angle's range bounds c: c >= cos 1.5 (outward, 6 decimals); sin is bounded by sin(+-1.5)
    c_lo, c_hi = got.trig_box["c_theta"]
    assert c_lo <= math.cos(1.5) < c_lo + Fraction(1, 10**6) * 2 and c_hi == 1
    s_lo, s_hi = got.trig_box["s_theta"]
    assert s_lo == -s_hi and math.sin(1.5) <= s_hi < math.sin(1.5) + 2e-6


def test_rational_row_is_proved_by_sos_and_the_checker_agrees(gain_cert):
    design, cert = gain_cert
    claim = _a2(cert)
    assert claim["status"] == "proved" and "sum of squares" in claim["method"]
    sos = claim["evidence"]["sos"]
    assert [d["row"] for d in sos["denominators"]] == ["h_e"]
    assert sos["denominators"][0]["q"] == [[[0, 0, 0, 0, 0, 1], "1"], [[0, 0, 0, 0, 0, 0], "2"]]
    ok, msg = check(claim, design)
    assert ok and "the SOS identity and Gram matrices verified exactly" in msg, msg
    without_tree = copy.deepcopy(claim)
    without_tree["evidence"].pop("tree", None)                 # the SOS proof alone carries it
    ok, msg = check(without_tree, design)
    assert ok and msg.startswith("the SOS identity and Gram matrices verified exactly"), msg


def _sign_flipped(sos):
    d = sos["denominators"][0]
    d["sign"] = -1
    d["enclosure"] = ["-3", "-1"]


def _enclosure_wrong(sos):
    sos["denominators"][0]["enclosure"] = ["5/2", "3"]           # 2 + cos(1.5) = 2.07 is outside


def _denominator_changed(sos):
    sos["denominators"][0]["q"][1][1] = "3"                      # q = c + 3


def _numerator_changed(sos):
    sos["denominators"][0]["a"][0][1] = "-3"


def _side_condition_removed(sos):
    del sos["denominators"]


def _trig_box_narrowed(sos):
    sos["trig_box"]["c_theta"] = ["1/2", "1"]                     # cos(1.5) = 0.07 < 1/2


def _u_changed(sos):
    sos["u"][0][1] = "7"


TAMPER = [
    (_sign_flipped, r"sos\.denominators\[h_e\]: q is not proved within \[-3, -1\]"),
    (_enclosure_wrong, r"sos\.denominators\[h_e\]: q is not proved within \[5/2, 3\] on the domain"),
    (_denominator_changed, r"sos\.denominators\[h_e\]: q is not the row's denominator"),
    (_numerator_changed, r"sos\.denominators\[h_e\]: the numerator a is not sign \* q \* a"),
    (_side_condition_removed, r"row h_e: its denominator c_theta \+ 2 has no side condition"),
    (_trig_box_narrowed, r"sos\.trig_box\[c_theta\] = \[1/2, 1\] does not contain cos\(x_theta\)"),
    (_u_changed, r"row h_e: the identity fails at monomial"),
]


@pytest.mark.parametrize(("tamper", "match"), TAMPER, ids=[t.__name__.strip("_") for t, _ in TAMPER])
def test_tampered_side_conditions_are_rejected(gain_cert, tamper, match):
    import re

    design, cert = gain_cert
    bad = copy.deepcopy(_a2(cert))
    tamper(bad["evidence"]["sos"])
    ok, msg = check(bad, design)
    assert not ok and msg.startswith("sos: ") and re.search(match, msg), msg


def test_tampered_certificate_exits_3_naming_the_claim(gain_cert, tmp_path, capsys, monkeypatch):
    """At the CLI (one case: the table above covers each tamper's message through ``check``)."""
    _, cert = gain_cert
    bad = copy.deepcopy(cert)
    _a2(bad)["evidence"].pop("tree", None)         # the SOS certificate alone is then at stake
    _denominator_changed(_a2(bad)["evidence"]["sos"])
    path = tmp_path / "bad.json"
    write_certificate(path, bad)
    monkeypatch.chdir(ROOT)
    assert main(["check", str(path)]) == 3
    out, err = capsys.readouterr()
    assert "claim 'assumption_2'" in out + err, out + err


def test_a_sign_changing_denominator_is_refused():
    """1/(cos theta) over [-3, 3]: no sign proof, so no polynomial form and no SOS certificate."""
    import dataclasses

    import sympy

    cond = derive_condition(load_design(DESIGNS / "pendulum-gain.toml"))
    th = cond.symbols[cond.names.index("x_theta")]
    row = cond.rows[0]
    bad = dataclasses.replace(cond, rows=(dataclasses.replace(row, a=(row.a[0] / sympy.cos(th),)),),
                              lower=(Fraction(-3),) + cond.lower[1:], upper=(Fraction(3),) + cond.upper[1:])
    got, why = polynomial_rows(bad)
    assert got is None and "was not proved of one sign on the domain" in why
    assert sos_certificate(bad) == (None, why)


@pytest.mark.parametrize("name", ["pendulum-gain"] + [f"segway/{p}" for p in SEGWAY])
def test_the_two_methods_agree(di, name):
    """Rational rows: both methods prove, or a proved witness refutes and SOS gives no certificate."""
    from mrverify.certify.assumption2.bnb import Budget, branch_and_bound

    if name.startswith("segway/"):
        from mrverify.certify.assumption2.claims import assumption_2_claim

        design = load_design(DESIGNS.parent / name)
        claim = assumption_2_claim(design)
    else:
        design, claim = di(name)
    cond = derive_condition(design)
    got, why = polynomial_rows(cond)
    assert got is not None, why                        # the denominators' signs are proved
    sos, msg = sos_certificate(cond)
    if claim["status"] == "failed":
        assert sos is None, msg
        assert check(claim, design)[0]                 # the witness stands, re-checked
        assert claim["evidence"]["witness"]["kind"] == "segment"
    else:
        assert claim["status"] == "proved" and sos is not None
        bnb = branch_and_bound(cond, Budget(boxes=20_000, seconds=20))
        assert bnb.counts["open"] == 0 and bnb.witness is None


@pytest.mark.parametrize("path", SEGWAY)
def test_segway_denominators_have_proved_signs_and_sos_needs_degree_6(path):
    """q = (10 c - 247)(10 c^2 - 247) > 0 for |theta| <= 0.78; the rows then have degree 6 > 4."""
    cond = derive_condition(load_design(DESIGNS.parent / "segway" / path))
    got, _ = polynomial_rows(cond)
    (den,) = got.denominators
    assert den["row"] == "h_e" and den["sign"] == 1
    k = [s.name for s in got.gens].index("c_theta")
    q = {m[k]: c for m, c in den["q"].items()}
    assert all(sum(m) == m[k] for m in den["q"])                       # q depends on c only
    assert q == {3: 100, 2: -2470, 1: -2470, 0: 61009}                 # (10c - 247)(10c^2 - 247)
    lo, hi = den["enclosure"]
    for c in (Fraction(71092, 100000), Fraction(1)):                   # cos(0.78) = 0.710913...
        val = sum(co * c**e for e, co in q.items())
        assert 0 < lo <= val <= hi
    assert got.trig_box["c_theta"] == (Fraction(710913, 1000000), Fraction(1))
    assert sos_certificate(cond) == (None, "degree 6 exceeds the limit 4 (at degree 6 in 10 variables sigma_0 "
                                           "alone needs a 286 x 286 Gram matrix)")


@pytest.mark.slow
def test_rational_row_with_bounded_u_is_proved_with_u_inside_u(tmp_path):
    """U = [-200, 200]: the u_upper / u_lower identities join the cleared row; both ways (1-2 min)."""
    from mrverify.certify.assumption2.claims import assumption_2_claim

    text = (DESIGNS / "pendulum-gain.toml").read_text().replace(
        'U = "unbounded"', "U = { lower = [-200.0], upper = [200.0] }")
    path = tmp_path / "pendulum-gain-bounded.toml"
    path.write_text(text)
    design = load_design(path)
    claim = assumption_2_claim(design)
    assert claim["status"] == "proved"
    sos = claim["evidence"]["sos"]
    assert {r["row"] for r in sos["rows"]} == {"h_e", "u_upper", "u_lower"}
    assert [d["row"] for d in sos["denominators"]] == ["h_e"]
    ok, msg = check(claim, design)
    assert ok and "the SOS identity and Gram matrices verified exactly" in msg, msg
