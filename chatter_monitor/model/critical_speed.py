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

import numpy as np
from scipy.optimize import brentq

from chatter_monitor.model.analysis import analyse
from chatter_monitor.model.errors import ModelError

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
_SAMPLES = 30
_XTOL = 1e-3  # m/s
_WARM_BRACKET = 2.0  # m/s: a braking region's speed moves far less in one cycle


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
    are skipped; a crossing is only ever taken between two solved samples. With ``guess``
    (the previous cycle's critical speed, as the node runs it) a bracket of +-2 m/s around
    it is tried first, three evaluations instead of thirty; if it holds no stable-to-
    unstable crossing the full range is searched.
    """
    lo, hi = speed_range
    if not 0.0 < lo < hi:
        raise ValueError(f"speed range must satisfy 0 < low < high, got {speed_range!r}")
    if guess is not None and lo < guess < hi:
        warm = _warm_crossing(op, p, guess, lo, hi)
        if warm is not None:
            return CriticalSpeed(Crossing.FOUND, warm, speed_range, op.speed)
    speeds = np.linspace(lo, hi, _SAMPLES)
    real: list[float] = []
    solved: list[float] = []
    for v in speeds:
        try:
            real.append(driveline_real_part(op, p, float(v)))
            solved.append(float(v))
        except ModelError:
            continue
    found = _first_crossing(op, p, solved, real)
    if found is not None:
        return CriticalSpeed(found[0], found[1], speed_range, op.speed)
    crossing = (Crossing.UNSTABLE_THROUGHOUT if real and all(r >= 0.0 for r in real)
                else Crossing.STABLE_THROUGHOUT)
    return CriticalSpeed(crossing, None, speed_range, op.speed)


def _warm_crossing(
    op: OperatingPoint, p: MotorcycleParameters, guess: float, lo: float, hi: float
) -> float | None:
    """The crossing inside guess +- 2 m/s, or None if that bracket does not hold one."""
    a, b = max(lo, guess - _WARM_BRACKET), min(hi, guess + _WARM_BRACKET)
    try:
        f_a, f_b = driveline_real_part(op, p, a), driveline_real_part(op, p, b)
    except ModelError:
        return None
    if not f_a < 0.0 <= f_b:
        return None
    return float(brentq(lambda v: driveline_real_part(op, p, v), a, b, xtol=_XTOL))


def _first_crossing(
    op: OperatingPoint, p: MotorcycleParameters, speeds: list[float], real: list[float]
) -> tuple[Crossing, float] | None:
    """Refine the first stable->unstable sign change, else the first unstable->stable one."""
    changes = [i for i in range(1, len(real)) if (real[i - 1] < 0.0) != (real[i] < 0.0)]
    if not changes:
        return None
    rising = [i for i in changes if real[i - 1] < 0.0]
    i = rising[0] if rising else changes[0]
    root = brentq(lambda v: driveline_real_part(op, p, v), speeds[i - 1], speeds[i],
                  xtol=_XTOL)
    return (Crossing.FOUND if rising else Crossing.UNSTABLE_BELOW), float(root)
