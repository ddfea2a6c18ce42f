"""Exact numbers stay small along every iteration the generator carries.

The chains of 8 states (``examples/chains``) once grew their rationals to thousands of digits
(the terminal set's rows ``C_i Ã^j``, the tube's ball radii) until the certificate writer
failed. Now every row, radius and multiplier an iteration carries is rounded at each step
(outward where it is a bound), so both chains certify in seconds, every number in their
certificates is short, and the checker verifies what they state.
"""

from __future__ import annotations

import importlib.util
import json
import re
import time
from fractions import Fraction
from pathlib import Path

import pytest

from mrverify.cli import main
from mrverify.exact import down_bits, round_row, up_bits

ROOT = Path(__file__).resolve().parents[2]
CHAINS = ROOT / "examples" / "chains"
RATIONAL = re.compile(r"-?\d+(/\d+)?")
MAX_DIGITS = 200


def _make_chain():
    spec = importlib.util.spec_from_file_location("make_chain", CHAINS / "make_chain.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _digits(node) -> int:
    """The most digits of any rational ``p/q`` text in a JSON tree (numerator + denominator)."""
    if isinstance(node, dict):
        return max((_digits(v) for v in node.values()), default=0)
    if isinstance(node, list):
        return max((_digits(v) for v in node), default=0)
    if isinstance(node, str) and RATIONAL.fullmatch(node):
        return sum(c.isdigit() for c in node)
    return 0


def _claims(cert: dict) -> dict:
    return {c["id"]: c["status"] for c in cert["claims"]}


def test_shipped_chain_files_are_the_generators():
    make = _make_chain()
    for kind in ("integrator", "coupled"):
        assert (CHAINS / f"{kind}-8.toml").read_text() == make.chain_toml(kind, 8)


@pytest.mark.parametrize("name", ["integrator-8", "coupled-8"])
def test_chain_of_8_certifies_with_short_numbers_and_checks(tmp_path, name):
    out = tmp_path / f"{name}.json"
    start = time.perf_counter()
    code = main(["-q", "certify", str(CHAINS / f"{name}.toml"), "-o", str(out)])
    seconds = time.perf_counter() - start
    assert code in (0, 1)
    assert seconds < 60
    cert = json.loads(out.read_text())
    assert _digits(cert) < MAX_DIGITS
    status = _claims(cert)
    # the tube and the terminal set are computed and proved (they are what grew before)
    assert status["tube"] == "proved"
    assert status["terminal_set_rpi"] == "proved"
    assert status["assumption_3"] == "proved"
    assert cert["data"]["X_F"] is not None and len(cert["data"]["X_F"]["A"]) > 2 * 8
    assert main(["-q", "check", str(out)]) in (0, 1)


def test_coupled_chain_fast_planner_terminal_set_proved(tmp_path):
    """At 10 Hz the support of W along a few facets has LP duals below HiGHS's noise floor on
    some rows; the multipliers must still be exact (they were inconclusive: facets 20, 21)."""
    design = tmp_path / "coupled-8-10hz.toml"
    design.write_text(_make_chain().chain_toml("coupled", 8)
                      .replace("planner_period = 0.2", "planner_period = 0.1"))
    out = tmp_path / "c.json"
    assert main(["-q", "certify", str(design), "-o", str(out)]) in (0, 1)
    cert = json.loads(out.read_text())
    assert _claims(cert)["terminal_set_rpi"] == "proved"
    assert _digits(cert) < MAX_DIGITS
    assert main(["-q", "check", str(out)]) in (0, 1)


@pytest.mark.parametrize("x", [Fraction(1, 3), Fraction(-22, 7), Fraction(10**40 + 1, 3**50),
                               Fraction(-1, 10**30), Fraction(5)])
def test_outward_bits_bracket_and_stay_short(x):
    hi, lo = up_bits(x, 53), down_bits(x, 53)
    assert lo <= x <= hi
    assert hi - lo <= abs(x) / 2**50
    for y in (hi, lo):
        assert y.denominator & (y.denominator - 1) == 0          # a power of two
        assert abs(y.numerator).bit_length() <= 55


def test_round_row_one_grid_relative_error():
    v = [Fraction(1, 3), Fraction(-2, 7), Fraction(1, 3**90), Fraction(0)]
    r = round_row(v, 64)
    top = max(abs(x) for x in v)
    assert all(abs(a - b) <= top / 2**63 for a, b in zip(v, r, strict=True))
    assert len({x.denominator for x in r if x}) == 1 or all(
        x.denominator <= 2**66 for x in r)
    assert r[2] == 0 and r[3] == 0
