"""What Theorem 1 rests on: every claim of the certificate, and the certificate itself.

:func:`certify` builds the shared context once (the tube floor's sets, the exact model and
its enclosure), computes the independent claims (in a process pool when ``workers > 1``;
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
from typing import Any

from mrverify.certify.context import CertContext, build_context
from mrverify.certify.error_set import claim_property_4, claim_S_e_outer
from mrverify.certify.lipschitz import claim_assumption_1
from mrverify.certify.mpc import claim_mpc_initial_feasibility
from mrverify.certify.record import claim
from mrverify.certify.terminal import claim_assumption_3, claim_terminal_set_rpi
from mrverify.certify.tube import claim_tube

__all__ = ["CLAIM_IDS", "DERIVED", "certify", "derive_status"]

logger = logging.getLogger(__name__)

CLAIM_IDS = ("S_e_outer", "tube", "terminal_set_rpi", "assumption_1", "assumption_2",
             "assumption_3", "mpc_initial_feasibility", "property_3", "property_4",
             "sampled_data", "theorem_1", "theorem_1_sampled_data")
DERIVED = {
    "property_3": ("S_e_outer", "tube", "assumption_3", "mpc_initial_feasibility"),
    "theorem_1": ("assumption_1", "assumption_2", "assumption_3", "mpc_initial_feasibility",
                  "property_3", "property_4"),
    "theorem_1_sampled_data": ("theorem_1", "sampled_data"),
}

_CTX: CertContext | None = None       # the context of the current run (inherited by workers)
_A2 = True                            # use the Assumption 2 methods of this run
_A2_RUN: dict = {"workers": 1, "dask": None}   # where Assumption 2's branch and bound runs
ENVELOPE = "assumption_2_envelope"    # the optional claim of ``certify(envelope=True)``


def _placeholder_a2(design: Any, sets: Any, use_methods: bool = True) -> list[dict]:
    """``assumption_2`` and ``sampled_data``, from the Assumption 2 issue's module when present."""
    a2_claims = None
    if use_methods:
        try:
            from mrverify.certify.assumption2 import claims as a2_claims
        except ImportError:
            a2_claims = None
    if a2_claims is not None:
        return list(a2_claims(design, sets, budget=None, **_A2_RUN))
    return [
        claim("assumption_2", words="Assumption 2: the CLF-CBF QP is feasible on I and V",
              symbols="∀ z = (x, x_bar) ∈ I ∩ (D × D), ∀ v ∈ V: QP (CLF-CBF-QP) is feasible, "
                      "I = {z : h_e(x - x_bar) >= 0, h_x(x) >= 0}",
              status="inconclusive", method="none (the Assumption 2 methods are not installed)",
              remaining="prove that for every z in I within the verification domain and every "
                        "v in V the CLF-CBF QP is feasible"),
        claim("sampled_data", words="the continuous-time guarantees of the CLF-CBF QP survive "
                                    "its sampling at the low-level period",
              symbols="h_x(x(t)) >= 0, h_e(e(t)) >= 0 for t ∈ (t_k, t_k + δ) under the ZOH "
                      "input of the 1 kHz QP",
              status="inconclusive", method="none (the Assumption 2 methods are not installed)",
              remaining="bound the inter-sample drift of h_x and h_e under the zero-order hold "
                        "of the low-level input"),
    ]


def _run(name: str) -> Any:
    ctx = _CTX
    t0 = time.perf_counter()
    if name == "S_e_outer":
        out = claim_S_e_outer(ctx)
    elif name == "tube":
        out = claim_tube(ctx)
    elif name == "terminal_set_rpi":
        out = claim_terminal_set_rpi(ctx)
    elif name == "assumption_1":
        out = claim_assumption_1(ctx)
    elif name == "property_4":
        out = claim_property_4(ctx)
    elif name == "assumption_2":
        out = _placeholder_a2(ctx.design, ctx.sets, _A2)
    else:
        raise ValueError(f"unknown independent claim {name!r}")
    return out, time.perf_counter() - t0


INDEPENDENT = ("tube", "terminal_set_rpi", "assumption_1", "S_e_outer", "property_4",
               "assumption_2")


def derive_status(statuses: list[str]) -> str:
    """proved iff all proved; else failed if one failed; else inconclusive."""
    if all(s == "proved" for s in statuses):
        return "proved"
    return "failed" if "failed" in statuses else "inconclusive"


def _closure(cid: str, by_id: dict) -> list[str]:
    seen, stack = [], list(by_id[cid]["depends_on"])
    while stack:
        d = stack.pop()
        if d not in seen:
            seen.append(d)
            stack.extend(by_id[d]["depends_on"])
    return seen


