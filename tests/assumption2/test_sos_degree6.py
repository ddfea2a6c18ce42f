"""Degree 6 on the repaired Segway's envelope (issue 10 items 3 and 5): the SOS method refuses it.

At s = 1/16 .. 1/256 of the repaired Segway Example 1 the one row ``h_e`` is, after clearing
its denominator q (cubic in c_theta), of degree 6 in 10 variables; u has degree 1, so the
identity has degree 6 and sigma_0 alone would need a 286 x 286 Gram matrix. ``sos_certificate``
refuses above ``max_degree = 4`` without calling a solver. (Degree-6 SDPs were tried by hand,
pruned and full, see the README: SCS reports optimal with a negative margin, so no certificate.)
"""

from __future__ import annotations

from fractions import Fraction

import pytest
import sympy

from mrverify.certify.assumption2.condition import derive_condition
from mrverify.certify.assumption2.envelope import scaled
from mrverify.certify.assumption2.envelope_claim import resolve_scaled
from mrverify.certify.assumption2.sos import sos_certificate
from mrverify.certify.assumption2.sos_poly import polynomial_rows

from .conftest import DESIGNS


@pytest.fixture(scope="module")
def repaired_cond():
    from mrverify.certify.assumption2.repair import repair_error_set, repaired_toml
    from mrverify.design import load_design, load_design_bytes

    path = DESIGNS.parent / "segway" / "example1.toml"
    text = repaired_toml(path.read_text(), repair_error_set(load_design(path)), name="segway-example1-repaired")
    cond = derive_condition(load_design_bytes(text.encode(), "segway-example1-repaired.toml"))
    return cond, resolve_scaled(cond, "all")


@pytest.mark.parametrize("s", ["1/16", "1/32", "1/256"])
def test_cleared_row_has_degree_6_in_10_variables_and_sos_refuses_it(repaired_cond, s):
    cond, names = repaired_cond
    c = scaled(cond, Fraction(s), names=names)
    got, why = polynomial_rows(c)
    assert why == "polynomial" and len(got.gens) == 10 and len(got.rows) == 1
    name, psi, a = got.rows[0]
    assert name == "h_e"
    assert (sympy.Poly(psi, *got.gens).total_degree(), sympy.Poly(a, *got.gens).total_degree()) == (6, 4)
    assert len(got.denominators) == 1 and max(m[-1] for m in got.denominators[0]["q"]) == 3   # q cubic in c_theta
    ev, msg = sos_certificate(c)
    assert ev is None
    assert msg == ("degree 6 exceeds the limit 4 (at degree 6 in 10 variables sigma_0 alone needs a "
                   "286 x 286 Gram matrix)")


def test_at_rest_the_row_is_quadratic_and_sos_proves_it(repaired_cond):
    cond, names = repaired_cond
    ev, msg = sos_certificate(scaled(cond, Fraction(0), names=names))
    assert ev is not None and msg == "SOS certificate of degree 2 verified exactly (attempt 1)"
    assert ev["variables"] == ["e_p_x", "e_v_x", "e_theta", "e_omega"]
    assert len(ev["rows"]) == 1 and len(ev["rows"][0]["sigma0"]["basis"]) == 5
