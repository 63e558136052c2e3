"""The node's parameters: one schema for the live node and the offline bag analysis (no ROS).

The node declares its ROS parameters from :data:`PARAMETERS` and the offline tools read the
same ROS 2 parameter file through :func:`load_node_config`, so the two cannot drift apart.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from chatter_monitor.estimator import CHANNELS, EstimatorSettings
from chatter_monitor.health import Thresholds
from chatter_monitor.input_gate import DEFAULT_LIMITS, GateSettings, Limits
from chatter_monitor.observed_mode import ModeEstimatorSettings
from msg_adapters import ROLES

__all__ = [
    "EXECUTOR_CHOICES",
    "PARAMETERS",
    "InputConfig",
    "NodeConfig",
    "NodeConfigError",
    "ParameterSpec",
    "config_from_values",
    "load_node_config",
    "observed_mode_settings",
]


EXECUTOR_CHOICES = ("auto", "events", "single_threaded")
"""Values of the ``executor`` parameter."""


class NodeConfigError(Exception):
    """The node cannot start with its parameters (exit status 2); the message names why."""


@dataclass(frozen=True)
class ParameterSpec:
    """One parameter: name, default, description and (for numbers) its range."""

    name: str
    default: Any
    description: str
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] | None = None


def _inputs() -> list[ParameterSpec]:
    defaults = {
        "speed": ("/vehicle/speed", "geometry_msgs/msg/TwistStamped"),
        "roll": ("/vehicle/imu", "sensor_msgs/msg/Imu"),
        "suspension": ("/rear_suspension/joint_states", "sensor_msgs/msg/JointState"),
        "tyre_force": ("/rear_tyre/wrench", "geometry_msgs/msg/WrenchStamped"),
        "wheel_speed": ("", "sensor_msgs/msg/JointState"),
    }
    out: list[ParameterSpec] = []
    for role, (topic, type_name) in defaults.items():
        out += [
            ParameterSpec(f"inputs.{role}.topic", topic,
                          f"topic of the {role} input" + (" (empty: not used)"
                                                          if role == "wheel_speed" else "")),
            ParameterSpec(f"inputs.{role}.type", type_name,
                          f"message type of the {role} input (see msg_adapters)"),
            ParameterSpec(f"inputs.{role}.timeout", 0.5,
                          f"the {role} input is STALE when older than this (s)", 0.01, 60.0),
        ]
    out += [
        ParameterSpec("inputs.suspension.joint", "swingarm",
                      "JointState joint whose position is the swingarm angle"),
        ParameterSpec("inputs.suspension.offset", 0.0,
                      "added to the measured angle to give the paper's alpha (rad)", -1.6, 1.6),
        ParameterSpec("inputs.suspension.sign", 1.0,
                      "multiplies the measured angle (+1 or -1) before the offset", -1.0, 1.0),
        ParameterSpec("inputs.wheel_speed.joint", "rear_wheel",
                      "JointState joint whose velocity is the rear wheel's spin (rad/s)"),
    ]
    return out


_LIMIT_UNITS = {"speed": "m/s", "roll": "rad", "yaw_rate": "rad/s", "swingarm_angle": "rad",
                "fx": "N", "fy": "N", "fz": "N", "wheel_speed": "rad/s"}
_LIMIT_RANGE = 1.0e7  # any bound a parameter file sets lies within this, of any unit
_SWINGARM_BOUND = 1.57  # rad: below pi/2, where the operating point refuses the angle


def _limits() -> list[ParameterSpec]:
    out = [
        ParameterSpec("limits.hampel_window", GateSettings.window,
                      "samples of the robust gate's trailing window, the one judged included "
                      "(a burst of fewer than half of it is replaced by its median)", 3, 101),
        ParameterSpec("limits.hampel_threshold", GateSettings.threshold,
                      "robust standard deviations (1.4826 MAD, at least the quantity's "
                      "spread_floor) from the window's median beyond which a sample is wild",
                      2.0, 1000.0),
        ParameterSpec("limits.faulty_after", 20,
                      "messages in a row rejected by the limits after which the input is "
                      "reported faulty (ERROR)", 1, 100000),
    ]
    for q, lim in DEFAULT_LIMITS.items():
        unit = _LIMIT_UNITS[q]
        # the swingarm's limits lie within the model's: it points neither straight up nor down
        bound = _SWINGARM_BOUND if q == "swingarm_angle" else _LIMIT_RANGE
        out += [
            ParameterSpec(f"limits.{q}.min", lim.lo, f"lowest plausible {q} ({unit}, SAE)",
                          -bound, bound),
            ParameterSpec(f"limits.{q}.max", lim.hi, f"highest plausible {q} ({unit}, SAE)",
                          -bound, bound),
            ParameterSpec(f"limits.{q}.max_rate", lim.max_rate,
                          f"largest credible change of {q} between samples ({unit}/s; "
                          "spread_floor more is allowed for noise)", 1e-6, 1e12),
            ParameterSpec(f"limits.{q}.spread_floor", lim.spread_floor,
                          f"smallest spread of {q} the robust gate assumes ({unit}): above "
                          "its noise and quantisation step", 1e-9, _LIMIT_RANGE),
        ]
    return out


def _input_sds() -> list[ParameterSpec]:
    """``risk.input_sd.<quantity>``: each measured quantity's uncertainty (docs/node.md)."""
    defaults = {  # quantity: (sd, unit, what sets it, largest accepted)
        "speed": (0.1, "m/s", "GPS and wheel-speed fusion", 10.0),
        "roll": (0.01, "rad", "the IMU's attitude filter in a lean", 0.5),
        "swingarm_angle": (0.0035, "rad", "the shock potentiometer's calibration through "
                                          "the linkage", 0.2),
        "fx": (2.0, "N", "the strain-gauged axle's zero drift", 1000.0),
        "fy": (2.0, "N", "the strain-gauged axle's zero drift", 1000.0),
        "fz": (2.0, "N", "the strain-gauged axle's zero drift", 1000.0),
    }
    return [ParameterSpec(f"risk.input_sd.{name}", sd,
                          f"standard uncertainty of the {name} the operating point takes "
                          f"({unit}; {why}); 0: left out of the risk", 0.0, hi)
            for name, (sd, unit, why, hi) in defaults.items()]


