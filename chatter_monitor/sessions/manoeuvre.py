"""The manoeuvre file: waypoints of the quasistatic operating point in time, and the setup.

Its keys: docs/sessions.md (``config/manoeuvres/braking_turn.yaml`` is an example).
"""

from __future__ import annotations

import hashlib
import itertools
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import yaml

from chatter_monitor.config_paths import reference_parameters_path
from chatter_monitor.model import (
    MotorcycleParameters,
    OperatingPoint,
    OperatingPointError,
    ParameterError,
    load_parameters,
    operating_point_from_mapping,
)
from chatter_monitor.model.parameters import parameters_from_mapping
from chatter_monitor.sessions import yaml_fields
from chatter_monitor.sessions.errors import ManoeuvreError
from chatter_monitor.sessions.road import RoadSpec, road_spec_from_mapping
from chatter_monitor.sessions.sensors import DEFAULT_SENSORS, SensorSuite, sensor_suite_from_mapping

__all__ = ["Manoeuvre", "Setup", "describe_changes", "load_manoeuvre", "load_setup_parameters"]

#: ``setup.params`` naming the bundled reference parameter set.
REFERENCE = "reference"
#: Header stamp of a session's first sample unless the file says otherwise: a fixed
#: instant (2023-11-14 22:13:20 UTC), so that a bag depends on its inputs only.
DEFAULT_START_TIME_S = 1_700_000_000

_TOP_KEYS = ("name", "description", "seed", "start_time_s", "duration", "setup", "waypoints",
             "sensors", "road")
_WAYPOINT_KEYS = ("time", "speed", "roll", "swingarm_angle", "fx", "fy", "fz", "yaw_rate",
                  "brake_moment")
_MAX_DURATION_S = 600.0


@dataclass(frozen=True)
class Waypoint:
    """The operating point the manoeuvre passes at one instant."""

    time: float
    """seconds from the session's start"""
    op: OperatingPoint


@dataclass(frozen=True)
class Setup:
    """Which motorcycle rides the manoeuvre."""

    params: str
    """``reference`` or the parameter file as written (in the file or on the command line)"""
    params_path: Path
    """the parameter file it resolves to"""
    changes: Mapping[str, float] = field(default_factory=dict)
    """parameter name -> value replacing the file's (``tyre.<name>`` for the tyre's)"""

    def __post_init__(self) -> None:
        object.__setattr__(self, "changes", MappingProxyType(dict(self.changes)))

    def with_changes(self, changes: Mapping[str, float]) -> Setup:
        """These changes added to (or replacing) the setup's own."""
        return Setup(self.params, self.params_path, {**self.changes, **changes})


@dataclass(frozen=True)
class Manoeuvre:
    """A validated manoeuvre file."""

    name: str
    description: str
    source: str
    """where it was read from (for messages and the session record)"""
    sha256: str
    """hash of the file's bytes ("" when built from a mapping)"""
    seed: int
    """seed of the sensor noise"""
    start_time_ns: int
    """header stamp of the first sample (ns since the Unix epoch)"""
    duration: float
    """session length (s); beyond the last waypoint the operating point is held"""
    setup: Setup
    waypoints: tuple[Waypoint, ...]
    """at least two; the first at time 0, times increasing"""
    sensors: SensorSuite = DEFAULT_SENSORS
    road: RoadSpec | None = None
    """the road's roughness (and a drive-torque ripple); None: a smooth circuit"""

    @property
    def times(self) -> tuple[float, ...]:
        """The waypoints' times (s)."""
        return tuple(w.time for w in self.waypoints)


def _waypoint(where: str, index: int, raw: object) -> Waypoint:
    key = f"waypoints[{index}]"
    data = yaml_fields.mapping(where, key, raw)
    yaml_fields.check_keys(where, key, data, _WAYPOINT_KEYS, required=("time",))
    time = yaml_fields.number(where, f"{key}.time", data["time"], lo=0.0, hi=_MAX_DURATION_S)
    try:
        op = operating_point_from_mapping({k: v for k, v in data.items() if k != "time"},
                                          where=f"{where}: {key}")
    except OperatingPointError as err:
        raise ManoeuvreError(str(err)) from err
    return Waypoint(time, op)


def _waypoints(where: str, raw: object) -> tuple[Waypoint, ...]:
    if not isinstance(raw, list) or len(raw) < 2:
        raise yaml_fields.fail(where, "waypoints", f"expected a list of at least two waypoints, "
                                                   f"got {raw!r:.60}")
    points = tuple(_waypoint(where, i, item) for i, item in enumerate(raw))
    if points[0].time != 0.0:
        raise yaml_fields.fail(where, "waypoints[0].time",
                               f"the first waypoint must be at time 0, got {points[0].time!r}")
    for i, (a, b) in enumerate(itertools.pairwise(points), start=1):
        if b.time <= a.time:
            raise yaml_fields.fail(where, f"waypoints[{i}].time",
                                   f"times must increase, got {b.time!r} after {a.time!r}")
    return points


