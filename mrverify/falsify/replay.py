"""Replaying a counterexample file: the same trial, the same trajectory, bit for bit.

The counterexample file comes from someone else: it is read and checked against
the design before anything is simulated (:mod:`mrverify.falsify.counterexample`;
a bad file is a :class:`~mrverify.errors.DesignError`, exit 2, naming the key).
The verdict follows only from the re-run:

* ``still violated``: the re-run violates the recorded property (exit 1);
* ``NOT violated``: the re-run completed to the stated duration with finite
  states and its monitors find no violation of the property (exit 0);
* ``run stopped``: the re-run ended early (a non-finite state, a planner's
  non-finite output): the property is not shown to hold, and the run left the
  states a closed loop may have, so this is reported as a failure (exit 1),
  never as "NOT violated".
"""

from __future__ import annotations

import hashlib
import logging
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mrverify.errors import DesignError
from mrverify.falsify.counterexample import (
    Counterexample,
    check_against,
    read_counterexample,
    read_design_bytes,
)

__all__ = ["ReplayResult", "replay"]

logger = logging.getLogger(__name__)


@dataclass(frozen=True)
class ReplayResult:
    """A replayed counterexample.

    ``reproduced``: the trajectory's digest is the recorded one (same states and
    inputs, bit for bit). ``still_violates``: the recorded property is violated again.
    ``completed``: the re-run reached the stated duration with finite states
    (else ``stop_reason`` says why it did not).
    """

    counterexample: Counterexample
    trajectory: object
    robustness: object
    reproduced: bool
    still_violates: bool
    design: object
    label: str
    completed: bool = True
    stop_reason: str = ""

    @property
    def verdict(self) -> str:
        """``"still violated"``, ``"run stopped"`` or ``"NOT violated"`` (module docstring)."""
        if self.still_violates:
            return "still violated"
        return "NOT violated" if self.completed else "run stopped"

    @property
    def exit_code(self) -> int:
        """1 when violated again or the re-run did not complete; 0 only for "NOT violated"."""
        return 0 if self.verdict == "NOT violated" else 1

    def summary(self) -> str:
        cex, pm = self.counterexample, self.robustness.properties[self.counterexample.property]
        unc = cex.inputs.to_json()["uncertainty"]
        under = ("" if not unc else
                 "; uncertainty " + ", ".join(f"{k} = {v}" for k, v in unc.items()))
        if self.completed:
            verdict = self.verdict
        else:
            t_end = float(getattr(self.trajectory, "t_end", math.nan))
            verdict = (f"{'still violated, and' if self.still_violates else 'NOT shown to hold:'} "
                       f"the re-run STOPPED at t = {t_end:g} s of {cex.duration:g} s "
                       f"({self.stop_reason})")
        return (f"replay of trial {cex.trial} (seed {cex.seed}, {self.label}): {cex.property} "
                f"{verdict}; first at t = {pm.first_t} s ({pm.first_where}), worst margin "
                f"{pm.margin:.6g} at t = {pm.t} s ({pm.where}); trajectory "
                f"{'identical to' if self.reproduced else 'DIFFERENT from'} the recorded one{under}")


def _completed(traj, duration: float, dt: float) -> tuple[bool, str]:
    """Whether ``traj`` ran to ``duration`` with finite logged states, and why not."""
    total = int(round(duration / dt))
    if getattr(traj, "stopped", False):
        return False, str(getattr(traj, "stop_reason", "") or "the run stopped early")
    arrays = [np.asarray(getattr(traj, name), dtype=float) for name in ("x", "xbar", "x_plus")
              if getattr(traj, name, None) is not None]
    if not all(np.isfinite(a).all() for a in arrays) or not np.isfinite(
            np.asarray(traj.x_end, dtype=float)).all():
        return False, "a logged state is not finite"
    if len(traj.t) < total:
        return False, f"{len(traj.t)} of {total} low-level samples were simulated"
    return True, ""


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
        On a malformed file, one that does not fit the design (lengths, duration,
        reset, property, uncertainty, engine), or a design file whose hash differs.
    """
    from mrverify.design import load_design_bytes

    cex = read_counterexample(cex_path)
    path = str(design_path) if design_path is not None else cex.design_path
    raw = read_design_bytes(path)
    if hashlib.sha256(raw).hexdigest() != cex.design_sha256:
        raise DesignError(str(path), "(file)", f"the design file the counterexample was found on "
                          f"(sha256 {cex.design_sha256[:12]}...)")
    check_against(cex, load_design_bytes(raw, str(path)), cex_path)

    from mrverify.falsify.evaluate import Evaluator, trajectory_digest
    from mrverify.falsify.robustness import robustness

    setup = cex.setup
    if path != setup.design_path:
        from dataclasses import replace

        setup = replace(setup, design_path=path)
    ev = Evaluator(setup)
    if ev.design.sha256 != cex.design_sha256:          # the file changed since it was checked
        raise DesignError(str(path), "(file)", f"the design file the counterexample was found on "
                          f"(sha256 {cex.design_sha256[:12]}...); it changed while being read")
    (traj,) = ev.simulate([cex.inputs])
    rob = robustness(traj, ev.design, tol=cex.tolerance, attacked=cex.attacked)
    completed, why = _completed(traj, cex.duration, ev.design.low_level_period)
    result = ReplayResult(cex, traj, rob, trajectory_digest(traj) == cex.digest,
                          cex.property in rob.violated, ev.design, ev.label, completed, why)
    logger.info("%s", result.summary())
    return result
