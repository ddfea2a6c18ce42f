"""A table of floats as CSV text, formatted with array operations and exact on reading back.

Python formats one float at a time (``repr``, ``"%.17g"``): about a
microsecond each, which made writing a trajectory cost as much as simulating
it. Here every number of the table is formatted at once with numpy.

Each finite nonzero ``x`` is written as ``d * 10**E`` in scientific notation
of a fixed width, ``+2.8100000000000003e-001``: a sign, the 17 digits of an
integer ``10**16 <= d < 10**17``, an exponent of three digits. ``d`` is
``|x| * 10**-E`` rounded to an integer, computed in extended precision (``numpy.longdouble``
with at least 63 mantissa bits) from powers of ten that are exact there
(``10**k``, ``k <= 27``), so each of the at most 13 products has a relative
error of at most ``2**-64``. Then ``|d*10**E - x| <= (0.5 + 13 * 2**-64 * d)
* 10**E``, which is below half an ulp of ``x`` (``> d * 2**-54 * 10**E``) for
every ``d >= 10**16``: any correctly rounded parser (Python's ``float``,
``numpy.loadtxt``) reads back ``x`` exactly. Where ``longdouble`` is no wider
than a double, the table is formatted with ``repr`` instead (exact too,
slower). Zeros keep their sign; ``nan``, ``inf`` and ``-inf`` are written as
Python writes them.
"""

from __future__ import annotations

from typing import IO

import numpy as np

__all__ = ["format_table", "write_table"]

_EXTENDED = np.finfo(np.longdouble).nmant >= 63
_CHUNK = 27                                # 10**27 < 2**64: exact in an extended mantissa


def _exact_powers() -> np.ndarray:
    """``10**k`` for k = 0..27 in extended precision, each exact (5**27 < 2**63)."""
    p = [np.longdouble(1)]
    for _ in range(_CHUNK):
        p.append(p[-1] * np.longdouble(10))
    return np.array(p, dtype=np.longdouble)


_POW = _exact_powers()
_HALF = np.longdouble(0.5)


def _scaled(a: np.ndarray, k: np.ndarray) -> np.ndarray:
    """``a * 10**k`` in extended precision, by exact powers of ten (at most 13 roundings)."""
    t = a.astype(np.longdouble)
    if k.min() >= 0 and k.max() <= _CHUNK:     # 1e-11 <= |x| < 1e17: one exact power, one product
        return t * _POW[k]
    k = k.copy()
    while True:
        step = np.clip(k, -_CHUNK, _CHUNK)
        p = _POW[np.abs(step)]
        up = step >= 0
        np.multiply(t, p, out=t, where=up)
        np.divide(t, p, out=t, where=~up)
        k -= step
        if not k.any():
            return t


