"""Each claim kind's checker, both ways, on hand-made variants of the scalar integrator.

Every variant is a design edit plus numbers computed by hand (see ``_certs``). The
claims a variant does not exercise are set to ``inconclusive``; derived claims get
the status the rule of SPEC.md gives.
"""

from __future__ import annotations

import copy

import pytest

from mrverify.check import check_certificate
from mrverify.format import dumps, write_certificate
from tests.check import _certs

DERIVED = ("property_3", "theorem_1", "theorem_1_sampled_data")
OWN = ("constraint_sets", "S_e_outer", "tube", "terminal_set_rpi", "assumption_1", "assumption_2", "assumption_3",
       "mpc_initial_feasibility", "property_4", "sampled_data")


def skeleton(design, keep: dict, data: dict | None = None) -> dict:
    """The integrator certificate with only ``keep`` (id -> (status, evidence)) asserted."""
    cert = _certs.integrator(design)
    cert["data"].update(copy.deepcopy(data or {}))
    for cid in OWN:
        c = _certs.find(cert, cid)
        if cid in keep:
            c["status"], c["evidence"] = keep[cid]
            c["remaining"] = None if c["status"] != "inconclusive" else "open"
        elif cid != "property_4":
            c["status"], c["evidence"], c["remaining"] = "inconclusive", {}, "not asserted here"
    by_id = {c["id"]: c for c in cert["claims"]}

    def closure(cid):
        seen, stack = set(), list(by_id[cid]["depends_on"])
        while stack:
            d = stack.pop()
            if d not in seen:
                seen.add(d)
                stack += by_id[d]["depends_on"]
        return seen

    for cid in ("property_4",) + DERIVED:
        st = [by_id[d]["status"] for d in closure(cid)]
        s = "proved" if all(x == "proved" for x in st) else "failed" if "failed" in st \
            else "inconclusive"
        by_id[cid]["status"], by_id[cid]["remaining"] = s, (None if s != "inconclusive" else "open")
    return cert


def check(tmp_path, cert) -> tuple[int, dict]:
    path = tmp_path / "c.json"
    path.write_text(dumps(cert))
    report = check_certificate(path)
    return report.exit_code, {r.id: r.verdict for r in report.results}, report.rejected


def edited(tmp_path, old: str, new: str):
    return _certs.copy_design(tmp_path, edit=lambda t: t.replace(old, new))


# ------------------------------------------------------------------------------ S_e_outer
SMALL_BOX = {"S_e_outer": {"A": [["1"], ["-1"]], "b": ["1/20", "1/20"]}}


def test_a_stated_box_that_cuts_the_ellipsoid_is_not_the_designs(tmp_path):
    """For kind "box" the design's S_e_bar contains S_e by definition: a stated box that cuts
    S_e is not the design's (exit 3 naming data.S_e_outer), never a refutation of S_e_outer."""
    design = _certs.copy_design(tmp_path)
    ev = {"Q_e_inverse": [["1/100"]], "failing_facet": 0}
    code, _, rejected = check(tmp_path, skeleton(design, {"S_e_outer": ("failed", ev)}, SMALL_BOX))
    assert code == 3 and "data.S_e_outer" in rejected


def test_S_e_outer_proved_on_a_box_that_cuts_the_ellipsoid_is_rejected(tmp_path):
    design = _certs.copy_design(tmp_path)
    ev = {"Q_e_inverse": [["1/100"]]}
    code, _, rejected = check(tmp_path, skeleton(design, {"S_e_outer": ("proved", ev)}, SMALL_BOX))
    assert code == 3 and "data.S_e_outer" in rejected


def test_S_e_outer_failed_on_a_box_that_holds_is_rejected(tmp_path):
    design = _certs.copy_design(tmp_path)
    ev = {"Q_e_inverse": [["1/100"]], "failing_facet": 1}
    code, v, _ = check(tmp_path, skeleton(design, {"S_e_outer": ("failed", ev)}))
    assert code == 3 and "'failed' is never accepted for this kind" in v["S_e_outer"].message


