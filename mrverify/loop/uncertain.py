"""The model uncertainty of one batch of :func:`~mrverify.loop.batch.simulate_batch` trials.

Parameters of the plant, sensor noise and low-level jitter (see
:mod:`mrverify.design.uncertainty` for what they mean): checked once per batch,
and each trial's noise and jitter drawn per planner period from its own
generator, ``numpy.random.Generator(PCG64(seed))``: first the noise of the
period's m samples (an (m, n) array), then the offsets of its m - 1 inner
samples, so a trial's numbers do not depend on the batch it runs in.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mrverify.design.schema import Design

__all__ = ["BatchUncertainty"]


class BatchUncertainty:
    """The model uncertainty of one batch (see the module docstring); inactive when all absent."""

    def __init__(self, P, noise, jitter: float) -> None:
        self.P, self.noise, self.jitter = P, noise, jitter
        self.general = P is not None or jitter > 0.0
        self.random = noise is not None or jitter > 0.0
        self.active = self.general or self.random
        self.gstep: Callable | None = None

    @classmethod
    def of(cls, design: Design, B: int, parameters, sensor_noise, jitter, seeds) -> BatchUncertainty:
        n, dt = design.n, design.low_level_period
        P = None
        if parameters is not None:
            names = () if design.parameters is None else design.parameters.names
            if not names:
                raise ValueError("parameters: the design declares no [system.parameters]")
            P = np.array(parameters, dtype=float).reshape(B, len(names))
            if not np.all(np.isfinite(P)):
                raise ValueError("parameters must be finite")
        noise = None
        if sensor_noise is not None:
            lo, hi = (np.array(b, dtype=float).reshape(n) for b in sensor_noise)
            if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi)) and np.all(lo <= hi)):
                raise ValueError("sensor_noise: expected finite boxes (lower, upper) with lower <= upper")
            noise = (lo, hi)
        jitter = float(jitter)
        if not 0.0 <= jitter < dt / 2:
            raise ValueError(f"jitter must be in [0, low_level_period / 2 = {dt / 2:g}), got {jitter}")
        if P is None and jitter > 0.0 and design.parameters is not None:   # the general step's q
            P = np.tile(np.array([float(v) for v in design.parameters.nominal]), (B, 1))
        out = cls(P, noise, jitter)
        if out.random and (seeds is None or len(seeds) < B):
            raise ValueError(f"seeds: expected one per trial ({B}) with sensor noise or jitter")
        return out

    def draw(self, ln, m: int, steps: int) -> None:
        """This planner period's noise (m samples) and offsets (0 at both planner samples)."""
        if self.noise is not None:
            lo, hi = self.noise
            ln.noise = lo + (hi - lo) * ln.rng.random((m, lo.size))
        if self.jitter > 0.0:
            j = np.zeros(m + 1)
            j[1:m] = self.jitter * (2.0 * ln.rng.random(m - 1) - 1.0)
            j[steps] = 0.0                  # the run's last sample ends on the grid
            ln.jit = j
