"""The certificate generator: every claim Theorem 1 rests on, with exact evidence.

:func:`certify` returns the certificate as a dict in the ``mrverify-certificate/1``
format (``mrverify/format/SPEC.md``); ``mrverify certify`` writes it with
:func:`mrverify.format.write_certificate`, which validates it against the schema.
Floats propose (LPs, eigenvectors, plans); rationals decide: every ``proved`` claim is
re-verified here exactly before it is written, and the independent checker
(:mod:`mrverify.check`) verifies it again from the file alone.
"""

from mrverify.certify.claims import CLAIM_IDS, certify, derive_status

__all__ = ["CLAIM_IDS", "certify", "derive_status"]