def test_S_e_outer_for_an_expression_is_inconclusive_only(tmp_path):
    text = (_certs.DATA / "integrator.toml").read_text()
    text = text.replace('ellipsoid = { semi_axes = [0.1] }', 'h = "1 - 100*e_x**2"').replace(
        'kind = "box"', 'kind = "given"\nset = { lower = [-0.1], upper = [0.1] }')
    design = tmp_path / "integrator.toml"
    design.write_text(text)
    ok = skeleton(design, {"S_e_outer": ("inconclusive", {})}, {"Q_e": None})
    code, v, _ = check(tmp_path, ok)
    assert code == 1 and v["S_e_outer"].ok and v["property_4"].ok
    bad = skeleton(design, {"S_e_outer": ("proved", {"Q_e_inverse": [["1/100"]]})}, {"Q_e": None})
    code, v, _ = check(tmp_path, bad)
    assert code == 3 and "expression" in v["S_e_outer"].message


# ------------------------------------------------------------------------------ terminal sets
def test_width_refutation(tmp_path):
    """X = [-3/20, 3/20]: E_3 has width 7/20 > 3/10, so no RPI set fits in C."""
    design = edited(tmp_path, "X_d = { lower = [-1.0], upper = [1.0] }",
                    "X_d = { lower = [-0.15], upper = [0.15] }")
    design.write_text(design.read_text().replace("initial_state = [0.5]", "initial_state = [0.1]"))
    ref = {"kind": "width", "c": ["1"], "k": 3,
           "C_upper": _certs.bound("3/20", ["1", "0", "0", "0"]),
           "C_lower": _certs.bound("3/20", ["0", "1", "0", "0"]),
           "e_plus": [["1/10"]] * 3, "e_minus": [["-1/10"]] * 3}
    data = {"X": {"A": [["1"], ["-1"]], "b": ["3/20", "3/20"]}, "initial_state": ["1/10"],
            "X_F": None}
    keep = {"terminal_set_rpi": ("failed", {"refutation": ref}),
            "assumption_3": ("failed", {"refutation": ref})}
    code, v, _ = check(tmp_path, skeleton(design, keep, data))
    assert code == 1 and v["terminal_set_rpi"].ok and v["assumption_3"].ok
    assert "E_3 is wider" in v["terminal_set_rpi"].message
    short = copy.deepcopy(ref)
    short["k"], short["e_plus"], short["e_minus"] = 2, [["1/10"]] * 2, [["-1/10"]] * 2
    code, v, _ = check(tmp_path, skeleton(
        design, {"terminal_set_rpi": ("failed", {"refutation": short})}, data))
    assert code == 3 and "is not above the width of C" in v["terminal_set_rpi"].message
    outside = copy.deepcopy(ref)
    outside["e_plus"][1] = ["1/5"]
    code, v, _ = check(tmp_path, skeleton(
        design, {"terminal_set_rpi": ("failed", {"refutation": outside})}, data))
    assert code == 3 and "not in S_e_bar" in v["terminal_set_rpi"].message


def test_mode_refutation_needs_the_mode(tmp_path):
    """With K = -1 (A_K = 1/2) the 'mode' l = 1, lambda = 1 does not refute anything."""
    design = _certs.copy_design(tmp_path)
    ref = _certs.mode_refutation()
    none = {"X_F": None}
    code, v, _ = check(tmp_path, skeleton(
        design, {"terminal_set_rpi": ("failed", {"refutation": ref})}, none))
    assert code == 3 and "is not above" in v["terminal_set_rpi"].message
    ref["lambda"] = "1/2"
    code, v, _ = check(tmp_path, skeleton(
        design, {"terminal_set_rpi": ("failed", {"refutation": ref})}, none))
    assert code == 3 and "lambda = 1/2 < 1" in v["terminal_set_rpi"].message


