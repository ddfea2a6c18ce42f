"""Replaying a counterexample file: the same trial, the same trajectory, bit for bit."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

from mrverify.errors import DesignError
from mrverify.falsify.counterexample import Counterexample, file_sha256, read_counterexample
from mrverify.falsify.evaluate import Evaluator, trajectory_digest
from mrverify.falsify.robustness import Robustness, robustness
from mrverify.loop.trajectory import Trajectory

__all__ = ["ReplayResult", "replay"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ReplayResult:
    """A replayed counterexample.

    ``reproduced``: the trajectory's digest is the recorded one (same states and
    inputs, bit for bit). ``still_violates``: the recorded property is violated again.
    """

    counterexample: Counterexample
    trajectory: Trajectory
    robustness: Robustness
    reproduced: bool
    still_violates: bool
    design: object
    label: str

    def summary(self) -> str:
        cex, pm = self.counterexample, self.robustness.properties[self.counterexample.property]
        verdict = "still violated" if self.still_violates else "NOT violated"
        unc = cex.inputs.to_json()["uncertainty"]
        under = ("" if not unc else
                 "; uncertainty " + ", ".join(f"{k} = {v}" for k, v in unc.items()))
        return (f"replay of trial {cex.trial} (seed {cex.seed}, {self.label}): {cex.property} "
                f"{verdict}; first at t = {pm.first_t} s ({pm.first_where}), worst margin "
                f"{pm.margin:.6g} at t = {pm.t} s ({pm.where}); trajectory "
                f"{'identical to' if self.reproduced else 'DIFFERENT from'} the recorded one{under}")


def replay(cex_path: str | Path, *, design_path: str | Path | None = None) -> ReplayResult:
    """Re-run the trial of the counterexample file ``cex_path``.

    Parameters
    ----------
    cex_path : path
    design_path : path, optional
        Another copy of the design file (default: the path the file records); its
        SHA-256 must be the recorded one.

    Raises
    ------
    DesignError
        On a malformed file or a design file whose hash differs.
    """
    cex = read_counterexample(cex_path)
    path = str(design_path) if design_path is not None else cex.design_path
    if file_sha256(path) != cex.design_sha256:
        raise DesignError(str(path), "(file)", f"the design file the counterexample was found on "
                          f"(sha256 {cex.design_sha256[:12]}...)")
    setup = cex.setup
    if path != setup.design_path:
        from dataclasses import replace

        setup = replace(setup, design_path=path)
    ev = Evaluator(setup)
    (traj,) = ev.simulate([cex.inputs])
    rob = robustness(traj, ev.design, tol=cex.tolerance, attacked=cex.attacked)
    result = ReplayResult(cex, traj, rob, trajectory_digest(traj) == cex.digest,
                          cex.property in rob.violated, ev.design, ev.label)
    logger.info("%s", result.summary())
    return result
