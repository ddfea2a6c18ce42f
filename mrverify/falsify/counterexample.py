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

A counterexample file travels: it is read as input from someone else, on the
design reader's terms (:func:`read_counterexample`, :func:`check_against`): a
regular file of at most :data:`COUNTEREXAMPLE_BYTES` bytes (at most that many
plus one are read; a FIFO, a device or a directory is refused before reading),
strict JSON nested at most :data:`~mrverify.design.limits.JSON_DEPTH` deep
(checked before parsing) with no key twice, every key known and of its
documented type and range, and then, against the design, every vector of the
design's length, the duration within the limits ``simulation.duration`` obeys,
the reset index one of the run's resets, the property one the controller has
(Properties 1-4 for the proposed strategy, 1 and 3 for linear MPC) and the
uncertainty the one the design declares. Anything else is a
:class:`~mrverify.errors.DesignError` naming the file and the key (exit 2).
"""

from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mrverify.design.limits import LIMITS, JsonRefused, strict_json
from mrverify.errors import DesignError, excerpt
from mrverify.io import FileRefused, atomic_write_text, json_float, json_text, read_regular_file

if TYPE_CHECKING:   # imported where used: reading and refusing a file needs neither
    from mrverify.falsify.attack import TrialInput
    from mrverify.falsify.evaluate import Setup, TrialResult


__all__ = ["COUNTEREXAMPLE_BYTES", "SCHEMA", "Counterexample", "check_against", "file_sha256",
           "read_counterexample", "read_design_bytes", "write_counterexample",
           "write_counterexamples"]

SCHEMA = "mrverify-counterexample/1"
#: Largest counterexample file read (bytes); one holds a few vectors of at most 12 entries.
COUNTEREXAMPLE_BYTES = 1_000_000
#: The monitors' tolerance a file may state: a larger one would hide violations.
MAX_TOLERANCE = 1e-3
_KEYS = ("schema", "design", "controller", "seed", "trial", "source", "theta", "duration",
         "tolerance", "attacked", "initial_state", "initial_error", "reset", "uncertainty",
         "property", "constraint", "time", "margin", "worst_time", "worst_constraint", "margins",
         "digest")
_OPTIONAL = ("engine",)
_HEX = re.compile(r"^[0-9a-f]{1,128}$")
_SHA = re.compile(r"^[0-9a-f]{64}$")
_BIG = float(LIMITS["magnitude"])
_VECTOR = LIMITS["states"]            # longest state or input vector
_THETA = 4 * LIMITS["states"] + 1 + LIMITS["inputs"] + 32
_TEXT = 1000                          # longest free text (constraint names)


def read_design_bytes(path: str | Path) -> bytes:
    """A design file's bytes (a regular file within the design-file limit).

    Raises
    ------
    DesignError
        When it is not a regular file, is too large or cannot be read.
    """
    try:
        return read_regular_file(path, limit=LIMITS["file_bytes"], what="the design file")
    except FileRefused as exc:
        raise DesignError(str(path), "<file>", str(exc)) from None
    except OSError as exc:
        raise DesignError(str(path), "<file>", f"cannot be read: {exc.strerror or exc}") from None


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a design file's bytes (:func:`read_design_bytes`)."""
    return hashlib.sha256(read_design_bytes(path)).hexdigest()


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
        from mrverify.falsify.evaluate import Setup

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


# --- reading: every key checked --------------------------------------------------------------