def test_existence_refutation_needs_no_stated_terminal_set(tmp_path):
    """A refutation of existence cannot stand next to a stated X_F (it may lie outside C)."""
    design = _certs.copy_design(tmp_path, edit=lambda t: t.replace("gain = [[1.0]]",
                                                                   "gain = [[0.0]]"))
    cert = _certs.no_feedback(design)
    cert["data"]["X_F"] = {"A": [["1"], ["-1"]], "b": ["1/2", "1/2"]}
    code, v, _ = check(tmp_path, cert)
    assert code == 3 and "data.X_F must be null" in v["terminal_set_rpi"].message


def test_point_refutation_of_assumption_3(tmp_path):
    """X_F = [-3/2, 3/2] is RPI (3/4 + 1/10 <= 3/2) but leaves X = [-1, 1]."""
    design = _certs.copy_design(tmp_path)
    rpi = {"X_F_box": _certs.box1("3/2", "3/2"),
           "facets": [{"mu": ["1/2", "0"], "nu": ["1", "0"]},
                      {"mu": ["0", "1/2"], "nu": ["0", "1"]}]}
    ref = {"kind": "point", "x": ["3/2"], "violates": {"set": "X", "row": 0}}
    data = {"X_F": {"A": [["1"], ["-1"]], "b": ["3/2", "3/2"]}}
    # X_F is stated: a point of it outside C refutes that X_F, not Assumption 3 for the design
    keep = {"terminal_set_rpi": ("proved", rpi), "assumption_3": ("failed", {"refutation": ref})}
    code, v, _ = check(tmp_path, skeleton(design, keep, data))
    assert code == 3 and not v["assumption_3"].ok
    keep["assumption_3"] = ("inconclusive", {"refutation": ref})
    code, v, _ = check(tmp_path, skeleton(design, keep, data))
    assert code == 1 and v["terminal_set_rpi"].status == "proved"
    assert v["assumption_3"].ok and v["assumption_3"].status == "inconclusive"
    keep["assumption_3"] = ("proved", {"X": [_certs.bound("3/2", ["1", "0"]),
                                             _certs.bound("3/2", ["0", "1"])],
                                       "V": [_certs.bound("3/2", ["0", "1"]),
                                             _certs.bound("3/2", ["1", "0"])]})
    code, v, _ = check(tmp_path, skeleton(design, keep, data))
    assert code == 3 and "exceeds the bound 1" in v["assumption_3"].message


def test_terminal_set_not_invariant_is_rejected(tmp_path):
    """X_F = [-1/10, 1/10]: A_K X_F ⊕ W = [-3/20, 3/20] is not inside it."""
    design = _certs.copy_design(tmp_path)
    rpi = {"X_F_box": _certs.box1("1/10", "1/10"),
           "facets": [{"mu": ["1/2", "0"], "nu": ["1", "0"]},
                      {"mu": ["0", "1/2"], "nu": ["0", "1"]}]}
    data = {"X_F": {"A": [["1"], ["-1"]], "b": ["1/10", "1/10"]}}
    code, v, _ = check(tmp_path, skeleton(design, {"terminal_set_rpi": ("proved", rpi)}, data))
    assert code == 3 and "facet 0" in v["terminal_set_rpi"].message


def test_enclosure_radius_enters_the_invariance_check(tmp_path):
    """A radius of 1/2 on A_K breaks invariance: 1/2·1/2 + 1/10 + 1/2·1/2 > 1/2."""
    design = _certs.copy_design(tmp_path)
    cert = _certs.integrator(design)
    cert["data"]["A_K"]["radius"] = [["1/2"]]
    code, v, _ = check(tmp_path, cert)
    assert code == 3 and "facet 0" in v["terminal_set_rpi"].message
    cert["data"]["A_K"]["radius"] = [["1/20"]]      # 1/4 + 1/40 + 1/10 <= 1/2
    code, v, _ = check(tmp_path, cert)
    assert code == 1 and v["terminal_set_rpi"].ok


