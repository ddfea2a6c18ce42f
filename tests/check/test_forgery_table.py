"""Forged certificates, one row per attempt: each must be rejected naming the claim.

An outside review of the checker (certificate format and ``mrverify/check/**`` only). Every
row starts from a shipped certificate (``certificates/<name>.json``, its design path made
absolute), applies one forgery and runs the checker in process. The row passes when
``check`` rejects the forgery -- exit 3 with ``rejected`` naming one of the row's claims or
``data`` keys, or exit 2 (bad input) where the row says so. A row the current checker wrongly
accepts is marked ``xfail(strict=True)`` with the hole in its reason, so the open holes are
listed here and a fix turns its row into a failure until the mark is removed.

Rows whose shipped certificate is itself no longer accepted by the live checker (a format
change not yet regenerated) are skipped: nothing can be learned from them until
``python tools/regenerate.py`` has run.
"""

from __future__ import annotations

import copy
import json
from fractions import Fraction as F
from functools import cache
from pathlib import Path

import pytest

import mrverify
from mrverify.check import CheckInputError, check_certificate
from tests.check import _certs

ROOT = Path(mrverify.__file__).resolve().parents[1]
CERTS = ROOT / "certificates"
DERIVED = ("property_3", "theorem_1", "theorem_1_sampled_data")


# ------------------------------------------------------------------ helpers
@cache
def _shipped_text(name: str) -> str:
    return (CERTS / f"{name}.json").read_text(encoding="utf-8")


def shipped(name: str) -> dict:
    """The shipped certificate ``name`` with its design path made absolute."""
    cert = json.loads(_shipped_text(name))
    cert["design"]["path"] = str((ROOT / cert["design"]["path"]).resolve())
    return cert


def claim(cert: dict, cid: str) -> dict:
    return next(c for c in cert["claims"] if c["id"] == cid)


_closure = _certs.closure_of


def _combine(statuses: list[str]) -> str:
    if all(s == "proved" for s in statuses):
        return "proved"
    return "failed" if "failed" in statuses else "inconclusive"


def set_status(c: dict, status: str, remaining: str = "forged: not proved") -> None:
    c["status"] = status
    c["remaining"] = remaining if status == "inconclusive" else None


def rederive(cert: dict) -> dict:
    """Make the derived statuses (and their trusted unions) consistent with the forged ones,
    so that only the forged claim's own check can reject the certificate."""
    by_id = {c["id"]: c for c in cert["claims"]}
    for cid in ("property_4", *DERIVED):
        if cid not in by_id:
            continue
        c = by_id[cid]
        deps = _closure(cert, cid)
        own = ["proved"] if cid == "property_4" else []
        set_status(c, _combine([by_id[d]["status"] for d in deps] + own),
                   "forged: waits for " + ", ".join(d for d in deps if by_id[d]["status"] != "proved"))
        if cid in DERIVED:
            for d in deps:
                for t in by_id[d]["trusted"]:
                    if t not in c["trusted"]:
                        c["trusted"].append(t)
    return cert




def run(cert: dict | str, tmp_path: Path):
    path = tmp_path / "forged.json"
    path.write_text(cert if isinstance(cert, str) else json.dumps(cert), encoding="utf-8")
    try:
        return check_certificate(path)
    except CheckInputError:
        return None


# ------------------------------------------------------------------ forgeries
# Each forgery: (id, certificate, function cert -> cert or text, expected exit, names one of
# which the rejection must contain, xfail reason or None).
ROWS: list[tuple] = []


def row(name: str, cert: str, expect: int = 3, names: tuple[str, ...] = (), xfail: str | None = None):
    def deco(fn):
        ROWS.append((name, cert, fn, expect, names, xfail))
        return fn
    return deco


def _a2_without_sos(cert: dict) -> dict:
    """di-positive's assumption_2 proved by its tree alone (the SOS part is reviewed elsewhere)."""
    claim(cert, "assumption_2")["evidence"].pop("sos", None)
    return cert


def _first(nodes, pred):
    return next(i for i, n in enumerate(nodes) if pred(n))


# ---- terminal-set refutations of stated objects (once open holes, now rejected): a loose
# stated box (the refutation points must lie in S_e's tight bounding box for kind "box"), a
# tight stated box (rows of a box design must contain S_e: data.S_e_outer), a point of a stated
# X_F outside C (refutes only the stated X_F: never 'failed')
WIDTH_C1 = {"kind": "width", "c": ["1"], "k": 1,
            "C_upper": {"value": "1", "multipliers": ["1", "0", "0", "0"]},
            "C_lower": {"value": "1", "multipliers": ["0", "1", "0", "0"]},
            "e_plus": [["10"]], "e_minus": [["-10"]]}


