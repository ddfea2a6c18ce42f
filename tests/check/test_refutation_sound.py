"""Terminal-set refutations and S_e_outer ``failed`` rest on the design, never on a stated object.

SPEC.md, "Refutations", ``S_e_outer``, ``terminal_set_rpi``, ``assumption_3``:
- a ``mode``/``width`` refutation takes its points in a set every S_e_bar the design can mean
  contains (``box``: S_e's tight bounding box; ``polytope``/``exact``: S_e; ``given``: the
  design's rows), so a loose stated box refutes nothing;
- stated rows of a ``box``/``polytope``/``exact`` S_e_bar must contain S_e (``data.S_e_outer``),
  and ``S_e_outer failed`` is accepted for ``given`` only;
- a ``point`` refutation (of the stated X_F) never makes ``assumption_3`` failed;
- a stated K (``lqr``) admits no terminal refutation.
The generator side: its refutation points lie in those sets exactly.
"""

from __future__ import annotations

import copy
import json
import random
from fractions import Fraction as F
from pathlib import Path

import pytest

import mrverify
from mrverify.check import check_certificate
from tests.check import _certs

ROOT = Path(mrverify.__file__).resolve().parents[1]
CERTS = ROOT / "certificates"
DERIVED = ("property_3", "theorem_1", "theorem_1_sampled_data")


def shipped(name: str) -> dict:
    cert = json.loads((CERTS / f"{name}.json").read_text(encoding="utf-8"))
    cert["design"]["path"] = str((ROOT / cert["design"]["path"]).resolve())
    return cert


def claim(cert: dict, cid: str) -> dict:
    return next(c for c in cert["claims"] if c["id"] == cid)


def set_status(c: dict, status: str) -> None:
    c["status"] = status
    c["remaining"] = "forged: not proved" if status == "inconclusive" else None


_closure = _certs.closure_of


def rederive(cert: dict) -> dict:
    by_id = {c["id"]: c for c in cert["claims"]}
    for cid in ("property_4", *DERIVED):
        if cid not in by_id:
            continue
        deps = _closure(cert, cid)
        st = [by_id[d]["status"] for d in deps] + (["proved"] if cid == "property_4" else [])
        status = ("proved" if all(s == "proved" for s in st)
                  else "failed" if "failed" in st else "inconclusive")
        set_status(by_id[cid], status)
        if cid in DERIVED:
            for d in deps:
                for t in by_id[d]["trusted"]:
                    if t not in by_id[cid]["trusted"]:
                        by_id[cid]["trusted"].append(t)
    return cert


def run(cert: dict, tmp_path: Path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps(cert), encoding="utf-8")
    return check_certificate(path)


def usable(name: str) -> dict:
    report = check_certificate(CERTS / f"{name}.json")
    if report.exit_code not in (0, 1):
        pytest.skip(f"certificates/{name}.json is not accepted by the live checker: regenerate")
    return shipped(name)


def drop_terminal_set(c: dict) -> dict:
    """X_F null: the tube loses its X_F rows, mpc_initial_feasibility has nothing to prove."""
    c["data"]["X_F"] = None
    t = claim(c, "tube")
    t["evidence"]["directions"] = [d for d in t["evidence"]["directions"]
                                   if d["source"]["set"] != "X_F"]
    set_status(t, "inconclusive")
    m = claim(c, "mpc_initial_feasibility")
    set_status(m, "inconclusive")
    m["evidence"] = {}
    return c


def with_refutation(c: dict, ref: dict) -> dict:
    for cid in ("terminal_set_rpi", "assumption_3"):
        set_status(claim(c, cid), "failed")
        claim(c, cid)["evidence"] = {"refutation": copy.deepcopy(ref)}
    return rederive(c)


def width_scalar(e: str, k: int = 1) -> dict:
    return {"kind": "width", "c": ["1"], "k": k,
            "C_upper": {"value": "1", "multipliers": ["1", "0", "0", "0"]},
            "C_lower": {"value": "1", "multipliers": ["0", "1", "0", "0"]},
            "e_plus": [[e]] * k, "e_minus": [[f"-{e}"]] * k}


# ---------------------------------------------------------------- hole 1: loose stated box
def test_loose_box_with_points_of_the_loose_box_is_rejected(tmp_path):
    c = drop_terminal_set(usable("scalar"))
    c["data"]["S_e_outer"]["b"] = ["10", "10"]
    r = run(with_refutation(c, width_scalar("10")), tmp_path)
    assert r.exit_code == 3 and "'terminal_set_rpi'" in r.rejected
    assert "tight bounding box" in r.rejected


def test_loose_box_with_points_of_S_e_does_not_refute_scalar(tmp_path):
    """e = +-1/10 (S_e's own box): the inequality fails, as X = [-1, 1] is RPI for scalar."""
    c = drop_terminal_set(usable("scalar"))
    c["data"]["S_e_outer"]["b"] = ["10", "10"]
    r = run(with_refutation(c, width_scalar("1/10", k=5)), tmp_path)
    assert r.exit_code == 3 and "is not above the width of C" in r.rejected


