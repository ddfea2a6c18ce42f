"""Repair of the Segway's error set (Finsler LMI) and what it buys: proved at rest, not beyond."""

from __future__ import annotations

from fractions import Fraction

import pytest

from mrverify.certify.assumption2.condition import derive_condition
from mrverify.certify.assumption2.envelope import (
    decide,
    equilibrium_witness,
    linear_margin,
    restrict,
    scaled,
)
from mrverify.certify.assumption2.repair import repair_error_set, repaired_toml
from mrverify.certify.assumption2.sos import sos_certificate
from mrverify.design import load_design, load_design_bytes

from .conftest import DESIGNS


@pytest.fixture(scope="module")
def repaired():
    path = DESIGNS.parent / "segway" / "example1.toml"
    design = load_design(path)
    Q = repair_error_set(design)
    text = repaired_toml(path.read_text(), Q, name="segway-example1-repaired")
    return design, Q, load_design_bytes(text.encode(), "segway-example1-repaired.toml")


def test_repaired_error_set_fits_the_old_box_and_has_a_decay_margin(repaired):
    old, Q, new = repaired
    assert new.name == "segway-example1-repaired"
    assert [[Fraction(repr(float(x))) for x in row] for row in new.S_e.Q_e.tolist()] == Q
    old_c, new_c = derive_condition(old), derive_condition(new)
    for lo_old, lo_new, name in zip(old_c.lower, new_c.lower, old_c.names, strict=True):
        if name.startswith("e_"):
            assert lo_new >= lo_old - Fraction(1, 10**5)       # inside the old bounding box
    assert linear_margin(old) > 0.99                             # refuted at rest
    assert linear_margin(new) == pytest.approx(-0.2, abs=1e-3)   # -2 lam


def test_repaired_design_is_proved_at_rest_by_sos_and_refuted_on_the_full_domain(repaired):
    _, _, new = repaired
    cond = derive_condition(new)
    assert equilibrium_witness(cond) is None
    at_rest = scaled(cond, Fraction(0), prefix=("x_", "v_"))
    assert at_rest.names == ("e_p_x", "e_v_x", "e_theta", "e_omega")   # x and v substituted
    evidence, msg = sos_certificate(at_rest)
    assert evidence is not None, msg
    from mrverify.certify.assumption2.bnb import Budget

    assert decide(cond, Budget(boxes=2_000, seconds=5)) == "failed"


def test_restrict_substitutes_points_exactly(ex1):
    cond = derive_condition(ex1)
    r = restrict(cond, {"x_theta": (Fraction(0), Fraction(0))})
    assert "x_theta" not in r.names and "x_theta=0" in r.dropped
    assert not r.rows[0].psi.has(__import__("sympy").cos)
