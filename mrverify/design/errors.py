"""Errors raised while reading a design file."""

from __future__ import annotations


class DesignError(ValueError):
    """A design file is malformed.

    The message always names the file, the key (dotted path) and what was
    expected, so the CLI can print it as is and exit with status 2.

    Parameters
    ----------
    file : str
        Path of the design file (or ``"<embedded>"``).
    key : str
        Dotted key path, e.g. ``"planner.Q"``.
    expected : str
        What was expected, and what was received.
    """

    def __init__(self, file: str, key: str, expected: str) -> None:
        self.file = file
        self.key = key
        self.expected = expected
        super().__init__(f"{file}: key '{key}': {expected}")
