"""What Theorem 1 rests on: every claim of the certificate, and the certificate itself.

One table, :data:`CLAIMS` (a :class:`ClaimSpec` per claim: its id, what it rests on, its
runner or its deduction), says everything the certificate's bookkeeping needs; the ids
(:data:`CLAIM_IDS`), the independent claims (:data:`INDEPENDENT`), the derived ones
(:data:`DERIVED`) and the order of computation (:data:`ORDER`) are computed from it, and the
sweep's columns are its labels. :func:`certify` builds the shared context once (the tube
floor's sets, the exact model and its enclosure), computes the independent claims (in a
process pool when ``workers > 1``, the run handed to each worker by the pool's initializer;
the certificate does not depend on ``workers`` except for the ``seconds`` fields), then
the claims that need others' results, then the derived ones. Every ``proved`` claim was
re-verified on this side in exact arithmetic before it is written; the independent
checker (:mod:`mrverify.check`) verifies it again from the file.
"""

from __future__ import annotations

import datetime as _dt
import logging
import multiprocessing
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from typing import Any

from mrverify.certify.constraint_sets import claim_constraint_sets
from mrverify.certify.context import CertContext, build_context
from mrverify.certify.error_set import claim_property_4, claim_S_e_outer
from mrverify.certify.lipschitz import claim_assumption_1
from mrverify.certify.mpc import claim_mpc_initial_feasibility
from mrverify.certify.record import claim
from mrverify.certify.terminal import claim_assumption_3, claim_terminal_set_rpi
from mrverify.certify.tube import claim_tube
from mrverify.errors import ClaimStatus
from mrverify.parallel import PerProcess

__all__ = ["CLAIMS", "CLAIM_IDS", "DERIVED", "INDEPENDENT", "ORDER", "ClaimSpec", "Deduction",
           "certify", "derive_status"]

logger = logging.getLogger(__name__)

ENVELOPE = "assumption_2_envelope"    # the optional claim of ``certify(envelope=True)``
PROVED, FAILED, INCONCLUSIVE = ClaimStatus.PROVED, ClaimStatus.FAILED, ClaimStatus.INCONCLUSIVE


@dataclass(frozen=True)
class Run:
    """What the runners of one certificate share: the context and the options of the run."""

    ctx: CertContext
    assumption2: bool = True          # use the Assumption 2 methods
    workers: int = 1                  # processes of Assumption 2's branch and bound
    dask: str | None = None           # or a Dask scheduler for it
    envelope_scale: str = "all"       # the optional envelope claim: what it scales
    envelope_seconds: float = 20.0    # and its seconds per bisection step


#: A runner: ``(run, done) -> (claims, extras)``; ``done`` holds the claims already made
#: (``"claims"``, by id) and the extras of earlier runners (``"extras"``; ``"supports"``: the
#: tube's stated supports).
Runner = Callable[[Run, dict], tuple[list[dict], dict]]


def _one(make: Callable[[CertContext], dict]) -> Runner:
    return lambda run, done: ([make(run.ctx)], {})


def _run_tube(run: Run, done: dict) -> tuple[list[dict], dict]:
    tube, supports = claim_tube(run.ctx)
    return [tube], {"supports": supports}


def _run_assumption_2(run: Run, done: dict) -> tuple[list[dict], dict]:
    """``assumption_2`` and ``sampled_data`` (one derivation of the condition serves both)."""
    if run.assumption2:
        from mrverify.certify.assumption2 import claims as a2_claims

        return list(a2_claims(run.ctx.design, run.ctx.sets, budget=None, workers=run.workers,
                              dask=run.dask)), {}
    return _a2_not_run(), {}


def _run_assumption_3(run: Run, done: dict) -> tuple[list[dict], dict]:
    return [claim_assumption_3(run.ctx, done["claims"]["terminal_set_rpi"])], {}


def _run_mpc(run: Run, done: dict) -> tuple[list[dict], dict]:
    return [claim_mpc_initial_feasibility(run.ctx, done["claims"]["tube"],
                                          done["extras"].get("supports", {}))], {}