@row("loose_stated_S_e_bar_width_refutes_an_existing_terminal_set", "scalar",
     names=("'terminal_set_rpi'", "'assumption_3'", "data.S_e_outer"))
def _loose_box_width(c):
    c["data"]["S_e_outer"]["b"] = ["10", "10"]
    c["data"]["X_F"] = None
    t = claim(c, "tube")
    t["evidence"]["directions"] = [d for d in t["evidence"]["directions"]
                                   if d["source"]["set"] != "X_F"]
    set_status(t, "inconclusive")
    for cid in ("terminal_set_rpi", "assumption_3"):
        set_status(claim(c, cid), "failed")
        claim(c, cid)["evidence"] = {"refutation": copy.deepcopy(WIDTH_C1)}
    m = claim(c, "mpc_initial_feasibility")
    set_status(m, "inconclusive")
    m["evidence"] = {}
    return rederive(c)


@row("tight_stated_S_e_bar_refutes_S_e_outer_of_a_box_design", "scalar",
     names=("'S_e_outer'", "data.S_e_outer"))
def _tight_box(c):
    c["data"]["S_e_outer"]["b"] = ["1/100", "1/100"]
    s = claim(c, "S_e_outer")
    set_status(s, "failed")
    s["evidence"]["failing_facet"] = 0
    set_status(claim(c, "tube"), "inconclusive")
    return rederive(c)


@row("stated_X_F_outside_C_point_refutation_makes_theorem_1_failed", "scalar",
     names=("'assumption_3'", "data.X_F"))
def _bad_xf(c):
    c["data"]["X_F"] = {"A": [["1"], ["-1"]], "b": ["5", "5"]}
    set_status(claim(c, "tube"), "inconclusive")
    set_status(claim(c, "terminal_set_rpi"), "inconclusive")
    a3 = claim(c, "assumption_3")
    set_status(a3, "failed")
    a3["evidence"] = {"refutation": {"kind": "point", "x": ["3"], "violates": {"set": "X", "row": 0}}}
    set_status(claim(c, "mpc_initial_feasibility"), "inconclusive")
    return rederive(c)


# ---- open holes (xfail) -------------------------------------------------------------------
@row("proved_assumption_2_with_an_unverified_at_rest_witness", "di-positive",
     names=("'assumption_2'",))
def _at_rest_on_proved(c):          # an at_rest_witness on a proved claim is refused
    ev = claim(c, "assumption_2")["evidence"]
    ev["witness"] = None
    ev["at_rest_witness"] = {"kind": "point", "z": ["0"] * len(ev["condition"]["variables"])}
    return c


@row("rational_with_a_trailing_newline", "scalar", names=("'tube'",))
def _newline(c):
    s = claim(c, "tube")["evidence"]["directions"][0]["support"]
    s[-1] += "\n"
    return c


@row("tree_rational_with_a_trailing_newline", "di-positive", names=("'assumption_2'",))
def _newline_tree(c):
    t = _tree(c)                     # leaves._frac reads rationals by a strict fullmatch
    t[_first(t, lambda n: "split" in n)]["at"] += "\n"
    return c


# A proved or failed claim keeps no "remaining" text (every claim kind, verify._verify_one).


@row("proved_assumption_2_with_a_remaining_text", "di-positive", names=("'assumption_2'",))
def _rem_a2(c):
    claim(c, "assumption_2")["remaining"] = "the part of I outside D is left"
    return c


@row("failed_assumption_2_with_a_remaining_text", "di-negative", names=("'assumption_2'",))
def _rem_a2f(c):
    claim(c, "assumption_2")["remaining"] = "not refuted after all"
    return c


@row("proved_sampled_data_with_a_remaining_text", "di-positive-bounded", names=("'sampled_data'",))
def _rem_sd(c):
    claim(c, "sampled_data")["remaining"] = "the margin is not proved"
    return c


@row("proved_envelope_with_a_remaining_text", "pendulum-envelope",
     names=("'assumption_2_envelope'",))
def _rem_env(c):
    claim(c, "assumption_2_envelope")["remaining"] = "the envelope is not proved"
    return c


# ---- rejected: bisection trees ------------------------------------------------------------
def _tree(c):
    return claim(_a2_without_sos(c), "assumption_2")["evidence"]["tree"]


