"""The dependency graph of the claims: ids, required dependencies, no cycles."""

from __future__ import annotations

from mrverify.check._exact import CheckFailure

__all__ = ["REQUIRED_IDS", "REQUIRED_DEPS", "NO_DEPENDENTS", "check_graph"]

REQUIRED_IDS = ("S_e_outer", "tube", "terminal_set_rpi", "assumption_1", "assumption_2",
                "assumption_3", "mpc_initial_feasibility", "property_3", "property_4",
                "sampled_data", "theorem_1", "theorem_1_sampled_data")

#: Optional claims no claim may list in ``depends_on`` (SPEC.md, ``assumption_2_envelope``).
NO_DEPENDENTS = ("assumption_2_envelope",)

#: What each claim must at least list in ``depends_on`` (SPEC.md, "Claims").
REQUIRED_DEPS: dict[str, tuple[str, ...]] = {
    "assumption_3": ("terminal_set_rpi",),
    "mpc_initial_feasibility": ("tube",),
    "property_3": ("S_e_outer", "tube", "assumption_3", "mpc_initial_feasibility"),
    "property_4": ("assumption_1",),
    "theorem_1": ("assumption_1", "assumption_2", "assumption_3", "mpc_initial_feasibility",
                  "property_3", "property_4"),
    "theorem_1_sampled_data": ("theorem_1", "sampled_data"),
}


def check_graph(claims: list[dict]) -> tuple[dict[str, dict], list[str]]:
    """Claims by id and a dependency order (dependencies first).

    Raises
    ------
    CheckFailure
        A duplicated or missing id, an unknown or missing dependency, or a cycle; the message
        names the claim.
    """
    by_id: dict[str, dict] = {}
    for c in claims:
        if c["id"] in by_id:
            raise CheckFailure(f"claim '{c['id']}' appears more than once")
        by_id[c["id"]] = c
    for cid in REQUIRED_IDS:
        if cid not in by_id:
            raise CheckFailure(f"claim '{cid}' is missing")
    for cid, c in by_id.items():
        for dep in c["depends_on"]:
            if dep not in by_id:
                raise CheckFailure(f"claim '{cid}': depends on unknown claim '{dep}'")
            if dep in NO_DEPENDENTS:
                raise CheckFailure(f"claim '{cid}': depends on '{dep}', on which no claim may rest "
                                   "(SPEC.md: it states where Assumption 2 holds, not Assumption 2)")
        for dep in REQUIRED_DEPS.get(cid, ()):
            if dep not in c["depends_on"]:
                raise CheckFailure(f"claim '{cid}': must depend on '{dep}'")
    order: list[str] = []
    state: dict[str, int] = {}

    def visit(cid: str, path: list[str]) -> None:
        if state.get(cid) == 2:
            return
        if state.get(cid) == 1:
            cycle = path[path.index(cid):] + [cid]
            raise CheckFailure(f"claim '{cid}': dependency cycle {' -> '.join(cycle)}")
        state[cid] = 1
        for dep in by_id[cid]["depends_on"]:
            visit(dep, path + [cid])
        state[cid] = 2
        order.append(cid)

    for cid in by_id:
        visit(cid, [])
    return by_id, order
