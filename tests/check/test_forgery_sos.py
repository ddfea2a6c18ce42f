"""Forged SOS proofs of Assumption 2: every structural element is the checker's, not the certificate's.

Each forgery of ``FALSE_PROOFS`` is arithmetically perfect (the identity holds coefficient by
coefficient, every Gram matrix is PSD) and "proves" a false ``assumption_2`` (the shipped
certificate refutes it with a verified witness) by using an equality that is false on the set:
``lambda (s^2 + c^2 - 1)`` with s, c two variables the checker did not introduce as the sin
and cos of one state. The checker before the fix accepted each of them; now each is rejected
(exit 3, naming ``assumption_2``).

The forgery, for a polynomial row P and a false equality E (E != 0 on the set): an identity
-1 = kappa + v'Mv + sum_j t_j g_j + sum_l c_l E_l (kappa, t_j >= 0, M PSD) times
S = K sum_h h^2 gives P = (P + (1 + kappa) S + S v'Mv) + sum_j t_j S g_j + sum_l c_l S E_l, where
P + S is SOS for K large (a diagonally dominant Gram matrix over the half-degree monomials h).

``STRUCTURE`` holds certificates whose SOS proof uses an element the checker does not derive
(arithmetic otherwise intact); those are checked at the level of ``check_sos``, since the
schema already refuses several of them.
"""

from __future__ import annotations

import copy
import json
import re
import time
from fractions import Fraction
from pathlib import Path

import pytest
import sympy

from mrverify.check import check_certificate
from mrverify.check._exact import CheckFailure
from mrverify.check.assumption2.derive import derive
from mrverify.check.assumption2.sos import MAX_GRAM, check_sos, psd_exact
from mrverify.design import load_design
from mrverify.format import dumps
from tests.check._certs import closure_of

ROOT = Path(__file__).resolve().parents[2]
CERTS = ROOT / "certificates"
STAYS = ("the closed loop keeps x in the verification domain D (the claim covers I within D only; "
         "D is not implied by S_x and its rows are not CBF rows of the QP)")
DERIVED = ("property_3", "theorem_1", "theorem_1_sampled_data")


def _q(x) -> str:
    x = Fraction(x)
    return str(x.numerator) if x.denominator == 1 else f"{x.numerator}/{x.denominator}"


def _claim(cert: dict, cid: str) -> dict:
    return next(c for c in cert["claims"] if c["id"] == cid)


def load(name: str) -> dict:
    cert = json.loads((CERTS / f"{name}.json").read_text())
    cert["design"]["path"] = str(ROOT / cert["design"]["path"])
    return cert


# --- the condition as the forger sees it (sympy, test side) --------------------------------------

