"""Counterexample files: everything needed to re-run one violating trial.

JSON, ``"schema": "mrverify-counterexample/1"``:

``design``
    ``name``, ``path`` and ``sha256`` of the design file's bytes.
``controller``, ``seed``, ``trial``, ``source``, ``theta``
    The campaign and the trial (its index, how it was found, its point of the unit box).
``duration``, ``tolerance``, ``attacked``
    The trial's length in seconds, the monitors' tolerance, the properties attacked.
``initial_state``, ``initial_error``, ``reset``
    The trial's inputs (:class:`~mrverify.falsify.attack.TrialInput`);
    ``reset`` is ``{"k", "t", "error"}`` or null.
``uncertainty``
    Values of the model uncertainty declared in the design's ``[uncertainty]``
    table, or ``{}``: then only what Theorem 1 covers was attacked. Keys, each
    present only when declared: ``input_disturbance`` (one value per input),
    ``parameters`` (``{name: value}``, the plant's), ``sensor_noise``
    (``{"lower", "upper"}``, the box), ``low_level_jitter`` (J, seconds) and
    ``seed`` (the trial's random stream, with noise or jitter).
``engine``
    The low-level flow the trial ran on (``"python"`` or ``"numba"``; absent
    in older files: ``"python"``); the replay takes the same.
``property``, ``constraint``, ``time``, ``margin``
    The violated property, the constraint and time of its first crossing, and
    its worst (most negative) margin; ``worst_time``, ``worst_constraint`` where
    that margin is met; ``margins``: every attacked property's margin.
``digest``
    SHA-256 of the trajectory's states and inputs, which a replay must reproduce bit for bit.

Floats are written with Python's shortest round-trip representation, so the
inputs read back are the inputs simulated.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

from mrverify.errors import DesignError, excerpt
from mrverify.falsify.attack import TrialInput
from mrverify.falsify.evaluate import Setup, TrialResult
from mrverify.io import atomic_write_text, json_float, json_text

__all__ = ["SCHEMA", "Counterexample", "read_counterexample", "write_counterexample",
           "write_counterexamples"]

SCHEMA = "mrverify-counterexample/1"


def file_sha256(path: str | Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


@dataclass(frozen=True)
class Counterexample:
    """A counterexample file's contents (see the module docstring)."""

    design_name: str
    design_path: str
    design_sha256: str
    controller: str
    seed: int
    trial: int
    source: str
    theta: tuple[float, ...]
    duration: float
    tolerance: float
    attacked: tuple[str, ...]
    inputs: TrialInput
    property: str
    constraint: str
    time: float | None
    margin: float
    worst_time: float | None
    worst_constraint: str
    margins: dict
    digest: str
    engine: str = "python"

    @classmethod
    def from_trial(cls, setup: Setup, design, seed: int, trial: TrialResult,
                   prop: str) -> Counterexample:
        pm = trial.robustness.properties[prop]
        return cls(design.name, str(setup.design_path), file_sha256(setup.design_path),
                   setup.controller, int(seed), trial.index, trial.source, trial.theta,
                   setup.duration, setup.tol, setup.attacked, trial.inputs, prop,
                   str(pm.first_where), pm.first_t, pm.margin, pm.t, pm.where,
                   {p: trial.robustness.properties[p].margin for p in setup.attacked},
                   trial.digest, setup.engine)

    @property
    def setup(self) -> Setup:
        return Setup(self.design_path, self.controller, self.duration, 1, self.tolerance,
                     self.attacked, engine=self.engine)

    def to_json(self, planner_period: float) -> dict:
        inputs = self.inputs.to_json()
        if inputs["reset"] is not None:
            inputs["reset"]["t"] = inputs["reset"]["k"] * planner_period
        return {"schema": SCHEMA,
                "design": {"name": self.design_name, "path": self.design_path,
                           "sha256": self.design_sha256},
                "controller": self.controller, "seed": self.seed, "trial": self.trial,
                "source": self.source, "theta": list(self.theta), "duration": self.duration,
                "tolerance": self.tolerance, "attacked": list(self.attacked), **inputs,
                "property": self.property, "constraint": self.constraint,
                "time": self.time, "margin": json_float(self.margin),
                "worst_time": self.worst_time, "worst_constraint": self.worst_constraint,
                "margins": {p: json_float(m) for p, m in self.margins.items()},
                "digest": self.digest, "engine": self.engine}


def write_counterexample(path: str | Path, cex: Counterexample, planner_period: float) -> Path:
    """Write ``cex`` atomically as JSON; returns the path."""
    path = Path(path)
    atomic_write_text(path, json_text(cex.to_json(planner_period)))
    return path


def _float(x) -> float:
    return float(x) if not isinstance(x, str) else {"inf": math.inf, "-inf": -math.inf}.get(x, math.nan)


def _engine(value) -> str:
    if value not in ("python", "numba"):
        raise ValueError(f"engine: expected 'python' or 'numba', got {excerpt(value)}")
    return value


def read_counterexample(path: str | Path) -> Counterexample:
    """Read a counterexample file.

    Raises
    ------
    DesignError
        When the file is not JSON or lacks a key (the message names the key).
    """
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DesignError(str(path), "(file)", f"a counterexample JSON file ({exc})") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise DesignError(str(path), "schema", f'"{SCHEMA}"')
    try:
        design = data["design"]
        design_path = Path(design["path"])
        if not design_path.is_absolute() and not design_path.exists():
            design_path = (path.parent / design_path)
        return Counterexample(
            str(design["name"]), str(design_path), str(design["sha256"]),
            str(data["controller"]), int(data["seed"]), int(data["trial"]), str(data["source"]),
            tuple(float(v) for v in data["theta"]), float(data["duration"]),
            float(data["tolerance"]), tuple(str(p) for p in data["attacked"]),
            TrialInput.from_json(data), str(data["property"]), str(data["constraint"]),
            None if data["time"] is None else float(data["time"]), _float(data["margin"]),
            None if data["worst_time"] is None else float(data["worst_time"]),
            str(data["worst_constraint"]),
            {str(k): _float(v) for k, v in data["margins"].items()}, str(data["digest"]),
            _engine(data.get("engine", "python")))
    except KeyError as exc:
        raise DesignError(str(path), str(exc.args[0]), "present in a counterexample file") from None
    except (TypeError, ValueError) as exc:
        raise DesignError(str(path), "(values)", f"numbers and strings as documented ({exc})") from None


def write_counterexamples(report, directory: str | Path = ".") -> dict[str, str]:
    """One file per violated property of a campaign report (its worst violating trial),
    ``counterexample-<design>-<controller>-<property>.json`` in ``directory``."""
    from mrverify.design import load_design

    setup = report.setup
    design = load_design(setup.design_path)
    out = {}
    for prop in setup.attacked:
        trial = report.worst_violation(prop)
        if trial is None:
            continue
        cex = Counterexample.from_trial(setup, design, report.seed, trial, prop)
        name = f"counterexample-{design.name}-{setup.controller}-{prop}.json"
        out[prop] = str(write_counterexample(Path(directory) / name, cex, design.planner_period))
    return out
