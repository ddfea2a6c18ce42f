"""Issue 10 item 1, the domain: does Assumption 2's tree cover all of I or only I within D?

Both sides decide it on their own (generator: certify/assumption2/domain.py, checker:
check/assumption2/domain.py) and must agree on every row of the table, with the exact
ellipsoid data where S_x lies in D. A claim whose domain is not proved must list
"the closed loop keeps x in D" as trusted; theorem_1 carries its hypotheses' trust.
"""

from __future__ import annotations

import copy
import re
from fractions import Fraction
from pathlib import Path

import pytest

from mrverify.certify.assumption2 import Budget
from mrverify.certify.assumption2.claims import assumption_2_claim
from mrverify.certify.assumption2.condition import STAYS_IN_DOMAIN, derive_condition
from mrverify.certify.assumption2.domain import decide_domain
from mrverify.check.assumption2.derive import derive
from mrverify.check.assumption2.domain import STAYS_PHRASE, decide
from mrverify.check.claims.assumption_2 import check as _check
from mrverify.design import load_design

from .outcome import outcome

check = outcome(_check)

ROOT = Path(__file__).resolve().parents[2]
SCALAR = (ROOT / "examples" / "scalar" / "scalar.toml").read_text()
DI = (ROOT / "examples" / "assumption2" / "di-positive.toml").read_text()


def scalar(tmp_path, h_x: str | None, lo: str = "-2.0", hi: str = "2.0"):
    text = SCALAR.replace('name = "scalar"', 'name = "scalar-domain"')
    if h_x is not None:
        text = text.replace("V = { lower = [-1.0], upper = [1.0] }",
                            f'V = {{ lower = [-1.0], upper = [1.0] }}\nh_x = "{h_x}"')
    text = text.replace("domain = { lower = [-2.0], upper = [2.0] }", f"domain = {{ lower = [{lo}], upper = [{hi}] }}")
    text = re.sub(r"initial_state = \[0.5\]", "initial_state = [0.0]", text)
    path = tmp_path / "d.toml"
    path.write_text(text)
    return load_design(path)


def di_hx(tmp_path, h_x: str, v_range: str = "-10.0, 10.0"):
    text = DI.replace("V = { lower = [-1.0], upper = [1.0] }", f'V = {{ lower = [-1.0], upper = [1.0] }}\nh_x = "{h_x}"')
    text = text.replace("alpha_e = 1.0", "alpha_e = 1.0\nalpha_x = 1.0").replace("[1.0, 0.0]", "[0.0, 0.0]")
    lo, hi = v_range.split(", ")
    text = text.replace("domain = { lower = [-10.0, -10.0], upper = [10.0, 10.0] }",
                        f"domain = {{ lower = [-10.0, {lo}], upper = [10.0, {hi}] }}")
    path = tmp_path / "d.toml"
    path.write_text(text)
    return load_design(path)


# (h_x, D's lower, upper, holds, (r, center, half_width_sq) or None)
TABLE = [
    (None, "-2.0", "2.0", "not_needed", None),                 # the condition keeps no x variable
    ("4 - x**2", "-2.0", "2.0", "implied_by_S_x", ("4", ["0"], ["4"])),      # S_x = [-2, 2] = D: tight
    ("4 - x**2", "-1.999", "2.0", "trusted", None),             # S_x pokes out below
    ("4 - x**2", "-2.0", "1.999", "trusted", None),             # ... and above
    ("3 - (x - 1)**2", "-2.0", "3.0", "implied_by_S_x", ("3", ["1"], ["3"])),  # centre 1, r = 3
    ("3 - (x - 1)**2", "-2.0", "2.7", "trusted", None),          # 1 + sqrt(3) = 2.732 > 2.7
    ("2 - x", "-2.0", "2.0", "trusted", None),                  # affine: a half-space
    ("x**2 - 4", "-2.0", "2.0", "trusted", None),               # convex: unbounded
    ("1 - x**4", "-2.0", "2.0", "trusted", None),               # degree 4: not decided
    ("cos(x)", "-2.0", "2.0", "trusted", None),                 # not a polynomial
]


