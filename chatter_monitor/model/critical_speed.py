"""Critical speed and stability margins: how far an operating point is from chatter.

The critical speed is the forward speed at which the driveline mode's real part is zero,
with the rest of the operating point held (roll, swingarm angle, forces; the slips, wheel
speed and, if it was not measured, the steady-turn yaw rate are re-derived at each speed):
the paper's V_k of Fig 11. The slip damping of the driveline falls as 1/V, so in the
reference region the driveline is stable below the critical speed and unstable above it.

The search is bracketed: the real part is sampled over a stated speed range, the first
sign change from stable to unstable is refined with Brent's method, and "no crossing in
range" is reported as such (stable throughout, or unstable throughout), never guessed.

Margins (all about the driveline mode):

- ``damping_ratio``: -Re / |lambda|, negative when unstable;
- ``real_part``: Re(lambda) (1/s), the growth rate when positive;
- ``speed_margin``: critical speed minus current speed (m/s): how much faster the bike can go
  at this roll, load and engine braking before the driveline turns unstable; negative when
  it is already past it; None when there is no crossing in the range.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from typing import TYPE_CHECKING

from chatter_monitor.model.analysis import analyse

if TYPE_CHECKING:
    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = [
    "DEFAULT_SPEED_RANGE",
    "CriticalSpeed",
    "Crossing",
    "critical_speed",
    "driveline_real_part",
]

DEFAULT_SPEED_RANGE = (5.0, 150.0)
"""Speeds searched (m/s): 18 to 540 km/h, every speed a motorcycle reaches."""


class Crossing(enum.Enum):
    """What the search found in the speed range."""

    FOUND = "found"
    """stable below, unstable above the critical speed"""
    STABLE_THROUGHOUT = "stable_throughout"
    """no crossing: stable at every speed of the range"""
    UNSTABLE_THROUGHOUT = "unstable_throughout"
    """no crossing: unstable at every speed of the range"""
    UNSTABLE_BELOW = "unstable_below"
    """the only crossing goes from unstable to stable with rising speed"""


@dataclass(frozen=True)
class CriticalSpeed:
    """The result of the search."""

    crossing: Crossing
    speed: float | None
    """critical speed (m/s), None unless ``crossing`` is FOUND or UNSTABLE_BELOW"""
    speed_range: tuple[float, float]
    """the range searched (m/s)"""
    current_speed: float
    """the operating point's own speed (m/s)"""

    @property
    def speed_margin(self) -> float | None:
        """Critical minus current speed (m/s); None without a critical speed."""
        return None if self.speed is None else self.speed - self.current_speed


def driveline_real_part(op: OperatingPoint, p: MotorcycleParameters, speed: float) -> float:
    """The driveline mode's real part with the operating point moved to ``speed``."""
    return analyse(op.replace(speed=speed), p).modes.driveline.real_part


def critical_speed(
    op: OperatingPoint,
    p: MotorcycleParameters,
    speed_range: tuple[float, float] = DEFAULT_SPEED_RANGE,
    guess: float | None = None,
) -> CriticalSpeed:
    """Find the speed at which the driveline turns unstable, holding the rest of ``op``.

    Speeds at which the equilibrium cannot be solved (e.g. the tyre cannot give the forces)
    are skipped; a crossing is only ever taken between two solved samples, and refined to
    1e-6 m/s. With ``guess`` (the previous cycle's critical speed, as the node runs it) a
    secant from it inside +-2 m/s is tried first, three evaluations instead of thirty, then
    that bracket; if neither holds a stable-to-unstable crossing the full range is searched.

    The real part is evaluated on the fast path (:mod:`chatter_monitor.model.fast`):
    :func:`driveline_real_part`'s numbers to rounding, re-solving only what the speed changes.
    """
    from chatter_monitor.model.fast import FastModel  # fast.py builds on this module's types

    return FastModel(p).critical_speed(op, speed_range, guess)
