"""The checker's claim table: one row per claim kind (SPEC.md, "Per-claim checker interface").

Each row names the claim id, its ``verify(claim, ctx) -> Verdict`` (imported here, once,
statically), the dependencies a claim of that id must list at least, whether it is derived
(its status recomputed from its dependencies) and whether it is optional (a certificate may
omit it). :func:`check_table` applies the ids and dependencies to a certificate's claims;
everything else of the checker that needs them reads them from here.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from mrverify.check._exact import CheckFailure
from mrverify.check.claims import (
    assumption_1,
    assumption_2,
    assumption_2_envelope,
    assumption_3,
    constraint_sets,
    derived,
    mpc_initial_feasibility,
    property_4,
    s_e_outer,
    sampled_data,
    terminal_set_rpi,
    tube,
)
from mrverify.check.verdict import Verdict

__all__ = ["ClaimKind", "TABLE", "KINDS", "REQUIRED_IDS", "REQUIRED_DEPS", "DERIVED_IDS",
           "check_table", "verifier"]


@dataclass(frozen=True)
class ClaimKind:
    """One claim kind: ``id``, ``verify``, the dependencies it ``requires``, ``derived``, ``optional``."""

    id: str
    verify: Callable[..., Verdict]
    requires: tuple[str, ...] = ()
    derived: bool = False
    optional: bool = False


TABLE: tuple[ClaimKind, ...] = (
    ClaimKind("constraint_sets", constraint_sets.verify),
    ClaimKind("S_e_outer", s_e_outer.verify),
    ClaimKind("tube", tube.verify),
    ClaimKind("terminal_set_rpi", terminal_set_rpi.verify),
    ClaimKind("assumption_1", assumption_1.verify),
    ClaimKind("assumption_2", assumption_2.verify),
    ClaimKind("assumption_3", assumption_3.verify, ("terminal_set_rpi",)),
    ClaimKind("mpc_initial_feasibility", mpc_initial_feasibility.verify, ("tube",)),
    ClaimKind("property_3", derived.verify,
              ("S_e_outer", "tube", "assumption_3", "mpc_initial_feasibility"), derived=True),
    ClaimKind("property_4", property_4.verify, ("assumption_1",)),
    ClaimKind("sampled_data", sampled_data.verify, ("assumption_2",)),
    ClaimKind("theorem_1", derived.verify,
              ("constraint_sets", "assumption_1", "assumption_2", "assumption_3",
               "mpc_initial_feasibility", "property_3", "property_4"), derived=True),
    ClaimKind("theorem_1_sampled_data", derived.verify, ("theorem_1", "sampled_data"),
              derived=True),
    ClaimKind("assumption_2_envelope", assumption_2_envelope.verify, optional=True),
)
KINDS: Mapping[str, ClaimKind] = {k.id: k for k in TABLE}
REQUIRED_IDS: tuple[str, ...] = tuple(k.id for k in TABLE if not k.optional)
REQUIRED_DEPS: Mapping[str, tuple[str, ...]] = {k.id: k.requires for k in TABLE if k.requires}
DERIVED_IDS: tuple[str, ...] = tuple(k.id for k in TABLE if k.derived)


def verifier(cid: str) -> Callable[..., Verdict]:
    """The ``verify`` function of claim ``cid``."""
    return KINDS[cid].verify


def check_table(by_id: Mapping[str, dict]) -> None:
    """Every required id is present, no id is unknown, and each claim lists its required
    dependencies.

    Raises
    ------
    CheckFailure
        Naming the claim (and the key ``depends_on``).
    """
    for cid in by_id:
        if cid not in KINDS:
            raise CheckFailure(f"claim '{cid}': not a claim id the checker knows")
    for cid in REQUIRED_IDS:
        if cid not in by_id:
            raise CheckFailure(f"claim '{cid}' is missing")
    for cid, c in by_id.items():
        for dep in KINDS[cid].requires:
            if dep not in c["depends_on"]:
                raise CheckFailure(f"claim '{cid}': depends_on must list '{dep}'")