@pytest.mark.parametrize("h_x, lo, hi, holds, data", TABLE, ids=[f"{r[0]}-[{r[1]},{r[2]}]" for r in TABLE])
def test_generator_and_checker_decide_alike(tmp_path, h_x, lo, hi, holds, data):
    design = scalar(tmp_path, h_x, lo, hi)
    fact = decide_domain(derive_condition(design))
    mine, their = fact.holds, decide(derive(design))
    assert (mine, their[0]) == (holds, holds), fact.reason
    assert fact.proved is (holds != "trusted")
    if data is not None:
        r, centre, wsq = data
        assert fact.r == Fraction(r) and list(fact.center) == [Fraction(c) for c in centre]
        assert list(fact.half_width_sq) == [Fraction(w) for w in wsq]
        assert their[1] == {"r": Fraction(r), "center": [Fraction(c) for c in centre],
                            "half_width_sq": [Fraction(w) for w in wsq]}


def test_two_dimensional_h_x_bounds_the_kept_velocity(tmp_path):
    """Double integrator with h_x = 1 - v^2: the condition keeps x_v only; S_x gives |v| <= 1."""
    fact = decide_domain(derive_condition(di_hx(tmp_path, "1 - v**2")))
    assert (fact.holds, fact.needed, fact.r, fact.half_width_sq) == ("implied_by_S_x", ("x_v",), 1, (1,))
    narrow = decide_domain(derive_condition(di_hx(tmp_path, "1 - v**2", "-0.5, 0.5")))
    assert narrow.holds == "trusted" and "x_v" in narrow.reason
    coupled = decide_domain(derive_condition(di_hx(tmp_path, "1 - v**2 - p**2 - p*v")))
    assert coupled.holds == "implied_by_S_x" and coupled.needed == ("x_p", "x_v")
    # P = [[1, 1/2], [1/2, 1]], P^-1 = [[4/3, -2/3], [-2/3, 4/3]]: half widths^2 = 4/3
    assert coupled.half_width_sq == (Fraction(4, 3), Fraction(4, 3))


@pytest.fixture(scope="module")
def implied(tmp_path_factory):
    design = scalar(tmp_path_factory.mktemp("implied"), "4 - x**2")
    return design, assumption_2_claim(design, budget=Budget(boxes=2000, seconds=10))


def test_proved_on_all_of_I_takes_no_domain_on_trust(implied):
    design, claim = implied
    assert claim["status"] == "proved" and claim["evidence"]["domain"]["holds"] == "implied_by_S_x"
    assert STAYS_IN_DOMAIN not in claim["trusted"] and "all of I" in claim["statement"]["words"]
    ok, msg = check(claim, design)
    assert ok and "I lies in D" in msg, msg


def test_pendulum_keeps_the_domain_trusted(di):
    design, claim = di("pendulum")
    assert claim["status"] == "proved" and claim["evidence"]["domain"]["holds"] == "trusted"
    assert STAYS_IN_DOMAIN in claim["trusted"] and STAYS_PHRASE in STAYS_IN_DOMAIN
    ok, msg = check(claim, design)
    assert ok and "that x stays in D is trusted" in msg, msg


def test_a_refutation_needs_no_domain(di):
    design, claim = di("di-negative")
    assert claim["status"] == "failed" and STAYS_IN_DOMAIN not in claim["trusted"]
    assert check(claim, design)[0]


def _drop_trust(c):
    c["trusted"] = [t for t in c["trusted"] if STAYS_PHRASE not in t]


def _say_implied(c):
    c["evidence"]["domain"]["holds"] = "implied_by_S_x"
    _drop_trust(c)


def _say_not_needed(c):
    c["evidence"]["domain"]["holds"] = "not_needed"


def _needed_emptied(c):
    c["evidence"]["domain"]["needed"] = []


def _r_lowered(c):
    c["evidence"]["domain"]["r"] = "39/10"