def _observed_mode() -> list[ParameterSpec]:
    """``observed_mode.*``: the driveline mode estimator's settings (docs/observed_mode.md)."""
    d = ModeEstimatorSettings()
    return [
        ParameterSpec("observed_mode.window_s", d.window_s,
                      "sliding window the observed driveline mode is fitted over (s)",
                      0.5, 60.0),
        ParameterSpec("observed_mode.band_min_hz", d.band_hz[0],
                      "lowest damped frequency the driveline mode is looked for at (Hz)",
                      1.0, 200.0),
        ParameterSpec("observed_mode.band_max_hz", d.band_hz[1],
                      "highest damped frequency the driveline mode is looked for at (Hz)",
                      1.0, 200.0),
        ParameterSpec("observed_mode.update_hz", d.update_hz,
                      "refits per second, at instants k / update_hz of the stamps' clock (a "
                      "cycle between them reuses the last fit)", 0.1, 100.0),
        ParameterSpec("observed_mode.channels", ",".join(d.channels),
                      "comma-separated estimator channels the mode is fitted to, the first "
                      "required (the ringing amplitude is in its unit)"),
        ParameterSpec("observed_mode.sample_hz", d.sample_hz,
                      "rate the channels are averaged down to before the fit (Hz)",
                      10.0, 1000.0),
        ParameterSpec("observed_mode.ar_order", d.ar_order,
                      "order of the multichannel autoregressive model (lags of 1 / sample_hz)",
                      2, 50),
        ParameterSpec("observed_mode.min_fill", d.min_fill,
                      "part of the window every channel's samples must cover", 0.1, 1.0),
        ParameterSpec("observed_mode.max_gap_s", d.max_gap_s,
                      "longest run without samples in a channel bridged by interpolation (s)",
                      0.0, 1.0),
        ParameterSpec("observed_mode.arrival_margin_s", d.arrival_margin_s,
                      "the window ends this long before the update instant, so that its "
                      "samples have arrived (s; more than the inputs' latency)", 0.0, 1.0),
    ]


