"""The generator's one soundness core: directed rounding and exact rational algebra.

Everything in :mod:`mrverify.sets` and :mod:`mrverify.tube` that decides a
sound bound goes through these modules, and nothing else rounds on its
own:

* :mod:`.rounding`: floats rounded in the safe direction (``add_up``,
  ``sub_down``, ``float_up`` of a Fraction, exact-maximum dot products,
  ``gamma``). NaN input and ``inf + (-inf)`` raise
  :class:`mrverify.errors.SetError`; no function returns NaN.
* exact rational algebra is :mod:`mrverify.exact` (the generator's one home of
  it), re-exported here under the names the set library uses: floats as exact
  Fractions (non-finite input raises), exact solves with one zero-pivot rule (a
  zero column is a free variable set to 0), exact definiteness and inverses.

It imports only :mod:`mrverify.errors`, :mod:`mrverify.exact`, numpy and the
standard library. The independent checker (``mrverify/check``) has its own,
separate core.
"""

from mrverify.exact import FracMatrix, dot, solve_exact, to_fraction, to_fractions
from mrverify.exact import inverse_pd as exact_inverse
from mrverify.exact import is_pd as is_pd_exact

from .rounding import (
    TINY,
    U,
    add_down,
    add_up,
    dot_error_bound,
    float_down,
    float_up,
    gamma,
    l1_up,
    matmul_error,
    max_dot,
    max_dot_up,
    mul_up,
    sub_down,
    sub_up,
    sum_error,
    violates,
)

__all__ = [
    "FracMatrix", "TINY", "U", "add_down", "add_up", "dot", "dot_error_bound", "exact_inverse",
    "float_down", "float_up", "gamma", "is_pd_exact", "l1_up", "matmul_error", "max_dot",
    "max_dot_up", "mul_up", "solve_exact", "sub_down", "sub_up", "sum_error", "to_fraction",
    "to_fractions", "violates",
]
