"""The generator's exact helpers: outward rounding, rational strings, duality bounds."""

from __future__ import annotations

from fractions import Fraction
from types import SimpleNamespace

import pytest

from mrverify.certify.duals import QPoly, bound_with, box_radius, support_evidence
from mrverify.certify.error_set import claim_S_e_outer
from mrverify.exact import Ball, down, dyadic, parse_q, qs, round_bits, up

Q = Fraction


@pytest.mark.parametrize("x, digits, lo, hi", [
    (Q(1, 3), 3, Q(333, 1000), Q(334, 1000)),
    (Q(-1, 3), 3, Q(-334, 1000), Q(-333, 1000)),
    (Q(5), 12, Q(5), Q(5)),
    (Q(0), 5, Q(0), Q(0)),
    (Q(123456789, 10**12), 4, Q(1234, 10**7), Q(1235, 10**7)),
])
def test_outward_rounding(x, digits, lo, hi):
    assert down(x, digits) == lo <= x <= hi == up(x, digits)


@pytest.mark.parametrize("x, text", [(Q(-7399, 1000), "-7399/1000"), (Q(3), "3"), (Q(0), "0")])
def test_rational_strings_round_trip(x, text):
    assert qs(x) == text and parse_q(text) == x


@pytest.mark.parametrize("bad", ["0.1", "1e3", "1/0", "", "1/-2", " 1", 0.5])
def test_parse_q_rejects_non_rationals(bad):
    with pytest.raises((ValueError, TypeError, ZeroDivisionError)):
        parse_q(bad)


def test_round_bits_and_dyadic():
    x = Q(1, 3)
    r = round_bits(x, 64)
    assert abs(r - x) <= x / 2**63 and r.denominator & (r.denominator - 1) == 0
    assert dyadic(0.1, 10) == Q(819, 8192)      # 0.1 = 0.8 * 2^-3, 0.8 * 1024 -> 819


BOX = QPoly([[Q(1), Q(0)], [Q(-1), Q(0)], [Q(0), Q(1)], [Q(0), Q(-1)]],
            [Q(2), Q(1), Q(3), Q(3)])


def test_support_of_a_box_is_exact():
    s = support_evidence(BOX, [Q(1), Q(-2)])
    assert s.value == Q(2) + 2 * Q(3)
    assert bound_with(BOX, s.y, [Q(1), Q(-2)], [Q(0), Q(0)], [None, None]) == s.value


def test_residual_is_charged_to_the_box():
    R, _ = box_radius(BOX)
    assert R == [Q(2), Q(3)]
    # multipliers for (1, 0) used on the ball (1, 0) ± (0, 1/10): pays 3/10 for the y-axis
    assert bound_with(BOX, {0: Q(1)}, [Q(1), Q(0)], [Q(0), Q(1, 10)], R) == Q(2) + Q(3, 10)
    assert bound_with(BOX, {0: Q(1)}, [Q(1), Q(0)], [Q(0), Q(1, 10)], [Q(2), None]) is None
    assert bound_with(BOX, {0: Q(-1)}, [Q(1), Q(0)], [Q(0), Q(0)], R) is None


def test_ball_images_contain_every_member():
    B = Ball([[Q(1, 2), Q(0)], [Q(1), Q(1, 4)]], [[Q(1, 100), Q(0)], [Q(0), Q(1, 100)]])
    m, r = B.row_image([Q(1), Q(1)], [Q(0), Q(0)])
    assert m == [Q(3, 2), Q(1, 4)] and r == [Q(1, 100), Q(1, 100)]
    for M in ([[Q(51, 100), Q(0)], [Q(1), Q(26, 100)]], [[Q(49, 100), Q(0)], [Q(1), Q(24, 100)]]):
        v = [M[0][j] + M[1][j] for j in range(2)]
        assert all(abs(v[j] - m[j]) <= r[j] for j in range(2))


def test_S_e_outer_fails_with_the_facet_that_cuts_S_e():
    """The loader refuses such a design; the generator's own test still must not say proved."""
    ctx = SimpleNamespace(Q_e=[[Q(100)]], S_bar=QPoly([[Q(1)], [Q(-1)]], [Q(1, 10), Q(1, 20)]))
    c = claim_S_e_outer(ctx)
    assert c["status"] == "failed" and c["evidence"]["failing_facet"] == 1
    ok = claim_S_e_outer(SimpleNamespace(Q_e=[[Q(100)]],
                                         S_bar=QPoly([[Q(1)], [Q(-1)]], [Q(1, 10), Q(1, 10)])))
    assert ok["status"] == "proved" and ok["evidence"]["Q_e_inverse"] == [["1/100"]]


@pytest.mark.parametrize("h, status, value", [
    ("1 - 100*e_x**2", "proved", "1"),
    ("-1 + 0*e_x", "failed", "-1"),
    ("sqrt(2) - e_x**2", "inconclusive", None),
])
def test_property_4_decides_h_e_at_zero_exactly(h, status, value):
    """h_e(0) >= 0 decides; the loader refuses h_e(0) <= 0, the claim must still say failed."""
    import sympy

    from mrverify.certify.error_set import claim_property_4

    e = sympy.Symbol("e_x")
    ctx = SimpleNamespace(design=SimpleNamespace(S_e=SimpleNamespace(h_e=sympy.sympify(
        h, locals={"e_x": e}))))
    c = claim_property_4(ctx)
    assert c["status"] == status
    assert c["evidence"].get("h_e_at_zero") == value
