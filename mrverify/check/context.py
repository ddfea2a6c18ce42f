"""What every claim verifier may use: the exact design data, the enclosures, the other claims."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Any

from flint import arb_mat

from mrverify.check._exact import CheckFailure, Vec, arb_matrix, precision
from mrverify.check.design_data import ExactData
from mrverify.check.enclose import Enclosure
from mrverify.check.verdict import Verdict

__all__ = ["CheckContext"]


@dataclass(frozen=True)
class CheckContext:
    """Shared, read-only inputs of the claim verifiers (see SPEC.md, "Per-claim checker interface").

    Attributes
    ----------
    design : Design
        The design as :mod:`mrverify.design` loaded it (hash already verified).
    data : ExactData
        The certificate's ``data`` as rationals, already compared with the design.
    enclosure : Enclosure
        The checker's own arb enclosures of A_bar, B_bar, A_K, B_K.
    claims : Mapping[str, dict]
        Every claim of the certificate by id.
    verdicts : dict[str, Verdict]
        Verdicts of the claims checked so far (dependencies come first).
    workers, dask : int, str or None
        Where the leaves of Assumption 2's trees are re-evaluated: ``workers`` local
        processes, or the Dask scheduler ``dask`` (:mod:`mrverify.check.leaf_pool`).
        No verdict depends on them.
    """

    design: Any
    data: ExactData
    enclosure: Enclosure
    claims: Mapping[str, dict]
    verdicts: dict[str, Verdict] = field(default_factory=dict)
    workers: int = 1
    dask: str | None = None
    _cache: dict = field(default_factory=dict, repr=False)

    @property
    def A_bar(self) -> arb_mat:
        return self.enclosure.A_bar

    @property
    def B_bar(self) -> arb_mat:
        return self.enclosure.B_bar

    @property
    def A_K(self) -> arb_mat:
        return self.enclosure.A_K

    @property
    def B_K(self) -> arb_mat:
        return self.enclosure.B_K

    def A_K_powers(self, k: int) -> list[arb_mat]:
        """[A_K^0, ..., A_K^k] (balls), cached."""
        powers = self._cache.setdefault("A_K_powers", [])
        with precision():
            if not powers:
                powers.append(arb_mat(arb_matrix(tuple(
                    tuple(Fraction(int(i == j)) for j in range(self.data.n))
                    for i in range(self.data.n)))))
            while len(powers) <= k:
                powers.append(powers[-1] * self.A_K)
        return powers[: k + 1]

    def row(self, ref: Any, what: str) -> tuple[Vec, Fraction]:
        """The state direction and right-hand side of a row reference ``{"set", "row"}``."""
        d = self.data
        sets = {"X": (d.X_A, d.X_b), "V": (d.VK, d.V_b),
                "X_F": (d.XF_A or (), d.XF_b or ())}
        if not isinstance(ref, dict) or ref.get("set") not in sets:
            raise CheckFailure(f"{what}: expected a row reference")
        A, b = sets[ref["set"]]
        i = ref.get("row")
        if not isinstance(i, int) or not 0 <= i < len(A):
            raise CheckFailure(f"{what}: {ref['set']} has no row {i!r} ({len(A)} rows)")
        return A[i], b[i]

