"""What the checker says about one claim."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Verdict", "STATUSES"]

STATUSES = ("proved", "failed", "inconclusive")


@dataclass(frozen=True)
class Verdict:
    """The checker's verdict on one claim.

    Attributes
    ----------
    ok : bool
        The evidence supports the status the certificate states.
    status : str
        The status the checker agrees with (the stated one when ``ok``).
    message : str
        One line; when not ``ok`` it names the failing item.
    seconds : float
        Time the checker spent on the claim.

    Examples
    --------
    >>> Verdict(True, "proved", "4 facets verified", 0.01).label
    'verified'
    """

    ok: bool
    status: str
    message: str
    seconds: float = 0.0

    @property
    def label(self) -> str:
        return "verified" if self.ok else "REJECTED"
