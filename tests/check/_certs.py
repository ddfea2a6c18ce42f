"""Hand-made certificates for the scalar integrator of ``data/integrator.toml``.

x_dot = w, T = 1/2, K = -1 (paper convention): A_bar = 1, B_bar = 1/2, A_K = 1/2,
B_K = 1/2 exactly. S_e = {|e| <= 1/10} = S_e_bar = W. N = 2, so
h(E_1, ±1) = 1/10, h(E_2, ±1) = 1/10 + 1/20 = 3/20. X = [-1, 1], V = [-2, 2],
X_F = [-1/2, 1/2]: A_K X_F ⊕ W = [-7/20, 7/20] ⊆ X_F. From x_0 = 1/2 the zero plan
gives x_1 = 1/4, x_2 = 1/8, inside X_F ⊖ E_2 = [-7/20, 7/20]. Every number below is
this arithmetic, written by hand; nothing comes from the generator.
"""

from __future__ import annotations

import copy
import hashlib
import json
import shutil
from functools import cache
from pathlib import Path

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).resolve().parents[2]

DEPS = {
    "constraint_sets": [],
    "S_e_outer": [], "tube": [], "terminal_set_rpi": [], "assumption_1": [],
    "assumption_2": [], "assumption_3": ["terminal_set_rpi"],
    "mpc_initial_feasibility": ["tube"],
    "property_3": ["S_e_outer", "tube", "assumption_3", "mpc_initial_feasibility"],
    "property_4": ["assumption_1"], "sampled_data": ["assumption_2"],
    "theorem_1": ["constraint_sets", "assumption_1", "assumption_2", "assumption_3",
                  "mpc_initial_feasibility", "property_3", "property_4"],
    "theorem_1_sampled_data": ["theorem_1", "sampled_data"],
}

# What the checker requires each claim to take on trust (mrverify/check/claims/caveats.py),
# written out by hand: the checker compares the words exactly.
PLANT = "the design file's f and g model the plant (x_dot = f(x) + g(x) w)"
LIPSCHITZ = "the Lipschitz property is shown on the verification domain only"
RESET = ("the planner resets its state to the measured state at every t_k "
         "(x_bar^+ = Δ(x^-) = x^+, paper eq. errorDynForCLF-CBF), so e^+ = 0")
ENFORCES = ("the planner enforces the stated tightened constraints a'x_k <= b - s_k(a) "
            "and a'(v_k + K x_k) <= b - s_k(K'a)")
PROBLEM = ("the planner's problem is the one stated: the tightened constraints of the "
           "tube claim with the terminal set X_F of the certificate")
STAYS = ("the closed loop keeps x in the verification domain D (the claim covers I within D "
         "only; D is not implied by S_x and its rows are not CBF rows of the QP)")
ARB = "python-flint's arb ball arithmetic is correct"
REGULARITY = ("regularity (not proved): the QP's solution is locally Lipschitz in (x, x_bar, v), "
              "as the CBF invariance argument needs; grad h_e != 0 where h_e = 0 holds for the "
              "ellipsoid (h_e = 0 gives e != 0, and grad h_e = -2 Q_e e)")
TIGHTENING = ("the low level tightens its CBF rows by nu (low_level.sampled_data_margin): the "
              "design's margin is \"auto\" (a float the controller computes) or below nu")
HELD = "v is held between planner updates"
TRUSTED = {
    "assumption_1": [PLANT, LIPSCHITZ], "tube": [ENFORCES], "mpc_initial_feasibility": [PROBLEM],
    "property_4": [RESET], "assumption_2": [PLANT, STAYS, ARB, REGULARITY],
    "sampled_data": [STAYS, TIGHTENING, HELD, ARB],
}


def _walk(deps_of, cid: str) -> list[str]:
    """The claims ``cid`` rests on, transitively (``deps_of(c)``: those ``c`` names)."""
    seen, stack = [], list(deps_of(cid))
    while stack:
        d = stack.pop()
        if d not in seen:
            seen.append(d)
            stack.extend(deps_of(d))
    return seen


def closure(cid: str) -> list[str]:
    return _walk(DEPS.__getitem__, cid)


def trusted_of(cid: str) -> list[str]:
    """The hand-made certificates' ``trusted``: a claim's own items, or its closure's."""
    items = list(TRUSTED.get(cid, []))
    for d in sorted(closure(cid)):
        items += TRUSTED.get(d, [])
    return list(dict.fromkeys(items))


