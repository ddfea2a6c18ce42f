"""Method (a): interval branch and bound over the condition's box (one input).

Each box is closed when, on all of it (python-flint arb, natural extension meet
mean-value form):

* ``outside_S_e`` / ``outside_S_x``: ``h_e < 0`` (or ``h_x < 0``), so the box is outside I;
* ``sign``: U = R and every row's ``a`` has the same strict sign (u can be taken large);
* ``u``: one rational u in U makes every row ``psi + a u - mu h_e >= 0`` (mu >= 0 rational:
  inside I, h_e >= 0, so the row is >= mu h_e >= 0 there; mu = 0 or alpha_e / 2);
* ``gain``: the feedback ``u = k a_he(z)`` with one rational k >= 0 (inside U) does.

Otherwise it is bisected where the enclosure is widest (smear heuristic). The
result is the bisection tree in preorder with rational leaf boxes. A budget
(boxes, seconds) bounds the search; boxes left are ``open`` (inconclusive).
At the centre of each box that does not close the search also looks for a
counterexample (:mod:`.witness`); the first one certified stops the search.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field
from fractions import Fraction

from flint import arb

from mrverify.certify.assumption2.arbeval import Enclosure
from mrverify.certify.assumption2.condition import Condition
from mrverify.certify.assumption2.witness import Witness, find_witness
from mrverify.errors import UnsupportedDesign
from mrverify.exact import bounded_denominator, qs, to_arb
from mrverify.parallel import PerProcess

__all__ = ["Budget", "SearchResult", "branch_and_bound", "layout"]

log = logging.getLogger(__name__)

#: Boxes are not split below this fraction of the root's width (2^-30) in any variable.
_MIN_WIDTH = Fraction(1, 2**30)


@dataclass(frozen=True)
class Budget:
    """Limits of one search: boxes processed and wall-clock seconds."""

    boxes: int = 200_000
    seconds: float = 60.0


@dataclass(frozen=True)
class SearchResult:
    """The bisection tree (preorder nodes), counts, and a witness if one was certified."""

    nodes: tuple[dict, ...]
    counts: dict
    witness: Witness | None
    seconds: float
    open_boxes: tuple[tuple[tuple[Fraction, Fraction], ...], ...] = field(default=())
    #: Closed ``u`` / ``gain`` leaves whose row enclosures are not all strictly positive (0:
    #: every closed leaf has a strict margin, Slater's condition on the tree's domain).
    nonstrict: int = 0


def layout(cond: Condition) -> list:
    """The expression list enclosed per box: h_e, h_x?, then (a, psi) per row."""
    exprs = [cond.h_e] + ([cond.h_x] if cond.h_x is not None else [])
    for r in cond.rows:
        exprs += [r.a[0], r.psi]
    return exprs



def _leaf(reason: str, lo, hi, **extra) -> dict:
    return {"leaf": reason, "box": [[qs(a), qs(b)] for a, b in zip(lo, hi, strict=True)], **extra}


def _candidates(cond: Condition, fc: list[float], base: int) -> list[Fraction]:
    """Rational u to try on a box, from the rows' values at its centre (floats only propose)."""
    ulo = cond.u_lower[0]
    uhi = cond.u_upper[0]
    L = float(ulo) if ulo is not None else -float("inf")
    H = float(uhi) if uhi is not None else float("inf")
    for k in range(len(cond.rows)):
        a, psi = fc[base + 2 * k], fc[base + 2 * k + 1]
        if a > 0:
            L = max(L, -psi / a)
        elif a < 0:
            H = min(H, -psi / a)
    out = []
    if L <= H:
        if L > -float("inf") and H < float("inf"):
            out.append((L + H) / 2)
        elif L > -float("inf"):
            out += [L + 1e-3 * (1 + abs(L)), L + 0.1 * (1 + abs(L))]
        elif H < float("inf"):
            out += [H - 1e-3 * (1 + abs(H)), H - 0.1 * (1 + abs(H))]
    zero_ok = (ulo is None or ulo <= 0) and (uhi is None or uhi >= 0)
    cands = [Fraction(0)] if zero_ok else []
    for u in out:
        q = bounded_denominator(u, 10**6)
        if ulo is not None:
            q = max(q, ulo)
        if uhi is not None:
            q = min(q, uhi)
        cands.append(q)
    return list(dict.fromkeys(cands))


_COUNT_KEYS = ("outside_S_e", "outside_S_x", "sign", "u", "gain", "open", "split")
_GAINS = tuple(Fraction(10) ** j for j in range(-2, 7))


def _mus(cond: Condition) -> tuple[Fraction, ...]:
    """Multipliers mu >= 0 of h_e tried per leaf: a row needs only psi + a u >= mu h_e >= 0 in I."""
    return (Fraction(0), cond.alpha_e / 2) if cond.alpha_e > 0 else (Fraction(0),)


