"""One claim as the certificate writes it (SPEC.md, "Claims")."""

from __future__ import annotations

STATUSES = ("proved", "failed", "inconclusive")


def claim(cid: str, *, words: str, symbols: str, status: str, method: str,
          depends_on: list | tuple = (), trusted: list | tuple = (), evidence: dict | None = None,
          remaining: str | None = None) -> dict:
    """A claim dict; ``seconds`` is filled in by the caller that timed it.

    ``remaining`` is required (non-empty) for ``inconclusive`` and dropped otherwise.
    """
    if status not in STATUSES:
        raise ValueError(f"claim {cid}: status must be one of {STATUSES}, got {status!r}")
    if status == "inconclusive" and not remaining:
        raise ValueError(f"claim {cid}: an inconclusive claim must say what remains unproved")
    return {"id": cid, "statement": {"words": words, "symbols": symbols}, "status": status,
            "method": method, "depends_on": list(depends_on), "trusted": list(trusted),
            "seconds": 0.0, "evidence": evidence or {},
            "remaining": remaining if status == "inconclusive" else None}