def _run_envelope(run: Run, done: dict) -> tuple[list[dict], dict]:
    from mrverify.certify.assumption2.envelope_claim import envelope_claim, step_budget

    return [envelope_claim(run.ctx.design, scale=run.envelope_scale, workers=run.workers,
                           dask=run.dask, assumption_2=done["claims"]["assumption_2"],
                           **step_budget(run.envelope_seconds))], {}


@dataclass(frozen=True)
class Deduction:
    """The statement of a derived claim, and the argument its method cites."""

    words: str
    symbols: str
    cites: str = ""                   # appended to "deduction from <its dependencies>"


@dataclass(frozen=True)
class ClaimSpec:
    """One row of the claim table.

    ``depends_on``: the claims it rests on (written into the certificate as they are here;
    a claim is computed after every claim it rests on);
    ``runner``: what makes it (None: made by another row's runner, ``made_by``, or derived);
    ``reads``: claims its runner reads without resting on them (computed before it, not
    written as dependencies);
    ``deduction``: a derived claim's statement: its status is deduced from its dependencies
    (no runner); ``derived`` says whether there is one;
    ``independent``: its runner needs the context only, so it may run in the process pool;
    ``distributes``: its runner puts its own work on the Dask scheduler when one is given
    (so it then runs in this process, not in the pool);
    ``combines``: its own check does not rest on its dependencies, so its written status
    combines its own with theirs (:func:`derive_status`, SPEC.md) instead of a proved one
    being demoted to inconclusive;
    ``optional``: only written on request (``certify(envelope=True)``), after the others;
    ``label``: its column in the sweep's table and figure.
    """

    id: str
    depends_on: tuple[str, ...] = ()
    runner: Runner | None = None
    deduction: Deduction | None = None
    made_by: str | None = None
    reads: tuple[str, ...] = ()
    independent: bool = False
    distributes: bool = False
    combines: bool = False
    optional: bool = False
    label: str = ""

    @property
    def derived(self) -> bool:
        """Whether its status is deduced from its dependencies."""
        return self.deduction is not None


_PROPERTY_3 = Deduction(
    words="high level safety (Property 3): every z ∈ Δ({x_bar^-(t_k)} ⊕ S_e) lies in "
          "S_x ∩ X_d, π^v(z) ∈ V and the MPC stays feasible",
    symbols="z ∈ S_x ∩ X_d, π^v(z) ∈ V  ∀ z ∈ Δ({x_bar^-(t_k)} ⊕ S_e), ∀ k >= 1",
    cites=" (recursive feasibility of the tube MPC, Chisci et al. 2001)")
_THEOREM_1 = Deduction(
    words="Theorem 1: the closed loop satisfies the state and input constraints for all t >= 0",
    symbols="x(t) ∈ X_c, x^+(t_k) ∈ X_d, u(t) ∈ U, v(t) ∈ V  ∀ t >= 0",
    cites=" (the paper's proof of Theorem 1)")
_THEOREM_1_SAMPLED = Deduction(
    words="Theorem 1 for the sampled (1 kHz) low-level implementation",
    symbols="theorem_1 with the QP sampled every low-level period")

#: The claims of a certificate, in the order they are written (SPEC.md, "Claims").
CLAIMS: tuple[ClaimSpec, ...] = (
    ClaimSpec("constraint_sets", (), _one(claim_constraint_sets), independent=True, label="sets"),
    ClaimSpec("S_e_outer", (), _one(claim_S_e_outer), independent=True, label="S_e_outer"),
    ClaimSpec("tube", (), _run_tube, independent=True, label="tube"),
    ClaimSpec("terminal_set_rpi", (), _one(claim_terminal_set_rpi), independent=True,
              label="X_F RPI"),
    ClaimSpec("assumption_1", (), _one(claim_assumption_1), independent=True, label="A1"),
    ClaimSpec("assumption_2", (), _run_assumption_2, independent=True, distributes=True,
              label="A2"),
    ClaimSpec("assumption_3", ("terminal_set_rpi",), _run_assumption_3, label="A3"),
    ClaimSpec("mpc_initial_feasibility", ("tube",), _run_mpc, label="MPC x(0)"),
    ClaimSpec("property_3", ("S_e_outer", "tube", "assumption_3", "mpc_initial_feasibility"),
              deduction=_PROPERTY_3, label="P3"),
    ClaimSpec("property_4", ("assumption_1",), _one(claim_property_4), independent=True,
              combines=True, label="P4"),
    ClaimSpec("sampled_data", ("assumption_2",), made_by="assumption_2", label="sampled"),
    ClaimSpec("theorem_1", ("constraint_sets", "assumption_1", "assumption_2", "assumption_3",
                            "mpc_initial_feasibility", "property_3", "property_4"),
              deduction=_THEOREM_1, label="theorem_1"),
    ClaimSpec("theorem_1_sampled_data", ("theorem_1", "sampled_data"),
              deduction=_THEOREM_1_SAMPLED, label="thm1 sampled"),
    ClaimSpec(ENVELOPE, (), _run_envelope, reads=("assumption_2",), optional=True,
              label=ENVELOPE),
)


