"""What a campaign attacks, as a map from the unit box to trial inputs.

A trial is a point ``theta`` of ``[0, 1]^p`` (random search draws it, the
optimiser moves it). :class:`AttackSpace` decodes it into what Theorem 1
covers and, only when the design declares it, model uncertainty:

* ``x0``: ``theta[:n]`` scaled to the box of the design's verification domain
  intersected with the single-variable rows of X_d; a point outside
  ``X_d ∩ S_x`` or from which the planner's FTOCP is infeasible is pulled
  along the segment towards a feasible centre (the goal, else the design's
  initial state): to the boundary a linear program gives where the planner
  has one (DAQP), else by bisection (see :class:`AttackSpace`), and kept only
  where the planner's verified optimum holds there, so every trial starts
  where the theorem applies (``x0`` in ``X_d ∩ S_x`` with the MPC feasible);
* ``e0`` (when ``errors``): ``theta[n:2n]`` scaled to S_e's bounding box, then
  pulled towards 0 along the ray until ``h_e(e0) >= 0`` and the true initial
  state ``x0 + e0`` is in ``X_d ∩ S_x``: an initial error in S_e;
* one reset ``k >= 1`` (``theta[2n]``) and an error ``e`` in S_e
  (``theta[2n+1:3n+1]``), so that ``x^-(t_k) = x_bar^-(t_k) + e``: a point of
  ``{x_bar^-} ⊕ S_e`` at which the reset Δ is applied (Property 3's premise).

* with an ``[uncertainty]`` table (:mod:`mrverify.design.uncertainty`): one
  constant matched disturbance per trial in its box (``d`` entries of
  ``theta`` after those above), then one value per attacked parameter in its
  interval (the last entries); with sensor noise or jitter declared, the
  trial's seed, ``int.from_bytes(sha256(b"mrverify-trial" + theta.tobytes())
  [:8], "little") >> 11`` of the clipped float64 ``theta`` (53 bits: exact as a
  JSON number anywhere), which seeds the trial's random stream, and the
  declared amplitudes.

Decoding is deterministic: the same ``theta`` gives the same trial anywhere.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass

import numpy as np

from mrverify.design.schema import Design
from mrverify.design.uncertainty import uncertainty_of
from mrverify.errors import UnsupportedDesign
from mrverify.loop.barriers import point_functions

__all__ = ["AttackSpace", "TrialInput"]

_BISECT = 20          # halvings: the boundary to 1e-6 of the segment
_BEYOND = 2.0 ** -10  # where a refused start's neighbour is refuted (class notes)


@dataclass(frozen=True)
class TrialInput:
    """One trial's attacked inputs (``reset_k`` None: no reset is attacked)."""

    x0: tuple[float, ...]
    e0: tuple[float, ...]
    reset_k: int | None
    reset_e: tuple[float, ...] | None
    #: the constant matched input disturbance of the trial (``[uncertainty]``), or None
    disturbance: tuple[float, ...] | None = None
    #: ``(name, value)`` of every attacked parameter: the plant's values (controllers: nominal)
    parameters: tuple[tuple[str, float], ...] = ()
    #: the seed of the trial's random stream (sensor noise, jitter), or None
    seed: int | None = None
    #: the declared sensor-noise box ``(lower, upper)`` (its amplitude), or None
    sensor_noise: tuple[tuple[float, ...], tuple[float, ...]] | None = None
    #: the declared jitter bound J (seconds), or None
    jitter: float | None = None

    def to_json(self) -> dict:
        unc: dict = {}
        if self.disturbance is not None:
            unc["input_disturbance"] = list(self.disturbance)
        if self.parameters:
            unc["parameters"] = dict(self.parameters)
        if self.sensor_noise is not None:
            unc["sensor_noise"] = {"lower": list(self.sensor_noise[0]),
                                   "upper": list(self.sensor_noise[1])}
        if self.jitter is not None:
            unc["low_level_jitter"] = self.jitter
        if self.seed is not None:
            unc["seed"] = self.seed
        return {"initial_state": list(self.x0), "initial_error": list(self.e0),
                "reset": None if self.reset_k is None else {"k": self.reset_k,
                                                              "error": list(self.reset_e)},
                "uncertainty": unc}

    @classmethod
    def from_json(cls, data: dict) -> TrialInput:
        reset = data.get("reset")
        unc = data.get("uncertainty") or {}
        dist, noise = unc.get("input_disturbance"), unc.get("sensor_noise")
        return cls(tuple(float(v) for v in data["initial_state"]),
                   tuple(float(v) for v in data["initial_error"]),
                   None if reset is None else int(reset["k"]),
                   None if reset is None else tuple(float(v) for v in reset["error"]),
                   None if dist is None else tuple(float(v) for v in dist),
                   tuple((str(k), float(v)) for k, v in (unc.get("parameters") or {}).items()),
                   None if unc.get("seed") is None else int(unc["seed"]),
                   None if noise is None else (tuple(float(v) for v in noise["lower"]),
                                               tuple(float(v) for v in noise["upper"])),
                   None if unc.get("low_level_jitter") is None else float(unc["low_level_jitter"]))


