"""Trajectory files: CSV and npz chosen by extension, the same numbers in both, atomic writes."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mrverify.control.low_level.cbf_qp import CbfQp
from mrverify.errors import BadInput
from mrverify.loop import trajectory as trajectory_module
from mrverify.loop.hybrid import simulate
from mrverify.loop.trajectory import csv_columns, read_table, trajectory_format
from tests.loop._doubles import FixedPlanner, example

EX1 = example("example1.toml")


@pytest.fixture(scope="module")
def traj():
    return simulate(EX1, FixedPlanner(0.5, lambda k: 0.3 * (-1) ** k), CbfQp.from_design(EX1),
                    duration=1.2)


@pytest.mark.parametrize("name", ["run.csv", "run.npz", "RUN.CSV", "dir.v1/run.npz"])
def test_save_dispatches_on_the_extension_and_both_formats_hold_the_same_floats(traj, tmp_path,
                                                                                name):
    path = tmp_path / name
    assert traj.save(path, EX1) == path
    columns, table = read_table(path)
    ref_columns, ref = traj.table(EX1)
    assert columns == ref_columns == csv_columns(EX1)
    assert table.shape == (1200, 13)
    assert np.array_equal(table, ref)           # exact: repr round-trips, npz stores the floats
    assert np.array_equal(table[:, 3], traj.x[:, 2]) and np.array_equal(table[:, -1], traj.h_e)


def test_npz_has_one_array_per_column(traj, tmp_path):
    path = traj.save(tmp_path / "run.npz", EX1)
    with np.load(path, allow_pickle=False) as data:
        assert list(data["columns"]) == csv_columns(EX1)
        assert set(data.files) == {"columns", *csv_columns(EX1)}
        assert np.array_equal(data["theta"], traj.x[:, 2])
        assert np.array_equal(data["xbar_omega"], traj.xbar[:, 3])
        assert data["t"].dtype == np.float64 and data["t"].shape == (1200,)


def test_csv_keeps_non_finite_values_and_signed_zero(traj, tmp_path):
    h_e = np.array(traj.h_e)
    h_e[:4] = [np.nan, np.inf, -np.inf, -0.0]
    odd = dataclasses.replace(traj, h_e=h_e)
    path = odd.save(tmp_path / "odd.csv", EX1)
    assert path.read_text().splitlines()[1].endswith(",nan")
    _, table = read_table(path)
    assert np.isnan(table[0, -1]) and table[1, -1] == np.inf and table[2, -1] == -np.inf
    assert table[3, -1] == 0.0 and np.signbit(table[3, -1])


@pytest.mark.parametrize("name, got", [
    ("run.txt", "'.txt'"), ("run", "'none'"), ("run.csv.gz", "'.gz'"), ("run.parquet", "'.parquet'"),
])
def test_unknown_extension_is_bad_input_and_nothing_is_written(traj, tmp_path, name, got):
    with pytest.raises(BadInput, match=rf"trajectory file .*{name}.*: expected the extension "
                                       rf"\.csv or \.npz, got {got}"):
        traj.save(tmp_path / name, EX1)
    with pytest.raises(BadInput):
        trajectory_format(name)
    assert list(tmp_path.iterdir()) == []


def test_npz_write_is_atomic(traj, tmp_path, monkeypatch):
    target = tmp_path / "run.npz"
    target.write_bytes(b"previous")

    def failing(fh, **arrays):
        fh.write(b"PK partial")
        raise OSError("disk full")

    monkeypatch.setattr(trajectory_module.np, "savez", failing)
    with pytest.raises(OSError, match="disk full"):
        traj.save(target, EX1)
    assert target.read_bytes() == b"previous"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.npz"]


@pytest.mark.parametrize("name", ["x.csv", "x.npz"])
def test_another_design_is_refused_before_writing(traj, tmp_path, name):
    from tests.loop._doubles import EX1_TEXT, variant
    other = variant(EX1_TEXT, ('states = ["p_x", "v_x", "theta", "omega"]',
                               'states = ["p", "v_x", "theta", "omega"]'))
    with pytest.raises(ValueError, match="has states"):
        traj.save(tmp_path / name, other)
    assert list(tmp_path.iterdir()) == []


def test_npz_refuses_a_column_named_columns(tmp_path):
    from tests.loop._doubles import EX1_TEXT, variant
    design = variant(EX1_TEXT, ('states = ["p_x", "v_x", "theta", "omega"]',
                                'states = ["columns", "v_x", "theta", "omega"]'))
    traj = simulate(design, FixedPlanner(0.5, 0.0), None, duration=0.01)
    with pytest.raises(ValueError, match="column named 'columns'"):
        traj.save(tmp_path / "x.npz", design)
    assert list(tmp_path.iterdir()) == []
    assert read_table(traj.save(tmp_path / "x.csv", design))[0][1] == "columns"
