"""What the tool says about the paper's own Segway examples (README, 'Findings')."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from mrverify.design import load_design
from mrverify.design.schema import GainSpec, OuterBoundSpec
from mrverify.tube.sets_for_design import compute_sets

SEGWAY = Path(__file__).resolve().parents[2] / "examples" / "segway"


def test_paper_K_read_literally_is_unstable():
    """The paper prints K = [0, -7.3989, -10.435, -3.7039] with A_bar + B_bar K."""
    design = load_design(SEGWAY / "example1.toml")
    literal = dataclasses.replace(design, gain=GainSpec(-np.asarray(design.gain.K), "literal"))
    ds = compute_sets(literal, horizon=2)
    assert ds.spectral_radius == pytest.approx(7.963, abs=0.005)  # 7.929 with B of the code
    assert ds.terminal.status != "converged"
    assert compute_sets(design, horizon=2).spectral_radius == pytest.approx(1.0, abs=1e-12)


def test_example1_terminal_set_is_a_cylinder_along_position():
    ds = compute_sets(load_design(SEGWAY / "example1.toml"))
    assert ds.terminal.status == "converged" and not ds.terminal.bounded
    assert "p_x" in ds.terminal.reason
    A = np.asarray(ds.terminal.set.A)
    assert np.all(A[:, 0] == 0)
    assert ds.terminal_rows is not None


@pytest.mark.parametrize("name", ["example1.toml", "example2.toml"])
def test_published_code_terminal_set_is_provably_empty(name):
    ds = compute_sets(load_design(SEGWAY / "published-code" / name))
    assert ds.terminal.status == "empty" and ds.terminal.set is None
    assert "λ = 1" in ds.terminal.reason
    assert ds.terminal_rows is None


def test_example2_needs_a_finer_outer_bound_for_a_terminal_set():
    design = load_design(SEGWAY / "example2.toml")
    box = compute_sets(design)
    assert box.terminal.status == "empty"
    assert "exact arithmetic" in box.terminal.reason
    fine = compute_sets(dataclasses.replace(design, S_e_outer=OuterBoundSpec("polytope", 64)))
    assert fine.terminal.status == "converged" and not fine.terminal.bounded
    # the finer S_e_bar gives a smaller tube everywhere
    assert np.all(fine.state_support <= box.state_support + 1e-12)
