"""What each claim takes on trust, as the checker derives it (SPEC.md, "Trusted").

The certificate's ``trusted`` lists are the generator's words; the checker does not take
them as they are. For every claim it computes its own list from the claim's kind, the
design, and (where they change it) the claim's status and evidence, and requires every
item of it in the certificate's list (a missing item is a rejection naming the claim and
``trusted``). What ``check`` prints as taken on trust, and reports in ``--json``, is the
checker's list. Extra items of the certificate are accepted (a claim that takes more on
trust claims less) and not printed. A derived claim takes on trust what every claim it
rests on (transitively) does.

For a design run by the certified runtime (``[runtime] monitor = true``) the planner's
items (:data:`RUN_TIME`) are not taken on trust but checked at run time: :func:`split`
moves them to the claim's ``checked_at_run_time`` list, which must equal the certificate's
(as a set: an item claimed checked that the checker does not derive is a rejection, and so
is one left out).

The texts are the checker's own copies; a certificate that words a caveat differently is
rejected, so a reader can rely on the printed words.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from mrverify.check.assumption2.domain import STAYS_PHRASE, domain_proved

__all__ = ["MAX_TRUSTED", "required", "missing", "PLANT", "LIPSCHITZ_DOMAIN", "RESET",
           "PLANNER_ENFORCES", "PLANNER_PROBLEM", "STAYS_IN_D", "ARB", "REGULARITY",
           "TIGHTENING", "HELD", "ENVELOPE_STAYS", "ENVELOPE_REGULARITY", "regularity_proved",
           "RUN_TIME", "split",
           "THEOREMS", "stays_in_d_proved"]

#: The most items a claim's ``trusted`` list may have (more is a rejection).
MAX_TRUSTED = 1000

PLANT = "the design file's f and g model the plant (x_dot = f(x) + g(x) w)"
LIPSCHITZ_DOMAIN = "the Lipschitz property is shown on the verification domain only"
RESET = ("the planner resets its state to the measured state at every t_k "
         "(x_bar^+ = Δ(x^-) = x^+, paper eq. errorDynForCLF-CBF), so e^+ = 0")
PLANNER_ENFORCES = ("the planner enforces the stated tightened constraints a'x_k <= b - s_k(a) "
                    "and a'(v_k + K x_k) <= b - s_k(K'a)")
PLANNER_PROBLEM = ("the planner's problem is the one stated: the tightened constraints of the "
                   "tube claim with the terminal set X_F of the certificate")
STAYS_IN_D = (f"the closed loop {STAYS_PHRASE} (the claim covers I within D only; D is not "
              "implied by S_x and its rows are not CBF rows of the QP)")
ARB = "python-flint's arb ball arithmetic is correct"
REGULARITY = ("regularity (not proved): the QP's solution is locally Lipschitz in (x, x_bar, v), "
              "as the CBF invariance argument needs; grad h_e != 0 where h_e = 0 holds for the "
              "ellipsoid (h_e = 0 gives e != 0, and grad h_e = -2 Q_e e)")
TIGHTENING = ("the low level tightens its CBF rows by nu (low_level.sampled_data_margin): the "
              "design's margin is \"auto\" (a float the controller computes) or below nu")
HELD = "v is held between planner updates"
ENVELOPE_STAYS = ("the closed loop keeps x in D_s and the planner keeps v in V_s (the claim says "
                  "where Assumption 2 holds, not that the loop stays there; nothing here proves it)")
ENVELOPE_REGULARITY = ("regularity (not proved): the QP's solution is locally Lipschitz, as the "
                       "CBF invariance argument needs")


def _a2_derivation(ctx: Any) -> Any:
    """The checker's Assumption 2 derivation of the design (cached), or None."""
    cache = ctx._cache
    if "a2_derive" not in cache:
        from mrverify.check.assumption2.derive import derive

        try:
            cache["a2_derive"] = derive(ctx.design)
        except (ValueError, ZeroDivisionError, TypeError, ArithmeticError):
            cache["a2_derive"] = None
    return cache["a2_derive"]


def _domain_proved(claim: dict, ctx: Any, *, flows: bool) -> bool:
    """Whether the checker proves that I lies in D for this claim (its own decision,
    lowered by an ``evidence.domain`` that says ``trusted``). A claim with no evidence (not
    attempted, or nothing to attempt it with) keeps the item."""
    if not claim.get("evidence"):
        return False
    return _decided(claim, ctx, flows)


def _decided(claim: dict, ctx: Any, flows: bool) -> bool:
    der = _a2_derivation(ctx)
    if der is None:
        return False
    try:
        return bool(domain_proved(claim, der, flows=flows))
    except (KeyError, TypeError, ValueError, IndexError, ArithmeticError):
        return False


