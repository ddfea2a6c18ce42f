"""Sets for certification: convex polytopes and ellipsoids with sound rounding.

``Polytope`` and ``Ellipsoid`` are immutable values with the operators of set
arithmetic (``M @ P``, ``P + Q``, ``P - Q``, ``P & Q``, ``alpha * P``,
``x in P``, ``P <= Q``).  Every operation errs only in its documented
direction despite floating-point rounding (OUTER for forward operations,
INNER for Pontryagin differences); see :mod:`mrverify.sets.polytope`.
:mod:`mrverify.sets.exact` re-checks claims in exact rational arithmetic.
"""

from ._validate import SetError
from .ellipsoid import Ellipsoid
from .polytope import Polytope

__all__ = ["Polytope", "Ellipsoid", "SetError"]