def _center_moved(c):
    c["evidence"]["domain"]["center"] = ["1/10"]


TAMPER = [
    ("pendulum", _drop_trust, "must list that the closed loop keeps x in the verification domain D"),
    ("pendulum", _say_implied, "the checker finds 'trusted' (no h_x)"),
    ("pendulum", _say_not_needed, "the checker finds 'trusted'"),
    ("pendulum", _needed_emptied, "domain.needed [] differs"),
    ("implied", _r_lowered, "r, center or half_width_sq is not the checker's"),
    ("implied", _center_moved, "r, center or half_width_sq is not the checker's"),
]


@pytest.mark.parametrize("which, tamper, message", TAMPER, ids=[t.__name__ for _, t, _ in TAMPER])
def test_tampered_domain_is_rejected(di, implied, which, tamper, message):
    design, claim = implied if which == "implied" else di("pendulum")
    bad = copy.deepcopy(claim)
    tamper(bad)
    ok, msg = check(bad, design)
    assert not ok and message in msg, msg


def test_claiming_less_is_accepted(implied):
    """Saying 'trusted' where the checker proves more (and listing the trust) is sound."""
    design, claim = implied
    weaker = copy.deepcopy(claim)
    weaker["evidence"]["domain"] = {"holds": "trusted", "needed": ["x_x"], "reason": "not tried"}
    weaker["trusted"].append(STAYS_IN_DOMAIN)
    ok, msg = check(weaker, design)
    assert ok and "that x stays in D is trusted" in msg, msg


def test_sampled_data_also_needs_the_x_its_flows_use(tmp_path, di):
    """The margin bounds the kept variables' flows over D: a dropped x they use keeps D trusted."""
    import dataclasses

    import sympy

    from mrverify.certify.assumption2.domain import flows_use_dropped_x
    from mrverify.check._exact import CheckFailure
    from mrverify.check.assumption2.domain import check_domain, domain_proved

    assert flows_use_dropped_x(derive_condition(di("pendulum")[0])) == ["x_omega"]    # theta' = omega
    design = scalar(tmp_path, "4 - x**2")
    cond = derive_condition(design)
    assert flows_use_dropped_x(cond) == [] and decide_domain(cond).proved
    y = sympy.Symbol("x_y", real=True)
    fake = dataclasses.replace(cond, flow={**cond.flow, "x_x": cond.flow["x_x"] + y})
    assert flows_use_dropped_x(fake) == ["x_y"]
    der = derive(design)
    claim = {"status": "proved", "trusted": [], "evidence": {}}
    assert check_domain(claim, der, flows=True) is True
    moved = dataclasses.replace(der, flow={**der.flow, "x_x": der.flow["x_x"] + y})
    assert not domain_proved(claim, moved, flows=True)
    with pytest.raises(CheckFailure, match="the flows use the range in D of x_y"):
        check_domain(claim, moved, flows=True)
    assert check_domain({**claim, "trusted": [STAYS_IN_DOMAIN]}, moved, flows=True) is False


def test_an_ellipsoid_that_pokes_out_cannot_be_passed_off_as_inside(tmp_path):
    """D = [-1.999, 2] with S_x = [-2, 2]: the generator says trusted; saying implied is rejected."""
    design = scalar(tmp_path, "4 - x**2", "-1.999", "2.0")
    claim = assumption_2_claim(design, budget=Budget(boxes=2000, seconds=10))
    assert claim["status"] == "proved" and claim["evidence"]["domain"]["holds"] == "trusted"
    assert STAYS_IN_DOMAIN in claim["trusted"] and check(claim, design)[0]
    bad = copy.deepcopy(claim)
    bad["evidence"]["domain"].update(holds="implied_by_S_x", r="4", center=["0"], half_width_sq=["4"])
    bad["trusted"].remove(STAYS_IN_DOMAIN)
    ok, msg = check(bad, design)
    assert not ok and "the checker finds 'trusted' (S_x reaches beyond D on x_x)" in msg, msg