def _gain_leaf(cond: Condition, bv, fc: list[float], base: int) -> tuple[Fraction, Fraction] | None:
    """``(k, mu)``: k >= 0 with every row - mu h_e >= 0 at u = k * a_he(z) on the box, or None.

    The feedback u = k L_g h_e drives h_e up wherever the input has authority; with U bounded
    it must also stay in U on the box.
    """
    m = len(cond.rows)
    kj = base + 2 * (m - 1)               # the h_e row's a
    a_c = fc[kj]
    tries = []
    if a_c != 0.0:
        need = max(-fc[base + 2 * k + 1] / (fc[base + 2 * k] * a_c) if fc[base + 2 * k] * a_c > 0 else 0.0
                   for k in range(m))
        if 0.0 < need < 1e12:
            tries += [Fraction(2 * need).limit_denominator(1000), Fraction(8 * need).limit_denominator(1000)]
    tries += [k for k in _GAINS if not tries or k > tries[0]][:3]
    a_j = bv.value(kj)
    for k in tries:
        K = to_arb(k)
        if cond.u_lower[0] is not None and not (K * a_j >= to_arb(cond.u_lower[0])):
            continue
        if cond.u_upper[0] is not None and not (K * a_j <= to_arb(cond.u_upper[0])):
            continue
        for mu in _mus(cond):
            if all(bv.with_gain(base + 2 * r + 1, base + 2 * r, kj, K, to_arb(mu)) >= 0 for r in range(m)):
                return k, mu
    return None



def _search(cond: Condition, enc: Enclosure, lo0, hi0, budget: Budget, *, frontier: int | None = None):
    """Depth-first search of the box ``[lo0, hi0]``.

    Returns ``(nodes, counts, witness, open_boxes, tasks, nonstrict)``; with ``frontier`` set,
    boxes at that depth are not processed but emitted as ``{"task": k}`` placeholders, listed in
    ``tasks``. ``nonstrict`` counts the closed ``u`` / ``gain`` leaves on which some row's
    enclosure is not strictly positive (a ``sign`` leaf is strict: u can be taken larger).
    """
    base = 2 if cond.h_x is not None else 1
    m = len(cond.rows)
    start = time.perf_counter()
    nodes: list[dict] = []
    counts = dict.fromkeys(_COUNT_KEYS, 0)
    stack = [(tuple(lo0), tuple(hi0), 0)]
    root_w = [b - a for a, b in zip(cond.lower, cond.upper, strict=True)]
    witness = None
    processed = 0
    open_boxes: list = []
    tasks: list = []
    nonstrict = 0

    def leave(reason, lo, hi, **extra):
        nodes.append(_leaf(reason, lo, hi, **extra))
        counts[reason] += 1
        if reason == "open":
            open_boxes.append(tuple(zip(lo, hi, strict=True)))

    while stack:
        lo, hi, depth = stack.pop()
        if frontier is not None and depth == frontier:
            nodes.append({"task": len(tasks)})
            tasks.append((lo, hi))
            continue
        if (processed >= budget.boxes or time.perf_counter() - start > budget.seconds
                or witness is not None):
            leave("open", lo, hi)
            continue
        processed += 1
        bv = enc.over(lo, hi)
        if bv.value(0) < 0:
            leave("outside_S_e", lo, hi)
            continue
        if cond.h_x is not None and bv.value(1) < 0:
            leave("outside_S_x", lo, hi)
            continue
        a_vals = [bv.value(base + 2 * k) for k in range(m)]
        if cond.u_unbounded:
            sign = next((s for s in (1, -1) if all((a * s) > 0 for a in a_vals)), 0)
            if sign:
                leave("sign", lo, hi, sign=sign)
                continue
        fc = [float(v.mid()) for v in bv.centre]
        u_ok = next(((u, mu) for mu in _mus(cond) for u in _candidates(cond, fc, base)
                     if all(bv.combo({base + 2 * k + 1: arb(1), base + 2 * k: to_arb(u), 0: -to_arb(mu)}) >= 0
                            for k in range(m))), None)
        if u_ok is not None:
            leave("u", lo, hi, u=[qs(u_ok[0])], **({"mu": qs(u_ok[1])} if u_ok[1] else {}))
            U, MU = to_arb(u_ok[0]), to_arb(u_ok[1])
            nonstrict += not all(bv.combo({base + 2 * k + 1: arb(1), base + 2 * k: U, 0: -MU}) > 0
                                 for k in range(m))
            continue
        gain = _gain_leaf(cond, bv, fc, base)
        if gain is not None:
            leave("gain", lo, hi, gain=qs(gain[0]), **({"mu": qs(gain[1])} if gain[1] else {}))
            kj, K, MU = base + 2 * (m - 1), to_arb(gain[0]), to_arb(gain[1])
            nonstrict += not all(bv.with_gain(base + 2 * r + 1, base + 2 * r, kj, K, MU) > 0
                                 for r in range(m))
            continue
        witness = find_witness(cond, enc, lo, hi, bv)
        if witness is not None:
            log.info("Assumption 2 refuted: %s witness in box %d", witness.kind, processed)
            leave("open", lo, hi, witness=True)
            continue
        splittable = [j for j in range(cond.dim) if hi[j] - lo[j] > root_w[j] * _MIN_WIDTH]
        if not splittable:
            leave("open", lo, hi)
            continue
        score = [0.0] * cond.dim
        for k in range(base, base + 2 * m):
            score = [s + t for s, t in zip(score, bv.smear(k), strict=True)]
        i = max(splittable, key=lambda j: (score[j], hi[j] - lo[j]))
        mid = (lo[i] + hi[i]) / 2
        nodes.append({"split": i, "at": qs(mid)})
        counts["split"] += 1
        stack.append((lo[:i] + (mid,) + lo[i + 1:], hi, depth + 1))
        stack.append((lo, hi[:i] + (mid,) + hi[i + 1:], depth + 1))
    return nodes, counts, witness, open_boxes, tasks, nonstrict