# ------------------------------------------------------------------------------ the MPC
def test_mpc_refuted_by_an_initial_state_outside_X(tmp_path):
    design = edited(tmp_path, "initial_state = [0.5]", "initial_state = [2.0]")
    ref = {"kind": "initial_state", "violates": {"set": "X", "row": 0}}
    code, v, _ = check(tmp_path, skeleton(
        design, {"mpc_initial_feasibility": ("failed", {"refutation": ref})},
        {"initial_state": ["2"]}))
    assert code == 1 and v["mpc_initial_feasibility"].status == "failed"
    ref["violates"]["row"] = 1
    code, v, _ = check(tmp_path, skeleton(
        design, {"mpc_initial_feasibility": ("failed", {"refutation": ref})},
        {"initial_state": ["2"]}))
    assert code == 3 and "satisfies X[1]" in v["mpc_initial_feasibility"].message


def test_mpc_plan_must_reach_the_terminal_set_minus_the_tube(tmp_path):
    """x_0 = 1/2, v = (1/2, 1/2, 0): x_2 = 7/16 > 7/20 (X_F ⊖ E_2)."""
    design = _certs.copy_design(tmp_path)
    cert = _certs.integrator(design)
    _certs.find(cert, "mpc_initial_feasibility")["evidence"]["inputs"] = [["1/2"], ["1/2"], ["0"]]
    code, v, _ = check(tmp_path, cert)
    assert code == 3 and "terminal row X_F[0]" in v["mpc_initial_feasibility"].message


def test_tube_row_without_support_is_rejected(tmp_path):
    design = _certs.copy_design(tmp_path)
    cert = _certs.integrator(design)
    _certs.find(cert, "tube")["evidence"]["directions"].pop()
    code, v, _ = check(tmp_path, cert)
    assert code == 3 and "has no stated support" in v["tube"].message


def test_tube_direction_must_match_its_row(tmp_path):
    design = _certs.copy_design(tmp_path)
    cert = _certs.integrator(design)
    _certs.find(cert, "tube")["evidence"]["directions"][4]["c"] = ["1"]   # V row 0 maps to -1
    code, v, _ = check(tmp_path, cert)
    assert code == 3 and "differs from the row V[0]" in v["tube"].message


# ------------------------------------------------------------------------------ assumption 1
POLE = ('f = ["0"]', 'f = ["x**2/(x - 2)"]')
WIDE = ("domain = { lower = [-1.0], upper = [1.0] }", "domain = { lower = [-3.0], upper = [3.0] }")


def test_assumption_1_bounds_a_nonlinear_jacobian(tmp_path):
    """f = x^2/(x - 2) on [-1, 1]: f' = x(x - 4)/(x - 2)^2 ranges over [-3, 5/9]."""
    design = edited(tmp_path, *POLE)
    ev = {"reset": "affine", "splits": [8], "jacobian_f": [[["-4", "1"]]],
          "jacobian_g": [[[["0", "0"]]]], "lipschitz_f": "4", "lipschitz_g": ["0"],
          "attained": "f' at x = 1"}
    code, v, _ = check(tmp_path, skeleton(design, {"assumption_1": ("proved", ev)}))
    assert code == 1 and v["assumption_1"].ok, v["assumption_1"].message
    ev["jacobian_f"] = [[["-2", "1"]]]                  # f'(1) = -3 is outside
    code, v, _ = check(tmp_path, skeleton(design, {"assumption_1": ("proved", ev)}))
    assert code == 3 and "is not inside the stated" in v["assumption_1"].message


def test_assumption_1_with_a_pole_in_the_domain_is_inconclusive_only(tmp_path):
    design = edited(tmp_path, *POLE)
    design.write_text(design.read_text().replace(*WIDE))
    ev = {"reset": "affine", "splits": [4], "jacobian_f": [[["-1000", "1000"]]],
          "jacobian_g": [[[["0", "0"]]]], "lipschitz_f": "1000", "lipschitz_g": ["0"],
          "attained": "nowhere"}
    data = {"domain": {"lower": ["-3"], "upper": ["3"]}}
    code, v, _ = check(tmp_path, skeleton(design, {"assumption_1": ("proved", ev)}, data))
    assert code == 3 and "no finite enclosure" in v["assumption_1"].message
    code, v, _ = check(tmp_path, skeleton(design, {"assumption_1": ("inconclusive", {})}, data))
    assert code == 1 and v["assumption_1"].ok


