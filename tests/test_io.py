"""Strict JSON output: every JSON file mrverify writes parses outside Python."""

import json
import math

import numpy as np
import pytest

from mrverify.io import json_float, json_text


def _strict_loads(text):
    def refuse(token):
        raise ValueError(f"non-JSON constant {token}")
    return json.loads(text, parse_constant=refuse)


@pytest.mark.parametrize(("value", "expected"), [
    (1.25, 1.25), (-0.0, -0.0), (math.inf, "inf"), (-math.inf, "-inf"), (math.nan, "nan"),
    (np.float64(-np.inf), "-inf"), (np.float64(2.5), 2.5),
])
def test_json_float(value, expected):
    assert json_float(value) == expected


def test_json_text_nested_non_finite_values_are_strings():
    value = {"a": [1.0, math.inf, (np.float64(-np.inf), {"b": math.nan})], "c": 3, "d": "x"}
    back = _strict_loads(json_text(value))
    assert back == {"a": [1.0, "inf", ["-inf", {"b": "nan"}]], "c": 3, "d": "x"}


def test_plain_json_dumps_would_not_be_strict():   # the reason json_text exists
    with pytest.raises(ValueError, match="Infinity"):
        _strict_loads(json.dumps({"m": math.inf}))