def _digits(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(d, E)``, ``10**16 <= d < 10**17``, with ``|x| = d * 10**E`` within the module's bound."""
    a = np.abs(x)
    E = np.floor(np.log10(a)).astype(np.int64) - 16
    t = _scaled(a, -E)
    for _ in range(4):                          # log10 can be one off near powers of ten
        off = (t >= _POW[17]) | (t < _POW[16])
        if not off.any():
            break
        E[off] += np.where(t[off] >= _POW[17], 1, -1)
        t[off] = _scaled(a[off], -E[off])
    else:
        raise RuntimeError("could not scale every value to 17 digits")   # log10 is never that far off
    d = (t + _HALF).astype(np.int64)            # t + 1/2 is exact (t < 2**57); then truncated
    top = d == 10 ** 17                         # rounded up to 10**17: the same value, one digit less
    d[top] //= 10
    E[top] += 1
    return d, E


def _four_digit_table() -> np.ndarray:
    """Entry g (0..9999): the four ASCII digits of g, as the bytes of one uint32."""
    text = "".join(f"{g:04d}" for g in range(10000)).encode("ascii")
    return np.frombuffer(text, dtype=np.uint32).copy()


_FOUR = _four_digit_table()


def _digit_chars(d: np.ndarray, out: np.ndarray) -> None:
    """The 17 digits of each ``d`` (``0 <= d < 10**17``) into ``out[:, 1]`` (the lead digit)
    and ``out[:, 3:19]`` (the 16 after the point), as ASCII."""
    hi = d // 10 ** 8                                   # < 10**9
    lo = (d - hi * 10 ** 8).astype(np.uint32)           # the last 8 digits
    hi = hi.astype(np.uint32)
    lead = hi // np.uint32(10 ** 8)
    hi -= lead * np.uint32(10 ** 8)                     # digits 2..9
    out[:, 1] = lead.astype(np.uint8) + ord("0")
    groups = np.empty((d.size, 4), dtype=np.uint32)
    for j, part in enumerate((hi, lo)):
        top = part // np.uint32(10 ** 4)
        groups[:, 2 * j] = _FOUR[top]
        groups[:, 2 * j + 1] = _FOUR[part - top * np.uint32(10 ** 4)]
    out[:, 3:3 + _FRAC] = groups.view(np.uint8)


def _grid(x: np.ndarray, ncols: int) -> np.ndarray:
    """Fixed-width fields ``±d.dddddddddddddddde±ddd`` plus delimiter, one row of bytes per value."""
    regular = np.isfinite(x) & (x != 0)
    d = np.zeros(x.size, dtype=np.int64)
    E = np.full(x.size, -_FRAC, dtype=np.int64)
    if regular.any():
        d[regular], E[regular] = _digits(x[regular])
    exp = E + _FRAC
    chars = np.empty((x.size, _WIDTH), dtype=np.uint8)
    chars[:, 0] = np.signbit(x).view(np.uint8) * np.uint8(2) + np.uint8(ord("+"))   # '+' or '-'
    chars[:, 2] = ord(".")
    _digit_chars(d, chars)
    at = 3 + _FRAC
    chars[:, at] = ord("e")
    chars[:, at + 1] = (exp < 0).view(np.uint8) * np.uint8(2) + np.uint8(ord("+"))
    chars[:, at + 2:at + 5] = _FOUR[np.abs(exp)].view(np.uint8).reshape(-1, 4)[:, 1:]
    chars[:, -1] = ord(",")
    chars[ncols - 1::ncols, -1] = ord("\n")
    return chars


def format_table(table: np.ndarray) -> bytes:
    """Rows of ``table`` joined by ``,``, each row ending with a newline, as ASCII bytes.

    Finite values are written in a fixed width of 24 characters
    (``+2.8100000000000003e-001``); ``nan``, ``inf`` and ``-inf`` as Python
    writes them.

    Examples
    --------
    >>> format_table(np.array([[0.5, -2.0, 0.0], [np.nan, 1e-300, 0.1]])).decode().split(",")
    ['+5.0000000000000000e-001', '-2.0000000000000000e+000', '+0.0000000000000000e+000\\nnan', '+1.0000000000000000e-300', '+1.0000000000000001e-001\\n']
    """
    T = np.asarray(table, dtype=np.float64)
    if T.ndim != 2:
        raise ValueError(f"table must be a 2-d array; got shape {T.shape}")
    if T.size == 0:
        return b"\n" * T.shape[0] if T.shape[1] == 0 else b""
    if not _EXTENDED:
        return "".join(",".join(map(float.__repr__, row)) + "\n" for row in T.tolist()).encode()
    x = T.ravel()
    chars = _grid(x, T.shape[1])
    special = ~np.isfinite(x)
    if not special.any():
        return chars.tobytes()
    sp = np.zeros((int(special.sum()), _WIDTH - 1), dtype=np.uint8)
    for i, v in enumerate(x[special].tolist()):
        sp[i, :4] = np.frombuffer(f"{v!r:\0<4}".encode("ascii"), dtype=np.uint8)
    chars[special, :-1] = sp
    return chars[chars != 0].tobytes()


def write_table(fh: IO[bytes], table: np.ndarray, *, rows: int = 4096) -> None:
    """Write :func:`format_table` of ``table`` to the binary file ``fh``, ``rows`` rows at a time.

    Blocks of a few thousand rows keep the work arrays in cache (about twice
    as fast as one block for a 40 s trajectory) and bound the memory used.
    """
    T = np.asarray(table, dtype=np.float64)
    if T.ndim != 2:
        raise ValueError(f"table must be a 2-d array; got shape {T.shape}")
    for start in range(0, T.shape[0], rows):
        fh.write(format_table(T[start:start + rows]))


_FRAC = 16                                  # digits after the point
_WIDTH = 3 + _FRAC + 1 + 4 + 1              # sign, lead, '.', digits, 'e', exponent, delimiter
