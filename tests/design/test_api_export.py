"""``mrverify sets --export``: .mat (MPT3 layout) and .json round trips; designs reading a set."""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from scipy.io import loadmat

from mrverify.cli import main
from mrverify.commands.sets_export import export_tables
from mrverify.design import load_design
from mrverify.tube.sets_for_design import compute_sets

ROOT = Path(__file__).resolve().parents[2]
DI = ROOT / "examples" / "double-integrator" / "double-integrator.toml"
ACC = ROOT / "examples" / "acc" / "acc.toml"


@pytest.fixture(scope="module")
def di_sets():
    return compute_sets(load_design(DI))


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    assert main(["-q", "sets", str(DI), "--export", str(out / "sets.mat"), "-o", str(out / "s.json")]) == 0
    assert main(["-q", "sets", str(DI), "--export", str(out / "sets.json"), "-o", str(out / "s2.json")]) == 0
    return out


def _hs(entry):
    return np.asarray(entry["A"], dtype=float), np.asarray(entry["b"], dtype=float).ravel()


def test_mat_file_read_back_by_loadmat_gives_the_same_sets(exported, di_sets):
    want = export_tables(di_sets)
    mat = loadmat(exported / "sets.mat", simplify_cells=True)
    assert mat["schema"] == "mrverify-sets/1" and list(mat["states"]) == ["p", "v"]
    raw = loadmat(exported / "sets.mat")
    shape = lambda entry: np.asarray(entry[0, 0]["A"]).shape  # noqa: E731
    assert shape(raw["V_tightened"][0, 0]) == (2, 1) and shape(raw["E"][3, 0]) == want["E"][3]["A"].shape
    assert raw["S_e_bar"][0, 0]["b"].shape == (8, 1)         # b a column, as Polyhedron wants it
    for key in ("S_e_bar", "X_F"):
        for got, exp in zip(_hs(mat[key]), _hs(want[key]), strict=True):
            np.testing.assert_array_equal(got, exp)
    for key in ("E", "X_tightened", "V_tightened"):
        assert len(mat[key]) == di_sets.horizon + 1
        for k in range(di_sets.horizon + 1):
            for got, exp in zip(_hs(mat[key][k]), _hs(want[key][k]), strict=True):
                np.testing.assert_array_equal(got.reshape(exp.shape), exp)


def test_json_export_equals_the_mat_export(exported):
    js = json.loads((exported / "sets.json").read_text())
    mat = loadmat(exported / "sets.mat", simplify_cells=True)
    assert js["X_F_status"] == "converged" and len(js["E"]) == 9
    for key in ("S_e_bar", "X_F"):
        for a, b in zip(_hs(js[key]), _hs(mat[key]), strict=True):
            np.testing.assert_array_equal(a, b)
    for k in range(9):
        for a, b in zip(_hs(js["E"][k]), _hs(mat["E"][k]), strict=True):
            np.testing.assert_array_equal(a, b)


def test_exported_E_k_are_outer(di_sets):
    """E_1 = W: each row's bound is at least W's support; axis supports bound the float tube's."""
    E = export_tables(di_sets)["E"]
    A1, b1 = _hs(E[1])
    WA, Wb = np.asarray(di_sets.W.A), np.asarray(di_sets.W.b)
    for a, beta in zip(WA, Wb, strict=True):        # W's own facets: the exported bound is >= b_i
        row = np.flatnonzero(np.all(np.abs(A1 - a / np.linalg.norm(a)) < 1e-15, axis=1))[0]
        assert b1[row] >= beta / np.linalg.norm(a)
    assert np.all(b1 <= np.array([di_sets.W.support(a) for a in A1]) * (1 + 1e-9))
    table = di_sets.tube_table()
    pos = np.array(table["state_support_pos"])
    for k in range(1, di_sets.horizon + 1):
        A, b = _hs(E[k])
        for i in range(2):
            row = np.flatnonzero(np.all(A == np.eye(2)[i], axis=1))[0]
            assert pos[k, i] <= b[row] <= pos[k, i] * (1 + 1e-9)
    assert np.all(_hs(E[0])[1] == 0)                           # E_0 = {0}


