"""Mutated certificates never crash the checker: each gives a report (exit 1 or 3) or bad input."""

from __future__ import annotations

import copy

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mrverify.check import CheckInputError, check_certificate
from mrverify.format import dumps
from tests.check import _certs

RATIONALS = st.one_of(
    st.integers(-5, 5).map(str),
    st.tuples(st.integers(-50, 50), st.integers(1, 20)).map(lambda t: f"{t[0]}/{t[1]}"),
)


def leaves(obj, path=()):
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from leaves(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from leaves(v, path + (i,))
    else:
        yield path


def set_at(obj, path, value):
    for p in path[:-1]:
        obj = obj[p]
    obj[path[-1]] = value


def drop_at(obj, path):
    for p in path[:-1]:
        obj = obj[p]
    if isinstance(obj, list):
        obj.pop(path[-1])
    else:
        del obj[path[-1]]


MUTATION = st.tuples(st.sampled_from(["set", "drop", "int"]), st.integers(0, 10_000), RATIONALS)


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(mutations=st.lists(MUTATION, min_size=1, max_size=3))
def test_mutations_never_crash(tmp_path_factory, mutations):
    tmp = tmp_path_factory.mktemp("fuzz")
    design = _certs.copy_design(tmp)
    cert = _certs.integrator(design)
    bad = copy.deepcopy(cert)
    for kind, index, value in mutations:
        paths = [p for p in leaves(bad) if p and p[0] not in ("design",)]
        if not paths:
            break
        path = paths[index % len(paths)]
        if kind == "drop":
            drop_at(bad, path)
        elif kind == "int":
            set_at(bad, path, index % 7)
        else:
            set_at(bad, path, value)
    path = tmp / "c.json"
    path.write_text(dumps(bad))
    try:
        report = check_certificate(path)
    except CheckInputError:
        return
    assert report.exit_code in (0, 1, 3)
    if report.exit_code != 3:
        assert report.rejected is None and all(r.verdict.ok for r in report.results)
