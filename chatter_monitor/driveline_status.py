"""The driveline status's name and key-values, and rate meters on a given clock (no ROS).

What the node publishes on ``/diagnostics`` and the offline results bag writes alike (keys:
docs/node.md). Figures are written with ``repr`` so that a reader parses them back exactly.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from chatter_monitor.estimator import Estimate
    from chatter_monitor.online import CycleResult

__all__ = [
    "OBSERVED_KEYS",
    "OBSERVED_TOPICS",
    "OPERATING_POINT_KEYS",
    "STATUS_NAME",
    "RateMeter",
    "driveline_key_values",
    "format_number",
]

STATUS_NAME = "chatter_monitor: driveline"

OPERATING_POINT_KEYS = (
    ("speed", "operating point speed (m/s)"),
    ("roll", "operating point roll (rad)"),
    ("yaw_rate", "operating point yaw rate (rad/s)"),
    ("swingarm_angle", "operating point swingarm angle (rad)"),
    ("fx", "operating point fx (N)"),
    ("fy", "operating point fy (N)"),
    ("fz", "operating point fz (N)"),
    ("wheel_speed", "operating point wheel speed (rad/s)"),
)
"""OperatingPoint field -> key (SAE axes, the model's units)."""

OBSERVED_TOPICS = (
    ("driveline/observed/frequency_hz", "frequency_hz"),
    ("driveline/observed/frequency_hz_se", "frequency_hz_se"),
    ("driveline/observed/damping_ratio", "damping_ratio"),
    ("driveline/observed/damping_ratio_se", "damping_ratio_se"),
    ("driveline/observed/real_part", "real_part"),
    ("driveline/observed/real_part_se", "real_part_se"),
)
"""The observed mode's std_msgs/Float64 topics under the node's name (``~/``) -> the
ObservedMode field each carries (NaN when not usable: ``observed mode`` says why)."""

OBSERVED_KEYS = (
    ("frequency_hz", "observed frequency (Hz)"),
    ("frequency_hz_se", "observed frequency se (Hz)"),
    ("damping_ratio", "observed damping ratio"),
    ("damping_ratio_se", "observed damping ratio se"),
    ("real_part", "observed real part (1/s)"),
    ("real_part_se", "observed real part se (1/s)"),
    ("amplitude", "observed ringing amplitude (rad/s)"),
)
"""ObservedMode field -> key; then ``observed mode``: ``ok`` or why the estimate is unusable."""


def format_number(value: float | None) -> str:
    """A figure as a diagnostic value: full precision, ``nan``; ``none`` when absent."""
    return "none" if value is None else repr(float(value))


class RateMeter:
    """Events per second of the node's clock, over the window between two readings.

    Fed a running count. A reading less than ``min_window_s`` after the window's start keeps
    the last rate and the window open (no rate over a sliver of time).
    """

    def __init__(self, min_window_s: float = 0.0) -> None:
        self.min_window_s = min_window_s
        self._last_count: int | None = None
        self._last_ns: int | None = None
        self.rate_hz = math.nan  # the last window's rate; NaN before a full window

    def update(self, count: int, now_ns: int) -> float:
        """Read the count at ``now_ns``; return the rate over the window that ends here."""
        if self._last_ns is not None and self._last_count is not None:
            window_s = (now_ns - self._last_ns) * 1e-9
            if window_s < 0.0:  # time went back (a replay restarted): start again
                self.rate_hz = math.nan
            elif window_s == 0.0 or window_s < self.min_window_s:
                return self.rate_hz
            else:
                self.rate_hz = (count - self._last_count) / window_s
        self._last_count, self._last_ns = count, now_ns
        return self.rate_hz


def driveline_key_values(
    result: CycleResult | None,
    estimate: Estimate | None,
    ages: Mapping[str, float | None],
    input_rates_hz: Mapping[str, float],
    extra: Mapping[str, str] | None = None,
) -> list[tuple[str, str]]:
    """The status's key-values: figures, operating point, inputs' ages and rates, ``extra``."""
    nan = math.nan
    r = result
    out: list[tuple[str, str]] = [
        ("cycle status", r.status if r else "no cycle yet"),
        ("cycle reason", r.reason if r else ""),
        ("driveline frequency (Hz)", format_number(r.frequency_hz if r else nan)),
        ("driveline damping ratio (-)", format_number(r.damping_ratio if r else nan)),
        ("driveline real part (1/s)", format_number(r.real_part if r else nan)),
        ("critical speed (m/s)", format_number(r.critical_speed if r else nan)),
        ("speed margin (m/s)", format_number(r.speed_margin if r else nan)),
        ("chatter risk (probability)", format_number(r.chatter_risk if r else nan)),
        ("chatter risk basis", r.risk_basis if r else ""),
        ("critical speed search", r.crossing if r else ""),
    ]
    mode = r.observed if r else None
    out += [(key, format_number(getattr(mode, name) if mode else nan))
            for name, key in OBSERVED_KEYS]
    out.append(("observed mode", "not estimated" if mode is None
                 else "ok" if mode.usable else mode.status))
    op = estimate.op if estimate else None
    out += [(key, format_number(getattr(op, name)) if op else "none")
            for name, key in OPERATING_POINT_KEYS]
    out += [
        ("quasistatic", str(estimate.quasistatic).lower() if estimate else "false"),
        ("fastest changing channel", (estimate.fastest or "") if estimate else ""),
        ("relative change over the horizon (-)",
         format_number(estimate.relative_change if estimate else nan)),
    ]
    for role, age in ages.items():
        out.append((f"{role} input age (s)", "never" if age is None else format_number(age)))
    for role, rate in input_rates_hz.items():
        out.append((f"{role} input rate (Hz)", format_number(rate)))
    out += list((extra or {}).items())
    return out
