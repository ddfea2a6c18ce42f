"""Fuzzing ``mrverify certify``: a design the loader accepts never ends in exit 4.

The designs are the loader fuzz's mutated examples (``tests/fuzz/_mutate.py``),
with one more mutation: a constant barrier ``h_x`` (``"0.5"``, ``"0"``, ...),
the case that once ended in a sympy ``GeneratorsNeeded`` (exit 4). Each
example is ``mrverify certify DESIGN -o CERT`` in this process, under an alarm
of :data:`BUDGET_SECONDS`; the exit code must be 0, 1 or 2, and ``mrverify check
CERT`` of a certificate it wrote must not end in exit 4 either. The default run
mutates the examples that certify in seconds (:data:`FAST`), 20 examples; the
slow run (``python -m pytest -m slow tests/fuzz/test_certify_fuzz.py``) every
example, :envvar:`MRVERIFY_CERTIFY_FUZZ_EXAMPLES` (default 200) of them.
"""

from __future__ import annotations

import copy
import os
import signal
import tempfile
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mrverify.cli import main

from ._mutate import EXAMPLES, TREES, mutation, to_toml

ROOT = Path(__file__).resolve().parents[2]
#: Examples whose certificate takes seconds (the default run mutates these only).
FAST = ("scalar.toml", "scalar-unstable.toml", "scalar-infeasible-start.toml",
        "scalar-expression-error-set.toml", "di-zero.toml", "first-order-lag.toml")
FAST_TREES = [t for p, t in zip(EXAMPLES, TREES, strict=True) if p.name in FAST]
#: Seconds one certify may take in the default run (typically 2-10 s on a loaded 2-core machine).
BUDGET_SECONDS = float(os.environ.get("MRVERIFY_CERTIFY_SECONDS", "30"))
SLOW_BUDGET_SECONDS = float(os.environ.get("MRVERIFY_CERTIFY_SLOW_SECONDS", "900"))   # the ACC: 264 s loaded
CONSTANT_BARRIERS = ["0.5", "1", "0", "1e-9", "pi", "-0.0", "2/3", "exp(1)"]
COUNTS = {"examples": 0, "refused": 0, "certified": 0, "seconds": 0.0}


class Overrun(BaseException):      # not an Exception: the CLI must not turn it into exit 4
    pass


@st.composite
def designs(draw, trees) -> bytes:
    tree = copy.deepcopy(draw(st.sampled_from(trees)))
    if draw(st.booleans()) and isinstance(tree.get("sets"), dict):
        tree["sets"]["h_x"] = draw(st.sampled_from(CONSTANT_BARRIERS))
    for _ in range(draw(st.integers(min_value=0, max_value=3))):
        draw(mutation(tree))
    return to_toml(tree).encode()


def _main(argv: list[str], budget: float) -> int | str:
    """``main(argv)``, or ``"overrun"`` when it ran beyond ``budget`` seconds."""
    def alarm(signum, frame):
        raise Overrun(f"{argv[1]} still running after {budget} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, budget)
    try:
        return main(argv)
    except Overrun:
        return "overrun"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def certify_code(raw: bytes, budget: float, capsys) -> tuple[int | str, str, int | str | None, str]:
    """``mrverify -q certify`` on ``raw`` (exit code, stderr) and, when it wrote a certificate,
    ``mrverify -q check`` of it (exit code, stderr; else None, ""), each within ``budget`` s."""
    with tempfile.TemporaryDirectory() as tmp:
        design, cert = Path(tmp) / "fuzz.toml", Path(tmp) / "cert.json"
        design.write_bytes(raw)
        start = time.monotonic()
        code = _main(["-q", "certify", str(design), "-o", str(cert)], budget)
        err = capsys.readouterr().err
        check, check_err = None, ""
        if cert.exists():
            check = _main(["-q", "check", str(cert)], budget)
            check_err = capsys.readouterr().err
        COUNTS["seconds"] += time.monotonic() - start
    COUNTS["examples"] += 1
    COUNTS["refused" if code == 2 else "certified"] += 1
    return code, err, check, check_err


def _check(raw: bytes, budget: float, capsys) -> None:
    code, err, check, check_err = certify_code(raw, budget, capsys)
    design = raw.decode(errors="replace")
    if os.environ.get("MRVERIFY_CERTIFY_FUZZ_LOG"):      # a directory: keep every design tried
        log = Path(os.environ["MRVERIFY_CERTIFY_FUZZ_LOG"])
        log.mkdir(parents=True, exist_ok=True)
        (log / f"{COUNTS['examples']:04d}-{code}.toml").write_bytes(raw)
    assert code in (0, 1, 2), f"certify exit {code}: {err[-1500:]}\n--- design ---\n{design}"
    assert "Traceback" not in err
    assert check != 4, f"check of its certificate: exit 4: {check_err[-1500:]}\n--- design ---\n{design}"


@settings(max_examples=20, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                 HealthCheck.function_scoped_fixture])
@given(raw=designs(FAST_TREES))
def test_certify_fuzz_never_internal_error(raw, capsys):
    _check(raw, BUDGET_SECONDS, capsys)


@pytest.mark.slow
@settings(max_examples=int(os.environ.get("MRVERIFY_CERTIFY_FUZZ_EXAMPLES", "200")), deadline=None,
          database=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                                HealthCheck.function_scoped_fixture])
@given(raw=designs(TREES))
def test_certify_fuzz_slow_never_internal_error(raw, capsys):
    _check(raw, SLOW_BUDGET_SECONDS, capsys)


def test_constant_barrier_is_not_an_internal_error(capsys):
    """``h_x = 0.5`` on the pendulum (a kept x variable in Assumption 2) was exit 4: a sympy
    ``GeneratorsNeeded`` from ``sympy.Poly`` of a constant, on both sides (the domain decision
    of the generator and of the checker). A constant barrier now leaves D trusted."""
    text = (ROOT / "examples" / "assumption2" / "pendulum.toml").read_text()
    assert "\n[sets]\n" in text and "\nh_x" not in text
    raw = text.replace("\n[sets]\n", '\n[sets]\nh_x = "0.5"\n', 1).encode()
    code, err, check, check_err = certify_code(raw, BUDGET_SECONDS, capsys)
    assert code in (0, 1, 2), err
    assert check in (0, 1), check_err