def _error_halfwidths(design: Design) -> np.ndarray:
    Q_e = design.S_e.Q_e
    if Q_e is not None:
        return np.sqrt(np.diag(np.linalg.inv(np.asarray(Q_e, dtype=float))))
    given = design.S_e_outer.given
    if given is not None and not given.is_universe:
        widths = np.zeros(design.n)
        for i in range(design.n):
            rows = [r for r in range(len(given.b)) if np.count_nonzero(given.A[r]) == 1
                    and given.A[r, i] != 0]
            if not rows:
                break
            widths[i] = max(abs(given.b[r] / given.A[r, i]) for r in rows)
        else:
            return widths
    raise UnsupportedDesign("sets.S_e", "an ellipsoid, or a box S_e_outer of kind 'given', "
                            "to draw errors from")


class AttackSpace:
    """Decode ``theta`` in ``[0, 1]^dim`` into a :class:`TrialInput` (module docstring).

    Parameters
    ----------
    design : Design
    feasible : callable
        ``feasible(x) -> bool``: the planner's FTOCP from ``x`` is solved to optimality.
    resets : int
        Number of resets in a trial (planner calls); a reset is attacked only when >= 2.
    errors : bool
        Attack the initial error and a reset (the proposed strategy); False for a
        baseline without a low level, where S_e plays no part.
    box : (lower, upper), optional
        A further box on the initial states (a region of interest).
    quick : callable, optional
        ``quick(x) -> bool``: a cheaper test, True only where ``feasible`` is True (DAQP's
        verified optimum without the Clarabel answer for the starts it does not solve).
    refutes : callable, optional
        ``refutes(x) -> bool``: True only where the FTOCP from ``x`` is infeasible (a
        Farkas certificate checked by the planner, no solve).
    boundary : callable, optional
        ``boundary(c, d, A, b) -> t or None``: the largest ``t`` in [0, 1] with the FTOCP
        feasible from ``c + t d`` and ``A (c + t d) <= b`` (a linear program; a float
        optimum, checked here).

    Notes
    -----
    With ``boundary`` (and no h_x), a start outside is first moved to the fraction
    ``boundary`` gives for X_d and the FTOCP along the segment, and taken where
    ``quick`` accepts it there (the linear program finds the boundary the bisection
    approaches, to its float accuracy rather than ``2**-20``, in one solve instead of
    twenty); otherwise, as without it:

    With ``quick``, a start ``quick`` accepts is taken as it is; otherwise the
    bisection runs on ``quick``, and only the last start it refused (the nearest to
    the centre) is asked of ``feasible``; where that refuses it too, the result is the
    bisection on ``feasible`` alone: the starts from which the FTOCP is feasible form a
    convex set containing the centre, so along the segment they are an interval from
    the centre, and every start ``quick`` refused beyond the nearest infeasible one is
    infeasible as well. Where ``feasible`` accepts it (or ``quick`` refused no
    midpoint), the start itself is asked of ``feasible`` and, if refused, the bisection
    is run again on ``feasible`` (where a midpoint was refused). With ``refutes``, the
    start a fraction ``2**-10`` of the segment beyond the nearest refused one is asked
    of ``refutes`` first: where it is proved infeasible, the boundary lies within
    ``2**-10`` of the last accepted start, which is taken without asking ``feasible``
    (so a start may stop up to ``2**-10`` of its segment short of the boundary where
    ``quick`` refused a feasible start; ``feasible``'s Clarabel solve at starts so near
    the boundary was most of a decode's time). (Taken on trust: that ``feasible``'s
    answers are those of the exact problem at starts farther out than one it refused.)
    """

    def __init__(self, design: Design, feasible, *, resets: int, errors: bool = True,
                 box: tuple | None = None, quick=None, refutes=None, boundary=None) -> None:
        self.design, self.n = design, design.n
        self._feasible, self._quick, self._refutes = feasible, quick, refutes
        self._boundary = boundary
        self._h_e, self._h_x = point_functions(design)
        X_d = design.X_d
        self._X_d = None if X_d.is_universe else (np.asarray(X_d.A, dtype=float),
                                                  np.asarray(X_d.b, dtype=float))
        lo = np.array(design.domain_lower, dtype=float)
        hi = np.array(design.domain_upper, dtype=float)
        X_d = design.X_d
        if not X_d.is_universe:
            for a, b in zip(X_d.A, X_d.b, strict=True):
                nz = np.flatnonzero(a)
                if len(nz) == 1:
                    i = int(nz[0])
                    if a[i] > 0:
                        hi[i] = min(hi[i], b / a[i])
                    else:
                        lo[i] = max(lo[i], b / a[i])
        if box is not None:
            lo = np.maximum(lo, np.asarray(box[0], dtype=float).reshape(self.n))
            hi = np.minimum(hi, np.asarray(box[1], dtype=float).reshape(self.n))
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
            raise UnsupportedDesign("verification.domain", "a bounded box meeting X_d to draw "
                                    "initial states from")
        self.lo, self.hi = lo, hi
        self.errors = bool(errors)
        self.resets = int(resets)
        self.halfwidths = _error_halfwidths(design) if self.errors else np.zeros(self.n)
        self.centre = self._centre()
        self.uncertainty = unc = uncertainty_of(design)
        self.disturbance = unc.input_disturbance
        self.dim = self.dimension(design, errors=self.errors)

    @staticmethod
    def dimension(design: Design, *, errors: bool) -> int:
        """Entries of ``theta``: ``n`` (x0), ``2 n + 1`` with ``errors`` (e0, reset index, reset
        error), one per input when ``[uncertainty]`` declares an input disturbance and one per
        attacked parameter."""
        n = design.n
        unc = uncertainty_of(design)
        dist = unc.input_disturbance
        return (n + (2 * n + 1 if errors else 0) + (0 if dist is None else len(dist[0]))
                + len(unc.parameters))

    def _uncertain(self, th: np.ndarray) -> tuple[np.ndarray, dict]:
        """Split off the uncertainty entries of ``th``: (the rest, TrialInput keywords)."""
        unc, kw = self.uncertainty, {}
        if unc.parameters:
            tp, th = th[len(th) - len(unc.parameters):], th[:len(th) - len(unc.parameters)]
            kw["parameters"] = tuple((name, float(lo + t * (hi - lo)))
                                     for (name, lo, hi), t in zip(unc.parameters, tp, strict=True))
        if self.disturbance is not None:
            lo, hi = (np.array(b, dtype=float) for b in self.disturbance)
            th, td = th[:len(th) - len(lo)], th[len(th) - len(lo):]
            kw["disturbance"] = tuple((lo + td * (hi - lo)).tolist())
        if unc.random:
            kw["sensor_noise"], kw["jitter"] = unc.sensor_noise, unc.low_level_jitter
        return th, kw

    def _admissible(self, x: np.ndarray) -> bool:
        return self._in_X_d_S_x(x) and bool(self._feasible(x))

    def _centre(self) -> np.ndarray:
        for c in (self.design.goal, self.design.initial_state):
            c = np.array(c, dtype=float)
            if self._admissible(c):
                return c
        raise UnsupportedDesign("planner.goal", "a goal or simulation.initial_state in X_d ∩ S_x "
                                "from which the MPC is feasible (the centre initial states are "
                                "pulled towards)")

    def _initial_state(self, theta: np.ndarray) -> np.ndarray:
        raw = self.lo + theta * (self.hi - self.lo)
        if self._quick is None:
            if self._admissible(raw):
                return raw
            good, _, _ = self._bisect(raw, self._feasible)
            return self.centre + good * (raw - self.centre)
        if self._in_X_d_S_x(raw) and self._quick(raw):
            return raw
        if self._boundary is not None and self._h_x is None:
            A, b = self._X_d if self._X_d is not None else (None, None)
            t = self._boundary(self.centre, raw - self.centre, A, b)
            if t is not None:
                x = self.centre + t * (raw - self.centre)
                if self._in_X_d_S_x(x) and self._quick(x):
                    return x
        good, bad, unsure = self._bisect(raw, self._quick)
        if unsure is not None and self._refutes is not None:
            beyond = self.centre + min(1.0, bad + _BEYOND) * (raw - self.centre)
            if self._refutes(beyond):            # the boundary is within _BEYOND of good
                return self.centre + good * (raw - self.centre)
        # the last start the quick test refused is the nearest to the centre: where the full
        # test refuses it too, so would it every farther one (see the class notes)
        if unsure is not None and not self._feasible(unsure):
            return self.centre + good * (raw - self.centre)
        if self._admissible(raw):          # the quick test refused a start the full one takes
            return raw
        if unsure is None:
            return self.centre + good * (raw - self.centre)
        good, _, _ = self._bisect(raw, self._feasible)
        return self.centre + good * (raw - self.centre)

    def _bisect(self, raw: np.ndarray, feasible) -> tuple[float, float, np.ndarray | None]:
        """Bisection of ``[centre, raw]`` with ``feasible`` as the MPC test: (the last
        admissible fraction, the last refused one, the last start in X_d ∩ S_x that
        ``feasible`` refused or None)."""
        good, bad, refused = 0.0, 1.0, None
        for _ in range(_BISECT):
            mid = 0.5 * (good + bad)
            x = self.centre + mid * (raw - self.centre)
            if not self._in_X_d_S_x(x):
                bad = mid
            elif feasible(x):
                good = mid
            else:
                bad, refused = mid, x
        return good, bad, refused

    def _in_X_d_S_x(self, x: np.ndarray) -> bool:
        if not np.isfinite(x).all():
            return False
        if self._X_d is not None:
            A, b = self._X_d
            if not (b - A @ x).min() >= 0.0:
                return False
        return self._h_x is None or self._h_x(x) >= 0.0

    def _error(self, theta: np.ndarray, base: np.ndarray | None = None) -> np.ndarray:
        """A point of S_e (and, with ``base``, with ``base + e`` in X_d ∩ S_x)."""
        raw = (2.0 * theta - 1.0) * self.halfwidths

        def ok(e: np.ndarray) -> bool:
            return self._h_e(e) >= 0.0 and (base is None or self._in_X_d_S_x(base + e))

        if ok(raw):
            return raw
        good, bad = 0.0, 1.0
        for _ in range(2 * _BISECT):
            mid = 0.5 * (good + bad)
            if ok(mid * raw):
                good = mid
            else:
                bad = mid
        return good * raw

    def decode(self, theta) -> TrialInput:
        """The trial of the point ``theta`` (clipped to the unit box)."""
        th = np.clip(np.asarray(theta, dtype=float).reshape(-1), 0.0, 1.0)
        if th.shape != (self.dim,):
            raise ValueError(f"theta must have {self.dim} entries, got {th.shape}")
        n = self.n
        full = th
        th, kw = self._uncertain(th)
        if self.uncertainty.random:
            digest = hashlib.sha256(b"mrverify-trial" + np.ascontiguousarray(full).tobytes()).digest()
            kw["seed"] = int.from_bytes(digest[:8], "little") >> 11
        x0 = self._initial_state(th[:n])
        if not self.errors:
            return TrialInput(tuple(x0.tolist()), (0.0,) * n, None, None, **kw)
        e0 = self._error(th[n:2 * n], base=x0)
        k = reset_e = None
        if self.resets >= 2:
            k = 1 + min(int(math.floor(th[2 * n] * (self.resets - 1))), self.resets - 2)
            reset_e = tuple(self._error(th[2 * n + 1:]).tolist())
        return TrialInput(tuple(x0.tolist()), tuple(e0.tolist()), k, reset_e, **kw)
