"""The dependency graph of the claims: unique ids, known dependencies, no cycles.

Which ids and dependencies are required is the claim table's (``check.claims.check_table``).
"""

from __future__ import annotations

from mrverify.check._exact import CheckFailure

__all__ = ["NO_DEPENDENTS", "check_graph"]

#: Optional claims no claim may list in ``depends_on`` (SPEC.md, ``assumption_2_envelope``).
NO_DEPENDENTS = ("assumption_2_envelope",)


def check_graph(claims: list[dict]) -> tuple[dict[str, dict], list[str]]:
    """Claims by id and a dependency order (dependencies first).

    Raises
    ------
    CheckFailure
        A duplicated id, an unknown dependency, a dependency on a claim nothing may rest on,
        or a cycle; the message names the claim.
    """
    by_id: dict[str, dict] = {}
    for c in claims:
        if c["id"] in by_id:
            raise CheckFailure(f"claim '{c['id']}' appears more than once")
        by_id[c["id"]] = c
    for cid, c in by_id.items():
        for dep in c["depends_on"]:
            if dep not in by_id:
                raise CheckFailure(f"claim '{cid}': depends on unknown claim '{dep}'")
            if dep in NO_DEPENDENTS:
                raise CheckFailure(f"claim '{cid}': depends on '{dep}', on which no claim may rest "
                                   "(SPEC.md: it states where Assumption 2 holds, not Assumption 2)")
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