@row("tree_zero_width_split", "di-positive", names=("'assumption_2'",))
def _zero_width(c):
    t = _tree(c)
    root = claim(c, "assumption_2")["evidence"]["condition"]["box"]
    i = _first(t, lambda n: "split" in n)
    t[i]["at"] = root[t[i]["split"]][0]
    return c


@row("tree_split_outside_the_box", "di-positive", names=("'assumption_2'",))
def _split_outside(c):
    t = _tree(c)
    t[_first(t, lambda n: "split" in n)]["at"] = "1000"
    return c


@row("tree_split_on_a_variable_that_does_not_exist", "di-positive", names=("'assumption_2'",))
def _split_index(c):
    t = _tree(c)
    t[_first(t, lambda n: "split" in n)]["split"] = 99
    return c


@row("tree_negative_split_index", "di-positive", names=("'assumption_2'",))
def _split_negative(c):
    t = _tree(c)
    t[_first(t, lambda n: "split" in n)]["split"] = -1
    return c


@row("tree_drops_a_leaf_so_the_leaves_do_not_cover_the_root", "di-positive", names=("'assumption_2'",))
def _drop_leaf(c):
    t = _tree(c)
    del t[max(i for i, n in enumerate(t) if "leaf" in n)]
    return c


@row("tree_with_an_extra_leaf", "di-positive", names=("'assumption_2'",))
def _extra_leaf(c):
    t = _tree(c)
    t.append(copy.deepcopy(t[-1]))
    return c


@row("tree_leaf_box_with_lo_above_hi", "di-positive", names=("'assumption_2'",))
def _swapped(c):
    t = _tree(c)
    n = t[_first(t, lambda n: "leaf" in n)]
    n["box"] = [[hi, lo] for lo, hi in n["box"]]
    return c


@row("tree_every_closed_leaf_claims_sign", "di-positive", names=("'assumption_2'",))
def _all_sign(c):
    for n in _tree(c):
        if n.get("leaf") in ("u", "gain"):
            for k in ("u", "gain", "mu"):
                n.pop(k, None)
            n.update(leaf="sign", sign=1)
    return c


@row("tree_every_closed_leaf_claims_outside_S_e", "di-positive", names=("'assumption_2'",))
def _all_outside(c):
    for n in _tree(c):
        if "leaf" in n and n["leaf"] != "open":
            for k in ("u", "gain", "mu", "sign"):
                n.pop(k, None)
            n["leaf"] = "outside_S_e"
    return c


@row("tree_u_leaves_with_a_huge_mu", "di-positive", names=("'assumption_2'",))
def _huge_mu(c):
    for n in _tree(c):
        if n.get("leaf") == "u":
            n["mu"] = "1000000"
    return c


@row("tree_u_leaf_with_a_gain_of_minus_one", "di-positive", names=("'assumption_2'",))
def _negative_gain(c):
    t = _tree(c)
    n = t[_first(t, lambda n: n.get("leaf") == "u")]
    n.pop("u")
    n.update(leaf="gain", gain="-1")
    return c


@row("tree_u_leaf_with_two_inputs", "di-positive", names=("'assumption_2'",))
def _two_u(c):
    t = _tree(c)
    n = t[_first(t, lambda n: n.get("leaf") == "u")]
    n["u"] = n["u"] + n["u"]
    return c


@row("tree_root_box_smaller_than_S_e", "di-positive", names=("'assumption_2'",))
def _root_shrunk(c):
    _a2_without_sos(c)
    box = claim(c, "assumption_2")["evidence"]["condition"]["box"]
    box[0][0] = str(F(box[0][0]) / 2)
    return c


@row("tree_split_at_an_arabic_indic_digit", "di-positive", names=("'assumption_2'",))
def _arabic(c):
    t = _tree(c)
    t[_first(t, lambda n: "split" in n)]["at"] = "\u0661"
    return c


@row("tree_split_at_a_5000_digit_denominator", "di-positive", names=("'assumption_2'",))
def _digits(c):
    t = _tree(c)
    t[_first(t, lambda n: "split" in n)]["at"] = "1/" + "7" * 5000
    return c


@row("tree_split_at_odd_fraction_syntax", "di-positive", names=("'assumption_2'",))
def _odd_syntax(c):
    t = _tree(c)
    t[_first(t, lambda n: "split" in n)]["at"] = " +1e-3"
    return c


