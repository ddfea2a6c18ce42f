"""Method (a) on the double integrator of the issue's "must show", each verdict re-checked."""

from __future__ import annotations

from fractions import Fraction

import pytest

from mrverify.certify.assumption2.claims import REGULARITY_PROVED
from mrverify.check.claims.assumption_2 import check as _check

from .outcome import outcome

check = outcome(_check)


def test_b_over_c_positive_is_proved_and_verified(di):
    design, claim = di("di-positive")
    assert claim["status"] == "proved" and claim["remaining"] is None
    assert claim["method"] == ("sum of squares (cvxpy + Clarabel, rounded and verified exactly) and "
                               "interval branch and bound (every leaf closed)" + REGULARITY_PROVED)
    assert claim["evidence"]["strict"] is True
    counts = claim["evidence"]["counts"]
    assert counts["open"] == 0 and counts["sign"] + counts["u"] + counts["outside_S_e"] >= 2
    ok, msg = check(claim, design)
    assert ok, msg
    n_leaves = counts["sign"] + counts["u"] + counts["outside_S_e"]
    assert msg == (f"{n_leaves} leaves verified; they cover the domain; "
                   "the SOS identity and Gram matrices verified exactly; "
                   "I lies in D (re-decided exactly), so it covers all of I")


def test_b_over_c_negative_with_u_unbounded_is_refuted_by_a_segment(di):
    design, claim = di("di-negative")
    assert claim["status"] == "failed"
    w = claim["evidence"]["witness"]
    assert w["kind"] == "segment" and w["row"] == "h_e" and w["pieces"] >= 1
    # the sign change of a = 2 e_p - 4 e_v between the ends, exactly
    a = [2 * Fraction(z[0]) - 4 * Fraction(z[1]) for z in (w["z0"], w["z1"])]
    assert a[0] * a[1] < 0
    assert check(claim, design) == (True, "segment witness verified: the QP is infeasible there"
                                     "; also at rest (x = 0, v = 0), so no scaled envelope of D and V exists")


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
    assert check(claim, design) == (True, "point witness verified: the QP is infeasible there"
                                     "; also at rest (x = 0, v = 0), so no scaled envelope of D and V exists")


def test_b_zero_is_never_failed_by_branch_and_bound_and_proved_by_sos(di):
    """Equality on a set: branch and bound cannot close it and says so; SOS proves it."""
    design, claim = di("di-zero")
    ev = claim["evidence"]
    assert ev["witness"] is None and ev["counts"]["open"] > 0        # bnb: open, never 'failed'
    for box in ev["open_region"]:
        # the open boxes sit at the two tangency points (+-1/2, 0)
        assert abs(abs(Fraction(box[0][0])) - Fraction(1, 2)) < Fraction(1, 100)
    assert claim["status"] == "proved" and "sum of squares" in claim["method"]
    assert "branch and bound" not in claim["method"]
    # u = -(a/c) e_p + k e_v: the coefficient of e_p is exactly -2
    assert dict((tuple(m), c) for m, c in ev["sos"]["u"])[(1, 0)] == "-2"
    ok, msg = check(claim, design)
    assert ok and msg == ("the SOS identity and Gram matrices verified exactly; "
                          "I lies in D (re-decided exactly), so it covers all of I")
    assert "tree" not in ev                   # an incomplete tree is not stored next to the proof


@pytest.mark.parametrize("b", ["-1.5", "-0.5", "-0.1", "0.1", "0.5", "1.5"])
def test_sign_of_b_decides(tmp_path, b):
    """b/c > 0 proved, b/c < 0 refuted (U = R), never the other way round."""
    from mrverify.certify.assumption2 import Budget
    from mrverify.certify.assumption2.claims import assumption_2_claim
    from mrverify.design import load_design

    from .conftest import DESIGNS

    text = (DESIGNS / "di-positive.toml").read_text().replace("[[4.0, 1.0], [1.0, 2.0]]", f"[[4.0, {b}], [{b}, 2.0]]")
    path = tmp_path / "di.toml"
    path.write_text(text)
    design = load_design(path)
    claim = assumption_2_claim(design, budget=Budget(boxes=20_000, seconds=20))
    assert claim["status"] == ("proved" if float(b) > 0 else "failed")
    assert check(claim, design)[0]


def test_trigonometric_pendulum_is_proved_by_both_methods(di):
    design, claim = di("pendulum")
    ev = claim["evidence"]
    assert claim["status"] == "proved"
    assert ev["counts"]["open"] == 0 and ev["witness"] is None          # branch and bound closed
    assert "s_theta" in ev["sos"]["variables"]                          # SOS on sin(theta) -> s
    assert ev["condition"]["dropped"] == ["x_omega", "v_w"]
    ok, msg = check(claim, design)
    assert ok and "leaves verified; they cover the domain; the SOS identity" in msg


EXAMPLES = ["di-positive", "di-negative", "di-negative-bounded", "di-zero", "pendulum", "di-positive-bounded"]


@pytest.mark.parametrize("name", EXAMPLES)
def test_the_two_methods_agree(di, name):
    """Both prove, or branch and bound (with its witness search) refutes and SOS does not prove."""
    from mrverify.certify.assumption2.bnb import Budget, branch_and_bound
    from mrverify.certify.assumption2.condition import derive_condition
    from mrverify.certify.assumption2.sos import sos_certificate

    design, claim = di(name)
    cond = derive_condition(design)
    sos, _ = sos_certificate(cond)
    bnb = branch_and_bound(cond, Budget(boxes=20_000, seconds=20))
    bnb_proved = bnb.counts["open"] == 0 and bnb.witness is None
    if claim["status"] == "failed":
        assert sos is None and not bnb_proved
    else:
        assert claim["status"] == "proved" and sos is not None
        assert bnb_proved or name == "di-zero"            # equality on a set: bnb stays open
        assert bnb.witness is None


def test_sos_with_bounded_u_proves_u_inside_u(di):
    """U = [-5, 5]: the SOS certificate carries hi - u and u - lo identities too, and they are checked."""
    import copy

    design, claim = di("di-positive-bounded")
    rows = {r["row"] for r in claim["evidence"]["sos"]["rows"]}
    assert rows == {"h_e", "u_upper", "u_lower"}
    assert check(claim, design)[0]
    bad = copy.deepcopy(claim)
    bad["evidence"]["sos"]["rows"] = [r for r in bad["evidence"]["sos"]["rows"] if r["row"] != "u_upper"]
    assert check(bad, design) == (False, "sos: sos.rows must give exactly one identity per row of the "
                                         "condition (and per side of U)")
