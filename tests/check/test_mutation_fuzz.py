"""Mutation fuzzing of shipped certificates against a meaning oracle.

Hypothesis picks a shipped certificate (small ones, one with bisection trees), applies one
mutation -- of a number (a tiny rational change, a sign flip, zero, a huge value, the same
value written otherwise), a string, the structure (drop, duplicate or reorder keys and list
items, change a type) or the claim graph (statuses, ``depends_on``, ``trusted``) -- writes the
mutant (design path made absolute) and runs :func:`mrverify.check.check_certificate` in
process under a time budget. The oracle:

* never an exception other than :class:`CheckInputError` (exit 2), never over the budget;
* exit 2 or 3 is always acceptable;
* an accepted mutant (exit 0 or 1) must be one whose meaning provably stays the same
  (``SAME``: only informative fields, a reordering the format does not give a meaning to,
  the same rational written otherwise, or a hint the checker re-verifies and whose claim
  statement is unchanged -- a leaf's ``u``, a plan, a bound's value, a witness point...; the
  exit code must then be the original's) or weaker (``WEAKER``: a status weakened to
  inconclusive, a dependency added or dropped, an item added to ``trusted``, a redundant part
  of the evidence dropped; the exit code may go from 0 to 1, never from 1 to 0).
  Any other acceptance -- a derived ``data`` entry changed, a status raised, a tree's split
  or box moved, an exact multiplier or Q_e^-1 entry changed, a text the checker compares --
  fails the test.

The default test runs 200 examples (derandomized); ``test_mutation_fuzz_long`` (``-m slow``)
runs 2,000 over a larger set of certificates, pendulum's 8,000-node tree included.
"""

from __future__ import annotations

import copy
import json
import random
import signal
from fractions import Fraction
from functools import cache
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st

import mrverify
from mrverify.check import CheckInputError, check_certificate
from tests.check._certs import baseline

ROOT = Path(mrverify.__file__).resolve().parents[1]
CERTS = ROOT / "certificates"

#: Small certificates (each checks in well under a second); di-positive-bounded has trees
#: for assumption_2 and sampled_data, di-negative a segment witness.
FAST = ("scalar", "double-integrator", "di-negative", "first-order-lag", "di-positive-bounded")
LONG = FAST + ("di-positive", "di-negative-bounded", "scalar-unstable", "pendulum")
#: CPU seconds one check of a mutant may take (the long run's pendulum certificate is 2 MB).
BUDGET = 10.0
BUDGET_LONG = 60.0

CLAIM_IDS = ["constraint_sets", "S_e_outer", "tube", "terminal_set_rpi", "assumption_1",
             "assumption_2", "assumption_3", "mpc_initial_feasibility", "property_3",
             "property_4", "sampled_data", "theorem_1", "theorem_1_sampled_data",
             "assumption_2_envelope"]

#: Keys whose content the checker does not rely on (SPEC.md: informative).
INFORMATIVE = {"seconds", "method", "created", "solvers", "statement", "counts", "float_minimum",
               "open_region", "attained", "reason", "resolution", "steps", "dropped", "tool"}
#: Parts of the evidence that may be dropped when the rest still proves the stated status.
REDUNDANT = {"sos", "tree", "domain", "at_rest_witness", "mu", "refuted", "counts",
             "float_minimum", "open_region", "attained", "resolution", "steps"}
#: Hints with slack: the checker re-verifies them and the claim's statement does not depend
#: on their value (another valid hint proves the same statement).
HINTS = {"u", "gain", "mu", "inputs", "z", "z0", "z1", "point", "w_plus", "w_minus", "e_plus", "e_minus",
         "lambda", "l", "value", "support", "lipschitz_f", "lipschitz_g", "jacobian_f",
         "jacobian_g", "splits", "ellipsoid_support", "w", "M", "L", "nu", "delta", "u_max",
         "cells", "pieces", "trig_box", "enclosure", "failing_facet", "refuted"}