@pytest.mark.parametrize("status", ["failed"])
def test_never_accepted_statuses(tmp_path, status):
    design = _certs.copy_design(tmp_path)
    for cid in ("tube", "assumption_1"):
        code, v, _ = check(tmp_path, skeleton(design, {cid: (status, {})}))
        assert code == 3 and "never accepted" in v[cid].message


def test_writer_accepts_the_variants(tmp_path):
    design = _certs.copy_design(tmp_path)
    write_certificate(tmp_path / "ok.json", skeleton(design, {}))


# ------------------------------------------------------------------------------ irrational A_K
def stable(tmp_path):
    """f = -x, K = 0: A_K = e^{-1/2} = 0.6065306597..., enclosed by 60653/100000 ± 1/100000."""
    design = _certs.copy_design(tmp_path, edit=lambda t: t.replace('f = ["0"]', 'f = ["-x"]')
                                .replace("gain = [[1.0]]", "gain = [[0.0]]"))
    zero = {"source": None, "c": ["0"], "support": ["0", "0", "0"],
            "multipliers": [["0", "0"], ["0", "0"]]}
    s = ["0", "1/10", "161/1000"]   # >= 1/10 + 3/50 + |e^{-1/2} - 3/5| / 10
    dirs = []
    for name in ("X", "X_F"):
        dirs.append({"source": {"set": name, "row": 0}, "c": ["1"], "support": list(s),
                     "multipliers": [["1", "0"], ["3/5", "0"]]})
        dirs.append({"source": {"set": name, "row": 1}, "c": ["-1"], "support": list(s),
                     "multipliers": [["0", "1"], ["0", "3/5"]]})
    dirs += [dict(copy.deepcopy(zero), source={"set": "V", "row": i}) for i in range(2)]
    tube = {"S_e_outer_box": _certs.box1("1/10", "1/10"), "directions": dirs}
    rpi = {"X_F_box": _certs.box1("1/2", "1/2"),
           "facets": [{"mu": ["60653/100000", "0"], "nu": ["1", "0"]},
                      {"mu": ["0", "60653/100000"], "nu": ["0", "1"]}]}
    data = {"A": [["-1"]], "K": [["0"]],
            "A_K": {"center": [["60653/100000"]], "radius": [["1/100000"]]}}
    keep = {"tube": ("proved", tube), "terminal_set_rpi": ("proved", rpi)}
    return design, keep, data


def test_irrational_A_K_enclosed_and_used(tmp_path):
    design, keep, data = stable(tmp_path)
    code, v, rejected = check(tmp_path, skeleton(design, keep, data))
    assert code == 1 and v["tube"].ok and v["terminal_set_rpi"].ok, rejected


def test_irrational_A_K_support_below_the_residual_is_rejected(tmp_path):
    design, keep, data = stable(tmp_path)
    for d in keep["tube"][1]["directions"][:4]:
        d["support"][2] = "4/25"                        # 1/10 + 3/50, without the residual
    code, v, _ = check(tmp_path, skeleton(design, keep, data))
    assert code == 3 and "k = 2" in v["tube"].message


def test_enclosure_too_tight_is_rejected(tmp_path):
    design, keep, data = stable(tmp_path)
    data["A_K"]["radius"] = [["1/10000000"]]        # |e^{-1/2} - 0.60653| = 6.6e-7
    code, _, rejected = check(tmp_path, skeleton(design, keep, data))
    assert code == 3 and rejected.startswith("data.A_K")