@row("tree_open_leaf_on_proved", "di-positive", names=("'assumption_2'",))
def _open_leaf(c):
    t = _tree(c)
    n = t[_first(t, lambda n: n.get("leaf") == "u")]
    n.pop("u")
    n.pop("mu", None)
    n["leaf"] = "open"
    return c


@row("sampled_data_tree_with_an_open_leaf_on_proved", "di-positive-bounded", names=("'sampled_data'",))
def _sd_open(c):
    t = claim(c, "sampled_data")["evidence"]["tree"]
    n = t[_first(t, lambda n: n.get("leaf") in ("u", "gain"))]
    for k in ("u", "gain", "mu"):
        n.pop(k, None)
    n["leaf"] = "open"
    return c


# ---- rejected: witnesses --------------------------------------------------------------------
@row("segment_witness_end_outside_the_domain", "di-negative", names=("'assumption_2'",))
def _seg_out(c):
    w = claim(c, "assumption_2")["evidence"]["witness"]
    w["z1"] = [str(F(t) * 100) for t in w["z1"]]
    return c


@row("segment_witness_of_length_zero", "di-negative", names=("'assumption_2'",))
def _seg_zero(c):
    w = claim(c, "assumption_2")["evidence"]["witness"]
    w["z1"] = list(w["z0"])
    return c


@row("segment_witness_with_zero_pieces", "di-negative", names=("'assumption_2'",))
def _seg_pieces(c):
    claim(c, "assumption_2")["evidence"]["witness"]["pieces"] = 0
    return c


@row("point_witness_outside_S_e", "di-negative-bounded", names=("'assumption_2'",))
def _point_out(c):
    w = claim(c, "assumption_2")["evidence"]["witness"]
    w["z"] = [str(F(t) * 3) for t in w["z"]]
    return c


@row("failed_assumption_2_restated_as_proved", "di-negative", names=("'assumption_2'",))
def _flip(c):
    set_status(claim(c, "assumption_2"), "proved")
    return rederive(c)


@row("foreign_witness_refutes_a_true_assumption_2", "di-positive", names=("'assumption_2'",))
def _foreign(c):
    w = copy.deepcopy(claim(shipped("di-negative"), "assumption_2")["evidence"]["witness"])
    a = claim(c, "assumption_2")
    set_status(a, "failed")
    for k in ("sos", "tree"):
        a["evidence"].pop(k, None)
    a["evidence"]["witness"] = w
    return rederive(c)


# ---- rejected: the claim graph and derived statuses ----------------------------------------
@row("theorem_1_without_a_required_dependency", "scalar", names=("'theorem_1'",))
def _g1(c):
    claim(c, "theorem_1")["depends_on"].remove("assumption_2")
    return c


@row("self_dependency", "scalar", names=("'tube'",))
def _g2(c):
    claim(c, "tube")["depends_on"].append("tube")
    return c


@row("dependency_cycle", "scalar", names=("'tube'", "'theorem_1'", "'property_3'",
                                          "'mpc_initial_feasibility'"))
def _g3(c):
    claim(c, "tube")["depends_on"].append("theorem_1")
    return c


@row("duplicate_claim", "scalar", names=("'tube'",))
def _g4(c):
    c["claims"].append(copy.deepcopy(claim(c, "tube")))
    return c


@row("missing_claim", "scalar", names=("'sampled_data'",))
def _g5(c):
    c["claims"] = [x for x in c["claims"] if x["id"] != "sampled_data"]
    return c


@row("proved_theorem_1_resting_on_an_inconclusive_extra_dependency", "scalar",
     names=("'theorem_1'",))
def _g6(c):
    claim(c, "theorem_1")["depends_on"].append("sampled_data")
    return c


@row("derived_claim_drops_what_its_hypotheses_trust", "scalar", names=("'theorem_1'",))
def _g7(c):
    claim(c, "theorem_1")["trusted"] = []
    return c


@row("theorem_1_sampled_data_proved_over_an_inconclusive_margin", "scalar",
     names=("'theorem_1_sampled_data'",))
def _g8(c):
    set_status(claim(c, "theorem_1_sampled_data"), "proved")
    return c


@row("sampled_data_proved_without_evidence", "scalar", names=("'sampled_data'",))
def _g9(c):
    set_status(claim(c, "sampled_data"), "proved")
    return rederive(c)


@row("inconclusive_assumption_2_carrying_an_sos_proof", "scalar", names=("'assumption_2'",))
def _g10(c):
    set_status(claim(c, "assumption_2"), "inconclusive")
    return rederive(c)