def _threshold(name: str, description: str, lo: float, hi: float) -> ParameterSpec:
    """``thresholds.<name>``, its default the :class:`~chatter_monitor.health.Thresholds` one."""
    return ParameterSpec(f"thresholds.{name}", getattr(Thresholds, name), description, lo, hi)


PARAMETERS: tuple[ParameterSpec, ...] = (
    ParameterSpec("motorcycle_params", "",
                  "motorcycle parameter file (YAML); empty: the bundled reference set"),
    ParameterSpec("rate_hz", 50.0, "analysis cycles per second", 1.0, 500.0),
    ParameterSpec("diagnostics_period", 1.0,
                  "seconds between /diagnostics messages (and at once on a level change)",
                  0.05, 60.0),
    ParameterSpec("hardware_id", "rear_driveline", "hardware_id of the diagnostic status"),
    ParameterSpec("qos.reliability", "best_effort",
                  "input QoS reliability: best_effort (sensor data) or reliable",
                  choices=("best_effort", "reliable")),
    ParameterSpec("qos.depth", 100,
                  "input QoS history depth (keep last): holds the samples that arrive while "
                  "a cycle runs (100: 1 kHz inputs lose none)", 1, 10000),
    ParameterSpec("executor", "auto",
                  "auto (the EventsExecutor if it runs callbacks here, else single-threaded), "
                  "events or single_threaded",
                  choices=EXECUTOR_CHOICES),
    *_inputs(),
    *_observed_mode(),
    ParameterSpec("estimator.cutoff_hz", 2.0,
                  "corner of each low-pass section that keeps the slow part (Hz)", 0.05, 8.0),
    ParameterSpec("estimator.order", 4, "number of low-pass sections", 1, 8),
    ParameterSpec("estimator.quasistatic_horizon", 0.5,
                  "time over which the operating point must stay nearly constant (s)",
                  0.05, 10.0),
    ParameterSpec("estimator.quasistatic_tolerance", 0.2,
                  "largest relative change over the horizon still quasistatic", 0.001, 10.0),
    ParameterSpec("estimator.settle_time", 0.0,
                  "a gap longer than this in an input restarts its filters, and the cycles "
                  "are settling for as long after (s); 0: from cutoff and order", 0.0, 60.0),
    ParameterSpec("analysis.risk_every", 10,
                  "cycles between refreshes of the risk's standard deviation", 1, 10000),
    ParameterSpec("analysis.speed_min", 5.0, "lowest speed of the critical-speed search (m/s)",
                  0.5, 100.0),
    ParameterSpec("analysis.speed_max", 150.0,
                  "highest speed of the critical-speed search (m/s)", 1.0, 200.0),
    *_limits(),
    *_input_sds(),
    _threshold("warn_speed_margin", "WARN below this speed margin (m/s)", -100.0, 100.0),
    _threshold("warn_damping_ratio", "WARN below this driveline damping ratio", -1.0, 1.0),
    _threshold("warn_chatter_risk", "WARN above this chatter risk (probability)", 0.0, 1.0),
    _threshold("error_real_part", "ERROR above this driveline real part (1/s)", -10.0, 10.0),
    _threshold("hysteresis_speed_margin", "band that clears a speed-margin WARN (m/s)",
               0.0, 100.0),
    _threshold("hysteresis_damping_ratio", "band that clears a damping WARN", 0.0, 1.0),
    _threshold("hysteresis_chatter_risk", "band that clears a risk WARN", 0.0, 1.0),
    _threshold("hysteresis_real_part", "band that clears an ERROR (1/s)", 0.0, 10.0),
    _threshold("observed_growth_sigma",
               "ERROR chatter observed when the observed damping ratio is this many of its "
               "standard errors below zero", 0.5, 20.0),
    _threshold("hysteresis_observed_growth_sigma",
               "the growth ERROR holds until the damping ratio is this many standard errors "
               "less below zero", 0.0, 20.0),
    _threshold("observed_chatter_amplitude",
               "ERROR chatter observed when the driveline rings above this with a negative "
               "damping ratio, held while it rings above it (rad/s of wheel speed)",
               1e-3, 1000.0),
    _threshold("hysteresis_observed_amplitude",
               "band below the chatter amplitude that ends the hold (rad/s)", 0.0, 1000.0),
    _threshold("observed_damping_warn", "WARN below this observed damping ratio", -1.0, 1.0),
    _threshold("hysteresis_observed_damping",
               "band that clears an observed-damping WARN, the trend's too", 0.0, 1.0),
    _threshold("observed_trend_window_s",
               "the usable observed estimates of the last so many seconds make the damping "
               "trend (s)", 0.5, 120.0),
    _threshold("observed_trend_horizon_s",
               "WARN when the observed damping trend reaches zero within this (s)",
               0.0, 60.0),
    _threshold("disagreement_sigma",
               "WARN model disagrees with the data when the model's driveline real part or "
               "frequency is more than this many observed standard errors off", 0.5, 100.0),
    _threshold("hysteresis_disagreement_sigma",
               "the disagreement ends when back within this many standard errors less",
               0.0, 100.0),
    _threshold("disagreement_s",
               "for longer than this (s) before the disagreement WARN", 0.0, 600.0),
)
"""Every parameter of chatter_monitor_node."""