def _setup(where: str, raw: object, base_dir: Path) -> Setup:
    data = yaml_fields.mapping(where, "setup", raw)
    yaml_fields.check_keys(where, "setup", data, ("params", "changes"))
    params = yaml_fields.text(where, "setup.params", data.get("params", REFERENCE))
    path = reference_parameters_path() if params == REFERENCE else base_dir / params
    known = MotorcycleParameters.scalar_names()
    changes: dict[str, float] = {}
    for name, value in yaml_fields.optional_mapping(where, "setup.changes",
                                                    data.get("changes")).items():
        key = f"setup.changes.{name}"
        if name not in known:
            raise yaml_fields.fail(where, key, "not a motorcycle parameter (see "
                                               "config/reference_motorcycle.yaml for the names)")
        changes[name] = yaml_fields.number(where, key, value)
    return Setup(params, path, changes)


def manoeuvre_from_mapping(
    data: object, where: str = "<mapping>", base_dir: Path | None = None, sha256: str = ""
) -> Manoeuvre:
    """Validate a parsed manoeuvre document read from ``where``; ManoeuvreError names the key.

    A relative ``setup.params`` is relative to ``base_dir`` (default: the working folder).
    """
    if data is None:
        raise ManoeuvreError(f"{where}: empty manoeuvre file")
    if not isinstance(data, Mapping):
        raise ManoeuvreError(f"{where}: expected a mapping of manoeuvre keys "
                             f"({', '.join(_TOP_KEYS)}), got {type(data).__name__}")
    doc = yaml_fields.mapping(where, "(top level)", data)
    yaml_fields.check_keys(where, "", doc, _TOP_KEYS, required=("setup", "waypoints"))
    waypoints = _waypoints(where, doc["waypoints"])
    default_name = Path(where).stem if where != "<mapping>" else "manoeuvre"
    name = yaml_fields.text(where, "name", doc.get("name", default_name))
    description = doc.get("description", "")
    if not isinstance(description, str):
        raise yaml_fields.fail(where, "description", f"expected a string, got {description!r:.60}")
    duration = yaml_fields.number(where, "duration", doc.get("duration", waypoints[-1].time),
                                  lo=0.0, hi=_MAX_DURATION_S, lo_open=True)
    start_s = yaml_fields.integer(where, "start_time_s",
                                  doc.get("start_time_s", DEFAULT_START_TIME_S), hi=2**32)
    return Manoeuvre(
        name=name,
        description=description.strip(),
        source=where,
        sha256=sha256,
        seed=yaml_fields.integer(where, "seed", doc.get("seed", 0)),
        start_time_ns=start_s * 1_000_000_000,
        duration=duration,
        setup=_setup(where, doc["setup"], base_dir or Path()),
        waypoints=waypoints,
        sensors=sensor_suite_from_mapping(doc.get("sensors"), where),
        road=road_spec_from_mapping(doc.get("road"), where),
    )


def load_manoeuvre(path: str | Path) -> Manoeuvre:
    """Load and validate a manoeuvre file (a relative ``setup.params`` is the file's sibling)."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise ManoeuvreError(f"{path}: cannot read manoeuvre file: {err.strerror}") from err
    try:
        data = yaml.safe_load(raw.decode("utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError) as err:
        raise ManoeuvreError(f"{path}: not valid YAML: {err}") from err
    return manoeuvre_from_mapping(data, where=str(path), base_dir=path.parent,
                                  sha256=hashlib.sha256(raw).hexdigest())


def load_setup_parameters(setup: Setup, where: str) -> MotorcycleParameters:
    """The parameter set of a setup: its file with the changes applied, then validated.

    ParameterError if the file is invalid; ManoeuvreError (naming ``where``) if a change is.
    """
    path = setup.params_path
    try:
        unchanged = load_parameters(path)  # the file alone must be valid
    except ParameterError as err:
        raise ParameterError(f"{err} (setup.params of {where})") from err
    if not setup.changes:
        return unchanged
    changed = yaml.safe_load(path.read_text(encoding="utf-8"))
    for name, value in setup.changes.items():  # keeping a ``{value, sd}`` form
        tyre = name.startswith("tyre.")
        section, key = (changed.setdefault("tyre", {}), name[5:]) if tyre else (changed, name)
        if isinstance(section, dict):  # else a malformed file: the validator says so
            old = section.get(key)
            section[key] = {**old, "value": value} if isinstance(old, dict) else value
    try:
        return parameters_from_mapping(changed, where=f"{path} with the changes of {where}")
    except ParameterError as err:
        raise ManoeuvreError(f"{where}: key 'setup.changes': {err}") from err


def describe_changes(changes: Mapping[str, float]) -> str:
    """``c_s = 350, k_c = 1e+06`` (or ``none``)."""
    return ", ".join(f"{k} = {v:g}" for k, v in changes.items()) or "none"