#: Stated objects (SPEC.md, data): a claim is about the stated one, so a changed one that
#: every claim still verifies is another true certificate; A_K is an enclosure (a hint).
STATED_DATA = {"X_F", "S_e_outer", "A_K"}
#: Lists whose order carries no meaning in the format.
UNORDERED = {"claims", "depends_on", "trusted", "solvers", "directions", "open_region", "steps",
             "dropped", "denominators", "lambda", "rows"}


class OverBudget(BaseException):
    """The checker ran longer than its budget (a BaseException: no checker code catches it)."""


# ------------------------------------------------------------------ certificates
@cache
def _text(name: str) -> str:
    return (CERTS / f"{name}.json").read_text(encoding="utf-8")


@cache
def original(name: str) -> dict:
    cert = json.loads(_text(name))
    cert["design"]["path"] = str((ROOT / cert["design"]["path"]).resolve())
    return cert




def usable(names) -> tuple[str, ...]:
    return tuple(n for n in names if (CERTS / f"{n}.json").exists() and baseline(n) in (0, 1))


def _walk(obj, path=()):
    yield path, obj
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _walk(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _walk(v, path + (i,))


@cache
def paths(name: str) -> dict[str, list[tuple]]:
    """Paths of the certificate by what they hold (leaves by type, lists, dicts)."""
    out: dict[str, list[tuple]] = {"rational": [], "int": [], "float": [], "str": [], "leaf": [],
                                   "list": [], "dict": [], "keyed": []}
    for p, v in _walk(original(name)):
        if isinstance(v, dict):
            out["dict"].append(p)
            out["keyed"] += [p + (k,) for k in v]
        elif isinstance(v, list):
            out["list"].append(p)
        else:
            out["leaf"].append(p)
            if isinstance(v, bool) or v is None:
                continue
            if isinstance(v, str):
                out["rational" if _is_rational(v) else "str"].append(p)
            elif isinstance(v, int):
                out["int"].append(p)
            else:
                out["float"].append(p)
    return out


def _is_rational(s: str) -> bool:
    import re
    return re.fullmatch(r"-?[0-9]+(/[1-9][0-9]*)?", s) is not None


def get(obj, path):
    for p in path:
        obj = obj[p]
    return obj


def put(obj, path, value):
    get(obj, path[:-1])[path[-1]] = value


def _keys(path) -> list[str]:
    return [p for p in path if isinstance(p, str)]


def _claim_of(cert, path):
    if len(path) >= 2 and path[0] == "claims":
        return cert["claims"][path[1]]
    return None


# ------------------------------------------------------------------ mutations
def _q(s: str) -> Fraction:
    return Fraction(s)


def _text_of(x: Fraction) -> str:
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


NUMBER_KINDS = ("tiny", "sign", "zero", "huge", "equal")


def mutate(cert: dict, name: str, draw) -> tuple[str, tuple, dict]:
    """Apply one drawn mutation to ``cert`` (in place); returns (kind, path, facts)."""
    P = paths(name)
    kind = draw(st.sampled_from(
        ["rational"] * 6 + ["int", "float", "str", "type", "drop", "dup", "undup", "shuffle",
         "reorder_keys", "reorder_claims", "status", "dep_add", "dep_drop", "trusted_add",
         "remaining"]))
    facts: dict = {}
    if kind == "rational":
        path = draw(st.sampled_from(P["rational"]))
        old = _q(get(cert, path))
        how = draw(st.sampled_from(NUMBER_KINDS))
        facts["how"] = how
        if how == "tiny":
            step = Fraction(draw(st.sampled_from([-1, 1])), 10 ** draw(st.integers(1, 40)))
            new = _text_of(old + step)
        elif how == "sign":
            new = _text_of(-old)
        elif how == "zero":
            new = "0"
        elif how == "huge":
            new = draw(st.sampled_from(["1" + "0" * 60, "-1" + "0" * 60, "1/1" + "0" * 60,
                                        "9" * 4000]))
        else:
            k = draw(st.integers(2, 7))
            new = f"{old.numerator * k}/{old.denominator * k}"
            if old == 0:
                new = draw(st.sampled_from(["-0", "00", "0/3"]))
        put(cert, path, new)
        return "rational", path, facts
    if kind == "int":
        if not P["int"]:
            return "noop", (), facts
        path = draw(st.sampled_from(P["int"]))
        old = get(cert, path)
        put(cert, path, draw(st.sampled_from([old + 1, old - 1, 0, -1, 10 ** 12, 2 ** 64])))
        return "int", path, facts
    if kind == "float":
        path = draw(st.sampled_from(P["float"] or P["int"]))
        put(cert, path, draw(st.sampled_from([0.0, 1.5, 1e300, -1.0, 3])))
        return "float", path, facts
    if kind == "str":
        path = draw(st.sampled_from(P["str"]))
        old = get(cert, path)
        put(cert, path, draw(st.sampled_from([old + "x", "", "1", old.upper(), old[::-1], " " + old])))
        return "str", path, facts
    if kind == "type":
        path = draw(st.sampled_from(P["leaf"] + P["list"] + P["dict"]))
        if not path:
            return "noop", (), facts
        put(cert, path, draw(st.sampled_from([None, 0, 1.5, "1", [], {}, True, ["1"], {"a": "1"}])))
        return "type", path, facts
    if kind == "drop":
        path = draw(st.sampled_from(P["keyed"]))
        facts["value"] = get(cert, path)
        del get(cert, path[:-1])[path[-1]]
        return "drop", path, facts
    if kind in ("dup", "undup", "shuffle"):
        lists = [p for p in P["list"] if get(cert, p)]
        path = draw(st.sampled_from(lists))
        items = get(cert, path)
        i = draw(st.integers(0, len(items) - 1))
        if kind == "dup":
            items.insert(i, copy.deepcopy(items[i]))
        elif kind == "undup":
            facts["value"] = items.pop(i)
        else:
            seed = draw(st.integers(0, 2 ** 16))
            random.Random(seed).shuffle(items)
        return kind, path, facts
    if kind == "reorder_keys":
        path = draw(st.sampled_from(P["dict"]))
        d = get(cert, path)
        flipped = dict(reversed(list(d.items())))
        if path:
            put(cert, path, flipped)
        else:
            cert.clear()
            cert.update(flipped)
        return kind, path, facts
    if kind == "reorder_claims":
        random.Random(draw(st.integers(0, 2 ** 16))).shuffle(cert["claims"])
        return kind, ("claims",), facts
    i = draw(st.integers(0, len(cert["claims"]) - 1))
    c = cert["claims"][i]
    path = ("claims", i)
    if kind == "status":
        new = draw(st.sampled_from(["proved", "failed", "inconclusive"]))
        facts["old"], facts["new"] = c["status"], new
        c["status"] = new
        if draw(st.booleans()):
            c["remaining"] = "mutated: not proved" if new == "inconclusive" else None
        return kind, path + ("status",), facts
    if kind == "dep_add":
        c["depends_on"].append(draw(st.sampled_from(CLAIM_IDS)))
        return kind, path + ("depends_on",), facts
    if kind == "dep_drop":
        if not c["depends_on"]:
            return "noop", (), facts
        c["depends_on"].pop(draw(st.integers(0, len(c["depends_on"]) - 1)))
        return kind, path + ("depends_on",), facts
    if kind == "trusted_add":
        c["trusted"].append("mutated: one more thing taken on trust")
        return kind, path + ("trusted",), facts
    facts["old"] = c["remaining"]
    c["remaining"] = draw(st.sampled_from([None, "mutated remaining text", ""]))
    return "remaining", path + ("remaining",), facts


# ------------------------------------------------------------------ the oracle
def meaning(kind: str, path: tuple, facts: dict, before: dict, after: dict) -> str | None:
    """``"same"``, ``"weaker"`` or None (the mutant means something else)."""
    keys = _keys(path)
    if kind in ("reorder_keys", "reorder_claims", "noop"):
        return "same"
    if any(k in INFORMATIVE for k in keys):
        return "same"
    if keys and keys[-1] == "witness" and isinstance(get(before, path), bool):
        return "same"                                   # a leaf's informative witness flag
    if kind == "rational" and facts.get("how") == "equal":
        return "same"
    if kind == "remaining":
        return "same" if facts["old"] is not None and get(after, path) else None
    if keys and keys[-1] == "remaining" and kind == "str":
        return "same" if get(before, path) is not None and get(after, path) else None
    if kind == "status":
        if facts["new"] == facts["old"]:
            return "same"
        return "weaker" if facts["new"] == "inconclusive" else None
    if kind in ("dep_add", "dep_drop", "trusted_add"):
        return "weaker"
    if kind in ("dup", "undup", "shuffle") and keys and keys[-1] in ("trusted", "depends_on"):
        if kind == "shuffle":
            return "same"
        # one more dependency or caveat claims less; one caveat fewer claims more
        return None if (kind == "undup" and keys[-1] == "trusted") else "weaker"
    if kind == "shuffle":
        items = get(after, path)
        if keys and keys[-1] in UNORDERED:
            return "same"
        if all(isinstance(t, list) and len(t) == 2 and isinstance(t[0], list) for t in items):
            return "same"                               # polynomial terms [exponents, q]
        return None
    if kind == "drop":
        if keys[-1] in REDUNDANT or (keys[-1] == "witness" and facts["value"] is None):
            return "weaker"
        return None
    if kind in ("rational", "int", "float"):
        if keys[:1] == ["data"]:
            return "same" if len(keys) > 1 and keys[1] in STATED_DATA else None
        exact = "sos" in keys or "facets" in keys and keys[-1] in ("mu", "nu")
        if (keys[-1] in HINTS and not exact) or ("directions" in keys and keys[-1] == "multipliers"):
            return "same"
    return None


def run_budgeted(path: Path, budget: float = BUDGET):
    def alarm(signum, frame):
        raise OverBudget(f"check ran over {budget} s")

    # CPU time of this process (ITIMER_PROF), not wall time: the budget catches a checker
    # that runs away, not a machine shared with other jobs
    old = signal.signal(signal.SIGPROF, alarm)
    signal.setitimer(signal.ITIMER_PROF, budget)
    try:
        return check_certificate(path)
    except CheckInputError:
        return None
    finally:
        signal.setitimer(signal.ITIMER_PROF, 0)
        signal.signal(signal.SIGPROF, old)


def one_example(names, data, tmp: Path, budget: float = BUDGET) -> None:
    name = data.draw(st.sampled_from(names), label="certificate")
    before = original(name)
    after = copy.deepcopy(before)
    kind, path, facts = mutate(after, name, data.draw)
    note(f"{name}: {kind} at {path} {facts if kind != 'drop' else ''}")
    if kind not in ("reorder_keys", "reorder_claims") and \
            json.dumps(after, sort_keys=True) == json.dumps(before, sort_keys=True):
        return
    file = tmp / "mutant.json"
    file.write_text(json.dumps(after), encoding="utf-8")
    report = run_budgeted(file, budget)
    if report is None or report.exit_code == 3:
        return
    assert report.exit_code in (0, 1), f"exit {report.exit_code}"
    verdict = meaning(kind, path, facts, before, after)
    assert verdict is not None, (f"accepted (exit {report.exit_code}) a mutation that changes the "
                                 f"meaning: {name}: {kind} at {path}")
    if verdict == "same":
        assert report.exit_code == baseline(name), \
            f"same meaning, exit {report.exit_code} instead of {baseline(name)}: {kind} at {path}"
    else:
        assert not (baseline(name) == 1 and report.exit_code == 0), \
            f"a weaker certificate proves more: {kind} at {path}"


def _require(names):
    ok = usable(names)
    if not ok:
        pytest.skip("no shipped certificate is accepted by the live checker: regenerate the "
                    "certificates first")
    return ok


@settings(max_examples=200, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large])
@given(data=st.data())
def test_mutation_fuzz(data, tmp_path):
    one_example(_require(FAST), data, tmp_path)


@pytest.mark.slow
@settings(max_examples=2000, derandomize=True, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large])
@given(data=st.data())
def test_mutation_fuzz_long(data, tmp_path):
    one_example(_require(LONG), data, tmp_path, BUDGET_LONG)
