"""Claims whose methods belong to the Assumption 2 issue, until their checker modules exist.

Only ``inconclusive`` with a ``remaining`` statement is accepted.
"""

from __future__ import annotations

from mrverify.check.claims._common import run
from mrverify.check.verdict import Verdict

__all__ = ["verify"]


def verify(claim: dict, ctx) -> Verdict:
    return run(claim, ctx)
