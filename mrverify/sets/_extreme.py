"""How many extreme points a set has, as reported to users (not used for soundness).

The stored generators of a :class:`~mrverify.sets.Polytope` are every point that
could not be *proved* redundant, so a vertex may come with near-duplicates
closer than rounding can separate (the Minkowski sum F_10 of Raković et al.
keeps 65 generators for its 40 vertices). :func:`count_extreme` merges them as
Qhull does at its working precision.
"""

from __future__ import annotations

import numpy as np

__all__ = ["count_extreme"]


def count_extreme(V: np.ndarray) -> int:
    """Number of vertices of ``conv(V)``; ``len(V)`` when Qhull cannot tell (flat sets).

    Examples
    --------
    >>> import numpy as np
    >>> count_extreme(np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.2, 0.2], [1e-17, 1e-17]]))
    3
    """
    from scipy.spatial import ConvexHull, QhullError

    V = np.unique(np.asarray(V, dtype=float), axis=0)
    k, n = V.shape
    if k <= 1:
        return k
    if n == 1:
        return 2
    if k <= n:
        return k
    try:
        return int(len(ConvexHull(V).vertices))
    except QhullError:  # lower-dimensional: no full-dimensional hull to count on
        return k