def _unstable_width(c: dict) -> dict:
    return claim(c, "terminal_set_rpi")["evidence"]["refutation"]


def test_box_design_points_just_outside_the_tight_box_are_rejected(tmp_path):
    c = usable("scalar-unstable")
    ref = _unstable_width(c)
    assert ref["kind"] == "width"
    ref["e_plus"][0] = [str(F(1, 10) + F(1, 10**30))]
    claim(c, "assumption_3")["evidence"] = {"refutation": copy.deepcopy(ref)}
    r = run(c, tmp_path)
    assert r.exit_code == 3 and "'terminal_set_rpi'" in r.rejected
    assert "tight bounding box" in r.rejected


def test_box_design_points_on_the_tight_box_are_accepted(tmp_path):
    """e = +-1/10 exactly (the corner of S_e's bounding box) refutes scalar-unstable."""
    c = usable("scalar-unstable")
    ref = _unstable_width(c)
    ref["e_plus"] = [["1/10"]] * ref["k"]
    ref["e_minus"] = [["-1/10"]] * ref["k"]
    claim(c, "assumption_3")["evidence"] = {"refutation": copy.deepcopy(ref)}
    r = run(c, tmp_path)
    assert r.exit_code == 1, r.rejected
    assert {x.id: x.verdict.status for x in r.results}["terminal_set_rpi"] == "failed"


def test_a_stated_lqr_gain_admits_no_refutation(tmp_path):
    """acc (planner.K.lqr): data.K is stated; a refutation for it refutes nothing of the design."""
    c = usable("acc")
    assert "lqr" in Path(c["design"]["path"]).read_text(encoding="utf-8")
    drop_terminal_set(c)
    ref = {"kind": "width", "c": c["data"]["X"]["A"][0], "k": 1,
           "C_upper": {"value": "0", "multipliers": []}, "C_lower": {"value": "0", "multipliers": []},
           "e_plus": [["0"] * len(c["data"]["states"])], "e_minus": [["0"] * len(c["data"]["states"])]}
    r = run(with_refutation(c, ref), tmp_path)
    assert r.exit_code == 3 and "'terminal_set_rpi'" in r.rejected
    assert "stated K" in r.rejected


# ---------------------------------------------------------------- hole 2: tight stated box
def test_tight_box_is_not_the_designs(tmp_path):
    c = usable("scalar")
    c["data"]["S_e_outer"]["b"] = ["1/100", "1/100"]
    r = run(c, tmp_path)
    assert r.exit_code == 3 and r.rejected.startswith("data.S_e_outer")


def test_box_rows_touching_S_e_are_accepted(tmp_path):
    """b = 1/10 exactly (b^2 = (Q_e^-1)_11) is S_e's bounding box: accepted."""
    c = usable("scalar")
    c["data"]["S_e_outer"]["b"] = ["1/10", "1/10"]    # smaller g: every dual bound still holds
    r = run(c, tmp_path)
    assert r.exit_code == 1, r.rejected


def test_S_e_outer_failed_is_never_accepted_for_a_box(tmp_path):
    c = usable("scalar")
    s = claim(c, "S_e_outer")
    set_status(s, "failed")
    s["evidence"]["failing_facet"] = 0
    r = run(rederive(c), tmp_path)
    assert r.exit_code == 3 and "'S_e_outer'" in r.rejected and "never accepted" in r.rejected


def test_polytope_row_cutting_S_e_is_rejected(tmp_path):
    c = shipped("double-integrator")
    b = c["data"]["S_e_outer"]["b"]
    b[-1] = str(F(b[-1]) / 2)
    r = run(c, tmp_path)
    assert r.exit_code == 3 and r.rejected.startswith("data.S_e_outer"), r.rejected


# ---------------------------------------------------------------- hole 3: stated X_F
def _stated_xf(c: dict, x: str, status: str) -> dict:
    c["data"]["X_F"] = {"A": [["1"], ["-1"]], "b": ["5", "5"]}
    set_status(claim(c, "tube"), "inconclusive")
    set_status(claim(c, "terminal_set_rpi"), "inconclusive")
    set_status(claim(c, "mpc_initial_feasibility"), "inconclusive")
    a3 = claim(c, "assumption_3")
    set_status(a3, status)
    a3["evidence"] = {"refutation": {"kind": "point", "x": [x], "violates": {"set": "X", "row": 0}}}
    return rederive(c)


def test_point_refutation_never_makes_assumption_3_failed(tmp_path):
    r = run(_stated_xf(usable("scalar"), "3", "failed"), tmp_path)
    assert r.exit_code == 3 and "'assumption_3'" in r.rejected
    assert "another terminal set may exist" in r.rejected