def _derived(cid: str, by_id: dict) -> dict:
    deps = DERIVED[cid]
    words = {"property_3": "high level safety (Property 3): every z ∈ Δ({x_bar^-(t_k)} ⊕ S_e) "
                           "lies in S_x ∩ X_d, π^v(z) ∈ V and the MPC stays feasible",
             "theorem_1": "Theorem 1: the closed loop satisfies the state and input constraints "
                          "for all t >= 0",
             "theorem_1_sampled_data": "Theorem 1 for the sampled (1 kHz) low-level "
                                       "implementation"}[cid]
    symbols = {"property_3": "z ∈ S_x ∩ X_d, π^v(z) ∈ V  ∀ z ∈ Δ({x_bar^-(t_k)} ⊕ S_e), ∀ k >= 1",
               "theorem_1": "x(t) ∈ X_c, x^+(t_k) ∈ X_d, u(t) ∈ U, v(t) ∈ V  ∀ t >= 0",
               "theorem_1_sampled_data": "theorem_1 with the QP sampled every low-level "
                                         "period"}[cid]
    tmp = {**by_id, cid: {"depends_on": list(deps)}}
    closure = _closure(cid, tmp)
    status = derive_status([by_id[d]["status"] for d in closure])
    waiting = [d for d in closure if by_id[d]["status"] != "proved"]
    remaining = None
    if status == "inconclusive":
        remaining = "waits for the claims that are not proved: " + ", ".join(waiting)
    method = ("deduction from " + ", ".join(deps)
              + {"property_3": " (recursive feasibility of the tube MPC, Chisci et al. 2001)",
                 "theorem_1": " (the paper's proof of Theorem 1)",
                 "theorem_1_sampled_data": ""}[cid])
    if status == "failed":
        method += "; refuted hypotheses: " + ", ".join(d for d in closure
                                                         if by_id[d]["status"] == "failed")
    # what the hypotheses take on trust, the derived claim takes on trust too (the checker requires it)
    trusted = list(dict.fromkeys(t for d in sorted(closure) for t in by_id[d]["trusted"]))
    return claim(cid, words=words, symbols=symbols, status=status, method=method,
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
        Use the Assumption 2 methods (issue 10) when installed; ``False`` writes the
        ``inconclusive`` placeholders (benchmarks of the rest).
    envelope : bool
        Also the claim ``assumption_2_envelope`` (last in the list; no claim depends on it),
        scaling the variables ``envelope_scale`` names (see
        :func:`mrverify.certify.assumption2.envelope_claim.resolve_scaled`), with
        ``envelope_seconds`` per bisection step (:func:`~mrverify.certify.assumption2.envelope_claim.step_budget`).
    dask : str, optional
        A Dask scheduler address (or ``"local:N"``) for Assumption 2's branch and bound,
        which otherwise runs on ``workers`` processes.
    """
    global _CTX, _A2
    t0 = time.perf_counter()
    ctx = build_context(design)
    logger.info("%s: sets and enclosure in %.2f s", design.name, time.perf_counter() - t0)
    _CTX, _A2 = ctx, bool(assumption2)
    _A2_RUN.update(workers=workers, dask=dask)
    results: dict = {}
    pooled = [n for n in INDEPENDENT if workers > 1 and not (dask and n == "assumption_2")]
    try:
        if pooled:
            mp = multiprocessing.get_context("fork")
            with ProcessPoolExecutor(max_workers=workers, mp_context=mp) as pool:
                futs = {name: pool.submit(_run, name) for name in pooled}
                for name in pooled:
                    results[name] = futs[name].result()
        for name in INDEPENDENT:
            if name not in results:
                results[name] = _run(name)
    finally:
        _CTX, _A2 = None, True
        _A2_RUN.update(workers=1, dask=None)
    by_id: dict = {}

    def add(c: dict, seconds: float) -> None:
        c["seconds"] = round(float(seconds), 3)
        by_id[c["id"]] = c
        if progress is not None:
            progress(c)

    (tube, supports), sec = results["tube"]
    for name in INDEPENDENT:
        out, sec = results[name]
        if name == "tube":
            add(tube, sec)
        elif name == "assumption_2":
            for c in out:
                add(c, sec / max(1, len(out)))
        else:
            add(out, sec)
    t1 = time.perf_counter()
    add(claim_assumption_3(ctx, by_id["terminal_set_rpi"]), time.perf_counter() - t1)
    t1 = time.perf_counter()
    add(claim_mpc_initial_feasibility(ctx, tube, supports), time.perf_counter() - t1)
    _own_status_property_4(by_id)
    _demote_unsupported(by_id)
    for cid in ("property_3", "theorem_1", "theorem_1_sampled_data"):
        add(_derived(cid, by_id), 0.0)
    ids = list(CLAIM_IDS)
    if envelope:
        from mrverify.certify.assumption2.envelope_claim import envelope_claim, step_budget

        t1 = time.perf_counter()
        add(envelope_claim(design, scale=envelope_scale, workers=workers, dask=dask,
                           assumption_2=by_id["assumption_2"], **step_budget(envelope_seconds)),
            time.perf_counter() - t1)
        ids.append(ENVELOPE)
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
    for cid in CLAIM_IDS:
        c = by_id.get(cid)
        if c is None or c["status"] != "proved" or cid in DERIVED:
            continue
        waiting = [d for d in c["depends_on"] if by_id[d]["status"] != "proved"]
        if waiting:
            c["status"] = "inconclusive"
            c["remaining"] = ("its own evidence verifies, but it rests on claims that are not "
                              "proved: " + ", ".join(waiting))


def _own_status_property_4(by_id: dict) -> None:
    """property_4's status combines its own check with its dependency (SPEC.md)."""
    c = by_id["property_4"]
    own = c["status"]
    dep = by_id["assumption_1"]["status"]
    combined = derive_status([own, dep])
    if combined != own:
        c["status"] = combined
        c["remaining"] = "waits for assumption_1" if combined == "inconclusive" else None
