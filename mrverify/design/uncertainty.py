"""The optional ``[uncertainty]`` table: what a falsification campaign may attack beyond
what Theorem 1 covers.

No certificate covers any of these; the design's controllers (the planner's
linear model, the low level's nominal f and g) never know them. Four kinds:

``input_disturbance = { lower = [...], upper = [...] }``
    A matched disturbance ``d``, one entry per input, added to the input the
    plant receives: ``x_dot = f(x) + g(x) (u + v + d)``. A campaign picks one
    constant ``d`` per trial in this box.

``[uncertainty.parameters]``, ``name = { lower = a, upper = b }`` or ``name = { relative = r }``
    Parameter mismatch. ``name`` is a constant of ``[system.parameters]``
    (``name = number``; f and g may use it; the nominal design substitutes it
    by its exact value on loading, so sets, certificates, controllers and the
    checker see the nominal model). ``relative = r`` is the interval between
    ``nominal (1 - r)`` and ``nominal (1 + r)``. The plant of a trial uses one
    constant value per parameter in its interval, the controllers keep the
    nominal model. A value at which f or g is not finite (``1/m`` at ``m = 0``)
    stops the trial with a ``nonfinite_state`` event.

``sensor_noise = { lower = [...], upper = [...] }``
    One entry per state. The planner at each ``t_k`` and the low level at
    every sample measure ``x + n``, ``n`` drawn independently, uniformly in the
    box, per sample (the planner and the low level share the sample at
    ``t_k``), from the trial's own random stream. The monitors of
    Properties 1-4 use the true state.

``low_level_jitter = J``
    Seconds, ``0 <= J < low_level_period / 2`` (compared exactly, in the
    decimals written). The low level's sample ``i`` happens at
    ``i dt + j_i``, ``j_i`` uniform in ``[-J, J]`` from the trial's stream,
    ``j_i = 0`` at the planner's samples (the planner stays on its grid);
    the zero-order hold lasts until the next sample, so the plant is
    integrated over intervals of length ``dt + j_{i+1} - j_i``. The planner
    state ``x_bar`` is evaluated at the actual sample times (exactly, it is
    linear), and the trajectory logs the actual times.

A campaign attacks the disturbance and the parameters as dimensions of its
search box; noise and jitter come from the trial's random stream, a
``numpy`` PCG64 generator seeded with the trial's seed (see
:mod:`mrverify.falsify.attack`), so a replay draws the same numbers.

Without the table nothing beyond Theorem 1's assumptions is attacked.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from mrverify.design.reader import exact_of

__all__ = ["Uncertainty", "read_uncertainty", "uncertainty_of"]

Box = tuple[tuple[float, ...], tuple[float, ...]]


@dataclass(frozen=True)
class Uncertainty:
    """The declared uncertainty of a design (``None`` / empty fields: not declared).

    ``parameters`` holds ``(name, lower, upper)`` per attacked parameter, in the
    order of the table; ``low_level_jitter`` is None when not declared (0.0 when
    declared zero).
    """

    input_disturbance: Box | None = None
    parameters: tuple[tuple[str, float, float], ...] = ()
    sensor_noise: Box | None = None
    low_level_jitter: float | None = None

    @property
    def declared(self) -> bool:
        return (self.input_disturbance is not None or bool(self.parameters)
                or self.sensor_noise is not None or self.low_level_jitter is not None)

    @property
    def random(self) -> bool:
        """Whether a trial draws from its random stream (noise or jitter declared)."""
        return self.sensor_noise is not None or self.low_level_jitter is not None


def _box(table, key: str, length: int) -> Box | None:
    box = table.table(key, optional=True)
    if box is None:
        return None
    lo, hi = box.vector("lower", length), box.vector("upper", length)
    if np.any(lo > hi):
        raise box.error("lower", "expected lower <= upper componentwise")
    box.finish()
    return tuple(lo.tolist()), tuple(hi.tolist())


def _parameters(table, design) -> tuple[tuple[str, float, float], ...]:
    pt = table.table("parameters", optional=True)
    if pt is None:
        return ()
    declared = design.parameters.names if design.parameters is not None else ()
    out = []
    for name in list(pt.data):
        if name not in declared:
            raise pt.error(name, f"a parameter declared in [system.parameters] "
                                 f"({', '.join(declared) or 'none declared'})")
        spec = pt.table(name)
        nominal = design.parameters.value(name)
        if not any(spec.has(k) for k in ("relative", "lower", "upper")):
            raise spec.error("lower", "expected { lower = a, upper = b } or { relative = r }, got "
                                      f"the keys {', '.join(map(repr, spec.data)) or 'none'}")
        if spec.has("relative"):
            if spec.has("lower") or spec.has("upper"):
                raise spec.error("relative", "either relative or lower and upper, not both")
            spec.number("relative", nonnegative=True)
            r = exact_of(spec.data["relative"])
            ends = sorted((nominal * (1 - r), nominal * (1 + r)))
            lo, hi = float(ends[0]), float(ends[1])
        else:
            lo, hi = spec.number("lower"), spec.number("upper")
            if lo > hi:
                raise spec.error("lower", "expected lower <= upper")
        spec.finish()
        out.append((name, lo, hi))
    pt.finish()
    return tuple(out)


def _jitter(table, design) -> float | None:
    if not table.has("low_level_jitter"):
        return None
    J = table.number("low_level_jitter", nonnegative=True)
    dt = design.exact.get("timing.low_level_period", Fraction(design.low_level_period))
    if not exact_of(table.data["low_level_jitter"]) < Fraction(dt) / 2:
        raise table.error("low_level_jitter", f"expected 0 <= J < low_level_period / 2 = "
                                              f"{float(dt) / 2:g} s, got {J:g}")
    return J


def read_uncertainty(top, design) -> Uncertainty:
    """Read ``[uncertainty]`` from the design file's top-level table into ``design.extra``.

    ``top`` is the loader's :class:`~mrverify.design.reader.Table`; errors name the key.
    """
    out = Uncertainty()
    table = top.table("uncertainty", optional=True)
    if table is not None:
        out = Uncertainty(input_disturbance=_box(table, "input_disturbance", len(design.inputs)),
                          parameters=_parameters(table, design),
                          sensor_noise=_box(table, "sensor_noise", len(design.states)),
                          low_level_jitter=_jitter(table, design))
        table.finish()
    design.extra["uncertainty"] = out
    return out


def uncertainty_of(design) -> Uncertainty:
    """The design's declared uncertainty (empty when the file has no table)."""
    return design.extra.get("uncertainty", Uncertainty())