#: In each process that searches subtrees: ``(condition, its compiled enclosure, id of the
#: condition)``, set by the pool's initializer (:func:`_init_worker`) or, on a Dask worker, by
#: its first task.
_SEARCH = PerProcess("the branch and bound's condition")


def _init_worker(cond: Condition) -> None:
    _SEARCH.set((cond, Enclosure(cond.symbols, layout(cond)), id(cond)))


def _run_task(args):
    lo, hi, budget = args
    cond, enc, _ = _SEARCH.get()
    nodes, counts, witness, open_boxes, _, nonstrict = _search(cond, enc, lo, hi, budget)
    return nodes, counts, witness, open_boxes, nonstrict


def _dask_task(cond: Condition, job):
    """One subtree on a Dask worker (the enclosure is compiled once per worker process)."""
    held = _SEARCH.get() if _SEARCH.is_set() else None
    if held is None or (held[0] is not cond and held[2] != id(cond)):
        _init_worker(cond)
    return _run_task(job)


def _run_dask(address: str, cond: Condition, jobs: list) -> list:
    """Run the subtrees on the Dask scheduler at ``address`` (``"local:N"``: a local cluster)."""
    from mrverify.parallel import dask_client

    with dask_client(address) as client:
        remote = client.scatter(cond, broadcast=True)
        return client.gather([client.submit(_dask_task, remote, job, pure=False) for job in jobs])


#: Depth of the deterministic prefix whose open boxes become independent subtrees (2^3 = 8 at most).
FRONTIER = 3


def branch_and_bound(cond: Condition, budget: Budget = Budget(), *, workers: int = 1,
                     dask: str | None = None) -> SearchResult:
    """Run method (a) on ``cond``; see the module docstring.

    The first :data:`FRONTIER` levels are searched here; the subtrees below are independent
    tasks, run on ``workers`` processes (``workers=1``: in this process) or on the Dask
    scheduler at ``dask`` (``"local:N"`` starts a local cluster of N workers). The box budget is
    split evenly among the tasks, so when it, not the time budget, binds the tree is the same
    for any number of workers.
    """
    if len(cond.u_lower) != 1:
        raise UnsupportedDesign("system.inputs", "one input for interval branch and bound")
    start = time.perf_counter()
    enc = Enclosure(cond.symbols, layout(cond))
    nodes, counts, witness, open_boxes, tasks, nonstrict = _search(cond, enc, cond.lower, cond.upper,
                                                                   budget, frontier=FRONTIER)
    if tasks:
        left = max(1, budget.boxes - sum(counts[k] for k in _COUNT_KEYS if k != "open"))
        sub = Budget(boxes=max(1, left // len(tasks)), seconds=budget.seconds)
        jobs = [(lo, hi, sub) for lo, hi in tasks]
        if dask is not None:
            results = _run_dask(dask, cond, jobs)
        elif workers <= 1:
            _init_worker(cond)
            results = [_run_task(j) for j in jobs]
        else:
            from concurrent.futures import ProcessPoolExecutor

            with ProcessPoolExecutor(max_workers=workers, initializer=_init_worker, initargs=(cond,)) as pool:
                results = list(pool.map(_run_task, jobs))
        merged: list[dict] = []
        for node in nodes:
            if "task" in node:
                t_nodes, t_counts, t_witness, t_open, t_nonstrict = results[node["task"]]
                merged += t_nodes
                nonstrict += t_nonstrict
                for k in _COUNT_KEYS:
                    counts[k] += t_counts[k]
                open_boxes += t_open
                if witness is None and t_witness is not None:
                    witness = t_witness
            else:
                merged.append(node)
        nodes = merged
    secs = time.perf_counter() - start
    log.info("branch and bound: %s in %.1f s (%d workers)", counts, secs, workers)
    return SearchResult(nodes=tuple(nodes), counts=counts, witness=witness, seconds=secs,
                        open_boxes=tuple(open_boxes), nonstrict=nonstrict)