def _order(specs: tuple[ClaimSpec, ...]) -> tuple[str, ...]:
    """The ids in an order of computation: every claim after the claims it rests on and after
    the row that makes it; among the claims that are ready, the table's order (Kahn's)."""
    by_id = {s.id: s for s in specs}
    if len(by_id) != len(specs):
        raise ValueError("the claim table has a repeated id")
    needs = {s.id: {*s.depends_on, *s.reads, *([s.made_by] if s.made_by else [])} for s in specs}
    for cid, deps in needs.items():
        unknown = deps - set(by_id)
        if unknown:
            raise ValueError(f"claim {cid} rests on claims not in the table: {sorted(unknown)}")
    out: list[str] = []
    while len(out) < len(specs):
        ready = [s.id for s in specs if s.id not in out and needs[s.id] <= set(out)]
        if not ready:
            raise ValueError("the claim table's dependencies have a cycle: "
                             + ", ".join(s.id for s in specs if s.id not in out))
        out.append(ready[0])
    return tuple(out)


SPECS = {s.id: s for s in CLAIMS}
#: The ids of a certificate's claims, in the order they are written (the optional ones after).
CLAIM_IDS = tuple(s.id for s in CLAIMS if not s.optional)
#: Claims whose runner needs the context only (run in the process pool when ``workers > 1``).
INDEPENDENT = tuple(s.id for s in CLAIMS if s.independent)
#: Derived claims and what they rest on.
DERIVED = {s.id: s.depends_on for s in CLAIMS if s.derived}
#: The order of computation (:func:`_order`).
ORDER = _order(CLAIMS)


def _a2_not_run() -> list[dict]:
    """``assumption_2`` and ``sampled_data`` when the run skips their methods (benchmarks)."""
    from mrverify.certify.assumption2.claims import trusted_items as a2_trusted
    from mrverify.certify.assumption2.sampled import trusted_items as sd_trusted

    return [
        claim("assumption_2", words="Assumption 2: the CLF-CBF QP is feasible on I and V",
              symbols="∀ z = (x, x_bar) ∈ I ∩ (D × D), ∀ v ∈ V: QP (CLF-CBF-QP) is feasible, "
                      "I = {z : h_e(x - x_bar) >= 0, h_x(x) >= 0}",
              status=INCONCLUSIVE, method="none (the Assumption 2 methods were not run)",
              trusted=a2_trusted(None, INCONCLUSIVE),
              remaining="prove that for every z in I within the verification domain and every "
                        "v in V the CLF-CBF QP is feasible"),
        claim("sampled_data", words="the continuous-time guarantees of the CLF-CBF QP survive "
                                    "its sampling at the low-level period",
              symbols="h_x(x(t)) >= 0, h_e(e(t)) >= 0 for t ∈ (t_k, t_k + δ) under the ZOH "
                      "input of the 1 kHz QP",
              status=INCONCLUSIVE, method="none (the Assumption 2 methods were not run)",
              depends_on=["assumption_2"], trusted=sd_trusted(domain_proved=False, margin_used=False),
              remaining="bound the inter-sample drift of h_x and h_e under the zero-order hold "
                        "of the low-level input"),
    ]


