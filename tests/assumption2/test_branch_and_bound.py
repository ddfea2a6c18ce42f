"""Method (a) on the double integrator of the issue's "must show", each verdict re-checked."""

from __future__ import annotations

from fractions import Fraction

import pytest

from mrverify.check.claims.assumption_2 import check


def test_b_over_c_positive_is_proved_and_verified(di):
    design, claim = di("di-positive")
    assert claim["status"] == "proved" and claim["remaining"] is None
    counts = claim["evidence"]["counts"]
    assert counts["open"] == 0 and counts["sign"] + counts["u"] + counts["outside_S_e"] >= 2
    ok, msg = check(claim, design)
    assert ok, msg
    assert msg.startswith(f"{counts['sign'] + counts['u'] + counts['outside_S_e']} leaves verified")


def test_b_over_c_negative_with_u_unbounded_is_refuted_by_a_segment(di):
    design, claim = di("di-negative")
    assert claim["status"] == "failed"
    w = claim["evidence"]["witness"]
    assert w["kind"] == "segment" and w["row"] == "h_e" and w["pieces"] >= 1
    # the sign change of a = 2 e_p - 4 e_v between the ends, exactly
    a = [2 * Fraction(z[0]) - 4 * Fraction(z[1]) for z in (w["z0"], w["z1"])]
    assert a[0] * a[1] < 0
    assert check(claim, design) == (True, "segment witness verified: the QP is infeasible there")


def test_b_over_c_negative_with_bounded_u_is_refuted_by_a_point(di):
    design, claim = di("di-negative-bounded")
    assert claim["status"] == "failed"
    w = claim["evidence"]["witness"]
    assert w["kind"] == "point"
    ep, ev = (Fraction(s) for s in w["z"])
    h_e = 1 - 4 * ep * ep + 2 * ep * ev - 2 * ev * ev
    a = 2 * ep - 4 * ev
    psi = 1 - 4 * ep * ep - 6 * ep * ev
    assert h_e >= 0 and psi + abs(a) * 1 < 0          # max over |u| <= 1 of psi + a u, exactly
    assert check(claim, design) == (True, "point witness verified: the QP is infeasible there")


def test_b_zero_is_never_failed(di):
    """Equality on a set: branch and bound cannot close it and must say so, not 'failed'."""
    design, claim = di("di-zero")
    assert claim["status"] == "inconclusive"
    assert claim["evidence"]["witness"] is None and claim["evidence"]["counts"]["open"] > 0
    assert "open" in claim["remaining"]
    for box in claim["evidence"]["open_region"]:
        # the open boxes sit at the two tangency points (+-1/2, 0)
        assert abs(abs(Fraction(box[0][0])) - Fraction(1, 2)) < Fraction(1, 100)
    ok, msg = check(claim, design)
    assert ok and msg.endswith(f"{claim['evidence']['counts']['open']} open")


@pytest.mark.parametrize("b", ["-1.5", "-0.5", "-0.1", "0.1", "0.5", "1.5"])
def test_sign_of_b_decides(tmp_path, b):
    """b/c > 0 proved, b/c < 0 refuted (U = R), never the other way round."""
    from mrverify.certify.assumption2 import Budget, claims
    from mrverify.design import load_design

    from .conftest import DESIGNS

    text = (DESIGNS / "di-positive.toml").read_text().replace("[[4.0, 1.0], [1.0, 2.0]]", f"[[4.0, {b}], [{b}, 2.0]]")
    path = tmp_path / "di.toml"
    path.write_text(text)
    design = load_design(path)
    claim = claims(design, budget=Budget(boxes=20_000, seconds=20))[0]
    assert claim["status"] == ("proved" if float(b) > 0 else "failed")
    assert check(claim, design)[0]