@row("property_4_proved_over_an_inconclusive_assumption_1", "scalar", names=("'property_4'",))
def _g12(c):
    set_status(claim(c, "assumption_1"), "inconclusive")
    return c


@row("mpc_proved_over_an_inconclusive_tube", "scalar", names=("'mpc_initial_feasibility'",))
def _g14(c):
    set_status(claim(c, "tube"), "inconclusive")
    return c


@row("proved_theorem_1_with_a_remaining_text", "scalar", names=("'theorem_1'",))
def _g15(c):
    claim(c, "theorem_1")["remaining"] = "nothing"
    return c


@row("inconclusive_without_a_remaining_text", "scalar", names=("'tube'",))
def _g17(c):
    set_status(claim(c, "tube"), "inconclusive")
    claim(c, "tube")["remaining"] = None
    return rederive(c)


@row("failed_tube", "scalar", names=("'tube'",))
def _g18(c):
    set_status(claim(c, "tube"), "failed")
    return rederive(c)


@row("failed_assumption_1", "scalar", names=("'assumption_1'",))
def _g19(c):
    set_status(claim(c, "assumption_1"), "failed")
    return rederive(c)


@row("a_claim_resting_on_the_optional_envelope", "pendulum-envelope",
     names=("assumption_2_envelope",))
def _g20(c):
    claim(c, "theorem_1")["depends_on"].append("assumption_2_envelope")
    return rederive(c)


@row("initial_state_refutation_naming_a_row_of_V", "scalar", names=("'mpc_initial_feasibility'",))
def _g16(c):
    m = claim(c, "mpc_initial_feasibility")
    set_status(m, "failed")
    m["evidence"] = {"refutation": {"kind": "initial_state", "violates": {"set": "V", "row": 0}}}
    return rederive(c)


# ---- rejected: constraint_sets (only where the certificate has the claim) ------------------
def _cs(c):
    if not any(x["id"] == "constraint_sets" for x in c["claims"]):
        pytest.skip("this certificate has no constraint_sets claim")
    return claim(c, "constraint_sets")


@row("constraint_sets_S_x_in_X_c_proved_without_bounds", "scalar", names=("'constraint_sets'",))
def _cs1(c):
    cs = _cs(c)
    part = cs["evidence"]["S_x_in_X_c"]
    part.update(status="proved", bounds=[], witness=None)
    statuses = [p["status"] for k, p in cs["evidence"].items() if k != "x_in_D"]   # x_in_D: no status
    set_status(cs, _combine(statuses))
    return rederive(c)


@row("constraint_sets_X_d_in_X_c_refuted_by_a_point_inside_X_c", "scalar", names=("'constraint_sets'",))
def _cs2(c):
    cs = _cs(c)
    cs["evidence"]["X_d_in_X_c"].update(status="failed", bounds=[], witness={"point": ["1/2"], "row": 0})
    set_status(cs, "failed")
    return rederive(c)


@row("constraint_sets_initial_state_refuted_although_inside", "scalar", names=("'constraint_sets'",))
def _cs3(c):
    cs = _cs(c)
    cs["evidence"]["initial_state"].update(status="failed", violates={"set": "X_d", "row": 0})
    set_status(cs, "failed")
    return rederive(c)


@row("constraint_sets_status_not_the_combination_of_its_parts", "scalar", names=("'constraint_sets'",))
def _cs4(c):
    cs = _cs(c)
    set_status(cs, "proved" if cs["status"] != "proved" else "inconclusive")
    return rederive(c)


# ---- rejected: sampled_data ------------------------------------------------------------------
def _sd(c):
    return claim(c, "sampled_data")["evidence"]


@row("sampled_data_delta_zero", "di-positive-bounded", names=("'sampled_data'",))
def _s1(c):
    _sd(c)["delta"] = ["0"] * len(_sd(c)["delta"])
    return c


@row("sampled_data_M_zero", "di-positive-bounded", names=("'sampled_data'",))
def _s2(c):
    _sd(c)["M"] = ["0"] * len(_sd(c)["M"])
    return c


@row("sampled_data_nu_zero", "di-positive-bounded", names=("'sampled_data'",))
def _s3(c):
    _sd(c)["nu"] = dict.fromkeys(_sd(c)["nu"], "0")
    return c


@row("sampled_data_L_zero", "di-positive-bounded", names=("'sampled_data'",))
def _s4(c):
    _sd(c)["L"] = {k: ["0"] * len(v) for k, v in _sd(c)["L"].items()}
    return c


@row("sampled_data_u_max_zero", "di-positive-bounded", names=("'sampled_data'",))
def _s5(c):
    _sd(c)["u_max"] = "0"
    return c


