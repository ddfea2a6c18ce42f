"""One claim as the certificate writes it (SPEC.md, "Claims")."""

from __future__ import annotations

from mrverify.errors import ClaimStatus


def claim(cid: str, *, words: str, symbols: str, status: str, method: str,
          depends_on: list | tuple = (), trusted: list | tuple = (), evidence: dict | None = None,
          remaining: str | None = None) -> dict:
    """A claim dict; ``seconds`` is filled in by the caller that timed it.

    ``status`` is a :class:`~mrverify.errors.ClaimStatus` (or its value, converted to it);
    ``remaining`` is required (non-empty) for ``inconclusive`` and dropped otherwise.

    Examples
    --------
    >>> c = claim("tube", words="w", symbols="s", status="proved", method="m")
    >>> c["status"] is ClaimStatus.PROVED, c["remaining"]
    (True, None)
    >>> claim("tube", words="w", symbols="s", status="maybe", method="m")
    Traceback (most recent call last):
    ...
    ValueError: claim tube: status must be one of ('proved', 'failed', 'inconclusive'), got 'maybe'
    """
    try:
        status = ClaimStatus(status)
    except ValueError:
        raise ValueError(f"claim {cid}: status must be one of "
                         f"{tuple(s.value for s in ClaimStatus)}, got {status!r}") from None
    if status == ClaimStatus.INCONCLUSIVE and not remaining:
        raise ValueError(f"claim {cid}: an inconclusive claim must say what remains unproved")
    return {"id": cid, "statement": {"words": words, "symbols": symbols}, "status": status,
            "method": method, "depends_on": list(depends_on), "trusted": list(trusted),
            "seconds": 0.0, "evidence": evidence or {},
            "remaining": remaining if status == ClaimStatus.INCONCLUSIVE else None}
