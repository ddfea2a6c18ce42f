"""Regenerate the emitted certificates: ``python tools/regenerate.py``.

A maintainers' script, not part of the installed package. Run from the repository root
(or pass ``--root``). Certifies every example design listed in :data:`DESIGNS` and writes
``certificates/<design name>.json`` (validated, atomic), with the design path recorded
relative to the repository root so that ``mrverify check`` finds it from anywhere in the
tree, and ``certificates/schema.json``; with no design named, also
``certificates/README.md``. Prints one line per design.

``python tools/regenerate.py examples/scalar/scalar-floor.toml`` regenerates one
certificate; ``--root DIR`` reads the designs from, and writes into, another tree.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DESIGNS = (
    "examples/segway/example1.toml",
    "examples/segway/example2.toml",
    "examples/segway/example2-exact.toml",
    "examples/segway/published-code/example1.toml",
    "examples/segway/published-code/example2.toml",
    "examples/scalar/scalar.toml",
    "examples/scalar/scalar-floor.toml",
    "examples/scalar/scalar-unstable.toml",
    "examples/scalar/scalar-infeasible-start.toml",
    "examples/scalar/scalar-expression-error-set.toml",
    "examples/scalar/scalar-singular-dynamics.toml",
    "examples/double-integrator/double-integrator.toml",
    "examples/double-integrator/double-integrator-no-position-feedback.toml",
    "examples/double-integrator/double-integrator-outside-start.toml",
    "examples/planar-double-integrator/planar-double-integrator.toml",
    "examples/cart-pole/cart-pole.toml",
    "examples/acc/acc.toml",
    "examples/assumption2/di-positive.toml",
    "examples/assumption2/di-negative.toml",
    "examples/assumption2/di-negative-bounded.toml",
    "examples/assumption2/di-zero.toml",
    "examples/assumption2/di-positive-bounded.toml",
    "examples/assumption2/di-positive-bounded-margin.toml",
    "examples/assumption2/pendulum.toml",
    "examples/assumption2/pendulum-bounded.toml",
    "examples/assumption2/pendulum-envelope.toml",
    "examples/assumption2/pendulum-gain.toml",
    "examples/uncertainty/first-order-lag.toml",
    "examples/uncertainty/double-integrator-jitter.toml",
    "examples/chains/integrator-8.toml",
    "examples/chains/coupled-8.toml",
)


#: Designs certified with ``envelope=True`` (the claim ``assumption_2_envelope``).
ENVELOPE = ("examples/assumption2/pendulum-envelope.toml",)


def certificate_path(root: Path, name: str) -> Path:
    return root / "certificates" / f"{name}.json"


_A2 = ("A test design of Assumption 2's methods (docs, methods: Assumption 2): only its "
       "`assumption_2` and `sampled_data` claims are what the design is about; its planner part "
       "is not tuned for Theorem 1. ")

NOTES = {
    "di-positive": _A2 + "b/c > 0: Assumption 2 is proved by both methods.",
    "di-negative": _A2 + "b/c < 0, U = R: Assumption 2 is refuted by a segment witness.",
    "di-negative-bounded": _A2 + "b/c < 0, bounded U: Assumption 2 is refuted by a point witness.",
    "di-zero": _A2 + "b = 0: the condition holds with equality on a set; SOS proves Assumption 2, "
        "branch and bound leaves boxes open and never says failed.",
    "di-positive-bounded": _A2 + "Bounded U: Assumption 2 and the sampled-data margin are proved, "
        "with the low level's tightening by nu taken on trust.",
    "di-positive-bounded-margin": _A2 + "The low level's margin 0.2 >= nu is stated in the design, so "
        "`sampled_data` is proved without that trust.",
    "pendulum": _A2 + "A trigonometric system: Assumption 2 is proved by both methods.",
    "pendulum-envelope": _A2 + "|w| <= 10 on |theta| <= 3: Assumption 2 is refuted; its certificate also "
        "has `assumption_2_envelope` (certify --envelope): proved for |theta| <= 105/64, refuted at 27/16.",
    "pendulum-gain": _A2 + "A rational row (input gain 1/(2 + cos theta)): SOS clears the denominator, its sign proved.",
    "pendulum-bounded": _A2 + "Bounded U: Assumption 2 is proved; the sampled-data margin exceeds "
        "the room available, so `sampled_data` is inconclusive.",
    "planar-double-integrator": "Two uncoupled copies of the double integrator with two inputs: "
        "the tube floor is proved; Assumption 2 is inconclusive (its methods handle one input).",
    "acc": "Adaptive cruise control (Ames et al.): the tube floor, a terminal set and a plan "
        "are proved; Assumption 2 is refuted (at a point of S_x the h_x row needs more braking "
        "than U allows), so Theorem 1 is not proved.",
    "cart-pole": "Barto, Sutton and Anderson's cart-pole at 20 Hz: the tube floor and a terminal "
        "set are proved; Assumption 2 is refuted (a segment witness), so Theorem 1 is not proved.",
    "segway-example1": "Every claim of the tube floor is proved: S_e ⊆ S_e_bar, the tube, a "
        "terminal set X_F (a cylinder, unbounded along p_x) that is robust positive invariant "
        "for every A_K in the enclosure, and a plan from x(0). Theorem 1 is nevertheless "
        "**not** proved: Assumption 2 is refuted (the CLF-CBF QP is infeasible at a point of I "
        "with v in V; the Assumption 2 methods carry the counterexample).",
    "segway-example2": "With the paper's X_d = {|theta| <= 0.78} and the box S_e_bar, **no** "
        "terminal set exists: the tube along theta grows wider than the 1.56 the constraint "
        "allows (width refutation after about 30 steps), so Assumption 3 fails for every "
        "choice of X_F inside C.",
    "segway-example2-exact": "Example 2 with S_e_outer.kind = \"exact\" (the ellipsoid's own "
        "support in the tube): a terminal set X_F (30 facets) is proved robust positive "
        "invariant, and Assumption 3 and Property 3 with it; Assumption 2 is refuted as for "
        "the box, so Theorem 1 is not proved.",
    "segway-published-example1": "The published code's terminal sets are provably empty: "
        "A_K keeps the eigenvalue 1 of the position integrator and |p| <= 10 bounds it, while "
        "every step the error box moves l'x (l its left eigenvector) by a fixed amount; after "
        "about 40 steps the tube is wider than C.",
    "segway-published-example2": "As published-code Example 1: no robust positive invariant "
        "set exists inside C (width refutation).",
    "scalar": "x_dot = -x + w: every claim of the tube floor, Assumptions 1-3 and Properties "
        "3-4 are proved, but Theorem 1 is **not**: X_c = [-2, 2] is bounded and the design has "
        "no h_x, so S_x = R is not inside X_c (`constraint_sets` is refuted by the point "
        "x = 3 of S_x), and the paper's proof of x(t) ∈ X_c needs S_x ⊆ X_c. An h_x with "
        "S_x ⊆ X_c (or X_c = R) would leave nothing refuted: see scalar-floor.",
    "scalar-floor": "The scalar system with the floor X_c = {x >= -2} kept by the state barrier "
        "h_x = x + 3/2: S_x = {x >= -3/2} lies in X_c (one LP-duality bound), Assumption 2 "
        "holds with the h_x row, and Theorem 1 is proved. The sampled-data claim is "
        "inconclusive: U is unbounded, so no bound on the QP's input (and no hold margin) "
        "is proved.",
    "scalar-unstable": "A_K ≈ 1.58: the width refutation shows that no terminal set exists.",
    "scalar-infeasible-start": "x(0) = 1.5 violates x <= 1: the MPC is infeasible at t = 0.",
    "scalar-expression-error-set": "S_e given by an expression: S_e_outer is inconclusive "
        "(the ellipsoid test of S_e ⊆ S_e_bar does not apply to an expression), so everything resting on it is inconclusive.",
    "scalar-singular-dynamics": "f has a pole inside the verification domain: no finite "
        "Jacobian bound exists there, so assumption_1 is inconclusive (and property_4 with it).",
    "double-integrator": "Every claim of the tube floor is proved (A_K is known exactly up to "
        "the enclosure: A is nilpotent, e^{AT} = I + A T); Theorem 1 is not, because X_c is a "
        "bounded box and there is no h_x, so S_x = R^2 is not inside X_c (`constraint_sets`).",
    "double-integrator-no-position-feedback": "Without position feedback no terminal set "
        "exists (width refutation along the left eigenvector of the eigenvalue 1).",
    "double-integrator-outside-start": "p(0) = 6 violates p <= 5: the MPC is infeasible at t = 0.",
}

HEADER = """# certificates/