class Rows:
    """The design's rows made polynomial (sin, cos -> s_b, c_b; denominators cleared)."""

    def __init__(self, design: Path, trig_box: dict[str, tuple[Fraction, Fraction]] | None = None):
        self.der = der = derive(load_design(design))
        exprs = [der.h_e] + list(der.row_psi) + list(der.row_a)
        subs, extra = {}, []
        for x in der.symbols:
            if x.name.startswith("x_"):
                for kind, fn in (("s", sympy.sin), ("c", sympy.cos)):
                    if any(ex.has(fn(x)) for ex in exprs):
                        sym = sympy.Symbol(f"{kind}_{x.name[2:]}", real=True)
                        subs[fn(x)] = sym
                        extra.append(sym)
        used = set().union(*(sympy.sympify(ex).xreplace(subs).free_symbols for ex in exprs))
        self.gens = [s for s in der.symbols if s in used] + extra
        self.sym = {s.name: s for s in self.gens}
        self.subs, self.trig_box = subs, dict(trig_box or {})
        self.rows, self.dens = [], []
        for name, a, psi in zip(der.row_names, der.row_a, der.row_psi, strict=True):
            a_s, psi_s = a.xreplace(subs), psi.xreplace(subs)
            dp, da = (sympy.fraction(sympy.together(e))[1] for e in (psi_s, a_s))
            own = sympy.Poly(sympy.lcm(sympy.Poly(dp, *self.gens), sympy.Poly(da, *self.gens)),
                             *self.gens).primitive()[1]
            if own.total_degree() == 0:
                self.rows.append((name, sympy.expand(psi_s)))
                continue
            q = own.as_expr()
            lo, hi = self._range(q)
            sign = 1 if lo > 0 else -1
            lo, hi = (lo * Fraction(9, 10), hi * Fraction(11, 10)) if sign > 0 else (lo * Fraction(11, 10), hi * Fraction(9, 10))
            P, A = (sympy.expand(sympy.cancel(sign * q * e)) for e in (psi_s, a_s))
            self.dens.append({"row": name, "q": self.terms(q), "sign": sign, "enclosure": [_q(lo), _q(hi)],
                              "psi": self.terms(P), "a": self.terms(A)})
            self.rows.append((name, P))
        if der.u_upper is not None:
            self.rows.append(("u_upper", sympy.Rational(der.u_upper)))
        if der.u_lower is not None:
            self.rows.append(("u_lower", -sympy.Rational(der.u_lower)))

    def _range(self, q) -> tuple[Fraction, Fraction]:
        """Float extremes of q over a grid of the domain (the checker proves the enclosure)."""
        back = {v: k for k, v in self.subs.items()}
        qx = q.xreplace(back)
        xs = sorted(qx.free_symbols, key=lambda s: s.name)
        bounds = dict(zip(self.der.names, zip(self.der.lower, self.der.upper, strict=True), strict=True))
        f = sympy.lambdify(xs, qx, "math")
        vals = []
        grids = [[float(bounds[s.name][0] + (bounds[s.name][1] - bounds[s.name][0]) * k / 40) for k in range(41)]
                 for s in xs]
        import itertools
        for pt in itertools.product(*grids):
            vals.append(f(*pt))
        return Fraction(min(vals)).limit_denominator(1000), Fraction(max(vals)).limit_denominator(1000)

    def poly(self, ex) -> sympy.Poly:
        return sympy.Poly(sympy.expand(ex), *self.gens)

    def terms(self, ex) -> list:
        return [[list(m), _q(Fraction(int(c.p), int(c.q)))] for m, c in self.poly(ex).terms()]

    def g(self, name: str):
        """A constraint the forgery uses, as the old checker defined it."""
        if name == "h_e":
            return self.der.h_e
        var = name.split(":", 1)[1]
        z = self.sym[var]
        if var[:2] in ("s_", "c_"):
            lo, hi = self.trig_box.get(var, (Fraction(-1), Fraction(1)))
        else:
            i = self.der.names.index(var)
            lo, hi = self.der.lower[i], self.der.upper[i]
        return (z - sympy.Rational(lo)) * (sympy.Rational(hi) - z)


def _gram_rows(M: list[list[Fraction]]) -> list[list[str]]:
    return [[_q(x) for x in r] for r in M]