def constraint_sets_evidence() -> dict:
    """X_c = R (no rows), no h_x (S_x = R), x(0) = 1/2 in X_d = [-1, 1]."""
    return {"X_d_in_X_c": {"status": "proved", "bounds": [], "witness": None},
            "S_x_in_X_c": {"form": "all", "status": "proved", "bounds": [], "witness": None},
            "initial_state": {"status": "proved", "violates": None}}


def bound(value: str, multipliers: list[str]) -> dict:
    return {"value": value, "multipliers": multipliers}


def box1(up: str, lo: str) -> dict:
    """Box of an interval {x <= up, -x <= lo} written as rows [1], [-1]."""
    return {"upper": [bound(up, ["1", "0"])], "lower": [bound(lo, ["0", "1"])]}


def claim(cid: str, status: str, evidence: dict, remaining: str | None = None) -> dict:
    return {"id": cid, "statement": {"words": f"{cid} holds", "symbols": cid}, "status": status,
            "method": "by hand", "depends_on": list(DEPS[cid]), "trusted": trusted_of(cid),
            "seconds": 0.0,
            "evidence": evidence, "remaining": remaining}


def tube_evidence() -> dict:
    s = ["0", "1/10", "3/20"]
    lam_plus = [["1", "0"], ["1/2", "0"]]     # G' lambda_j = (A_K^j)' c = (1/2)^j for c = +1
    lam_minus = [["0", "1"], ["0", "1/2"]]
    dirs = []
    for name in ("X", "X_F"):
        dirs.append({"source": {"set": name, "row": 0}, "c": ["1"], "support": list(s),
                     "multipliers": copy.deepcopy(lam_plus)})
        dirs.append({"source": {"set": name, "row": 1}, "c": ["-1"], "support": list(s),
                     "multipliers": copy.deepcopy(lam_minus)})
    # rows of V mapped by K = -1: V row 0 (w <= 2) is the state direction -1
    dirs.append({"source": {"set": "V", "row": 0}, "c": ["-1"], "support": list(s),
                 "multipliers": copy.deepcopy(lam_minus)})
    dirs.append({"source": {"set": "V", "row": 1}, "c": ["1"], "support": list(s),
                 "multipliers": copy.deepcopy(lam_plus)})
    return {"S_e_outer_box": box1("1/10", "1/10"), "directions": dirs}


def integrator(design: Path) -> dict:
    """The certificate of ``design`` (a copy of data/integrator.toml): all but A2 proved."""
    raw = design.read_bytes()
    open_ = "the Assumption 2 methods are not implemented"
    claims = [
        claim("constraint_sets", "proved", constraint_sets_evidence()),
        claim("S_e_outer", "proved", {"Q_e_inverse": [["1/100"]]}),
        claim("tube", "proved", tube_evidence()),
        claim("terminal_set_rpi", "proved", {
            "X_F_box": box1("1/2", "1/2"),
            "facets": [{"mu": ["1/2", "0"], "nu": ["1", "0"]},
                       {"mu": ["0", "1/2"], "nu": ["0", "1"]}]}),
        claim("assumption_1", "proved", {
            "reset": "affine", "splits": [2], "jacobian_f": [[["0", "0"]]],
            "jacobian_g": [[[["0", "0"]]]], "lipschitz_f": "0", "lipschitz_g": ["0"],
            "attained": "f and g are constant"}),
        claim("assumption_2", "inconclusive", {}, open_),
        claim("assumption_3", "proved", {
            "X": [bound("1/2", ["1", "0"]), bound("1/2", ["0", "1"])],
            "V": [bound("1/2", ["0", "1"]), bound("1/2", ["1", "0"])]}),
        claim("mpc_initial_feasibility", "proved", {"inputs": [["0"], ["0"], ["0"]]}),
        claim("property_3", "proved", {}),
        claim("property_4", "proved", {"h_e_at_zero": "1"}),
        claim("sampled_data", "inconclusive", {}, open_),
        claim("theorem_1", "inconclusive", {}, "waits for assumption_2"),
        claim("theorem_1_sampled_data", "inconclusive", {}, "waits for theorem_1, sampled_data"),
    ]
    return {
        "schema": "mrverify-certificate/1", "tool": {"name": "mrverify", "version": "0.1.0"},
        "solvers": [], "created": "2026-12-16T00:00:00Z",
        "design": {"name": "scalar-integrator", "sha256": hashlib.sha256(raw).hexdigest(),
                   "path": str(design)},
        "data": {
            "states": ["x"], "inputs": ["w"], "period": "1/2", "horizon": 2,
            "A": [["0"]], "B": [["1"]], "reset": {"T": [["1"]], "p": ["0"]},
            "Q_e": [["100"]], "K": [["-1"]],
            "S_e_outer": {"A": [["1"], ["-1"]], "b": ["1/10", "1/10"]},
            "X": {"A": [["1"], ["-1"]], "b": ["1", "1"]},
            "V": {"A": [["1"], ["-1"]], "b": ["2", "2"]},
            "X_F": {"A": [["1"], ["-1"]], "b": ["1/2", "1/2"]},
            "initial_state": ["1/2"], "domain": {"lower": ["-1"], "upper": ["1"]},
            "A_K": {"center": [["1/2"]], "radius": [["0"]]},
        },
        "claims": claims,
    }