class _Keys:
    """Typed access to one JSON object of the file; errors name the file and the dotted key."""

    def __init__(self, data: dict, file: str, prefix: str = "") -> None:
        self.data, self.file, self.prefix = data, file, prefix

    def key(self, name: str) -> str:
        return f"{self.prefix}.{name}" if self.prefix else name

    def error(self, name: str, expected: str) -> DesignError:
        return DesignError(self.file, self.key(name), expected)

    def only(self, required: tuple[str, ...], optional: tuple[str, ...] = ()) -> None:
        for name in required:
            if name not in self.data:
                raise self.error(name, "present in a counterexample file")
        unknown = sorted(set(self.data) - set(required) - set(optional))
        if unknown:
            raise self.error(unknown[0][:60], "unknown key; allowed keys here: "
                             + ", ".join(sorted(required + optional)))

    def sub(self, name: str, *, nullable: bool = False) -> _Keys | None:
        value = self.data[name]
        if value is None and nullable:
            return None
        if not isinstance(value, dict):
            raise self.error(name, f"expected an object{' or null' if nullable else ''}, got "
                                   f"{excerpt(value)}")
        return _Keys(value, self.file, self.key(name))

    def text(self, name: str, *, limit: int = _TEXT, pattern: re.Pattern | None = None,
             choices: tuple[str, ...] | None = None) -> str:
        value = self.data[name]
        if not isinstance(value, str) or len(value) > limit or "\0" in value:
            raise self.error(name, f"expected a string of at most {limit} characters, got "
                                   f"{excerpt(value)}")
        if choices is not None and value not in choices:
            raise self.error(name, f"expected one of {', '.join(map(repr, choices))}, got {excerpt(value)}")
        if pattern is not None and not pattern.match(value):
            raise self.error(name, f"expected {pattern.pattern!r}, got {excerpt(value)}")
        return value

    def integer(self, name: str, lo: int, hi: int) -> int:
        value = self.data[name]
        if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
            raise self.error(name, f"expected an integer in [{lo}, {hi}], got {excerpt(value)}")
        return value

    def number(self, name: str, lo: float = -_BIG, hi: float = _BIG, *, nullable: bool = False,
               positive: bool = False) -> float | None:
        value = self.data[name]
        if value is None and nullable:
            return None
        if not _finite(value) or not lo <= value <= hi or (positive and not value > 0):
            rng = f"in ({lo:g}, {hi:g}]" if positive else f"in [{lo:g}, {hi:g}]"
            raise self.error(name, f"expected a finite number {rng}{' or null' if nullable else ''}, "
                                   f"got {excerpt(value)}")
        return float(value)

    def margin(self, name: str, value: Any = None) -> float:
        value = self.data[name] if value is None else value
        if isinstance(value, str) and value in ("inf", "-inf", "nan"):
            return float(value)
        if not _finite(value):
            raise self.error(name, f"expected a finite number or \"inf\", \"-inf\", \"nan\", got "
                                   f"{excerpt(value)}")
        return float(value)

    def vector(self, name: str, *, limit: int = _VECTOR, lo: float = -_BIG, hi: float = _BIG,
               value: Any = None) -> tuple[float, ...]:
        value = self.data[name] if value is None else value
        if (not isinstance(value, list) or not 1 <= len(value) <= limit
                or not all(_finite(v) and lo <= v <= hi for v in value)):
            raise self.error(name, f"expected a list of 1 to {limit} finite numbers in "
                                   f"[{lo:g}, {hi:g}], got {excerpt(value)}")
        return tuple(float(v) for v in value)


def _finite(value: Any) -> bool:
    if isinstance(value, int) and not isinstance(value, bool):
        return abs(value) <= _BIG        # before any float(): 10**400 does not convert
    return isinstance(value, float) and math.isfinite(value) and abs(value) <= _BIG


def _uncertainty(u: _Keys) -> dict:
    u.only((), ("input_disturbance", "parameters", "sensor_noise", "low_level_jitter", "seed"))
    out: dict = {}
    if "input_disturbance" in u.data:
        out["disturbance"] = u.vector("input_disturbance", limit=LIMITS["inputs"])
    if "parameters" in u.data:
        pt = u.sub("parameters")
        if not 1 <= len(pt.data) <= 32:
            raise u.error("parameters", f"expected 1 to 32 parameters, got {len(pt.data)}")
        for name in pt.data:
            if not name.isidentifier() or len(name) > 60:
                raise pt.error(name[:60], "expected a parameter name (an identifier)")
        out["parameters"] = tuple((name, pt.number(name)) for name in pt.data)
    if "sensor_noise" in u.data:
        sn = u.sub("sensor_noise")
        sn.only(("lower", "upper"))
        out["sensor_noise"] = (sn.vector("lower"), sn.vector("upper"))
    if "low_level_jitter" in u.data:
        out["jitter"] = u.number("low_level_jitter", 0.0, float(LIMITS["low_level_period"][1]))
    if "seed" in u.data:
        out["seed"] = u.integer("seed", 0, 2**53 - 1)
    return out


