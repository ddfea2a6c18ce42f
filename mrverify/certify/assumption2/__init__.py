"""Assumption 2 (CLF-CBF QP feasibility) proved or refuted.

:func:`claims` returns the ``assumption_2`` and ``sampled_data`` claim dicts of
the certificate (``mrverify/format/SPEC.md``).
"""

from mrverify.certify.assumption2.bnb import Budget
from mrverify.certify.assumption2.claims import claims

__all__ = ["Budget", "claims"]