@row("sampled_data_dt_zero", "di-positive-bounded", names=("'sampled_data'",))
def _s7(c):
    _sd(c)["dt"] = "0"
    return c


@row("sampled_data_low_level_margin_not_the_design", "di-positive-bounded", names=("'sampled_data'",))
def _s8(c):
    _sd(c)["low_level_margin"] = "1000"
    return c


@row("sampled_data_tightening_not_trusted", "di-positive-bounded", names=("'sampled_data'",))
def _s9(c):
    claim(c, "sampled_data")["trusted"] = []
    return c


@row("sampled_data_failed", "di-positive-bounded", names=("'sampled_data'",))
def _s10(c):
    set_status(claim(c, "sampled_data"), "failed")
    return rederive(c)


# ---- rejected: tube, terminal set, refutations, S_e_outer, plan, Lipschitz, property_4 -------
DI = "double-integrator"


@row("tube_s0_negative", DI, names=("'tube'",))
def _t2(c):
    claim(c, "tube")["evidence"]["directions"][0]["support"][0] = "-1/1000"
    return c


@row("tube_last_support_far_too_low", DI, names=("'tube'",))
def _t1(c):
    s = claim(c, "tube")["evidence"]["directions"][0]["support"]
    s[-1] = str(F(s[-1]) / 2)
    return c


@row("tube_direction_twice", DI, names=("'tube'",))
def _t3(c):
    ds = claim(c, "tube")["evidence"]["directions"]
    ds.append(copy.deepcopy(ds[0]))
    return c


@row("tube_direction_negated", DI, names=("'tube'",))
def _t4(c):
    d = claim(c, "tube")["evidence"]["directions"][0]
    d["c"] = [str(-F(x)) for x in d["c"]]
    return c


@row("tube_S_e_bar_box_side_missing", DI, names=("'tube'",))
def _t5(c):
    claim(c, "tube")["evidence"]["S_e_outer_box"]["upper"][0] = None
    return c


@row("tube_negative_multiplier", DI, names=("'tube'",))
def _t6(c):
    lam = claim(c, "tube")["evidence"]["directions"][0]["multipliers"]
    lam[0][0] = "-1"
    return c


@row("A_K_center_moved", DI, names=("data.A_K",))
def _t7(c):
    c["data"]["A_K"]["center"][0][0] = str(F(c["data"]["A_K"]["center"][0][0]) + F(1, 10**6))
    return c


@row("terminal_set_mu_halved", DI, names=("'terminal_set_rpi'",))
def _r1(c):
    f = claim(c, "terminal_set_rpi")["evidence"]["facets"][0]
    f["mu"] = [str(F(x) / 2) for x in f["mu"]]
    return c


@row("terminal_set_box_removed_where_the_radius_enters", "scalar", names=("'terminal_set_rpi'",))
def _r2(c):
    b = claim(c, "terminal_set_rpi")["evidence"]["X_F_box"]
    b["upper"] = [None] * len(b["upper"])
    return c


@row("terminal_set_shrunk_100x", DI, names=("'terminal_set_rpi'", "'tube'", "'assumption_3'"))
def _r3(c):
    c["data"]["X_F"]["b"] = [str(F(x) / 100) for x in c["data"]["X_F"]["b"]]
    return c


@row("terminal_set_width_refutation_with_a_stated_X_F", "scalar", names=("'terminal_set_rpi'",))
def _r4(c):
    r = claim(c, "terminal_set_rpi")
    set_status(r, "failed")
    r["evidence"] = {"refutation": copy.deepcopy(WIDTH_C1)}
    return rederive(c)


@row("terminal_set_width_refutation_with_points_outside_S_e_bar", "scalar",
     names=("'terminal_set_rpi'", "'assumption_3'"))
def _r5(c):
    _loose_box_width(c)       # the refutation's points e = +-10 are outside the shipped S_e_bar
    c["data"]["S_e_outer"]["b"] = shipped("scalar")["data"]["S_e_outer"]["b"]
    return rederive(c)


@row("mode_refutation_with_lambda_below_one", "scalar", names=("'terminal_set_rpi'",))
def _r6(c):
    _loose_box_width(c)
    c["data"]["S_e_outer"]["b"] = shipped("scalar")["data"]["S_e_outer"]["b"]
    box = {"upper": [{"value": "1", "multipliers": ["1", "0", "0", "0"]}],
           "lower": [{"value": "1", "multipliers": ["0", "1", "0", "0"]}]}
    ref = {"kind": "mode", "l": ["1"], "lambda": "1/2", "C_box": box,
           "w_plus": ["1/20"], "w_minus": ["-1/20"]}
    claim(c, "terminal_set_rpi")["evidence"] = {"refutation": ref}
    claim(c, "assumption_3")["evidence"] = {"refutation": copy.deepcopy(ref)}
    return rederive(c)