def read_counterexample(path: str | Path) -> Counterexample:
    """Read a counterexample file, every key checked (module docstring); what depends on the
    design is checked by :func:`check_against`.

    Raises
    ------
    DesignError
        Naming the file and the key: not a regular file, too large, not strict JSON, nested
        too deeply, a key missing, twice, unknown, or of the wrong type or range.
    """
    path = Path(path)
    file = str(path)
    try:
        data = strict_json(read_regular_file(path, limit=COUNTEREXAMPLE_BYTES, what="the counterexample"))
    except (FileRefused, JsonRefused) as exc:
        why = f", but it {exc}" if str(exc).startswith("is") else f": {exc}"
        raise DesignError(file, "(file)", f"expected a counterexample JSON file{why}") from None
    except OSError as exc:
        raise DesignError(file, "(file)", f"expected a counterexample JSON file that can be read "
                                          f"({exc.strerror or exc})") from None
    if not isinstance(data, dict) or data.get("schema") != SCHEMA:
        raise DesignError(file, "schema", f'expected "{SCHEMA}"')
    top = _Keys(data, file)
    top.only(_KEYS, _OPTIONAL)
    d = top.sub("design")
    d.only(("name", "path", "sha256"))
    name = d.text("name", limit=200)
    design_path = Path(d.text("path", limit=4096))
    if not str(design_path):
        raise d.error("path", "a design file path, got an empty string")
    sha = d.text("sha256", pattern=_SHA)
    # the strategies a campaign runs, and the properties each one's low level declares
    from mrverify.falsify.evaluate import campaign_strategies, default_attacked

    controller = top.text("controller", choices=campaign_strategies())
    applicable = default_attacked(controller)
    attacked = data["attacked"]
    if (not isinstance(attacked, list) or not attacked or len(set(map(str, attacked))) != len(attacked)
            or not all(isinstance(p, str) and p in applicable for p in attacked)):
        raise top.error("attacked", f"expected distinct properties the {controller} controller has "
                                    f"({', '.join(applicable)}), got {excerpt(attacked)}")
    prop = top.text("property", limit=40)
    if prop not in attacked:
        raise top.error("property", f"expected a property the {controller} controller has and the "
                                    f"campaign attacked ({', '.join(attacked)}), got {excerpt(prop)}")
    margins = top.sub("margins")
    unknown = [p for p in margins.data if p not in attacked]
    if unknown:
        raise margins.error(unknown[0][:40], f"expected a property attacked ({', '.join(attacked)})")
    engine = "python"
    if "engine" in data:
        engine = top.text("engine", choices=("python", "numba"))
    reset = top.sub("reset", nullable=True)
    reset_k = reset_e = None
    if reset is not None:
        reset.only(("k", "error"), ("t",))
        reset_k = reset.integer("k", 1, LIMITS["simulation_steps"])
        reset_e = reset.vector("error")
        if "t" in reset.data:
            reset.number("t", 0.0)
    unc = _uncertainty(top.sub("uncertainty"))
    if not design_path.is_absolute() and not design_path.exists():
        design_path = path.parent / design_path

    from mrverify.falsify.attack import TrialInput

    inputs = TrialInput(top.vector("initial_state"), top.vector("initial_error"), reset_k, reset_e,
                        **unc)
    return Counterexample(
        name, str(design_path), sha, controller, top.integer("seed", -(2**64), 2**64),
        top.integer("trial", 0, 10**9), top.text("source", limit=64),
        top.vector("theta", limit=_THETA, lo=0.0, hi=1.0),
        top.number("duration", 0.0, _BIG, positive=True), top.number("tolerance", 0.0, MAX_TOLERANCE),
        tuple(attacked), inputs, prop, top.text("constraint"), top.number("time", 0.0, nullable=True),
        top.margin("margin"), top.number("worst_time", 0.0, nullable=True),
        top.text("worst_constraint"), {p: margins.margin(p) for p in margins.data},
        top.text("digest", pattern=_HEX), engine)