@pytest.mark.parametrize("ext", [".json", ".mat"])
def test_a_design_reading_a_set_from_the_file_gets_it_exactly(exported, ext, tmp_path):
    text = DI.read_text().replace(
        "X_d = { lower = [-5.0, -2.0], upper = [5.0, 2.0] }",
        f'X_d = {{ file = "{exported / ("sets" + ext)}", set = "X_F" }}')
    design_path = tmp_path / "di-xf.toml"
    design_path.write_text(text)
    design = load_design(design_path)
    A, b = _hs(json.loads((exported / "sets.json").read_text())["X_F"])
    np.testing.assert_array_equal(design.X_d.A, A)
    np.testing.assert_array_equal(design.X_d.b, b)
    assert all(Fraction(float(x)) == Fraction(y) for x, y in zip(design.X_d.b, b, strict=True))


def test_relative_set_file_and_indexed_entry(exported, tmp_path):
    (tmp_path / "sets.json").write_bytes((exported / "sets.json").read_bytes())
    text = DI.read_text().replace("X_c = { lower = [-6.0, -3.0], upper = [6.0, 3.0] }",
                                  'X_c = { file = "sets.json", set = "X_tightened/0" }')
    (tmp_path / "d.toml").write_text(text)
    design = load_design(tmp_path / "d.toml")
    A, b = _hs(json.loads((exported / "sets.json").read_text())["X_tightened"][0])
    np.testing.assert_array_equal(design.X_c.A, A)
    np.testing.assert_array_equal(design.X_c.b, b)


@pytest.mark.parametrize("value, match", [
    ('{ file = "missing.json", set = "X_F" }', "sets.X_d.file: expected cannot be read"),
    ('{ file = "sets.txt", set = "X_F" }', "expected a .json or .mat file"),
    ('{ file = "sets.json", set = "Y" }', "expected S_e_bar, X_F, E/k"),
    ('{ file = "sets.json", set = "E/99" }', "E has 9 entries; no entry 99"),
    ('{ file = "sets.json", set = "V_tightened/0" }', "expected A with 2 columns"),
    ('{ file = "sets.json", set = "X_F", extra = 1 }', "extra"),
    ('{ file = "bad.json", set = "X_F" }', "mrverify-sets/1"),
])
def test_bad_set_file_is_exit_2_naming_the_key(exported, tmp_path, capsys, value, match):
    (tmp_path / "sets.json").write_bytes((exported / "sets.json").read_bytes())
    (tmp_path / "sets.txt").write_text("x")
    (tmp_path / "bad.json").write_text('{"schema": "other"}')
    text = DI.read_text().replace("X_d = { lower = [-5.0, -2.0], upper = [5.0, 2.0] }", f"X_d = {value}")
    (tmp_path / "d.toml").write_text(text)
    assert main(["sets", str(tmp_path / "d.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "sets.X_d" in err and match.split(": expected ")[-1] in err


@pytest.mark.parametrize("name", ["sets.txt", "sets"])
def test_export_needs_mat_or_json_and_writes_nothing(tmp_path, capsys, name):
    assert main(["sets", str(DI), "--export", str(tmp_path / name), "-o", str(tmp_path / "o.json")]) == 2
    assert "expected a file ending in .mat or .json" in capsys.readouterr().err
    assert not (tmp_path / "o.json").exists() and not (tmp_path / name).exists()


def test_acc_export_has_no_bounded_box_but_every_set(tmp_path):
    """The ACC's X_d bounds dv only; E_k stay bounded by the template (axes included)."""
    assert main(["-q", "sets", str(ACC), "--export", str(tmp_path / "acc.json"), "-o", str(tmp_path / "o.json")]) == 0
    js = json.loads((tmp_path / "acc.json").read_text())
    assert len(js["E"]) == 21 and js["X_F"] is not None
    A, b = _hs(js["E"][20])
    assert A.shape[1] == 2 and np.all(b[:2] > 0)


def test_exported_S_e_bar_given_back_reproduces_the_tube(exported, di_sets, tmp_path):
    """S_e_outer kind 'given' read from the export: the same S_e_bar, hence the same tube."""
    text = DI.read_text().replace(
        'kind = "polytope"\nfacets = 8',
        f'kind = "given"\nset = {{ file = "{exported / "sets.mat"}", set = "S_e_bar" }}')
    (tmp_path / "given.toml").write_text(text)
    again = compute_sets(load_design(tmp_path / "given.toml"))
    np.testing.assert_array_equal(again.S_e_outer.A, di_sets.S_e_outer.A)
    np.testing.assert_array_equal(again.S_e_outer.b, di_sets.S_e_outer.b)
    assert again.tube_table() == di_sets.tube_table()