Certificates (`mrverify-certificate/1`, `mrverify/format/SPEC.md`) of every example design,
and `schema.json`, a copy of the certificate schema. Regenerate them all, from the repository
root, with

    python tools/regenerate.py

(it also rewrites this file). `tests/certify/test_emitted.py` fails when a design file changed
after its certificate was written (the SHA-256 no longer matches), and runs `mrverify check`
on each. Check one by hand with `mrverify check certificates/<name>.json`.

A claim is `proved` only with exact evidence that the independent checker re-verifies;
`failed` carries a refutation it re-verifies too; `inconclusive` says what is left.
`theorem_1` is proved only when every claim it rests on is, `constraint_sets` among them
(X_d ⊆ X_c, S_x = {h_x >= 0} ⊆ X_c and x(0) ∈ S_x ∩ X_d, the paper's standing hypotheses): a
design with a bounded X_c and no h_x has S_x = R^n, which is not inside X_c, so its Theorem 1
is not proved even when everything else is.
"""


def render_readme(rows: list[tuple[str, str, dict]]) -> str:
    """certificates/README.md: per design, the claims and their status."""
    out = [HEADER]
    for name, rel, status in rows:
        out.append(f"## {name}\n\nDesign `{rel}`. {NOTES.get(name, '')}\n")
        out.append("| claim | status |\n|---|---|")
        out += [f"| `{cid}` | {st} |" for cid, st in status.items()]
        out.append("")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    from mrverify.certify import certify
    from mrverify.design import load_design
    from mrverify.format import write_certificate

    p = argparse.ArgumentParser(prog="python tools/regenerate.py",
                                description="Regenerate certificates/*.json of the example designs.")
    p.add_argument("--root", default=".", help="repository root (default: the working directory)")
    p.add_argument("--workers", type=int, default=1,
                   help="processes per certificate (default 1; the certificates are the same)")
    p.add_argument("designs", nargs="*", help="a subset of the example designs (paths)")
    args = p.parse_args(argv)
    root = Path(args.root)
    rows = []
    for rel in args.designs or DESIGNS:
        design = load_design(root / rel)
        cert = certify(design, workers=args.workers, design_path=rel, envelope=rel in ENVELOPE)
        out = certificate_path(root, design.name)
        write_certificate(out, cert)
        status = {c["id"]: c["status"] for c in cert["claims"]}
        rows.append((design.name, rel, status))
        sys.stdout.write(f"{out}: theorem_1 {status['theorem_1']}\n")
    from mrverify.format import schema_files
    from mrverify.io import atomic_write_text

    atomic_write_text(root / "certificates" / "schema.json", schema_files()["mrverify-certificate-1.json"])
    if not args.designs:
        atomic_write_text(root / "certificates" / "README.md", render_readme(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