def test_point_refutation_under_inconclusive_is_verified(tmp_path):
    r = run(_stated_xf(usable("scalar"), "3", "inconclusive"), tmp_path)
    assert r.exit_code == 1, r.rejected
    a3 = next(x for x in r.results if x.id == "assumption_3")
    assert "stated X_F is not inside C" in a3.verdict.message
    assert a3.verdict.status == "inconclusive"


def test_point_refutation_under_inconclusive_that_does_not_hold(tmp_path):
    r = run(_stated_xf(usable("scalar"), "1/2", "inconclusive"), tmp_path)
    assert r.exit_code == 3 and "'assumption_3'" in r.rejected


# ---------------------------------------------------------------- the generator's points
def test_generator_ellipsoid_points_are_inside_S_e():
    from mrverify.certify.ellipsoid_support import EllipsoidSupport
    from mrverify.certify.terminal import _ellipsoid_point

    class Bar:
        H, b = [], []

        @staticmethod
        def contains(e):
            return True

    class Ctx:
        S_bar = Bar()

    rng = random.Random(7)
    for _ in range(40):
        n = rng.randint(1, 4)
        L = [[F(rng.randint(-9, 9), rng.randint(1, 9)) if j <= i else F(0) for j in range(n)]
             for i in range(n)]
        for i in range(n):
            L[i][i] = F(rng.randint(1, 9), rng.randint(1, 9))
        Q = [[sum((L[i][k] * L[j][k] for k in range(n)), F(0)) for j in range(n)] for i in range(n)]
        Ctx.Q_e = Q
        es = EllipsoidSupport(Q)
        d = [F(rng.randint(-20, 20), rng.randint(1, 7)) for _ in range(n)]
        if not any(d):
            continue
        e = _ellipsoid_point(Ctx, es, d)
        assert e is not None
        quad = sum((e[i] * Q[i][j] * e[j] for i in range(n) for j in range(n)), F(0))
        assert quad <= 1
        best = float(es.quad(d)) ** 0.5           # max of d'e over S_e
        got = float(sum((a * b for a, b in zip(d, e, strict=True)), F(0)))
        assert got <= best * (1 + 1e-12) and got >= best * (1 - 1e-9)


def test_generator_box_corner_is_inside_the_tight_box():
    from mrverify.certify.terminal import _sqrt_down, _sqrt_recip_down

    for s in (F(1, 100), F(2), F(1, 3), F(10**6 + 1, 7), F(1, 10**12)):
        r = _sqrt_down(s)
        assert r * r <= s and float(r) > float(s) ** 0.5 * (1 - 1e-14)
        t = _sqrt_recip_down(s)
        assert t * t * s <= 1 and float(t) > (1 / float(s) ** 0.5) * (1 - 1e-14)


def _scalar_unstable_variant(tmp_path: Path, outer: str) -> Path:
    text = (ROOT / "examples/scalar/scalar-unstable.toml").read_text(encoding="utf-8")
    text = text.replace('[sets.S_e_outer]\nkind = "box"', "[sets.S_e_outer]\n" + outer)
    assert outer in text
    path = tmp_path / "variant.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.mark.parametrize("outer", ['kind = "exact"',
                                   'kind = "given"\nset = { lower = [-0.1], upper = [0.1] }'])
def test_generator_refutes_scalar_unstable_for_other_kinds(outer, tmp_path):
    """The width refutation with points in S_e (exact) or in the given box, certified and checked."""
    from mrverify.certify.claims import certify
    from mrverify.design import load_design
    from mrverify.format import write_certificate

    design_file = _scalar_unstable_variant(tmp_path, outer)
    cert = certify(load_design(design_file), assumption2=False, design_path=str(design_file))
    assert claim(cert, "terminal_set_rpi")["status"] == "failed"
    write_certificate(tmp_path / "c.json", cert)
    r = check_certificate(tmp_path / "c.json")
    assert r.exit_code == 1, r.rejected
    assert {x.id: x.verdict.status for x in r.results}["assumption_3"] == "failed"


def test_a_given_S_e_bar_cutting_S_e_is_no_design():
    """kind = "given": the loader refuses rows that cut S_e (exactly), so S_e_outer 'failed'
    (accepted by the checker for "given" only, re-verified on the derived rows) is unreachable
    for an ellipsoidal S_e; for box/polytope/exact it is never accepted."""
    from mrverify.design import DesignError, load_design_bytes

    text = (ROOT / "examples/scalar/scalar-unstable.toml").read_text(encoding="utf-8").replace(
        '[sets.S_e_outer]\nkind = "box"',
        '[sets.S_e_outer]\nkind = "given"\nset = { lower = [-0.05], upper = [0.05] }')
    with pytest.raises(DesignError, match="does not contain S_e"):
        load_design_bytes(text.encode(), "variant.toml")