# ------------------------------------------------------------------------------ nonlinear S_x
def test_nonlinear_h_x_leaves_X_d_only_and_blocks_what_needs_S_x(tmp_path):
    """h_x = 1/4 - x^2 (S_x = [-1/2, 1/2]) has no row: data.X is X_d; A3 and the MPC stay open."""
    design = edited(tmp_path, 'V = { lower = [-2.0], upper = [2.0] }',
                    'V = { lower = [-2.0], upper = [2.0] }\nh_x = "1/4 - x**2"')
    design.write_text(design.read_text().replace("initial_state = [0.5]", "initial_state = [0.25]"))
    data = {"initial_state": ["1/4"]}
    full = _certs.integrator(design)
    keep = {cid: (_certs.find(full, cid)["status"], _certs.find(full, cid)["evidence"])
            for cid in ("S_e_outer", "tube", "terminal_set_rpi", "assumption_1")}
    code, v, rejected = check(tmp_path, skeleton(design, keep, data))
    assert code == 1 and all(v[c].ok for c in keep), rejected
    a3 = _certs.find(full, "assumption_3")["evidence"]
    code, v, _ = check(tmp_path, skeleton(design, {**keep, "assumption_3": ("proved", a3)}, data))
    assert code == 3 and "S_x is not a half-space" in v["assumption_3"].message


# ------------------------------------------------------------------------------ affine reset
def test_affine_reset_enters_A_K_W_and_the_tube(tmp_path):
    """Delta(x) = x/2 + 1/100: A_K = 1/4, W = [-1/25, 3/50], h(W, d) = |d|/20 + d/100.

    Along +1: 3/50, then 3/50 + 3/200 (stated 61/1000, 76/1000: the 1/100 is a ball);
    along -1: 1/25, then 1/25 + 1/100 (stated 41/1000, 51/1000). X_F = [-1/2, 1/2]:
    1/8 + 1/20 ± 1/100 <= 1/2.
    """
    design = _certs.copy_design(tmp_path, edit=lambda t: t.replace(
        "[sets]", "[reset]\nT = [[0.5]]\np = [0.01]\n\n[sets]"))
    plus = {"support": ["0", "61/1000", "76/1000"], "multipliers": [["1/2", "0"], ["1/8", "0"]]}
    minus = {"support": ["0", "41/1000", "51/1000"], "multipliers": [["0", "1/2"], ["0", "1/8"]]}
    dirs = []
    for name, i, c, ev in (("X", 0, "1", plus), ("X", 1, "-1", minus), ("X_F", 0, "1", plus),
                           ("X_F", 1, "-1", minus), ("V", 0, "-1", minus), ("V", 1, "1", plus)):
        dirs.append({"source": {"set": name, "row": i}, "c": [c], **copy.deepcopy(ev)})
    tube = {"S_e_outer_box": _certs.box1("1/10", "1/10"), "directions": dirs}
    rpi = {"X_F_box": _certs.box1("1/2", "1/2"),
           "facets": [{"mu": ["1/4", "0"], "nu": ["1/2", "0"]},
                      {"mu": ["0", "1/4"], "nu": ["0", "1/2"]}]}
    data = {"reset": {"T": [["1/2"]], "p": ["1/100"]},
            "A_K": {"center": [["1/4"]], "radius": [["0"]]}}
    keep = {"tube": ("proved", tube), "terminal_set_rpi": ("proved", rpi),
            "mpc_initial_feasibility": ("proved", {"inputs": [["0"], ["0"], ["0"]]})}
    code, v, rejected = check(tmp_path, skeleton(design, keep, data))
    assert code == 1, rejected
    assert all(v[c].ok and v[c].status == "proved" for c in keep)
    tight = copy.deepcopy(keep)
    tight["tube"][1]["directions"][0]["support"] = ["0", "3/50", "3/40"]   # no room for the ball
    code, v, _ = check(tmp_path, skeleton(design, tight, data))
    assert code == 3 and "k = 1" in v["tube"].message
    data["reset"]["p"] = ["0"]
    code, _, rejected = check(tmp_path, skeleton(design, keep, data))
    assert code == 3 and rejected.startswith("data.reset.p")