def _execute(spec: ClaimSpec, run: Run, done: dict) -> tuple[list[dict], dict, float]:
    t0 = time.perf_counter()
    claims, extras = spec.runner(run, done)
    return claims, extras, time.perf_counter() - t0


#: In a pool worker: the run the pool's initializer received (:func:`_init_worker`).
_RUN = PerProcess("the certificate's run")


def _init_worker(run: Run) -> None:
    _RUN.set(run)


def _pooled(cid: str) -> tuple[list[dict], dict, float]:
    return _execute(SPECS[cid], _RUN.get(), {"claims": {}, "extras": {}})


def derive_status(statuses: list[str]) -> ClaimStatus:
    """proved iff all proved; else failed if one failed; else inconclusive.

    Examples
    --------
    >>> derive_status(["proved", "inconclusive", "failed"]) == "failed"
    True
    >>> derive_status([]) is ClaimStatus.PROVED
    True
    """
    if all(s == PROVED for s in statuses):
        return PROVED
    return FAILED if FAILED in statuses else INCONCLUSIVE


def _closure(cid: str, by_id: dict) -> list[str]:
    seen, stack = [], list(by_id[cid]["depends_on"])
    while stack:
        d = stack.pop()
        if d not in seen:
            seen.append(d)
            stack.extend(by_id[d]["depends_on"])
    return seen


def _derived(spec: ClaimSpec, by_id: dict) -> dict:
    cid, deps, ded = spec.id, spec.depends_on, spec.deduction
    tmp = {**by_id, cid: {"depends_on": list(deps)}}
    closure = _closure(cid, tmp)
    status = derive_status([by_id[d]["status"] for d in closure])
    waiting = [d for d in closure if by_id[d]["status"] != PROVED]
    remaining = None
    if status == INCONCLUSIVE:
        remaining = "waits for the claims that are not proved: " + ", ".join(waiting)
    method = "deduction from " + ", ".join(deps) + ded.cites
    if status == FAILED:
        method += "; refuted hypotheses: " + ", ".join(d for d in closure
                                                         if by_id[d]["status"] == FAILED)
    # what the hypotheses take on trust, the derived claim takes on trust too (the checker requires it)
    trusted = list(dict.fromkeys(t for d in sorted(closure) for t in by_id[d]["trusted"]))
    if cid in ("theorem_1", "theorem_1_sampled_data"):     # Theorem 1 keeps x in D (x_in_D)
        from mrverify.certify.assumption2.condition import STAYS_IN_DOMAIN

        reach = by_id.get("constraint_sets", {}).get("evidence", {}).get("x_in_D", {})
        if reach.get("holds") is True:
            trusted = [t for t in trusted if t != STAYS_IN_DOMAIN]
    return claim(cid, words=ded.words, symbols=ded.symbols, status=status, method=method,
                 depends_on=deps, trusted=trusted, remaining=remaining)


def _solvers() -> list:
    import importlib.metadata as md

    out = []
    for name in ("highspy", "scipy", "python-flint", "sympy"):
        try:
            out.append({"name": name, "version": md.version(name)})
        except md.PackageNotFoundError:
            continue
    return out


