"""Branch and bound on several processes gives the same tree as on one."""

from __future__ import annotations

from mrverify.certify.assumption2.bnb import Budget, branch_and_bound
from mrverify.certify.assumption2.condition import derive_condition
from mrverify.design import load_design

from .conftest import DESIGNS


def test_same_tree_for_one_and_two_workers():
    cond = derive_condition(load_design(DESIGNS / "di-zero.toml"))
    one = branch_and_bound(cond, Budget(boxes=2_000, seconds=600), workers=1)
    two = branch_and_bound(cond, Budget(boxes=2_000, seconds=600), workers=2)
    assert one.nodes == two.nodes and one.counts == two.counts
    assert one.counts["open"] > 0 and one.witness is None


def test_same_tree_on_a_local_dask_cluster():
    import pytest

    pytest.importorskip("distributed")
    cond = derive_condition(load_design(DESIGNS / "di-zero.toml"))
    one = branch_and_bound(cond, Budget(boxes=2_000, seconds=600), workers=1)
    dask = branch_and_bound(cond, Budget(boxes=2_000, seconds=600), dask="local:2")
    assert one.nodes == dask.nodes and one.counts == dask.counts


def test_checker_leaves_on_two_workers(di):
    import copy

    from mrverify.check.claims.assumption_2 import check as _check

    from .outcome import outcome

    check = outcome(_check)

    design, claim = di("pendulum")
    no_sos = copy.deepcopy(claim)
    del no_sos["evidence"]["sos"]
    assert check(no_sos, design, workers=2) == check(no_sos, design)
    assert check(no_sos, design, workers=2)[0]
    tree = no_sos["evidence"]["tree"]
    last_u = max(i for i, n in enumerate(tree) if n.get("leaf") == "u")
    tree[last_u]["u"] = ["1000000"]           # a <= 0 on that box: a u far below -psi
    ok, msg = check(no_sos, design, workers=2)
    assert not ok and msg.startswith(f"tree node {last_u} (u)")
