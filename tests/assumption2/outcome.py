"""``(ok, message)`` of a whole-claim checker, for the tests that compare it with a pair.

The checkers (``check(claim, design, ...)`` of ``assumption_2``, ``assumption_2_envelope`` and
``sampled_data``) return their message and raise :class:`CheckFailure` on a rejection; one with no
``key`` (a rational the checker cannot read) is raised here too, as it always was.
"""

from __future__ import annotations

from collections.abc import Callable

from mrverify.check._exact import CheckFailure


def outcome(check: Callable[..., str]) -> Callable[..., tuple[bool, str]]:
    """``check`` answering ``(True, message)`` or ``(False, the rejection's message)``."""
    def run(*args, **kwargs) -> tuple[bool, str]:
        try:
            return True, check(*args, **kwargs)
        except CheckFailure as exc:
            if exc.key is None:
                raise
            return False, str(exc)
    return run
