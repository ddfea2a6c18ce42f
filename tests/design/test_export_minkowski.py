"""``mrverify sets --export FILE --export-minkowski``: E_k as exact Minkowski sums, on request."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from mrverify.cli import main
from mrverify.design import load_design
from mrverify.tube.sets_for_design import compute_sets
from mrverify.tube.tube import tube_support

ROOT = Path(__file__).resolve().parents[2]
DI = ROOT / "examples" / "double-integrator" / "double-integrator.toml"
EXACT = ROOT / "examples" / "segway" / "example2-exact.toml"


def _hs(entry):
    return np.asarray(entry["A"], dtype=float), np.asarray(entry["b"], dtype=float).ravel()


def _lp_max(A, b, c) -> float:
    res = linprog(-np.asarray(c), A_ub=A, b_ub=b, bounds=[(None, None)] * A.shape[1],
                  method="highs")
    assert res.status == 0
    return -res.fun


def test_minkowski_export_is_E_k_itself_and_inside_the_template_one(tmp_path):
    ds = compute_sets(load_design(DI))
    for flag, name in (([], "t.json"), (["--export-minkowski"], "m.json")):
        assert main(["-q", "sets", str(DI), "--export", str(tmp_path / name), *flag,
                     "-o", str(tmp_path / ("o" + name))]) == 0
    template = json.loads((tmp_path / "t.json").read_text())["E"]
    mink = json.loads((tmp_path / "m.json").read_text())["E"]
    assert len(mink) == len(template) == ds.horizon + 1
    for k in range(1, ds.horizon + 1):
        A, b = _hs(mink[k])
        T, t = _hs(template[k])
        # each facet of the exported set supports E_k: b_i = h(E_k, a_i) up to outward rounding
        h = tube_support(ds.A_K, ds.W, A, ds.horizon)[k]
        assert np.all(b >= h - 1e-12) and np.all(b <= h + 1e-9 * (1 + np.abs(h)))
        # and the set is no larger than E_k along the template directions
        ht = tube_support(ds.A_K, ds.W, T, ds.horizon)[k]
        for c, hc, tc in zip(T, ht, t, strict=True):
            assert _lp_max(A, b, c) <= hc + 1e-9 * (1 + abs(hc)) <= tc + 2e-9 * (1 + abs(tc))


@pytest.mark.parametrize("argv, match", [
    (["sets", str(EXACT), "--export", "{d}/x.json", "--export-minkowski"], "polytopic S_e_outer"),
    (["sets", str(DI), "--export-minkowski"], "with --export"),
])
def test_minkowski_export_refusals_exit_2_write_nothing(tmp_path, capsys, argv, match):
    argv = [a.format(d=tmp_path) for a in argv] + ["-o", str(tmp_path / "o.json")]
    assert main(argv) == 2
    assert match in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
