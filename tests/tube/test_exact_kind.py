"""``[sets.S_e_outer] kind = "exact"``: the tube uses the ellipsoid S_e's own support.

Every tightened bound lies between the exact ellipsoidal support (computed here
independently, in arb from the float A_K) and the box's; on the paper's Example 2
the terminal set, empty with the box, exists with the ellipsoid (README, "Exact error set").
"""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from flint import arb, fmpq, fmpq_mat

from mrverify.design import load_design, load_design_bytes
from mrverify.design.errors import DesignError
from mrverify.sets import Ellipsoid, Polytope
from mrverify.tube.sections import tube_sections
from mrverify.tube.sets_for_design import compute_sets
from mrverify.tube.tube import tube_support

SEGWAY = Path(__file__).resolve().parents[2] / "examples" / "segway"


def _q(x: float) -> fmpq:
    f = Fraction(float(x))
    return fmpq(f.numerator, f.denominator)


def _exact_tube(A_K: np.ndarray, Q_e: np.ndarray, C: np.ndarray, N: int) -> np.ndarray:
    """Enclosures [lo, hi] of Σ_{j<k} sqrt(c' A^j Q^{-1} A^j' c) with A = A_K exactly as stored."""
    n = A_K.shape[0]
    A = fmpq_mat(n, n, [_q(v) for v in A_K.ravel()])
    Qi = fmpq_mat(n, n, [_q(v) for v in Q_e.ravel()]).inv()
    out = np.zeros((N + 1, C.shape[0], 2))
    for i, c in enumerate(C):
        v = fmpq_mat(n, 1, [_q(x) for x in c])
        total = arb(0)
        for k in range(1, N + 1):
            quad = (v.transpose() * Qi * v)[0, 0]
            total += arb(quad).sqrt()
            out[k, i] = [float(total.lower()), float(total.upper())]
            v = A.transpose() * v
    return out


@pytest.fixture(scope="module")
def example2():
    box = compute_sets(load_design(SEGWAY / "example2.toml"))
    exact = compute_sets(load_design(SEGWAY / "example2-exact.toml"))
    return box, exact


def test_exact_kind_uses_the_ellipsoid(example2):
    box, exact = example2
    assert isinstance(exact.W, Ellipsoid) and isinstance(box.W, Polytope)
    # S_e_bar is still reported (the bounding box), but the tube does not use it
    np.testing.assert_array_equal(np.asarray(exact.S_e_outer.b), np.asarray(box.S_e_outer.b))


def test_every_tightened_bound_lies_between_the_exact_support_and_the_box(example2):
    box, exact = example2
    Q_e = np.asarray(exact.design.S_e.Q_e, float)
    N = exact.horizon
    for rows, hs_exact, hs_box in ((exact.state_rows, exact.state_support, box.state_support),
                                   (exact.input_rows @ exact.K, exact.input_support,
                                    box.input_support)):
        ref = _exact_tube(np.asarray(exact.A_K), Q_e, np.asarray(rows, float), N)
        assert np.all(hs_exact >= ref[..., 1])                  # sound: at least the exact value
        assert np.all(hs_exact <= ref[..., 1] * (1 + 1e-9) + 1e-12)   # and tight
        assert np.all(hs_exact <= hs_box)                       # at most the box's
    # what it buys after N steps: along theta 0.3712 instead of 0.4401 (the box is 18.6 % larger),
    # along the input 4.878 instead of 6.990 (43.3 % larger)
    assert exact.state_support[N, 0] == pytest.approx(0.37122, abs=5e-6)
    assert box.state_support[N, 0] == pytest.approx(0.44013, abs=5e-6)
    assert exact.input_support[N, 0] == pytest.approx(4.87815, abs=5e-5)
    assert box.input_support[N, 0] == pytest.approx(6.98989, abs=5e-5)


def test_example2_terminal_set_empty_with_the_box_exists_with_the_ellipsoid(example2):
    box, exact = example2
    assert box.terminal_rows is None and box.terminal_status == "empty"
    assert exact.terminal_status == "converged" and exact.terminal_rows.shape == (30, 4)
    assert exact.terminal.iterations == 13
    assert exact.feasible
    # h(F_400, e_theta), the minimal RPI set's half-width along theta (README): 0.630 < 0.78
    theta = [0.0, 0.0, 1.0, 0.0]
    assert tube_support(exact.A_K, exact.W, theta, 400)[-1, 0] == pytest.approx(0.6302, abs=5e-5)
    assert tube_support(box.A_K, box.W, theta, 400)[-1, 0] == pytest.approx(0.7900, abs=5e-5)


def test_the_loader_refuses_exact_without_an_ellipsoid():
    text = (SEGWAY / "example2-exact.toml").read_text()
    bad = text.replace('ellipsoid = { semi_axes = [0.2, 0.1, 0.05, 0.01] }',
                       'h = "1 - e_p_x**2 - e_v_x**2 - e_theta**2 - e_omega**2"')
    assert bad != text
    with pytest.raises(DesignError, match="S_e_outer"):
        load_design_bytes(bad.encode(), "bad.toml")


def _area(V: np.ndarray) -> float:
    x, y = V[:, 0], V[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def test_planar_sections_of_the_exact_tube_lie_inside_the_box_ones(example2):
    """The figure's polygons (examples/segway/figure_exact_tube.py): E_N on (theta, omega)."""
    box, exact = example2
    Pb, Pe = (tube_sections(ds.A_K, ds.W, ds.horizon, (2, 3)) for ds in (box, exact))
    t = 2 * np.pi * np.arange(64) / 64
    U = np.c_[np.cos(t), np.sin(t)]
    hb = np.max(Pb[-1] @ U.T, axis=0)                  # the box polygon's own supports
    assert np.all(Pe[-1] @ U.T <= hb + 1e-12)          # every exact vertex inside it
    # outer: each polygon contains the projection's supports along its directions
    C = np.zeros((64, 4))
    C[:, 2:] = U
    h = tube_support(exact.A_K, exact.W, C, exact.horizon)[-1]
    assert np.all(np.max(Pe[-1] @ U.T, axis=0) >= h - 1e-12)
    assert _area(Pb[-1]) / _area(Pe[-1]) == pytest.approx(1.629, abs=5e-3)


def test_sections_figure_is_written(example2, tmp_path):
    from mrverify import plots

    secs = {label: tube_sections(ds.A_K, ds.W, ds.horizon, (2, 3))
            for label, ds in zip(("box", "exact"), example2, strict=True)}
    out = plots.tube_sections_figure(secs, ("theta", "omega"), tmp_path / "t.png",
                                     bounds={"theta": 0.78})
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000


def test_sets_command_says_the_box_is_not_used(capsys):
    from mrverify.cli import main

    assert main(["sets", str(SEGWAY / "example2-exact.toml")]) == 0
    out = capsys.readouterr().out
    assert "S_e_bar: exact with 8 facets (its bounding box, not used" in out
    assert "terminal set X_F: converged after 13 iterations, 30 facets" in out