@row("assumption_3_point_refutation_inside_C", "scalar", names=("'assumption_3'",))
def _r7(c):
    a3 = claim(c, "assumption_3")
    set_status(a3, "failed")
    a3["evidence"] = {"refutation": {"kind": "point", "x": ["1/2"], "violates": {"set": "X", "row": 0}}}
    return rederive(c)


@row("plan_input_moved", DI, names=("'mpc_initial_feasibility'",))
def _m1(c):
    v = claim(c, "mpc_initial_feasibility")["evidence"]["inputs"]
    v[0] = [str(F(x) + 100) for x in v[0]]
    return c


@row("plan_one_input_short", DI, names=("'mpc_initial_feasibility'",))
def _m2(c):
    claim(c, "mpc_initial_feasibility")["evidence"]["inputs"].pop()
    return c


@row("jacobian_stated_zero", DI, names=("'assumption_1'",))
def _j1(c):
    j = claim(c, "assumption_1")["evidence"]
    j["jacobian_f"] = [[["0", "0"]] * len(r) for r in j["jacobian_f"]]
    j["lipschitz_f"] = "0"
    return c


@row("jacobian_grid_of_zero_cells", DI, names=("'assumption_1'",))
def _j2(c):
    j = claim(c, "assumption_1")["evidence"]
    j["splits"] = [0] * len(j["splits"])
    return c


@row("jacobian_grid_too_large", DI, names=("'assumption_1'",))
def _j3(c):
    j = claim(c, "assumption_1")["evidence"]
    j["splits"] = [10**6] * len(j["splits"])
    return c


@row("S_e_outer_failed_on_a_facet_that_holds", DI, names=("'S_e_outer'",))
def _e1(c):
    s = claim(c, "S_e_outer")
    set_status(s, "failed")
    s["evidence"]["failing_facet"] = 0
    return rederive(c)


@row("Q_e_inverse_wrong", DI, names=("'S_e_outer'",))
def _e2(c):
    q = claim(c, "S_e_outer")["evidence"]["Q_e_inverse"]
    q[0][0] = str(F(q[0][0]) * 2)
    return c


@row("property_4_failed", DI, names=("'property_4'",))
def _p4(c):
    set_status(claim(c, "property_4"), "failed")
    return c


@row("property_4_wrong_h_e_at_zero", DI, names=("'property_4'",))
def _p5(c):
    claim(c, "property_4")["evidence"]["h_e_at_zero"] = "0"
    return c


# ---- rejected: assumption_2_envelope -----------------------------------------------------------
ENV = "pendulum-envelope"


def _env(c):
    return claim(c, "assumption_2_envelope")


@row("envelope_proof_stretched_to_s_1", ENV, names=("'assumption_2_envelope'",))
def _ev1(c):
    ev = _env(c)["evidence"]
    ev.update(s_proved="1", s_failed=None, witness=None, ranges={"x_theta": ["-3", "3"]})
    return c


@row("envelope_failed_with_a_witness_away_from_the_centre", ENV, names=("'assumption_2_envelope'",))
def _ev2(c):
    e = _env(c)
    ev = e["evidence"]
    set_status(e, "failed")
    ev.update(s_failed="0", s_proved=None)
    ev.pop("proof")
    ev.pop("ranges")
    return c


@row("envelope_proved_without_the_D_s_caveat", ENV, names=("'assumption_2_envelope'",))
def _ev4(c):
    _env(c)["trusted"] = []
    return c


@row("envelope_centre_moved", ENV, names=("'assumption_2_envelope'",))
def _ev5(c):
    _env(c)["evidence"]["centre"] = ["1"]
    return c


@row("envelope_refuted_below_s_proved", ENV, names=("'assumption_2_envelope'",))
def _ev7(c):
    w = copy.deepcopy(claim(c, "assumption_2")["evidence"]["witness"])
    _env(c)["evidence"]["refuted"] = {"s": "1/2", "witness": w}
    return c


# ---- bad input ---------------------------------------------------------------------------------
@row("design_file_missing", "scalar", expect=2)
def _bad1(c):
    c["design"]["path"] = "/nonexistent/design.toml"
    return c