_BY_NAME = {spec.name: spec for spec in PARAMETERS}


@dataclass(frozen=True)
class InputConfig:
    """One input topic."""

    role: str
    topic: str
    type_name: str
    timeout: float
    options: Mapping[str, Any]
    """adapter options (joint, offset, sign)"""


@dataclass(frozen=True)
class NodeConfig:
    """The validated parameter values."""

    values: Mapping[str, Any]

    def __getitem__(self, name: str) -> Any:
        return self.values[name]

    @property
    def inputs(self) -> tuple[InputConfig, ...]:
        """The subscribed inputs (wheel speed only when its topic is set)."""
        out = []
        for role in ROLES:
            topic = self.values[f"inputs.{role}.topic"]
            if not topic:
                continue
            options = {k: v for k, v in self._section(f"inputs.{role}.").items()
                       if k in ("joint", "offset", "sign")}
            out.append(InputConfig(role, topic, self.values[f"inputs.{role}.type"],
                                   self.values[f"inputs.{role}.timeout"], options))
        return tuple(out)

    def _section(self, prefix: str) -> dict[str, Any]:
        return {k[len(prefix):]: v for k, v in self.values.items() if k.startswith(prefix)}

    @property
    def estimator(self) -> EstimatorSettings:
        """The estimator's settings (``estimator.*``)."""
        return EstimatorSettings(**self._section("estimator."))

    @property
    def observed_mode(self) -> ModeEstimatorSettings:
        """The driveline mode estimator's settings (``observed_mode.*``)."""
        return observed_mode_settings(self.values)

    @property
    def gate(self) -> GateSettings:
        """The input gate's limits and Hampel window (``limits.*``)."""
        v = self.values
        limits = {q: Limits(v[f"limits.{q}.min"], v[f"limits.{q}.max"],
                            v[f"limits.{q}.max_rate"], v[f"limits.{q}.spread_floor"])
                  for q in DEFAULT_LIMITS}
        return GateSettings(limits, int(v["limits.hampel_window"]),
                            float(v["limits.hampel_threshold"]))

    @property
    def input_sd(self) -> dict[str, float]:
        """The inputs' standard uncertainties for the risk, by quantity (``risk.input_sd.*``)."""
        return self._section("risk.input_sd.")

    @property
    def thresholds(self) -> Thresholds:
        """The health levels' thresholds and hysteresis (``thresholds.*``)."""
        return Thresholds(**self._section("thresholds."),
                          observed_window_s=float(self.values["observed_mode.window_s"]))

    @property
    def speed_range(self) -> tuple[float, float]:
        """The critical-speed search range (m/s)."""
        return (float(self.values["analysis.speed_min"]),
                float(self.values["analysis.speed_max"]))


