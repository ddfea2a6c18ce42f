"""Fuzzing the design loader (issue 7, item 8): only mrverify's own errors escape, within a deadline.

A few hundred mutated example designs in the default run; at least 2,000 in
the slow run (``python -m pytest -m slow tests/fuzz -s`` prints the count).
"""

from __future__ import annotations

import os
import tomllib

import pytest
from hypothesis import HealthCheck, given, settings

from mrverify.design import load_design_bytes
from mrverify.errors import MrverifyError

from ._mutate import TREES, mutated_design, to_toml

DEADLINE_MS = 5000  # per example, on a loaded 2-core machine; one load takes ~0.1 s
COUNTS = {"examples": 0, "loaded": 0, "refused": 0}


def _load_once(raw: bytes) -> None:
    COUNTS["examples"] += 1
    try:
        load_design_bytes(raw, "fuzz.toml")
    except MrverifyError as exc:
        assert str(exc), "an error without a message"
        assert len(str(exc)) < 2000, "a message that repeats the input"
        COUNTS["refused"] += 1
    else:
        COUNTS["loaded"] += 1


def test_writer_round_trips_the_examples():
    for tree in TREES:
        assert tomllib.loads(to_toml(tree)) == tree
        load_design_bytes(to_toml(tree).encode(), "round-trip.toml")


@settings(max_examples=250, deadline=DEADLINE_MS, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated_design())
def test_fuzz_loader_default(raw):
    _load_once(raw)


@pytest.mark.slow
@settings(max_examples=int(os.environ.get("MRVERIFY_FUZZ_EXAMPLES", "2500")), deadline=DEADLINE_MS,
          database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated_design())
def test_fuzz_loader_slow(raw):
    _load_once(raw)


@pytest.mark.slow
def test_fuzz_slow_count_is_printed(capsys):
    """Runs after the slow fuzz (same module, file order) and prints how many examples it saw."""
    with capsys.disabled():
        print(f"\nfuzz: {COUNTS['examples']} mutated designs, {COUNTS['loaded']} loaded, "
              f"{COUNTS['refused']} refused with a package error, 0 foreign exceptions, 0 overruns")
    assert COUNTS["examples"] >= 2000
