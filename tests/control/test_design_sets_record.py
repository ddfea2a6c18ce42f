"""One record of the discrete model: DesignSets holds it, MpcSets takes its arrays as they are."""

from __future__ import annotations

import dataclasses

import pytest

from mrverify.control.planner.mpc_sets import MpcSets
from mrverify.tube.discretise import DiscreteModel
from mrverify.tube.sets_for_design import DesignSets, compute_sets


def test_design_sets_hold_the_model_once(ex1):
    ds = compute_sets(ex1)
    model_fields = {f.name for f in dataclasses.fields(DiscreteModel)}
    own = {f.name for f in dataclasses.fields(DesignSets)}
    assert own.isdisjoint(model_fields) and "model" in own
    assert isinstance(ds.model, DiscreteModel)
    for name in model_fields:                       # read through, the same objects
        assert getattr(ds, name) is getattr(ds.model, name)
    assert ds.period == ds.model.period == 0.5 and ds.spectral_radius == ds.model.spectral_radius
    with pytest.raises(AttributeError, match="no attribute 'A_KK'"):
        _ = ds.A_KK


def test_mpc_sets_share_the_model_arrays(ex1):
    ds = compute_sets(ex1)
    s = MpcSets.from_design_sets(ds)
    assert s.A_K is ds.model.A_K and s.B_K is ds.model.B_K and s.K is ds.model.K
    assert s.state_rows is ds.state_rows and s.horizon == ds.horizon == 10
