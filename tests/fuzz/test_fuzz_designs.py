"""Fuzzing the design loader (issue 7, item 8): only mrverify's own errors escape, within a deadline.

A few hundred mutated example designs in the default run; at least 2,000 in
the slow run (``python -m pytest -m slow tests/fuzz -s`` prints the count).
"""

from __future__ import annotations

import os
import time
import tomllib

import pytest
from hypothesis import HealthCheck, given, settings

from mrverify.design import load_design_bytes
from mrverify.errors import MrverifyError

from ._mutate import TREES, mutated_design, to_toml

DEADLINE_MS = 5000  # per example, on a loaded 2-core machine; one load takes ~0.1 s
COUNTS = {"examples": 0, "loaded": 0, "refused": 0, "foreign": 0, "overruns": 0}


def _load_once(raw: bytes) -> None:
    COUNTS["examples"] += 1
    start = time.perf_counter()
    try:
        load_design_bytes(raw, "fuzz.toml")
    except MrverifyError as exc:
        assert str(exc), "an error without a message"
        assert len(str(exc)) < 2000, "a message that repeats the input"
        COUNTS["refused"] += 1
    except BaseException:
        COUNTS["foreign"] += 1
        raise
    else:
        COUNTS["loaded"] += 1
    finally:
        if time.perf_counter() - start > DEADLINE_MS / 1000:
            COUNTS["overruns"] += 1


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
        line = (f"\nfuzz: {COUNTS['examples']} mutated designs, {COUNTS['loaded']} loaded, "
                f"{COUNTS['refused']} refused with a package error, {COUNTS['foreign']} foreign "
                f"exceptions, {COUNTS['overruns']} deadline overruns")
        print(line)  # noqa: T201 - the count is what the slow run reports
    assert COUNTS["examples"] >= 2000
    assert COUNTS["foreign"] == 0 and COUNTS["overruns"] == 0


@pytest.mark.slow
@settings(max_examples=int(os.environ.get("MRVERIFY_FUZZ_CLI_EXAMPLES", "400")), deadline=60_000,
          database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(mutated_design())
def test_fuzz_cli_sets_never_internal_error(raw):
    """Through ``mrverify sets``: bad input is exit 2, a valid design computes; never exit 4 or 1."""
    import tempfile
    from pathlib import Path

    from mrverify.cli import main

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "fuzz.toml"
        path.write_bytes(raw)
        code = main(["-q", "sets", str(path), "--format", "json", "-o", str(Path(tmp) / "out.json")])
        assert code in (0, 2), f"exit {code}"
        assert (Path(tmp) / "out.json").exists() == (code == 0)
