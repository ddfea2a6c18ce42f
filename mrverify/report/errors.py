"""The report's one error type."""

from __future__ import annotations

from mrverify.errors import BadInput

__all__ = ["ReportInputError"]


class ReportInputError(BadInput):
    """Bad input to ``mrverify report`` (exit 2); the message names the file."""
