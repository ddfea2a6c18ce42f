"""Errors raised while reading a design file (defined in :mod:`mrverify.errors`)."""

from __future__ import annotations

from mrverify.errors import DesignError

__all__ = ["DesignError"]
