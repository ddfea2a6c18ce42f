"""The Examples sections of the checker's and the format's docstrings run."""

from __future__ import annotations

import doctest
import importlib

import pytest

MODULES = ["mrverify.format", "mrverify.check._exact", "mrverify.check.enclose",
           "mrverify.check.interval_eval", "mrverify.check.verdict",
           "mrverify.check.claims._common"]


@pytest.mark.parametrize("name", MODULES)
def test_doctests(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
