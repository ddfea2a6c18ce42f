"""The optional ``[uncertainty]`` table: what a falsification campaign may attack beyond
what Theorem 1 covers.

Today one kind is read:

``input_disturbance = { lower = [...], upper = [...] }``
    A matched disturbance ``d``, one entry per input, added to the input the
    plant receives: ``x_dot = f(x) + g(x) (u + v + d)``. A campaign picks one
    constant ``d`` per trial in this box. The design's controllers never see
    it, and no certificate covers it.

Without the table nothing beyond Theorem 1's assumptions is attacked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Uncertainty", "read_uncertainty", "uncertainty_of"]


@dataclass(frozen=True)
class Uncertainty:
    """The declared uncertainty of a design (``None`` fields: not declared)."""

    input_disturbance: tuple[tuple[float, ...], tuple[float, ...]] | None = None

    @property
    def declared(self) -> bool:
        return self.input_disturbance is not None


def read_uncertainty(top, design) -> Uncertainty:
    """Read ``[uncertainty]`` from the design file's top-level table into ``design.extra``.

    ``top`` is the loader's :class:`~mrverify.design.reader.Table`; errors name the key.
    """
    out = Uncertainty()
    table = top.table("uncertainty", optional=True)
    if table is not None:
        d = len(design.inputs)
        box = table.table("input_disturbance", optional=True)
        if box is not None:
            lo, hi = box.vector("lower", d), box.vector("upper", d)
            if np.any(lo > hi):
                raise box.error("lower", "expected lower <= upper componentwise")
            box.finish()
            out = Uncertainty(input_disturbance=(tuple(lo.tolist()), tuple(hi.tolist())))
        table.finish()
    design.extra["uncertainty"] = out
    return out


def uncertainty_of(design) -> Uncertainty:
    """The design's declared uncertainty (empty when the file has no table)."""
    return design.extra.get("uncertainty", Uncertainty())
