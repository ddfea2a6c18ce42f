"""Hand-made certificates for a double integrator (``data/double_integrator.toml``).

A = [[0, 1], [0, 0]], B = [0, 1]', T = 1/2: A_bar = [[1, 1/2], [0, 1]], B_bar = [1/8, 1/2]'
(the exponential of a nilpotent matrix, exact). With K = [-1, -3/2],
A_K = A_bar + B_bar K = [[7/8, 5/16], [-1/2, 1/4]]. S_e_bar is the box |e_1| <= 1/10,
|e_2| <= 1/20, so h(W, d) = |d_1|/10 + |d_2|/20 and the exact multipliers are the positive
and negative parts of d. The supports below are these sums, in exact arithmetic.
"""

from __future__ import annotations

import hashlib
from fractions import Fraction as F

from mrverify.check import check_certificate
from mrverify.format import write_certificate
from tests.check import _certs

AK = ((F(7, 8), F(5, 16)), (F(-1, 2), F(1, 4)))
HALF = (F(1, 10), F(1, 20))
G = [["1", "0"], ["-1", "0"], ["0", "1"], ["0", "-1"]]
N = 3


def s(x: F) -> str:
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


def box_tube(c, AK_=AK):
    """Supports s_0..s_N of E_k along c and the multipliers (A_K^j)'c = G' lambda_j."""
    d, total, supports, lams = list(c), F(0), ["0"], []
    for _ in range(N):
        lams.append([s(max(d[0], F(0))), s(max(-d[0], F(0))), s(max(d[1], F(0))),
                     s(max(-d[1], F(0)))])
        total += abs(d[0]) * HALF[0] + abs(d[1]) * HALF[1]
        supports.append(s(total))
        d = [AK_[0][0] * d[0] + AK_[1][0] * d[1], AK_[0][1] * d[0] + AK_[1][1] * d[1]]  # A_K' d
    return supports, lams


def certificate(design, K=(F(-1), F(-3, 2)), AK_=AK) -> dict:
    cert = _certs.integrator(design)           # reuse the skeleton of claims, replace the data
    cert["design"] = {"name": "double-integrator-hand",
                      "sha256": hashlib.sha256(design.read_bytes()).hexdigest(),
                      "path": str(design)}
    cert["data"] = {
        "states": ["p", "v"], "inputs": ["w"], "period": "1/2", "horizon": N,
        "A": [["0", "1"], ["0", "0"]], "B": [["0"], ["1"]],
        "reset": {"T": [["1", "0"], ["0", "1"]], "p": ["0", "0"]},
        "Q_e": [["100", "0"], ["0", "400"]], "K": [[s(K[0]), s(K[1])]],
        "S_e_outer": {"A": G, "b": ["1/10", "1/10", "1/20", "1/20"]},
        "X": {"A": G, "b": ["1", "1", "1", "1"]},
        "V": {"A": [["1"], ["-1"]], "b": ["2", "2"]}, "X_F": None,
        "initial_state": ["1/2", "0"],
        "domain": {"lower": ["-1", "-1"], "upper": ["1", "1"]},
        "A_K": {"center": [[s(x) for x in r] for r in AK_], "radius": [["0", "0"], ["0", "0"]]},
    }
    rows = [("X", i, [F(int(t)) for t in G[i]]) for i in range(4)]
    rows += [("V", 0, [K[0], K[1]]), ("V", 1, [-K[0], -K[1]])]
    dirs = []
    for name, i, c in rows:
        sup, lam = box_tube(c, AK_)
        dirs.append({"source": {"set": name, "row": i}, "c": [s(x) for x in c],
                     "support": sup, "multipliers": lam})
    e4 = ["1", "0", "0", "0"], ["0", "1", "0", "0"], ["0", "0", "1", "0"], ["0", "0", "0", "1"]
    box = {"upper": [_certs.bound("1/10", e4[0]), _certs.bound("1/20", e4[2])],
           "lower": [_certs.bound("1/10", e4[1]), _certs.bound("1/20", e4[3])]}
    jac_f = [[["0", "0"], ["1", "1"]], [["0", "0"], ["0", "0"]]]
    return _certs.variant(
        cert,
        S_e_outer=("proved", {"Q_e_inverse": [["1/100", "0"], ["0", "1/400"]]}, None),
        tube=("proved", {"S_e_outer_box": box, "directions": dirs}, None),
        terminal_set_rpi=("inconclusive", {}, "not asserted in this test"),
        assumption_1=("proved", {"reset": "affine", "splits": [1, 1], "jacobian_f": jac_f,
                                 "jacobian_g": [[[["0", "0"]] * 2] * 2], "lipschitz_f": "1",
                                 "lipschitz_g": ["0"], "attained": "row p: df_p/dv = 1"}, None),
        assumption_3=("inconclusive", {}, "not asserted in this test"),
        mpc_initial_feasibility=("inconclusive", {}, "no terminal set stated"),
        property_3=("inconclusive", {}, "waits for assumption_3"),
    )