def certify(design: Any, *, workers: int = 1, progress: Callable[[dict], None] | None = None,
            design_path: str | None = None, assumption2: bool = True, envelope: bool = False,
            envelope_scale: str = "all", envelope_seconds: float = 20.0, dask: str | None = None) -> dict:
    """The certificate (a dict in the ``mrverify-certificate/1`` format) of ``design``.

    Parameters
    ----------
    design : Design
    workers : int
        Processes for the independent claims (1: in this process).
    progress : callable, optional
        Called with each claim as soon as it is known.
    design_path : str, optional
        The path recorded in the certificate (default: ``design.path``).
    assumption2 : bool
        Use the Assumption 2 methods; ``False`` writes ``assumption_2`` and
        ``sampled_data`` as ``inconclusive`` without running them (benchmarks of the rest).
    envelope : bool
        Also the claim ``assumption_2_envelope`` (last in the list; no claim depends on it),
        scaling the variables ``envelope_scale`` names (see
        :func:`mrverify.certify.assumption2.envelope_claim.resolve_scaled`), with
        ``envelope_seconds`` per bisection step (:func:`~mrverify.certify.assumption2.envelope_claim.step_budget`).
    dask : str, optional
        A Dask scheduler address (or ``"local:N"``) for Assumption 2's branch and bound,
        which otherwise runs on ``workers`` processes.
    """
    t0 = time.perf_counter()
    ctx = build_context(design)
    logger.info("%s: sets and enclosure in %.2f s", design.name, time.perf_counter() - t0)
    run = Run(ctx, bool(assumption2), workers, dask, envelope_scale, envelope_seconds)
    requested = {ENVELOPE} if envelope else set()
    made = [SPECS[cid] for cid in ORDER if SPECS[cid].runner is not None]
    pooled = [s.id for s in made
              if s.independent and workers > 1 and not (dask and s.distributes)]
    results: dict = {}
    if pooled:
        mp = multiprocessing.get_context("fork")
        with ProcessPoolExecutor(max_workers=workers, mp_context=mp, initializer=_init_worker,
                                 initargs=(run,)) as pool:
            futs = {cid: pool.submit(_pooled, cid) for cid in pooled}
            for cid in pooled:
                results[cid] = futs[cid].result()
    by_id: dict = {}
    done = {"claims": by_id, "extras": {}}

    def add(c: dict, seconds: float) -> None:
        spec = SPECS[c["id"]]
        c["depends_on"] = list(spec.depends_on)       # the table is the one place they are set
        c["seconds"] = round(float(seconds), 3)
        by_id[c["id"]] = c
        if progress is not None:
            progress(c)

    def make(spec: ClaimSpec) -> None:
        out, extras, sec = results.get(spec.id) or _execute(spec, run, done)
        done["extras"].update(extras)
        for c in out:
            add(c, sec / max(1, len(out)))

    for spec in made:                     # the order of computation: dependencies first
        if not spec.optional:
            make(spec)
    _combine_with_dependencies(by_id)
    _demote_unsupported(by_id)
    for cid in ORDER:
        if SPECS[cid].derived:
            add(_derived(SPECS[cid], by_id), 0.0)
    for spec in made:
        if spec.optional and spec.id in requested:
            make(spec)
    ids = [s.id for s in CLAIMS if not s.optional or s.id in requested]
    from mrverify.certify.run_time import split_run_time

    split_run_time([by_id[c] for c in ids], design)     # the certified runtime's items ([runtime])
    from mrverify import __version__

    return {
        "schema": "mrverify-certificate/1",
        "tool": {"name": "mrverify", "version": __version__},
        "solvers": _solvers(),
        "design": {"name": design.name, "sha256": design.sha256,
                   "path": design_path or design.path},
        "created": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "data": ctx.data,
        "claims": [by_id[c] for c in ids],
    }


def _demote_unsupported(by_id: dict) -> None:
    """A claim whose own evidence holds but which rests on a claim that is not proved is
    written ``inconclusive`` (its evidence kept), as the checker requires."""
    for cid in ORDER:
        c, spec = by_id.get(cid), SPECS[cid]
        if c is None or c["status"] != PROVED or spec.derived:
            continue
        waiting = [d for d in c["depends_on"] if by_id[d]["status"] != PROVED]
        if waiting:
            c["status"] = INCONCLUSIVE
            c["remaining"] = ("its own evidence verifies, but it rests on claims that are not "
                              "proved: " + ", ".join(waiting))


def _combine_with_dependencies(by_id: dict) -> None:
    """The status of a claim that ``combines`` (property_4) is its own check's combined with
    its dependencies' (SPEC.md)."""
    for cid in ORDER:
        spec = SPECS[cid]
        if not spec.combines or cid not in by_id:
            continue
        c = by_id[cid]
        own = c["status"]
        combined = derive_status([own, *(by_id[d]["status"] for d in spec.depends_on)])
        if combined != own:
            c["status"] = combined
            c["remaining"] = ("waits for " + ", ".join(spec.depends_on)
                              if combined == INCONCLUSIVE else None)
