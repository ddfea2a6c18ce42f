"""The generator's one home of exact arithmetic: rationals, outward rounding, exact linear algebra.

Every exact number the generator computes with goes through this package; no
other generator module defines a conversion to rationals, a ``"p/q"`` writer
or reader, a positive-definiteness test, an LDL' or an inverse
(``tests/test_exact_home.py`` checks this over the source):

* :mod:`.rationals`: conversions (:func:`to_fraction` of a float exactly,
  :func:`shortest_decimal` of a float's decimal text, :func:`dyadic`,
  :func:`bounded_denominator`, :func:`to_sympy` / :func:`from_sympy`,
  :func:`to_arb` / :func:`arb_to_fraction` / :func:`arb_hull` for python-flint),
  the ``"p/q"`` text (:func:`qs`, :func:`parse_q`) and rounding (outward:
  :func:`up`, :func:`down`, :func:`up_bits`, :func:`down_bits`; nearest:
  :func:`round_bits`, :func:`round_row`), which keeps every number an iteration
  carries short.
* :mod:`.linalg`: exact vectors and matrices of Fractions (:func:`dot`,
  :func:`quad`, :func:`mat_mul`, ...), elementwise rational balls
  (:class:`Ball`), :func:`solve_exact`, :func:`ldl`, :func:`is_pd`,
  :func:`is_psd`, :func:`inverse_pd` and :func:`inverse`.

It is on the lowest floor: it imports only :mod:`mrverify.errors`, numpy,
sympy, python-flint and the standard library. Float directed rounding (a float
on the safe side of an exact value) is :mod:`mrverify.sets.core.rounding`.

Two exact cores live elsewhere, on purpose:

* the independent checker (``mrverify/check``) has its own, separate core, so
  that a bug in this package cannot hide in the checker's verdict;
* :mod:`mrverify.design.exact` is the design reader's own minimal copy (dot,
  quadratic form, PSD test, inverse of a PD matrix): the design reader is part
  of the checker's trusted base (the checker loads designs with it), so if it
  imported this package the generator's arithmetic would enter that base.

Examples
--------
>>> from fractions import Fraction as F
>>> qs(to_fraction(0.5)), parse_q("-7399/1000")
('1/2', Fraction(-7399, 1000))
>>> is_pd([[F(2), F(1)], [F(1), F(1)]]), is_psd([[F(1), F(1)], [F(1), F(1)]])
(True, True)
"""

from .linalg import (
    ZERO,
    Ball,
    FracMatrix,
    dot,
    inverse,
    inverse_pd,
    is_pd,
    is_psd,
    is_symmetric,
    ldl,
    mat_abs,
    mat_add,
    mat_mul,
    quad,
    row_times,
    solve_exact,
    symmetric_part,
    vec_abs,
)
from .rationals import (
    arb_hull,
    arb_to_fraction,
    bounded_denominator,
    down,
    down_bits,
    dyadic,
    float_down,
    float_up,
    from_sympy,
    parse_q,
    qs,
    round_bits,
    round_row,
    shortest_decimal,
    to_arb,
    to_fraction,
    to_fractions,
    to_sympy,
    up,
    up_bits,
)

__all__ = [
    "ZERO", "Ball", "FracMatrix", "arb_hull", "arb_to_fraction", "bounded_denominator", "dot",
    "down", "down_bits", "dyadic", "float_down", "float_up", "from_sympy", "inverse", "inverse_pd", "is_pd", "is_psd",
    "is_symmetric", "ldl", "mat_abs", "mat_add", "mat_mul", "parse_q", "qs", "quad", "round_bits",
    "round_row", "row_times", "shortest_decimal", "solve_exact", "symmetric_part", "to_arb",
    "to_fraction", "to_fractions", "to_sympy", "up", "up_bits", "vec_abs",
]