def regularity_proved(claim: dict, ctx: Any) -> bool:
    """Whether the checker takes the QP's regularity as proved for this ``assumption_2`` claim.

    From the design and the verified evidence only: the claim is ``proved`` with a complete tree
    (no ``open`` leaf; the verifier checks that it covers the root box) whose every closed leaf
    is checked with every row strictly positive (``evidence.strict``, which
    the verifier re-evaluates with ``> 0``; a leaf that is not strict rejects the claim), so a
    strictly feasible u exists at every point of I ∩ D (Slater's condition; U must have
    interior, from the checker's derivation); the objective |u|^2 + c1 gamma^2 is strongly
    convex (c1 > 0, the design's exact value); and the low level enforces exactly these rows
    (``low_level.sampled_data_margin`` exactly 0). Then the QP's solution is locally
    Lipschitz (Hager 1979; Morris, Powell and Ames 2013).
    """
    ev = claim.get("evidence") or {}
    if claim.get("status") != "proved" or ev.get("strict") is not True or "tree" not in ev:
        return False
    if any(node.get("leaf") == "open" for node in ev["tree"]):
        return False            # proved by SOS; the tree's open boxes show no strict margin
    design = ctx.design
    c1 = design.exact.get("low_level.c1")
    if c1 is None or not c1 > 0:
        return False
    if design.low_level.sampled_data_margin == "auto" or \
            design.exact.get("low_level.sampled_data_margin", 0) != 0:
        return False
    der = _a2_derivation(ctx)
    if der is None:
        return False
    lo, hi = der.u_lower, der.u_upper          # one input (the condition's)
    return lo is None or hi is None or lo < hi


def _assumption_2(claim: dict, ctx: Any) -> list[str]:
    out = [PLANT]
    if claim["status"] != "failed" and not _domain_proved(claim, ctx, flows=False):
        out.append(STAYS_IN_D)
    return out + [ARB] + ([] if regularity_proved(claim, ctx) else [REGULARITY])


def _sampled_data(claim: dict, ctx: Any) -> list[str]:
    out = [] if _domain_proved(claim, ctx, flows=True) else [STAYS_IN_D]
    if "low_level_margin" not in claim.get("evidence", {}):
        out.append(TIGHTENING)
    return out + [HELD, ARB]


def _envelope(claim: dict, ctx: Any) -> list[str]:
    return [PLANT] + ([] if claim["status"] == "failed" else [ENVELOPE_STAYS]) + [ARB, ENVELOPE_REGULARITY]


#: claim id -> its own caveats (derived claims: none of their own; see :func:`required`).
_OWN: dict[str, Callable[[dict, Any], list[str]]] = {
    "constraint_sets": lambda c, ctx: [],
    "S_e_outer": lambda c, ctx: [],
    "tube": lambda c, ctx: [PLANNER_ENFORCES] if c["status"] == "proved" else [],
    "terminal_set_rpi": lambda c, ctx: [],
    "assumption_1": lambda c, ctx: [PLANT, LIPSCHITZ_DOMAIN],
    "assumption_2": _assumption_2,
    "assumption_3": lambda c, ctx: [],
    "mpc_initial_feasibility": lambda c, ctx: [PLANNER_PROBLEM],
    "property_4": lambda c, ctx: [RESET],
    "sampled_data": _sampled_data,
    "assumption_2_envelope": _envelope,
}


def required(claim: dict, ctx: Any, closure: Iterable[str] = (),
             known: dict[str, tuple[str, ...]] | None = None) -> tuple[str, ...]:
    """The checker's list of what ``claim`` takes on trust.

    ``closure``: for a derived claim, the claims it rests on (transitively), whose lists
    ``known`` (id -> the checker's list) already holds; their union is its list.
    """
    cid = claim["id"]
    own = _OWN.get(cid)
    items = list(own(claim, ctx)) if own is not None else []
    for dep in sorted(closure):
        items += list((known or {}).get(dep, ()))
    if cid in THEOREMS and STAYS_IN_D in items and stays_in_d_proved(ctx):
        items = [t for t in items if t != STAYS_IN_D]
    return tuple(dict.fromkeys(items))


#: The derived claims that conclude on the closed loop, where "x stays in D" can be deduced.
THEOREMS = ("theorem_1", "theorem_1_sampled_data")


def stays_in_d_proved(ctx: Any) -> bool:
    """Whether the checker proves that Theorem 1 keeps x in D (cached): one planner period's
    reach from X under V, plus S_e, lies strictly inside D (:mod:`.stays_in_d`), so up to the
    first time x would leave D it lies in D's interior, and there is no such time. Derived from
    the checked ``data`` only. The claims on I ∩ D themselves (``assumption_2``,
    ``sampled_data``) keep the item: they are about points, not the loop."""
    cache = ctx._cache
    if "stays_in_d" not in cache:
        from mrverify.check.claims.stays_in_d import decide

        try:
            cache["stays_in_d"] = decide(ctx.data)[0]
        except (ValueError, ZeroDivisionError, TypeError, ArithmeticError, IndexError):
            cache["stays_in_d"] = False
    return cache["stays_in_d"]


#: The items the certified runtime (``mrverify.runtime``) checks before applying each plan.
RUN_TIME = (PLANNER_ENFORCES, PLANNER_PROBLEM, RESET)


def split(items: Iterable[str], design: Any) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """``(trusted, checked_at_run_time)`` of the checker's list ``items`` for ``design``.

    A design with ``[runtime] monitor = true`` is run by the certified runtime, which checks
    the planner's items (:data:`RUN_TIME`) before applying each plan: they leave ``trusted``
    for ``checked_at_run_time``. Any other design checks nothing at run time. Derived from the
    design only, never from the certificate.
    """
    items = tuple(items)
    if not getattr(design, "runtime_monitor", False):
        return items, ()
    return (tuple(t for t in items if t not in RUN_TIME), tuple(t for t in items if t in RUN_TIME))


def missing(stated: Iterable[str], needed: Iterable[str]) -> list[str]:
    """The items of ``needed`` that ``stated`` does not list (exact words)."""
    have = set(stated)
    return [t for t in needed if t not in have]