def observed_mode_settings(values: Mapping[str, Any]) -> ModeEstimatorSettings:
    """ModeEstimatorSettings from ``observed_mode.*`` values; ValueError if they do not fit."""
    s = {k[len("observed_mode."):]: v for k, v in values.items()
         if k.startswith("observed_mode.")}
    channels = tuple(c.strip() for c in str(s.pop("channels")).split(",") if c.strip())
    if unknown := [c for c in channels if c not in CHANNELS]:
        raise ValueError(f"'observed_mode.channels': unknown channel {', '.join(unknown)} "
                         f"(the estimator's: {', '.join(CHANNELS)})")
    band = (float(s.pop("band_min_hz")), float(s.pop("band_max_hz")))
    return ModeEstimatorSettings(band_hz=band, channels=channels, **s)


def check_value(name: str, value: Any) -> str | None:
    """Why ``value`` is not acceptable for parameter ``name``; None if it is."""
    spec = _BY_NAME.get(name)
    if spec is None:
        return f"unknown parameter '{name}'"
    if isinstance(spec.default, str):
        if not isinstance(value, str):
            return f"'{name}' must be a string, got {value!r}"
        if spec.choices and value not in spec.choices:
            return f"'{name}' must be one of {', '.join(spec.choices)}, got {value!r}"
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        return f"'{name}' must be a number, got {value!r}"
    if isinstance(spec.default, int) and not isinstance(value, int):
        return f"'{name}' must be an integer, got {value!r}"
    if not math.isfinite(value):
        return f"'{name}' must be finite, got {value!r}"
    if spec.lo is not None and spec.hi is not None and not spec.lo <= value <= spec.hi:
        return f"'{name}' = {value!r} is outside [{spec.lo:g}, {spec.hi:g}]"
    return None


def config_from_values(values: Mapping[str, Any], where: str = "parameters") -> NodeConfig:
    """Defaults overlaid with ``values``; ValueError naming the parameter if one is bad."""
    merged = {spec.name: spec.default for spec in PARAMETERS}
    for name, value in values.items():
        problem = check_value(name, value)
        if problem is not None:
            raise ValueError(f"{where}: {problem}")
        merged[name] = float(value) if isinstance(merged[name], float) else value
    if merged["analysis.speed_min"] >= merged["analysis.speed_max"]:
        raise ValueError(f"{where}: 'analysis.speed_min' must be below 'analysis.speed_max'")
    for q in DEFAULT_LIMITS:
        if merged[f"limits.{q}.min"] >= merged[f"limits.{q}.max"]:
            raise ValueError(f"{where}: 'limits.{q}.min' must be below 'limits.{q}.max'")
    try:
        observed_mode_settings(merged)
    except ValueError as err:
        raise ValueError(f"{where}: observed_mode: {err}") from err
    return NodeConfig(merged)


def _flatten(data: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in data.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(_flatten(value, name + "."))
        else:
            out[name] = value
    return out


def load_node_config(path: str | Path | None = None,
                     node_name: str = "chatter_monitor") -> NodeConfig:
    """Read a ROS 2 parameter file the way the node would (defaults for what it omits).

    ``None`` reads the bundled ``config/chatter_monitor.yaml``; the ``/**`` section, then
    ``node_name``'s (or ``/node_name``'s).
    """
    from chatter_monitor.config_paths import config_file

    path = Path(path) if path is not None else config_file("chatter_monitor.yaml")
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
    except OSError as err:
        raise ValueError(f"{path}: cannot read node parameter file: {err.strerror}") from err
    except yaml.YAMLError as err:
        raise ValueError(f"{path}: not valid YAML: {err}") from err
    if not isinstance(data, Mapping):
        raise ValueError(f"{path}: expected a ROS 2 parameter file (a mapping)")
    values: dict[str, Any] = {}
    for section in ("/**", node_name, f"/{node_name}"):
        block = data.get(section)
        if isinstance(block, Mapping):
            params = block.get("ros__parameters")
            if not isinstance(params, Mapping):
                raise ValueError(f"{path}: section '{section}' has no 'ros__parameters'")
            values.update(_flatten(params))
    values.pop("use_sim_time", None)  # a ROS built-in, not ours
    return config_from_values(values, where=str(path))