def forge_row(R: Rows, P, neg: dict) -> dict:
    """An identity "proving" P >= 0 from the negative identity ``neg`` (see the module docstring)."""
    kappa, mvars, M = neg["kappa"], neg["mvars"], neg["M"]
    ident = (kappa + sum(M[i][j] * R.sym[a] * R.sym[b] for i, a in enumerate(mvars) for j, b in enumerate(mvars))
             + sum(t * R.g(g) for g, t in neg["mults"].items())
             + sum(c * (R.sym[s] ** 2 + R.sym[cc] ** 2 - 1) for s, cc, c in neg["lams"]))
    assert sympy.expand(ident + 1) == 0, sympy.expand(ident + 1)
    poly = R.poly(P)
    n = len(R.gens)
    half: dict[tuple, int] = {}
    pairs = []
    for m, c in poly.terms():
        a = tuple(k // 2 for k in m)
        b = tuple(k - j for k, j in zip(m, a, strict=True))
        for h in (a, b):
            half.setdefault(h, len(half))
        pairs.append((half[a], half[b], Fraction(int(c.p), int(c.q))))
    H = list(half)
    k = len(H)
    G = [[Fraction(0)] * k for _ in range(k)]
    for i, j, c in pairs:
        if i == j:
            G[i][i] += c
        else:
            G[i][j] += c / 2
            G[j][i] += c / 2
    K = max((sum(abs(x) for x in r) for r in G), default=Fraction(0)) + 1
    S_terms = [[[2 * e for e in h], K] for h in H]                 # S = K sum h^2
    top = [[G[i][j] + ((1 + Fraction(kappa)) * K if i == j else 0) for j in range(k)] for i in range(k)]
    basis = [list(h) for h in H]
    m_idx = [R.gens.index(R.sym[v]) for v in mvars]
    for a in range(len(mvars)):                                    # S v'Mv over the basis v_a h
        basis += [[e + (1 if t == m_idx[a] else 0) for t, e in enumerate(h)] for h in H]
    size = len(basis)
    gram = [[Fraction(0)] * size for _ in range(size)]
    for i in range(k):
        for j in range(k):
            gram[i][j] = top[i][j]
    for a in range(len(mvars)):
        for b in range(len(mvars)):
            for i in range(k):
                gram[k * (1 + a) + i][k * (1 + b) + i] = K * Fraction(M[a][b])
    row = {"sigma0": {"basis": basis, "gram": _gram_rows(gram)}, "multipliers": [], "lambda": []}
    for g, t in neg["mults"].items():
        row["multipliers"].append({"g": g, "basis": [list(h) for h in H],
                                   "gram": _gram_rows([[K * Fraction(t) if i == j else Fraction(0)
                                                        for j in range(k)] for i in range(k)])})
    for s, cc, c in neg["lams"]:
        row["lambda"].append({"s": s, "c": cc, "poly": [[e, _q(Fraction(c) * K)] for e, _ in S_terms]})
    assert len(basis[0]) == n
    return row


def honest_const(R: Rows, value) -> dict:
    """The true identity value = value (a constant >= 0: a u-side row with u = 0)."""
    return {"sigma0": {"basis": [[0] * len(R.gens)], "gram": [[_q(value)]]}, "multipliers": [], "lambda": []}


def forged_sos(R: Rows, neg: dict) -> dict:
    rows = []
    for name, P in R.rows:
        if name in ("u_upper", "u_lower"):
            rows.append({"row": name, **honest_const(R, P)})
        else:
            rows.append({"row": name, **forge_row(R, P, neg)})
    sos = {"variables": [s.name for s in R.gens], "u": [], "rows": rows}
    if R.dens:
        sos["denominators"] = R.dens
    if R.trig_box:
        sos["trig_box"] = {k: [_q(lo), _q(hi)] for k, (lo, hi) in R.trig_box.items()}
    return sos


# --- negative identities: -1 = kappa + v'Mv + sum t_j g_j + sum c_l E_l, E_l false on the set ------

def _diag_q(der) -> dict[str, Fraction]:
    es = [s for s in der.symbols if s.name.startswith("e_")]
    return {s.name: Fraction(str(-sympy.Poly(der.h_e, *es).coeff_monomial(s ** 2))) for s in es}


def neg_same_e(R: Rows, mu: Fraction) -> dict:
    """lambda (e_k, e_k) for every error e_k: 2 e_k^2 - 1 != 0 on S_e (e_k^2 < 1/2 there).

    t h_e + sum c (2 e_k^2 - 1) = -1 - e'(t (Q - mu I)) e with c = t mu / 2, t = 1 / (n mu / 2 - 1).
    """
    es = [s for s in R.der.symbols if s.name.startswith("e_")]
    n = len(es)
    Q = [[Fraction(str(-sympy.diff(R.der.h_e, a, b) / 2)) for b in es] for a in es]
    if all(Q[i][j] == 0 for i in range(n) for j in range(n) if i != j):   # c_k = t q_k / 2: M = 0
        t = 1 / (sum(Q[i][i] for i in range(n)) / 2 - 1)             # Segway: t = 2/10523
        return {"kappa": 0, "mvars": [], "M": [], "mults": {"h_e": t},
                "lams": [(s.name, s.name, t * Q[i][i] / 2) for i, s in enumerate(es)]}
    t = 1 / (Fraction(n) * mu / 2 - 1)
    M = [[t * (Q[i][j] - (mu if i == j else 0)) for j in range(n)] for i in range(n)]
    assert psd_exact(_gram_rows(M))
    return {"kappa": 0, "mvars": [s.name for s in es], "M": M, "mults": {"h_e": t},
            "lams": [(s.name, s.name, t * mu / 2) for s in es]}


def neg_pair_with_e(R: Rows, other: str, e: str, box: str, hi_sq: Fraction) -> dict:
    """lambda (other, e): other^2 + e^2 - 1 < 0 on the set, with box: hi_sq - other^2 >= 0.

    E + box + h_e / q_e + sum_{k != e} (q_k / q_e) e_k^2 = hi_sq + 1 / q_e - 1 = -kappa0 < 0.
    """
    q = _diag_q(R.der)
    kappa0 = 1 - hi_sq - 1 / q[e]
    assert kappa0 > 0
    rest = [k for k in q if k != e]
    M = [[(q[a] / q[e] / kappa0 if a == b else Fraction(0)) for b in rest] for a in rest]
    return {"kappa": 0, "mvars": rest, "M": M,
            "mults": {box: 1 / kappa0, "h_e": 1 / (q[e] * kappa0)}, "lams": [(other, e, 1 / kappa0)]}


def neg_s_s(R: Rows, s: str, hi_sq: Fraction) -> dict:
    """lambda (s, s): 2 s^2 - 1 < 0 when s^2 <= hi_sq < 1/2 (box: hi_sq - s^2 >= 0)."""
    kappa0 = 1 - 2 * hi_sq
    return {"kappa": 0, "mvars": [], "M": [], "mults": {f"box:{s}": 2 / kappa0}, "lams": [(s, s, 1 / kappa0)]}


# --- the forged certificates ---------------------------------------------------------------------

def with_forged_a2(cert: dict, sos: dict) -> dict:
    """``cert`` with assumption_2 "proved" by ``sos``; the derived claims' statuses follow."""
    bad = copy.deepcopy(cert)
    c = _claim(bad, "assumption_2")
    ev = {"condition": c["evidence"]["condition"], "sos": sos}
    if "domain" in c["evidence"]:
        ev["domain"] = c["evidence"]["domain"]
    c["status"], c["remaining"], c["evidence"] = "proved", None, ev
    if ev.get("domain", {}).get("holds") == "trusted" and STAYS not in c["trusted"]:
        c["trusted"].append(STAYS)
    claims = {x["id"]: x for x in bad["claims"]}
    for cid in DERIVED:
        d = claims[cid]
        deps = closure_of(bad, cid)
        st = [claims[x]["status"] for x in deps]
        d["status"] = "failed" if "failed" in st else ("proved" if all(s == "proved" for s in st) else "inconclusive")
        d["remaining"] = None if d["status"] != "inconclusive" else "waits for " + ", ".join(
            x for x in deps if claims[x]["status"] != "proved")
        for x in deps:
            for t in claims[x].get("trusted", []):
                if t not in d["trusted"]:
                    d["trusted"].append(t)
    return bad


def segway_rows(trig_box=None) -> Rows:
    return Rows(ROOT / "examples/segway/example2-exact.toml", trig_box)


SIN_HI = Fraction(7034, 10000)          # sin(39/50) = 0.70327... <= SIN_HI: 2 SIN_HI^2 < 1


def forgery(kind: str) -> tuple[str, dict]:
    """(certificate name, forged sos evidence) of a ``FALSE_PROOFS`` row."""
    if kind == "segway_lambda_s_eq_c_errors":
        R = segway_rows()
        return "segway-example2-exact", forged_sos(R, neg_same_e(R, Fraction(24)))
    if kind == "di_negative_lambda_s_eq_c_errors":
        R = Rows(ROOT / "examples/assumption2/di-negative.toml")
        return "di-negative", forged_sos(R, neg_same_e(R, Fraction(3, 2)))
    if kind == "di_negative_bounded_lambda_s_eq_c_errors":
        R = Rows(ROOT / "examples/assumption2/di-negative-bounded.toml")
        return "di-negative-bounded", forged_sos(R, neg_same_e(R, Fraction(3, 2)))
    if kind == "segway_lambda_x_and_e_of_one_state":
        R = segway_rows()
        return "segway-example2-exact", forged_sos(
            R, neg_pair_with_e(R, "x_theta", "e_theta", "box:x_theta", Fraction(39, 50) ** 2))
    if kind == "segway_lambda_s_and_e_of_one_state":
        R = segway_rows({"s_theta": (-SIN_HI, SIN_HI)})
        return "segway-example2-exact", forged_sos(
            R, neg_pair_with_e(R, "s_theta", "e_theta", "box:s_theta", SIN_HI ** 2))
    if kind == "segway_lambda_s_twice":
        R = segway_rows({"s_theta": (-SIN_HI, SIN_HI)})
        return "segway-example2-exact", forged_sos(R, neg_s_s(R, "s_theta", SIN_HI ** 2))
    raise KeyError(kind)


FALSE_PROOFS = [
    # (kind, the structural element the forgery fakes)
    ("segway_lambda_s_eq_c_errors", "lambda with s = c = e_k (2 e_k^2 - 1 = 0), the reviewer's forgery"),
    ("di_negative_lambda_s_eq_c_errors", "lambda with s = c = e_p, e_v on a non-diagonal S_e"),
    ("di_negative_bounded_lambda_s_eq_c_errors", "the same with U bounded (u_upper, u_lower honest)"),
    ("segway_lambda_x_and_e_of_one_state", "lambda pair (x_theta, e_theta): two condition variables"),
    ("segway_lambda_s_and_e_of_one_state", "lambda pair (s_theta, e_theta): an s with an error"),
    ("segway_lambda_s_twice", "lambda pair (s_theta, s_theta): 2 sin^2 - 1 = 0"),
]


def forged_certificate(tmp_path: Path, kind: str) -> Path:
    name, sos = forgery(kind)
    bad = with_forged_a2(load(name), sos)
    path = tmp_path / f"{kind}.json"
    path.write_text(dumps(bad))
    return path


@pytest.mark.parametrize("kind, element", FALSE_PROOFS, ids=[k for k, _ in FALSE_PROOFS])
def test_forged_sos_proof_rejected(tmp_path, kind, element):
    path = forged_certificate(tmp_path, kind)
    report = check_certificate(path)
    assert report.exit_code == 3, report.table()
    assert "'assumption_2'" in report.rejected, report.rejected
    assert "lambda" in report.rejected, report.rejected


def test_forged_segway_through_the_cli(tmp_path):
    """The must-show: the reviewer's Segway forgery, through ``mrverify check`` (exit 3)."""
    from mrverify.cli import main
    path = forged_certificate(tmp_path, "segway_lambda_s_eq_c_errors")
    assert main(["check", str(path)]) == 3


def test_forged_identities_are_exact():
    """Each forgery is arithmetically perfect: with its lambda read as the old checker did, the
    identity holds and the Gram matrices are PSD (so only the structure rejects it)."""
    for kind, _ in FALSE_PROOFS:
        _name, sos = forgery(kind)
        for row in sos["rows"]:
            for g in [row["sigma0"]] + row["multipliers"]:
                assert psd_exact(g["gram"]), (kind, row["row"])


# --- structural elements, at the level of check_sos ------------------------------------------------

def _shipped_sos(name: str) -> tuple[object, dict]:
    cert = load(name)
    ev = _claim(cert, "assumption_2")["evidence"]
    return derive(load_design(cert["design"]["path"])), copy.deepcopy(ev["sos"])


def _add_variable(sos: dict, name: str) -> None:
    sos["variables"].append(name)

    def ext(terms):
        for t in terms:
            t[0].append(0)
    ext(sos["u"])
    for d in sos.get("denominators", []):
        for k in ("q", "psi", "a"):
            ext(d[k])
    for r in sos["rows"]:
        for g in [r["sigma0"]] + r["multipliers"]:
            for b in g["basis"]:
                b.append(0)
        for lam in r["lambda"]:
            ext(lam["poly"])


def extra_trig_variable(sos):            # cos(theta) does not occur in the pendulum's rows
    _add_variable(sos, "c_theta")


def extra_condition_variable(sos):       # x_omega is dropped (in no row)
    _add_variable(sos, "x_omega")


def missing_variable(sos):
    sos["variables"] = sos["variables"][:-1]


def lambda_swapped(sos):                 # (c, s) instead of (s, c): the kinds must be right
    lam = sos["rows"][0]["lambda"][0]
    lam["s"], lam["c"] = lam["c"], lam["s"]


def lambda_two_states(sos):
    sos["rows"][0]["lambda"][0]["c"] = "c_omega"


def box_on_error(sos):
    sos["rows"][0]["multipliers"][0]["g"] = "box:e_theta"


def h_x_without_h_x(sos):
    sos["rows"][0]["multipliers"][0]["g"] = "h_x"


def unknown_kind(sos):
    sos["rows"][0]["multipliers"][0]["g"] = "1 - e_theta"


def trig_box_not_introduced(sos):
    sos.setdefault("trig_box", {})["s_omega"] = ["-1", "1"]


def sign_two(sos):
    sos["denominators"][0]["sign"] = 2


def sign_bool(sos):
    sos["denominators"][0]["sign"] = True


def q_zero(sos):
    sos["denominators"][0]["q"] = []


def enclosure_not_proved(sos):
    sos["denominators"][0]["enclosure"] = ["5", "6"]


def denominator_for_plain_row(sos):
    sos["denominators"] = sos.get("denominators", []) + [dict(sos["denominators"][0], row="h_x")]


def row_twice(sos):
    sos["rows"].append(copy.deepcopy(sos["rows"][0]))


def row_omitted(sos):
    sos["rows"] = []


def exponent_bool(sos):
    sos["rows"][0]["sigma0"]["basis"][0][0] = True


def exponent_float(sos):
    sos["rows"][0]["sigma0"]["basis"][0][0] = 1.0


def exponent_negative(sos):
    sos["rows"][0]["sigma0"]["basis"][0][0] = -1


def gram_not_square(sos):
    sos["rows"][0]["sigma0"]["gram"][0].append("0")


STRUCTURE = [
    # (shipped certificate, tamper, what the message says)
    ("pendulum", extra_trig_variable, "sos.variables"),
    ("pendulum", extra_condition_variable, "sos.variables"),
    ("pendulum", missing_variable, "sos.variables"),
    ("pendulum-gain", lambda_swapped, "lambda"),
    ("pendulum-gain", lambda_two_states, "lambda"),
    ("pendulum-gain", box_on_error, "box:e_theta"),
    ("pendulum-gain", h_x_without_h_x, "'h_x'"),
    ("pendulum-gain", unknown_kind, "unknown constraint"),
    ("pendulum-gain", trig_box_not_introduced, "trig_box"),
    ("pendulum-gain", sign_two, "sign"),
    ("pendulum-gain", sign_bool, "sign"),
    ("pendulum-gain", q_zero, "q is not"),
    ("pendulum-gain", enclosure_not_proved, "not proved"),
    ("pendulum-gain", denominator_for_plain_row, "denominators"),
    ("pendulum-gain", row_twice, "sos.rows"),
    ("pendulum-gain", row_omitted, "sos.rows"),
    ("pendulum-gain", exponent_bool, "exponents"),
    ("pendulum-gain", exponent_float, "exponents"),
    ("pendulum-gain", exponent_negative, "exponents"),
    ("pendulum-gain", gram_not_square, "Gram"),
]


def test_shipped_sos_proofs_verify():
    for name in ("pendulum", "pendulum-gain"):
        der, sos = _shipped_sos(name)
        check_sos(der, sos)                 # no CheckFailure


@pytest.mark.parametrize("name, tamper, said", STRUCTURE, ids=[t.__name__ for _, t, _ in STRUCTURE])
def test_structural_element_rejected(name, tamper, said):
    der, sos = _shipped_sos(name)
    tamper(sos)
    with pytest.raises(CheckFailure, match=re.escape(said)):
        check_sos(der, sos)


def test_gram_dimension_bounded():
    der, sos = _shipped_sos("pendulum-gain")
    n, k = MAX_GRAM + 1, len(sos["variables"])
    sos["rows"][0]["sigma0"] = {"basis": [[0] * k] * n, "gram": [["0"] * n for _ in range(n)]}
    with pytest.raises(CheckFailure, match=re.escape(f"at most {MAX_GRAM}")):
        check_sos(der, sos)


@pytest.mark.parametrize("n", [100, 225])
def test_large_gram_fast(n):
    """A dense n x n Gram matrix (m' G m and its PSD test) takes seconds, not minutes."""
    import random
    rnd = random.Random(n)
    der, sos = _shipped_sos("di-positive")
    k = len(sos["variables"])
    basis = [[i, j] for i in range(30) for j in range(30) if i + j <= 30][:n]
    from flint import fmpq, fmpq_mat
    A = fmpq_mat(n, n, [fmpq(rnd.randint(-10**8, 10**8), 10**8) for _ in range(n * n)])
    G = A * A.transpose()
    gram = [[str(G[i, j] + (1 if i == j else 0)) for j in range(n)] for i in range(n)]
    assert k == 2 and len(basis) == n
    sos["rows"][0]["sigma0"] = {"basis": basis, "gram": gram}
    start = time.perf_counter()
    with pytest.raises(CheckFailure, match="identity fails"):   # PSD, but not the row's identity
        check_sos(der, sos)
    took = time.perf_counter() - start
    assert took < 60, took


@pytest.mark.parametrize("kind", [k for k, _ in FALSE_PROOFS])
def test_forgery_is_arithmetically_exact(kind):
    """With the forged lambda pair read as the old checker read it (s^2 + c^2 - 1 for any two
    named variables), the identity holds exactly in the checker's own arithmetic and every Gram
    matrix is PSD: only the structure (which pairs exist) rejects the forgery."""
    from mrverify.check.assumption2.poly import Budget, Ring, cleared_rows, structure, trig_bounds
    from mrverify.check.assumption2.sos import _sigma
    name, sos = forgery(kind)
    der = derive(load_design(load(name)["design"]["path"]))
    st = structure(der)
    ring, budget = Ring(sos["variables"], st.symbols), Budget()
    gen = dict(zip(ring.names, ring.ctx.gens(), strict=True))
    trig = trig_bounds(der, st, sos.get("trig_box", {}))
    g_defs = {"h_e": ring.from_expr(der.h_e)}
    for var, (lo, hi) in list(st.boxes.items()) + list(trig.items()):
        g_defs[f"box:{var}"] = (gen[var] - _fq(lo)) * (_fq(hi) - gen[var])
    names, a_list, psi_list = list(der.row_names), list(der.row_a), list(der.row_psi)
    if der.u_upper is not None:
        names.append("u_upper"), a_list.append(sympy.Integer(-1)), psi_list.append(sympy.Rational(der.u_upper))
    if der.u_lower is not None:
        names.append("u_lower"), a_list.append(sympy.Integer(1)), psi_list.append(-sympy.Rational(der.u_lower))
    cleared = cleared_rows(der, ring, st, sos.get("denominators", []), names, a_list, psi_list, budget)
    rows = {r["row"]: r for r in sos["rows"]}
    for rname, psi, a in cleared:
        r = rows[rname]
        rhs = _sigma(ring, r["sigma0"], budget, rname, "sigma0")      # no CheckFailure
        for m in r["multipliers"]:
            sig = _sigma(ring, m, budget, rname, m["g"])
            rhs += sig * g_defs[m["g"]]
        for lam in r["lambda"]:
            rhs += ring.terms(lam["poly"], budget) * (gen[lam["s"]] ** 2 + gen[lam["c"]] ** 2 - 1)
        assert psi + a * ring.terms(sos["u"], budget) - rhs == 0, (kind, rname)


def _fq(x: Fraction):
    from flint import fmpq
    return fmpq(x.numerator, x.denominator)
