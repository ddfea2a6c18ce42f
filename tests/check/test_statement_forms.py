"""The form of a statement and of its evidence comes from the design, never from the evidence.

Each case forges a shipped certificate (``certificates/``) so that a piece of evidence, or a
stated set, has the form of another ``S_e_outer.kind`` than the design's; each must be rejected
(exit 3) naming the claim (or ``data.S_e_outer``) and the key. The first two forgeries carry
evidence that verifies in the form they use (ellipsoid supports on a box design: the supports
of S_e, smaller than those of the planner's S_e_bar), so only the form decides.
"""

from __future__ import annotations

import math
from fractions import Fraction as F
from pathlib import Path

import numpy as np
import pytest

from tests.check import _certs

ROOT = Path(__file__).resolve().parents[2]
CERTS = ROOT / "certificates"


load = _certs.shipped


claim = _certs.find


def text(x: F) -> str:
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


def above(x: float) -> str:
    """A rational a little above the float ``x`` >= 0 (margins far above the float error)."""
    return text(F(x * (1 + 1e-6) + 1e-12).limit_denominator(10**15) + F(1, 10**15))


def _floats(M) -> np.ndarray:
    return np.array([[float(F(v)) for v in row] for row in M])


def _inverse_diag(cert: dict) -> list[list[str]]:
    Q = [[F(v) for v in row] for row in cert["data"]["Q_e"]]
    n = len(Q)
    assert all(Q[i][j] == 0 for i in range(n) for j in range(n) if i != j)
    return [[text(1 / Q[i][i]) if i == j else "0" for j in range(n)] for i in range(n)]


def tube_to_ellipsoid_form(cert):
    """Box design: the tube restated in the ellipsoid form, with true ellipsoid supports."""
    ev = claim(cert, "tube")["evidence"]
    Pinv = _inverse_diag(cert)
    P = _floats(Pinv)
    AK = _floats(cert["data"]["A_K"]["center"])
    Tr = _floats(cert["data"]["reset"]["T"])
    N = cert["data"]["horizon"]
    for d in ev["directions"]:
        c = np.array([float(F(v)) for v in d["c"]])
        us, v = [], c.copy()
        for _ in range(N):
            dj = Tr.T @ v
            us.append(above(math.sqrt(float(dj @ P @ dj))))
            v = AK.T @ v
        del d["multipliers"]
        d["ellipsoid_support"] = us
    del ev["S_e_outer_box"]
    ev["Q_e_inverse"] = Pinv


def rpi_to_ellipsoid_form(cert):
    """Box design: terminal_set_rpi restated in the ellipsoid form (w in place of nu)."""
    ev = claim(cert, "terminal_set_rpi")["evidence"]
    Pinv = _inverse_diag(cert)
    P = _floats(Pinv)
    Tr = _floats(cert["data"]["reset"]["T"])
    for facet, row in zip(ev["facets"], cert["data"]["X_F"]["A"], strict=True):
        dT = Tr.T @ np.array([float(F(v)) for v in row])
        del facet["nu"]
        facet["w"] = above(math.sqrt(float(dT @ P @ dT)))
    ev["Q_e_inverse"] = Pinv


def tube_to_polytope_form(cert):
    """Exact design: the tube restated over the stated bounding box (S_e_outer_box, multipliers)."""
    ev = claim(cert, "tube")["evidence"]
    G, g = cert["data"]["S_e_outer"]["A"], cert["data"]["S_e_outer"]["b"]
    n, m = len(G[0]), len(G)

    def bound(c):
        i = next(k for k, row in enumerate(G) if [F(v) for v in row] == c)
        return {"value": g[i], "multipliers": ["1" if k == i else "0" for k in range(m)]}

    unit = [[F(int(i == j)) for j in range(n)] for i in range(n)]
    ev["S_e_outer_box"] = {"upper": [bound(e) for e in unit], "lower": [bound([-t for t in e]) for e in unit]}
    del ev["Q_e_inverse"]
    for d in ev["directions"]:
        d["multipliers"] = [["0"] * m for _ in d.pop("ellipsoid_support")]


def tube_direction_with_multipliers(cert):
    """Exact design: one direction gives multipliers in place of ellipsoid_support."""
    d = claim(cert, "tube")["evidence"]["directions"][0]
    m = len(cert["data"]["S_e_outer"]["A"])
    d["multipliers"] = [["0"] * m for _ in d.pop("ellipsoid_support")]


def rpi_nu_in_ellipsoid_form(cert):
    """Exact design: a facet gives nu (a polytope dual) in place of w."""
    facet = claim(cert, "terminal_set_rpi")["evidence"]["facets"][0]
    del facet["w"]
    facet["nu"] = ["0"] * len(cert["data"]["S_e_outer"]["A"])


def rpi_q_e_inverse_in_polytope_form(cert):
    """Box design: Q_e_inverse added beside the polytope duals."""
    claim(cert, "terminal_set_rpi")["evidence"]["Q_e_inverse"] = _inverse_diag(cert)


def outer_box_with_an_extra_pair(cert):
    """Box design: S_e_bar stated with a pair of rows a box does not have."""
    so = cert["data"]["S_e_outer"]
    n = len(so["A"][0])
    so["A"] += [["1", "1"] + ["0"] * (n - 2), ["-1", "-1"] + ["0"] * (n - 2)]
    so["b"] += ["1000", "1000"]


def polytope_with_a_pair_dropped(cert):
    """Polytope design (facets = 8): S_e_bar stated with 6 rows."""
    so = cert["data"]["S_e_outer"]
    keep = [i for i in range(len(so["A"])) if i not in (3, 7)]
    so["A"] = [so["A"][i] for i in keep]
    so["b"] = [so["b"][i] for i in keep]


def polytope_not_in_pairs(cert):
    """Polytope design: one row replaced so that the rows are not in ± pairs."""
    so = cert["data"]["S_e_outer"]
    so["A"][7] = ["-1", "-1"]
    so["b"][7] = "1000"


CASES = [
    ("segway-example1", tube_to_ellipsoid_form, "'tube'", "Q_e_inverse"),
    ("segway-example1", rpi_to_ellipsoid_form, "'terminal_set_rpi'", "Q_e_inverse"),
    ("segway-example1", rpi_q_e_inverse_in_polytope_form, "'terminal_set_rpi'", "Q_e_inverse"),
    ("segway-example2-exact", tube_to_polytope_form, "'tube'", "S_e_outer_box"),
    ("segway-example2-exact", tube_direction_with_multipliers, "'tube'", "ellipsoid_support"),
    ("segway-example2-exact", rpi_nu_in_ellipsoid_form, "'terminal_set_rpi'", "nu"),
    ("segway-example1", outer_box_with_an_extra_pair, "data.S_e_outer", "'box'"),
    ("double-integrator", polytope_with_a_pair_dropped, "data.S_e_outer", "facets = 8"),
    ("double-integrator", polytope_not_in_pairs, "data.S_e_outer", "pairs"),
]


@pytest.mark.parametrize("name, forge, named, key", CASES, ids=[c[1].__name__ for c in CASES])
def test_forged_form_is_rejected(tmp_path, name, forge, named, key):
    report = _certs.check_edited(tmp_path, name, forge)
    assert report.exit_code == 3, report.table()
    assert named in report.rejected, report.rejected
    assert key in report.rejected, report.rejected
