"""The gallery designs (issue 11) through ``sets``, ``simulate``, ``certify`` and ``check``.

Exit codes must agree: ``certify`` exits 0 exactly when ``theorem_1`` is proved, and
``check`` on that certificate exits the same. Fresh certification of the ACC and the
cart-pole (about a minute each) is ``slow``; the default run checks the emitted
certificates (``certificates/``) of all three and certifies the planar double integrator.
"""

from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from mrverify.cli import main
from mrverify.design import load_design

ROOT = Path(__file__).resolve().parents[2]
GALLERY = {
    "acc": ROOT / "examples" / "acc" / "acc.toml",
    "planar-double-integrator": ROOT / "examples" / "planar-double-integrator" / "planar-double-integrator.toml",
    "cart-pole": ROOT / "examples" / "cart-pole" / "cart-pole.toml",
}


def _sets(name: str, tmp_path: Path) -> dict:
    out = tmp_path / f"{name}-sets.json"
    assert main(["-q", "sets", str(GALLERY[name]), "-o", str(out)]) == 0
    return json.loads(out.read_text())


@pytest.mark.parametrize("name", sorted(GALLERY))
def test_sets_exit_0_with_a_proved_terminal_set(name, tmp_path):
    data = _sets(name, tmp_path)
    assert data["design"]["name"] == name
    assert data["X_F_status"] == "converged"
    assert data["spectral_radius"] < 1


def test_planar_double_integrator_sets_are_the_hand_computed_ones(tmp_path):
    """Per axis: A_bar = I + A T, B_bar = (T^2/2, T); E_1 is S_e_bar (the box of semi-axes)."""
    data = _sets("planar-double-integrator", tmp_path)
    T = 0.5
    A_bar = np.eye(4)
    A_bar[0, 2] = A_bar[1, 3] = T
    np.testing.assert_allclose(data["A_bar"], A_bar, atol=1e-14)
    np.testing.assert_allclose(data["B_bar"], [[T**2 / 2, 0], [0, T**2 / 2], [T, 0], [0, T]], atol=1e-14)
    # A_K per axis: [[7/8, 5/16], [-1/2, 1/4]]; |lambda| = sqrt(3/8)
    np.testing.assert_allclose(data["A_K"], [[7 / 8, 0, 5 / 16, 0], [0, 7 / 8, 0, 5 / 16],
                                             [-1 / 2, 0, 1 / 4, 0], [0, -1 / 2, 0, 1 / 4]], atol=1e-14)
    assert data["spectral_radius"] == pytest.approx(np.sqrt(3 / 8), abs=1e-12)
    support = np.array(data["tube"]["state_support_pos"])
    np.testing.assert_allclose(support[1], [0.05, 0.05, 0.1, 0.1], rtol=1e-12)
    # E_2 = A_K S_e_bar + S_e_bar: p: 7/8 0.05 + 5/16 0.1 + 0.05 = 0.125; v: 0.5 0.05 + 0.25 0.1 + 0.1
    np.testing.assert_allclose(support[2], [0.125, 0.125, 0.15, 0.15], rtol=1e-12)
    # the two axes are the same problem: every support is symmetric in x and y
    np.testing.assert_array_equal(support[:, 0], support[:, 1])


def _simulate(name: str, tmp_path: Path, duration: float) -> tuple[int, dict]:
    out = tmp_path / f"{name}.npz"
    code = main(["-q", "simulate", str(GALLERY[name]), "--duration", str(duration), "-o", str(out)])
    with np.load(out) as z:
        return code, {k: z[k] for k in z.files}


@pytest.mark.parametrize("name, duration", [("planar-double-integrator", 2.0), ("cart-pole", 1.0)])
def test_simulate_exit_0_and_inside_X_d(name, duration, tmp_path):
    design = load_design(GALLERY[name])
    code, run = _simulate(name, tmp_path, duration)
    assert code == 0
    x = np.column_stack([run[s] for s in design.states])
    assert x.shape[0] == round(duration / design.low_level_period)
    assert np.all(design.X_d.A @ x.T <= design.X_d.b[:, None])


def test_cart_pole_stays_within_12_degrees_and_comes_to_rest(tmp_path):
    code, run = _simulate("cart-pole", tmp_path, 5.0)
    assert code == 0
    assert np.max(np.abs(run["theta"])) <= 0.2094
    assert abs(run["theta"][0]) == pytest.approx(0.1)
    assert np.max(np.abs(run["theta"][-1000:])) < 0.01