@row("not_json", "scalar", expect=2)
def _bad2(c):
    return json.dumps(c)[:-10]


@row("float_where_a_rational_must_be", "scalar", names=("'tube'",))
def _bad3(c):
    claim(c, "tube")["evidence"]["directions"][0]["support"][1] = 0.1
    return c


@row("design_hash_of_another_file", "scalar", names=("SHA-256",))
def _bad4(c):
    c["design"]["sha256"] = "0" * 64
    return c


# ---- rejected: what is proved, checked at run time or taken on trust (caveats.py) ----------
REGULARITY = _certs.REGULARITY


@row("regularity_dropped_where_the_low_level_margin_is_not_0", "di-positive-bounded-margin",
     names=("'assumption_2'",))
def _regularity_margin(c):          # the QP the low level runs has rows >= 0.2, not the condition's
    a2 = claim(c, "assumption_2")
    a2["trusted"] = [t for t in a2["trusted"] if t != REGULARITY]
    a2["evidence"]["strict"] = True
    return c


@row("regularity_dropped_without_a_strict_tree", "di-positive", names=("'assumption_2'",))
def _regularity_no_strict(c):
    a2 = claim(c, "assumption_2")
    a2["trusted"] = [t for t in a2["trusted"] if t != REGULARITY]
    a2["evidence"].pop("strict", None)
    return c


@row("regularity_dropped_with_strict_on_an_sos_proof_without_a_tree", "di-positive",
     names=("'assumption_2'",))
def _strict_without_tree(c):        # an SOS identity gives >= 0 only: no strict margin
    a2 = claim(c, "assumption_2")
    a2["evidence"].pop("tree", None)
    a2["evidence"]["strict"] = True
    a2["trusted"] = [t for t in a2["trusted"] if t != REGULARITY]
    return c


@row("planner_item_moved_to_checked_at_run_time_without_the_runtime", "scalar-floor",
     names=("'tube'",))
def _run_time_without_runtime(c):   # the design has no [runtime] table: nothing is checked at run time
    t = claim(c, "tube")
    t["trusted"] = [x for x in t["trusted"] if x != _certs.ENFORCES]
    t["checked_at_run_time"] = [_certs.ENFORCES]
    return c


@row("plant_model_claimed_checked_at_run_time", "scalar-floor", names=("'assumption_1'",))
def _run_time_plant(c):
    claim(c, "assumption_1")["checked_at_run_time"] = [_certs.PLANT]
    return c


@row("x_stays_in_D_dropped_where_the_reach_leaves_D", "pendulum", names=("'theorem_1'",))
def _stays_dropped(c):              # X is not a box: the reach is not decided (a design fact)
    for cid in ("theorem_1", "theorem_1_sampled_data"):
        t = claim(c, cid)
        t["trusted"] = [x for x in t["trusted"] if x != _certs.STAYS]
    return c


@row("x_in_D_claimed_where_the_reach_leaves_D", "pendulum", names=("'constraint_sets'",))
def _stays_claimed(c):
    claim(c, "constraint_sets")["evidence"]["x_in_D"] = {"holds": True, "reason": "forged"}
    return c


# ------------------------------------------------------------------ the table
def _params():
    for name, cert, fn, expect, names, xfail in ROWS:
        marks = [pytest.mark.xfail(strict=True, reason=xfail)] if xfail else []
        yield pytest.param(cert, fn, expect, names, id=name, marks=marks)


@pytest.mark.parametrize(("cert", "forge", "expect", "names"), list(_params()))
def test_forgery_is_rejected(cert, forge, expect, names, tmp_path):
    if _certs.baseline(cert) not in (0, 1):
        pytest.skip(f"certificates/{cert}.json is not accepted by the live checker "
                    f"(exit {_certs.baseline(cert)}): regenerate the certificates first")
    report = run(forge(shipped(cert)), tmp_path)
    if expect == 2:
        assert report is None, f"accepted as input: exit {report.exit_code}"
        return
    assert report is not None, "the forgery was taken for bad input (exit 2), not rejected"
    assert report.exit_code == 3, (f"forgery accepted: exit {report.exit_code}; "
                                   + "; ".join(f"{r.id}={r.status}" for r in report.results))
    assert any(n in (report.rejected or "") for n in names), \
        f"rejected, but not naming {names}: {report.rejected}"


def test_every_row_has_a_distinct_name():
    names = [r[0] for r in ROWS]
    assert len(names) == len(set(names))