def check(tmp_path, cert):
    path = tmp_path / "c.json"
    write_certificate(path, cert)
    report = check_certificate(path)
    return report.exit_code, {r.id: r.verdict for r in report.results}, report.rejected


def test_supports_by_hand():
    sup, _ = box_tube([F(1), F(0)])
    # d_0 = (1, 0), d_1 = A_K' d_0 = (7/8, 5/16): s_2 = 1/10 + (7/8)/10 + (5/16)/20
    assert sup[:3] == ["0", "1/10", s(F(1, 10) + F(7, 80) + F(5, 320))]


def test_double_integrator_claims_verified(tmp_path):
    design = _certs.copy_design(tmp_path, "double_integrator.toml")
    code, v, rejected = check(tmp_path, certificate(design))
    assert code == 1, rejected
    for cid in ("S_e_outer", "tube", "assumption_1", "property_4"):
        assert v[cid].ok and v[cid].status == "proved", (cid, v[cid].message)


def test_double_integrator_support_lowered_is_rejected(tmp_path):
    design = _certs.copy_design(tmp_path, "double_integrator.toml")
    cert = certificate(design)
    d = _certs.find(cert, "tube")["evidence"]["directions"][0]
    d["support"][3] = s(F(d["support"][3]) - F(1, 10**9))
    code, v, _ = check(tmp_path, cert)
    assert code == 3 and "k = 3" in v["tube"].message


def test_double_integrator_position_mode_refutes_a_terminal_set(tmp_path):
    """K = 0: l = (0, 1) is a left eigenvector of A_K = A_bar for 1; C bounds it; W moves it."""
    design = _certs.copy_design(tmp_path, "double_integrator.toml",
                                edit=lambda t: t.replace("gain = [[1.0, 1.5]]", "gain = [[0.0, 0.0]]"))
    AK0 = ((F(1), F(1, 2)), (F(0), F(1)))
    cert = certificate(design, K=(F(0), F(0)), AK_=AK0)
    six = lambda i: ["1" if j == i else "0" for j in range(6)]  # noqa: E731 - rows of C
    ref = {"kind": "mode", "l": ["0", "1"], "lambda": "1",
           "C_box": {"upper": [_certs.bound("1", six(0)), _certs.bound("1", six(2))],
                     "lower": [_certs.bound("1", six(1)), _certs.bound("1", six(3))]},
           "w_plus": ["0", "1/20"], "w_minus": ["0", "-1/20"]}
    cert = _certs.variant(
        cert, terminal_set_rpi=("failed", {"refutation": ref}, None),
        assumption_3=("failed", {"refutation": ref}, None),
        property_3=("failed", {}, None), theorem_1=("failed", {}, None),
        theorem_1_sampled_data=("failed", {}, None))
    code, v, rejected = check(tmp_path, cert)
    assert code == 1, rejected
    assert v["terminal_set_rpi"].status == "failed" and "mode lambda = 1" in \
        v["terminal_set_rpi"].message
    ref["l"] = ["1", "0"]          # not a left eigenvector: eps = (0, 1/2), eta = 1/2 > 1/20
    code, v, _ = check(tmp_path, cert)
    assert code == 3 and "is not above" in v["terminal_set_rpi"].message