def check_against(cex: Counterexample, design, file: str | Path) -> None:
    """Refuse what ``cex`` says that does not fit ``design``: vector lengths, a duration beyond
    the limits of ``simulation.duration``, a reset that is not one of the run's, uncertainty
    the design does not declare (or other than it declares), an engine that does not apply.

    Raises
    ------
    DesignError
        Naming ``file`` and the key.
    """
    from mrverify.design.uncertainty import uncertainty_of

    file = str(file)
    err = lambda key, expected: DesignError(file, key, expected)  # noqa: E731
    n, d, inp = design.n, design.d, cex.inputs
    for key, vec in (("initial_state", inp.x0), ("initial_error", inp.e0),
                     ("reset.error", inp.reset_e)):
        if vec is not None and len(vec) != n:
            raise err(key, f"expected {n} numbers (one per state of {design.name}: "
                           f"{', '.join(design.states)}), got {len(vec)}")
    dt = design.exact.get("timing.low_level_period", Fraction(design.low_level_period))
    T = design.exact.get("timing.planner_period", Fraction(design.planner_period))
    steps = Fraction(cex.duration) / Fraction(dt)
    total = int(round(cex.duration / design.low_level_period))
    if not 1 <= steps <= LIMITS["simulation_steps"] or total < 1:
        raise err("duration", f"expected between 1 and {LIMITS['simulation_steps']} low-level steps "
                              f"(duration / low_level_period, the limits of simulation.duration), got "
                              f"{float(steps):.3g}")
    m = int(Fraction(T) / Fraction(dt))
    resets = (total + m - 1) // m
    if inp.reset_k is not None and not 1 <= inp.reset_k <= resets - 1:
        raise err("reset.k", f"expected a reset of the run, an integer in [1, {resets - 1}] "
                             f"({resets} planner calls in {cex.duration:g} s), got {inp.reset_k}"
                  if resets >= 2 else f"expected null: a run of {cex.duration:g} s has one planner "
                                      f"call and no reset to attack, got {inp.reset_k}")
    unc = uncertainty_of(design)
    declared = {"input_disturbance": unc.input_disturbance is not None,
                "parameters": bool(unc.parameters), "sensor_noise": unc.sensor_noise is not None,
                "low_level_jitter": unc.low_level_jitter is not None, "seed": unc.random}
    given = {"input_disturbance": inp.disturbance is not None, "parameters": bool(inp.parameters),
             "sensor_noise": inp.sensor_noise is not None, "low_level_jitter": inp.jitter is not None,
             "seed": inp.seed is not None}
    for key in declared:
        if declared[key] != given[key]:
            raise err(f"uncertainty.{key}", "absent: the design declares no such uncertainty"
                      if given[key] else "present: the design's [uncertainty] declares it")

    def within(x: float, lo: float, hi: float) -> bool:
        slack = 1e-12 * (1.0 + abs(lo) + abs(hi))
        return lo - slack <= x <= hi + slack

    if inp.disturbance is not None:
        lo, hi = unc.input_disturbance
        if len(inp.disturbance) != d or not all(map(within, inp.disturbance, lo, hi)):
            raise err("uncertainty.input_disturbance", f"expected {d} numbers in the declared box "
                                                       f"[{list(lo)}, {list(hi)}]")
    if inp.parameters:
        box = {name: (lo, hi) for name, lo, hi in unc.parameters}
        names = [name for name, _ in inp.parameters]
        if sorted(names) != sorted(box):
            raise err("uncertainty.parameters", f"expected the declared parameters "
                                                f"{', '.join(box)}, got {excerpt(names)}")
        for name, value in inp.parameters:
            if not within(value, *box[name]):
                raise err(f"uncertainty.parameters.{name}", f"expected a value in the declared "
                                                            f"interval {list(box[name])}, got {value!r}")
    if inp.sensor_noise is not None and tuple(map(tuple, inp.sensor_noise)) != tuple(
            map(tuple, unc.sensor_noise)):
        raise err("uncertainty.sensor_noise", f"expected the declared box {unc.sensor_noise}")
    if inp.jitter is not None and inp.jitter != unc.low_level_jitter:
        raise err("uncertainty.low_level_jitter", f"expected the declared J = {unc.low_level_jitter}")
    if cex.engine == "numba":
        from mrverify.errors import UsageError
        from mrverify.falsify.evaluate import campaign_engine

        try:
            campaign_engine(design, cex.controller, "numba")
        except UsageError as exc:
            raise err("engine", f"an engine that applies here: {exc}") from None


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