def shipped(name: str) -> dict:
    """The shipped certificate ``certificates/<name>.json`` (its design path as written)."""
    return json.loads((ROOT / "certificates" / f"{name}.json").read_text())


def check_edited(tmp: Path, name: str, edit):
    """The checker's report on the shipped certificate ``name`` after ``edit(cert)`` (in place),
    written to ``tmp`` with its design path made absolute."""
    from mrverify.check import check_certificate
    from mrverify.format import dumps

    cert = shipped(name)
    edit(cert)
    cert["design"]["path"] = str(ROOT / cert["design"]["path"])
    path = tmp / f"{name}.json"
    path.write_text(dumps(cert))
    return check_certificate(path)


def closure_of(cert: dict, cid: str) -> list[str]:
    """The claims ``cid`` rests on in ``cert``, transitively."""
    by_id = {c["id"]: c for c in cert["claims"]}
    return _walk(lambda c: by_id[c]["depends_on"], cid)


@cache
def baseline(name: str) -> int:
    """The live checker's exit code on the shipped certificate ``name`` (2: not readable)."""
    from mrverify.check import CheckInputError, check_certificate

    try:
        return check_certificate(ROOT / "certificates" / f"{name}.json").exit_code
    except CheckInputError:
        return 2


def find(cert: dict, cid: str) -> dict:
    return next(c for c in cert["claims"] if c["id"] == cid)


def copy_design(tmp: Path, name: str = "integrator.toml", edit=None) -> Path:
    """A copy of a test design in ``tmp`` (optionally with its text edited)."""
    target = tmp / name
    shutil.copy(DATA / name, target)
    if edit is not None:
        target.write_text(edit(target.read_text()))
    return target


def variant(cert: dict, **changes) -> dict:
    out = copy.deepcopy(cert)
    for cid, (status, evidence, remaining) in changes.items():
        c = find(out, cid)
        c["status"], c["evidence"], c["remaining"] = status, evidence, remaining
    return out


def mode_refutation() -> dict:
    """K = 0: A_K = 1, the mode l = 1 is bounded by C = [-1, 1] and W moves it by 1/5."""
    return {"kind": "mode", "l": ["1"], "lambda": "1",
            "C_box": {"upper": [bound("1", ["1", "0", "0", "0"])],
                      "lower": [bound("1", ["0", "1", "0", "0"])]},
            "w_plus": ["1/10"], "w_minus": ["-1/10"]}


def no_feedback(design: Path) -> dict:
    """The certificate of integrator.toml with gain 0: no terminal set exists (refuted)."""
    cert = integrator(design)
    cert["data"]["K"] = [["0"]]
    cert["data"]["X_F"] = None
    cert["data"]["A_K"]["center"] = [["1"]]
    s_x = ["0", "1/10", "1/5"]
    dirs = [{"source": {"set": "X", "row": 0}, "c": ["1"], "support": s_x,
             "multipliers": [["1", "0"], ["1", "0"]]},
            {"source": {"set": "X", "row": 1}, "c": ["-1"], "support": s_x,
             "multipliers": [["0", "1"], ["0", "1"]]}]
    dirs += [{"source": {"set": "V", "row": i}, "c": ["0"], "support": ["0", "0", "0"],
              "multipliers": [["0", "0"], ["0", "0"]]} for i in range(2)]
    find(cert, "tube")["evidence"] = {"S_e_outer_box": box1("1/10", "1/10"), "directions": dirs}
    return variant(
        cert,
        terminal_set_rpi=("failed", {"refutation": mode_refutation()}, None),
        assumption_3=("failed", {"refutation": mode_refutation()}, None),
        mpc_initial_feasibility=("inconclusive", {}, "there is no terminal set"),
        property_3=("failed", {}, None),
        theorem_1=("failed", {}, None),
        theorem_1_sampled_data=("failed", {}, None),
    )
