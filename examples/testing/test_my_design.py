"""Properties 1-4 of a design in a user's own pytest suite (the example of docs/methods/falsification.md).

Run it with ``python -m pytest examples/testing/test_my_design.py``; the
project's suite runs it too (``tests/falsify/test_testing.py``). The region
of start states is the one this test is about; campaigns over the whole of
X_d find violations on this design (docs/methods/falsification.md).
"""

from pathlib import Path

import pytest
from hypothesis import given, settings

from mrverify.testing import assert_properties, initial_states

DESIGN = Path(__file__).resolve().parents[1] / "segway" / "published-code" / "example2.toml"
NEAR_REST = ([-2.0, -0.2, -0.05, -0.2], [2.0, 0.2, 0.05, 0.2])    # (lower, upper) per state


@settings(max_examples=5, deadline=None, derandomize=True)
@given(initial_states(DESIGN, box=NEAR_REST))
def test_proposed_strategy_keeps_properties_1_to_4(x0):
    rob = assert_properties(DESIGN, x0, duration=1.0)
    assert rob.properties["property_2"].margin >= 0.0


def test_linear_mpc_alone_leaves_the_theta_bound():
    with pytest.raises(AssertionError, match="property_3"):
        assert_properties(DESIGN, controller="linear-mpc", duration=0.5)
