"""Emptiness diagnosis of tightened constraints with zero rows (K = 0 maps V's rows to 0)."""

import warnings

import numpy as np
import pytest

from mrverify.tube.tighten import _emptiness


@pytest.mark.parametrize(("A", "b", "rows"), [
    ([[0.0, 0.0], [1.0, 0.0]], [1.0, 2.0], None),            # 0 <= 1 is no constraint
    ([[0.0, 0.0], [0.0, 0.0]], [0.0, 3.0], None),            # only zero rows, all satisfied
    ([[1.0, 0.0], [0.0, 0.0]], [1.0, -0.5], (1,)),           # 0 <= -0.5: empty, row 1
    ([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0]], [1.0, 1.0, -2.0], (1, 2)),   # indices of the input
    ([[0.0, 0.0], [1.0, 1.0], [-1.0, 0.0], [0.0, -1.0]], [1.0, 1.0, -1.0, -1.0], (1, 2, 3)),
])
def test_zero_rows(A, b, rows):
    with warnings.catch_warnings():
        warnings.simplefilter("error")                        # no divide-by-zero warning
        found = _emptiness("input", 0, np.array(A), np.array(b))
    if rows is None:
        assert found is None
    else:
        assert found is not None and found.rows == rows
