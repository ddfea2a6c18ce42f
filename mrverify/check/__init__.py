"""The independent checker of ``mrverify-certificate/1`` certificates.

It shares nothing with the generator (:mod:`mrverify.certify`) but the file
formats: it imports only the standard library, python-flint, sympy,
:mod:`mrverify.format`, :mod:`mrverify.design` and itself (a test enforces
this). It re-derives the design's exact data, encloses the irrational
quantities in arb balls and verifies each claim's hints exactly; it never
optimises or searches. The contract is ``mrverify/format/SPEC.md``.

Examples
--------
>>> from pathlib import Path
>>> import mrverify
>>> from mrverify.check import check_certificate
>>> report = check_certificate(Path(mrverify.__file__).parents[1] / "certificates" / "scalar-floor.json")
>>> report.exit_code
0
"""

from mrverify.check.verdict import Verdict
from mrverify.check.verify import CheckInputError, ClaimResult, Report, check_certificate

__all__ = ["CheckInputError", "ClaimResult", "Report", "Verdict", "check_certificate"]
