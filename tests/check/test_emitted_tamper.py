"""Tampering with the generator's emitted Segway certificates is caught (exit 3, claim named).

The untouched certificates pass ``check`` (tests/certify/test_emitted.py); here each one is
changed in one place and must be rejected, naming the claim.
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest

from tests.check import _certs

ROOT = Path(__file__).resolve().parents[2]
CERTS = ROOT / "certificates"


load = _certs.shipped


claim = _certs.find


def lower(text: str, by: Fraction) -> str:
    x = Fraction(text) - by
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


def support_lowered(cert):
    d = claim(cert, "tube")["evidence"]["directions"][0]
    d["support"][-1] = lower(d["support"][-1], Fraction(1, 10**6))


def facet_rhs_multiplier_scaled(cert):
    mu = claim(cert, "terminal_set_rpi")["evidence"]["facets"][0]["mu"]
    i = next(i for i, t in enumerate(mu) if Fraction(t) != 0)
    mu[i] = lower(mu[i], -Fraction(mu[i]))          # doubled: H' mu no longer A~' H_0


def plan_input_changed(cert):
    v = claim(cert, "mpc_initial_feasibility")["evidence"]["inputs"]
    v[0][0] = lower(v[0][0], Fraction(-1000))


def assumption_2_failed_to_proved(cert):
    c = claim(cert, "assumption_2")
    c["status"], c["remaining"] = "proved", None


def theorem_proved(cert):
    c = claim(cert, "theorem_1")
    c["status"], c["remaining"] = "proved", None


def refutation_width_of_C_lowered(cert):
    ref = claim(cert, "terminal_set_rpi")["evidence"]["refutation"]
    key = "C_upper" if ref["kind"] == "width" else "C_box"
    if key == "C_upper":
        ref["C_upper"]["value"] = lower(ref["C_upper"]["value"], Fraction(1))
    else:
        ref["C_box"]["upper"][0]["value"] = lower(ref["C_box"]["upper"][0]["value"], Fraction(1))


def refuted_terminal_set_flipped(cert):
    c = claim(cert, "terminal_set_rpi")
    c["status"] = "proved"


def gain_changed(cert):
    cert["data"]["K"][0][1] = lower(cert["data"]["K"][0][1], Fraction(1, 1000))


CASES = [
    ("segway-example1", support_lowered, "'tube'"),
    ("segway-example1", facet_rhs_multiplier_scaled, "'terminal_set_rpi'"),
    ("segway-example1", plan_input_changed, "'mpc_initial_feasibility'"),
    ("segway-example1", assumption_2_failed_to_proved, "'assumption_2'"),
    ("segway-example1", theorem_proved, "'theorem_1'"),
    ("segway-example1", gain_changed, "data.K"),
    ("segway-published-example1", refutation_width_of_C_lowered, "'terminal_set_rpi'"),
    ("segway-published-example1", refuted_terminal_set_flipped, "'terminal_set_rpi'"),
]


@pytest.mark.parametrize("name, tamper, named", CASES,
                         ids=[f"{n}-{t.__name__}" for n, t, _ in CASES])
def test_emitted_certificate_tampered(tmp_path, name, tamper, named):
    report = _certs.check_edited(tmp_path, name, tamper)
    assert report.exit_code == 3, report.table()
    assert named in report.rejected, report.rejected
