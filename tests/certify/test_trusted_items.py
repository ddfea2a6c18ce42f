"""The generator's side of three trusted items: regularity (a strict tree), x staying in D (one
planner period's reach), and the planner's items checked at run time ([runtime] monitor).

Each is also decided by the checker with its own code; where both decide, they must agree.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from mrverify.certify.assumption2.bnb import Budget, branch_and_bound
from mrverify.certify.assumption2.claims import REGULARITY, regularity_proved
from mrverify.certify.assumption2.condition import derive_condition
from mrverify.certify.constraint_sets import _x_in_d
from mrverify.certify.context import build_context
from mrverify.certify.run_time import RUN_TIME_ITEMS, split_run_time
from mrverify.check.claims import caveats
from mrverify.check.claims.stays_in_d import decide
from mrverify.check.design_data import parse_data
from mrverify.design import load_design, load_design_bytes

ROOT = Path(__file__).resolve().parents[2]
FLOOR = ROOT / "examples" / "scalar" / "scalar-floor.toml"


def _variant(old: str, new: str):
    text = FLOOR.read_text()
    assert old in text
    return load_design_bytes(text.replace(old, new, 1).encode(), "variant.toml")


@pytest.mark.parametrize("workers", [1, 2])
def test_a_strict_tree_is_counted_as_such(workers):
    res = branch_and_bound(derive_condition(load_design(FLOOR)), Budget(boxes=20_000), workers=workers)
    assert res.counts["open"] == 0 and res.witness is None and res.nonstrict == 0


def test_a_row_that_is_0_on_every_leaf_is_not_strict():
    design = _variant('h_x = "x + 1.5"', 'h_x = "0"')     # the h_x row is 0 + 0 u
    cond = derive_condition(design)
    res = branch_and_bound(cond, Budget(boxes=20_000))
    closed = res.counts["u"] + res.counts["gain"]
    assert res.counts["open"] == 0 and closed > 0 and res.nonstrict == closed
    assert not regularity_proved(design, cond, strict=False)


@pytest.mark.parametrize(("old", "new", "proved"), [
    ("alpha_e = 10.0", "alpha_e = 10.0", True),
    ("alpha_e = 10.0", "alpha_e = 10.0\nsampled_data_margin = 0.5", False),
    ("alpha_e = 10.0", 'alpha_e = 10.0\nsampled_data_margin = "auto"', False),
    ("alpha_e = 10.0", "alpha_e = 10.0\nsampled_data_margin = 0.0", True),
])
def test_regularity_needs_the_low_level_to_enforce_the_conditions_rows(old, new, proved):
    design = _variant(old, new)
    cond = derive_condition(design)
    assert regularity_proved(design, cond, strict=True) is proved
    assert regularity_proved(design, cond, strict=False) is False


def test_regularity_text_is_the_checkers():
    assert REGULARITY == caveats.REGULARITY


@pytest.mark.parametrize(("path", "holds"), [
    ("examples/scalar/scalar-floor.toml", True),
    ("examples/scalar/scalar.toml", True),
    ("examples/double-integrator/double-integrator.toml", False),
    ("examples/assumption2/pendulum.toml", False),
])
def test_the_reach_is_decided_alike_by_generator_and_checker(path, holds):
    ctx = build_context(load_design(ROOT / path))
    mine = _x_in_d(ctx)
    assert mine["holds"] is holds, mine["reason"]
    theirs, why = decide(parse_data(json.loads(json.dumps(ctx.data))))
    assert theirs is holds, why


def test_a_domain_the_reach_leaves_is_not_proved():
    design = _variant("domain = { lower = [-2.0], upper = [2.0] }",
                      "domain = { lower = [-1.09], upper = [1.09] }")      # reach [-1.1, 1.1]
    assert _x_in_d(build_context(design))["holds"] is False
    design = _variant("domain = { lower = [-2.0], upper = [2.0] }",
                      "domain = { lower = [-1.11], upper = [1.11] }")
    assert _x_in_d(build_context(design))["holds"] is True


def test_run_time_items_are_the_checkers_and_move_only_with_the_runtime():
    assert set(RUN_TIME_ITEMS) == set(caveats.RUN_TIME)
    plain = load_design(FLOOR)
    monitored = load_design_bytes(FLOOR.read_bytes() + b"\n[runtime]\nmonitor = true\n", "m.toml")
    assert monitored.runtime_monitor and not plain.runtime_monitor
    claims = [{"trusted": ["x", *RUN_TIME_ITEMS]}, {"trusted": ["y"]}]
    split_run_time(claims, plain)
    assert claims[0]["trusted"] == ["x", *RUN_TIME_ITEMS] and "checked_at_run_time" not in claims[0]
    split_run_time(claims, monitored)
    assert claims[0] == {"trusted": ["x"], "checked_at_run_time": list(RUN_TIME_ITEMS)}
    assert claims[1] == {"trusted": ["y"]}