def test_acc_keeps_h_x_nonnegative_while_it_closes_the_gap(tmp_path):
    """The closed loop from v = 20 m/s, z = 100 m behind a lead at 13.89 m/s (30 s)."""
    code, run = _simulate("acc", tmp_path, 30.0)
    assert code == 0
    v = run["dv"] + 13.89
    z = run["dz"] + 40.0
    h_x = z - 1.8 * v
    np.testing.assert_allclose(run["h_x"], h_x, atol=1e-9)
    assert (v[0], z[0]) == pytest.approx((20.0, 100.0))
    assert np.min(h_x) >= 0
    assert (np.min(h_x), z[-1]) == pytest.approx((8.79, 34.26), abs=0.01)   # README "Gallery"
    assert z[-1] < 40.0                                  # the gap closed from 100 m to below 40 m
    assert np.all(np.diff(z) < 0)                        # and it closes monotonically
    assert abs(v[-1] - 13.89) < 0.5                      # at about the lead's speed
    a = run["u"] + run["v"]                              # (F_w - F_r(v_0)) / m
    F_w = 1650 * a + (0.1 + 5 * 13.89 + 0.25 * 13.89**2)
    assert np.max(np.abs(F_w)) <= 0.3 * 1650 * 9.81      # the wheel force bound of Ames et al.


def test_acc_coordinates_are_the_published_dynamics():
    """f + g a in (dv, dz) is m v_dot = -F_r(v) + F_w, z_dot = v_0 - v, exactly."""
    import sympy

    design = load_design(GALLERY["acc"])
    dv = sympy.Symbol("dv", real=True)
    a, F_w, v = sympy.symbols("a F_w v", real=True)
    m, v0 = sympy.Rational(1650), sympy.Rational("13.89")
    F_r = lambda s: sympy.Rational("0.1") + 5 * s + sympy.Rational("0.25") * s**2  # noqa: E731
    rhs = (design.f + design.g * a).subs({a: (F_w - F_r(v0)) / m, dv: v - v0})
    assert sympy.simplify(rhs[0] - (-F_r(v) + F_w) / m) == 0
    assert sympy.simplify(rhs[1] - (v0 - v)) == 0
    assert design.exact["sets.U.upper"][0] + design.exact["sets.V.upper"][0] <= \
        Fraction("0.3") * Fraction("9.81") - F_r(v0) / m


def test_planar_double_integrator_certify_and_check_agree(tmp_path):
    cert = tmp_path / "pdi.json"
    code = main(["-q", "certify", str(GALLERY["planar-double-integrator"]), "-o", str(cert)])
    status = {c["id"]: c["status"] for c in json.loads(cert.read_text())["claims"]}
    assert code == (0 if status["theorem_1"] == "proved" else 1)
    assert main(["-q", "check", str(cert)]) == code
    for claim in ("S_e_outer", "tube", "terminal_set_rpi", "assumption_1", "assumption_3",
                  "mpc_initial_feasibility", "property_3", "property_4"):
        assert status[claim] == "proved", claim


@pytest.mark.parametrize("name", sorted(GALLERY))
def test_emitted_certificate_and_check_agree(name):
    path = ROOT / "certificates" / f"{name}.json"
    cert = json.loads(path.read_text())
    assert cert["design"]["path"] == str(GALLERY[name].relative_to(ROOT))
    proved = next(c for c in cert["claims"] if c["id"] == "theorem_1")["status"] == "proved"
    assert main(["-q", "check", str(path), "--design", str(GALLERY[name])]) == (0 if proved else 1)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["acc", "cart-pole"])
def test_fresh_certify_and_check_agree(name, tmp_path):
    cert = tmp_path / f"{name}.json"
    code = main(["-q", "certify", str(GALLERY[name]), "-o", str(cert)])
    status = {c["id"]: c["status"] for c in json.loads(cert.read_text())["claims"]}
    assert code == (0 if status["theorem_1"] == "proved" else 1)
    assert main(["-q", "check", str(cert)]) == code


def test_readme_gallery_table_is_the_emitted_certificates():
    """The gallery's rows of the README's certificate table (the front page)."""
    text = (ROOT / "README.md").read_text()
    section = text[text.index("## Certificates"):]
    section = section[: section.index("\n## ", 3)]
    cols = ["constraint_sets", "S_e_outer", "tube", "terminal_set_rpi", "assumption_1",
            "assumption_2", "assumption_3",
            "mpc_initial_feasibility", "property_3", "property_4", "sampled_data", "theorem_1"]
    rows = {line.split("|")[1].strip().strip("`"): [c.strip() for c in line.strip("|").split("|")[1:]]
            for line in section.splitlines() if line.startswith("| ") and line.count("|") == 14}
    for name in GALLERY:
        cert = json.loads((ROOT / "certificates" / f"{name}.json").read_text())
        status = {c["id"]: c["status"] for c in cert["claims"]}
        assert rows[name] == [status[c] for c in cols], name
