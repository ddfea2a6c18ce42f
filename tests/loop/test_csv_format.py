"""The bulk CSV formatter: every float64 reads back bit for bit, whatever its size."""

from __future__ import annotations

import io

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mrverify.loop import _csv

EDGES = [0.0, -0.0, np.inf, -np.inf, np.nan, 5e-324, -5e-324, 2.2250738585072014e-308,
         1.7976931348623157e308, 0.1, 0.2, 0.3, 1 / 3, 1e16, 1e17, 9.999999999999999e16,
         99999999999999999.0, 0.28100000000000003, 123.456, -25.0, 1e-11, 1e-12, 1e27, 1e28]
POWERS = [s * f(10.0 ** k) for k in range(-307, 309) for s in (1, -1)
          for f in (lambda v: v, lambda v: np.nextafter(v, np.inf), lambda v: np.nextafter(v, 0))]


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.all((a.view(np.uint64) == b.view(np.uint64)) | (np.isnan(a) & np.isnan(b))))


def _parse(text: str, shape) -> np.ndarray:
    return np.array([float(v) for line in text.splitlines() for v in line.split(",")]).reshape(shape)


@pytest.mark.parametrize("values", [EDGES, POWERS], ids=["edges", "powers of ten and neighbours"])
def test_edge_values_read_back_exactly(values):
    X = np.array(values, dtype=float).reshape(-1, 1)
    text = _csv.format_table(X).decode("ascii")
    assert _same_bits(_parse(text, X.shape), X)
    assert _same_bits(np.loadtxt(io.StringIO(text), delimiter=",", ndmin=2), X)


@given(st.lists(st.integers(0, 2**64 - 1), min_size=1, max_size=60), st.integers(1, 7))
def test_random_bit_patterns_read_back_exactly(bits, ncols):
    x = np.array(bits, dtype=np.uint64).view(np.float64)
    x = x[: len(x) // ncols * ncols].reshape(-1, ncols)
    text = _csv.format_table(x).decode("ascii")
    assert len(text.splitlines()) == x.shape[0]
    if x.size:
        assert _same_bits(_parse(text, x.shape), x)


def test_fixed_width_fields_and_specials():
    text = _csv.format_table(np.array([[0.5, -2.0, 0.0], [np.nan, 1e-300, -np.inf]])).decode()
    assert text == ("+5.0000000000000000e-001,-2.0000000000000000e+000,+0.0000000000000000e+000\n"
                    "nan,+1.0000000000000000e-300,-inf\n")
    assert _csv.format_table(np.array([[-0.0]])) == b"-0.0000000000000000e+000\n"


def test_blocks_give_the_same_bytes_as_one_piece():
    rng = np.random.default_rng(3)
    T = rng.standard_normal((1001, 5)) * 10.0 ** rng.integers(-20, 20, size=(1001, 5))
    T[17, 2] = np.nan
    whole, blocks = io.BytesIO(), io.BytesIO()
    _csv.write_table(whole, T, rows=10**6)
    _csv.write_table(blocks, T, rows=7)
    assert whole.getvalue() == blocks.getvalue() == _csv.format_table(T)


def test_without_extended_precision_falls_back_to_repr(monkeypatch):
    T = np.array([[0.1, -0.0, np.nan], [1e300, 5e-324, 2.5]])
    monkeypatch.setattr(_csv, "_EXTENDED", False)
    text = _csv.format_table(T).decode()
    assert text == "0.1,-0.0,nan\n1e+300,5e-324,2.5\n"
    assert _same_bits(_parse(text, T.shape), T)


@pytest.mark.parametrize("table, match", [
    (np.zeros(3), "2-d array"), (np.zeros((2, 2, 2)), "2-d array"),
])
def test_bad_shapes(table, match):
    with pytest.raises(ValueError, match=match):
        _csv.format_table(table)
    with pytest.raises(ValueError, match=match):
        _csv.write_table(io.BytesIO(), table)


def test_empty_tables():
    assert _csv.format_table(np.zeros((0, 3))) == b""
    assert _csv.format_table(np.zeros((2, 0))) == b"\n\n"
