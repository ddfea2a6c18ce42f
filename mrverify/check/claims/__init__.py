"""One verifier module per claim kind, dispatched by claim id (SPEC.md, "Per-claim checker interface").

Each module has ``verify(claim: dict, ctx: CheckContext) -> Verdict``. The
``assumption_2`` and ``sampled_data`` modules belong to the Assumption 2 issue;
until they exist, :mod:`.placeholder` accepts only ``inconclusive``.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable

from mrverify.check.verdict import Verdict

__all__ = ["REGISTRY", "verifier"]

#: claim id -> module under mrverify.check.claims
REGISTRY: dict[str, str] = {
    "S_e_outer": "s_e_outer",
    "tube": "tube",
    "terminal_set_rpi": "terminal_set_rpi",
    "assumption_1": "assumption_1",
    "assumption_2": "assumption_2",
    "assumption_3": "assumption_3",
    "mpc_initial_feasibility": "mpc_initial_feasibility",
    "property_3": "derived",
    "property_4": "property_4",
    "sampled_data": "sampled_data",
    "theorem_1": "derived",
    "theorem_1_sampled_data": "derived",
    "assumption_2_envelope": "assumption_2_envelope",     # only with certify --envelope
}
_OPTIONAL = ("assumption_2", "sampled_data")


def verifier(cid: str) -> Callable[..., Verdict]:
    """The ``verify`` function of claim ``cid``."""
    name = f"{__name__}.{REGISTRY[cid]}"
    try:
        module = importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if cid in _OPTIONAL and exc.name == name:
            module = importlib.import_module(f"{__name__}.placeholder")
        else:
            raise
    return module.verify
