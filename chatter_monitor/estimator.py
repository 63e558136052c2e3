"""The operating-point estimator: each input's slow part, its age, and quasistatic checks.

It says whether the inputs vary slowly enough for the frozen-time verdict to hold. It sits
between the message adapters and the model. Each channel is low-passed by a cascade of
first-order sections on the samples' own time stamps (irregular rates are fine): four
sections at 2 Hz attenuate the 17-22 Hz chatter band by more than 70 dB, so chatter in the
signals does not leak into the operating point (paper section 2.4: frozen-time
eigenvalues take the slow part alone). The price is a group delay of about 0.3 s, small
next to the seconds a braking region lasts.

The quasistatic check: frozen-time eigenvalues hold where the operating point varies slowly
compared with the mode (Rosenbrock, paper section 2.4). Each channel's filtered rate of
change, over a horizon of ``quasistatic_horizon`` seconds (about ten driveline periods),
must stay below ``quasistatic_tolerance`` of the channel's scale.

Time is whatever the caller's clock says (ns): bag time offline, the node's clock (sim time
with a replay) online. Time going back (a bag looping, a replay restarted) restarts the
estimator once per jump: on a sample stamped well before its channel's last one, or, via
:meth:`OperatingPointEstimator.follow_clock`, on the caller's clock going back past the
samples held. Samples left over from before the jump (other topics' messages still in
flight) are dropped, not taken for a new timeline. No ROS here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from chatter_monitor.model.operating_point import OperatingPoint

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = [
    "CHANNELS",
    "REQUIRED_CHANNELS",
    "Estimate",
    "EstimatorSettings",
    "LowPass",
    "OperatingPointEstimator",
]

CHANNELS = ("speed", "roll", "yaw_rate", "swingarm_angle", "fx", "fy", "fz", "wheel_speed")
"""Quantities the estimator tracks (SAE, SI)."""
REQUIRED_CHANNELS = ("speed", "roll", "swingarm_angle", "fx", "fy", "fz")
"""Those without which there is no operating point."""

# scales below which a channel's rate is judged against the floor, not its value
_SCALE_FLOOR = {"speed": 10.0, "roll": 0.1, "yaw_rate": 0.1, "swingarm_angle": 0.05,
                "fx": 100.0, "fy": 100.0, "fz": 100.0, "wheel_speed": 30.0}


@dataclass(frozen=True)
class EstimatorSettings:
    """Filter and quasistatic-check settings."""

    cutoff_hz: float = 2.0
    """corner frequency of each low-pass section (Hz)"""
    order: int = 4
    """number of first-order sections"""
    quasistatic_horizon: float = 0.5
    """time over which the operating point must stay nearly constant (s)"""
    quasistatic_tolerance: float = 0.2
    """largest relative change over the horizon that still counts as quasistatic"""
    reset_after_jump_back: float = 1.0
    """a stamp this much older than the channel's last one restarts the estimator (s)"""


class LowPass:
    """A cascade of first-order low-pass sections on time-stamped samples, and its rate."""

    def __init__(self, cutoff_hz: float, order: int) -> None:
        self._tau = 1.0 / (2.0 * math.pi * cutoff_hz)
        self._order = order
        self._stages: list[float] | None = None
        self.last_ns: int | None = None
        self.rate = 0.0
        """d(output)/dt (unit/s), itself low-passed by one section"""
        self._dt, self._a = math.nan, 0.0  # the last step and its gain

    @property
    def value(self) -> float | None:
        """The filtered value, None before the first sample."""
        return None if self._stages is None else self._stages[-1]

    def reset(self) -> None:
        """Forget everything."""
        self._stages, self.last_ns, self.rate = None, None, 0.0

    def update(self, stamp_ns: int, x: float) -> None:
        """Feed one sample; a sample not newer than the last one is the caller's to handle."""
        self.update_run((stamp_ns,), (x,))

    def update_run(self, stamps_ns: Sequence[int], xs: Sequence[float]) -> None:
        """Feed samples in order, as :meth:`update` one by one (the same arithmetic)."""
        start = 0
        if self._stages is None or self.last_ns is None:
            self._stages = [xs[0]] * self._order  # start settled on the first sample
            self.last_ns = stamps_ns[0]
            start = 1
        stages, order, tau = self._stages, self._order, self._tau
        last, rate, last_dt, last_a = self.last_ns, self.rate, self._dt, self._a
        for k in range(start, len(stamps_ns)):
            stamp_ns = stamps_ns[k]
            dt = (stamp_ns - last) * 1e-9
            last = stamp_ns
            if dt == last_dt:  # sensors sample at fixed rates: the same dt, the same gain
                a = last_a
            else:
                a = 1.0 - math.exp(-dt / tau)
                last_dt, last_a = dt, a
            previous = stages[-1]
            value = xs[k]
            for i in range(order):
                s = stages[i]
                s += a * (value - s)
                stages[i] = value = s
            if dt > 0.0:
                rate += a * ((value - previous) / dt - rate)
        self.last_ns, self.rate, self._dt, self._a = last, rate, last_dt, last_a


@dataclass(frozen=True)
class Estimate:
    """The estimator's view at one instant."""

    op: OperatingPoint | None
    """the slow operating point, None while a required channel has no data"""
    ages: dict[str, float | None]
    """seconds since each channel's last sample (None: never seen)"""
    quasistatic: bool
    """every channel varies slowly enough for the frozen-time verdict"""
    fastest: str | None
    """the channel that changes fastest relative to its scale"""
    relative_change: float
    """its relative change over the horizon"""
    missing: tuple[str, ...] = field(default=())
    """required channels never seen"""
    now_ns: int | None = None
    """the clock reading the ages are taken at"""


class OperatingPointEstimator:
    """Keeps the slow operating point up to date from adapter samples."""

    def __init__(self, settings: EstimatorSettings | None = None) -> None:
        self.settings = settings or EstimatorSettings()
        self._filters = {c: LowPass(self.settings.cutoff_hz, self.settings.order)
                         for c in CHANNELS}
        self.rejected_out_of_order = 0
        """samples dropped because they were older than their channel's last one"""
        self.resets = 0
        """times the estimator restarted because time jumped back (a looping bag)"""
        self.last_reset = ""
        """why it last restarted ('' never)"""
        self.last_rejection = ""
        """why the last rejected sample was rejected ('' none yet)"""
        self._head_ns: int | None = None  # newest stamp taken since the last restart
        self._old_head_ns: int | None = None  # the newest before it
        self._clock_ns: int | None = None  # the caller's clock at the last follow_clock

    def reset(self) -> None:
        """Forget every channel."""
        for f in self._filters.values():
            f.reset()
        self._head_ns = self._old_head_ns = None

    def _restart(self, to_ns: int, why: str) -> None:
        """Time went back to ``to_ns``: forget everything, count it, remember why."""
        old = self._head_ns
        self.reset()
        self._old_head_ns, self._head_ns = old, to_ns
        self.resets += 1
        self.last_reset = why

    def follow_clock(self, now_ns: int) -> bool:
        """Tell the estimator the caller's clock; True if it restarted on this reading.

        A clock that went back by more than ``reset_after_jump_back`` while the samples held
        are that much ahead of it (a replay's /clock looping before its messages do) restarts
        the estimator, as a sample stamped back in time would. A clock going back to where
        the samples already are (they looped first) restarts nothing.
        """
        previous, self._clock_ns = self._clock_ns, now_ns
        jump_ns = self.settings.reset_after_jump_back * 1e9
        head = self._head_ns
        if previous is None or head is None or previous - now_ns <= jump_ns \
                or head - now_ns <= jump_ns:
            return False
        self._restart(now_ns, f"the clock went back {(previous - now_ns) * 1e-9:.3f} s, "
                              f"{(head - now_ns) * 1e-9:.3f} s before the newest sample")
        return True

    def update(self, channel: str, stamp_ns: int, value: float) -> bool:
        """Feed one sample of one channel. Returns False if it was rejected.

        Non-finite values are rejected (the caller reports them). A stamp older than the
        channel's last by more than ``reset_after_jump_back`` restarts the whole estimator
        (time went back: a bag looping, a replay restarted); a slightly older or equal one
        is dropped as out of order, and so is, after a restart, a sample on a channel not yet
        restarted that lies that much ahead of the new time but not past the old time by as
        much: one left over from before the jump. ``last_rejection`` says why.
        """
        f = self._filters[channel]
        if not math.isfinite(value):
            self.last_rejection = f"{channel} = {value!r}: not a finite number"
            return False
        last = f.last_ns
        jump_s = self.settings.reset_after_jump_back
        if last is None:
            old, head = self._old_head_ns, self._head_ns
            if old is not None and head is not None and \
                    (stamp_ns - head) * 1e-9 > jump_s and (stamp_ns - old) * 1e-9 <= jump_s:
                self.rejected_out_of_order += 1
                self.last_rejection = (f"{channel} stamped {(stamp_ns - head) * 1e-9:.3f} s "
                                       "ahead of the time the estimator restarted at: left "
                                       "over from before time went back")
                return False
        elif stamp_ns <= last:
            back_s = (last - stamp_ns) * 1e-9
            if back_s > jump_s:
                self._restart(stamp_ns, f"{channel} stamped {back_s:.3f} s before its last "
                                        "sample: time went back (a replay looping?)")
            else:
                self.rejected_out_of_order += 1
                self.last_rejection = (
                    f"{channel} stamp repeated (duplicate)" if back_s == 0.0 else
                    f"{channel} stamped {1e3 * back_s:.1f} ms before its last sample "
                    "(out of order)")
                return False
        f.update(stamp_ns, value)
        if self._head_ns is None or stamp_ns > self._head_ns:
            self._head_ns = stamp_ns
        return True

    def takes_run(self, channel: str, stamps_ns: Sequence[int],
                  values: Sequence[float]) -> bool:
        """Whether :meth:`update` would take every sample of this run of one channel.

        And change nothing but the channel's filter and the newest stamp: the channel has a
        sample already, the stamps rise from its last one, the values are finite.
        """
        last = self._filters[channel].last_ns
        if last is None or not stamps_ns or stamps_ns[0] <= last:
            return False
        for k in range(1, len(stamps_ns)):
            if stamps_ns[k] <= stamps_ns[k - 1]:
                return False
        return all(map(math.isfinite, values))

    def update_run(self, channel: str, stamps_ns: Sequence[int],
                   values: Sequence[float]) -> None:
        """Feed a run :meth:`takes_run` says is taken whole: :meth:`update` for each sample."""
        self._filters[channel].update_run(stamps_ns, values)
        if self._head_ns is None or stamps_ns[-1] > self._head_ns:
            self._head_ns = stamps_ns[-1]

    def estimate(self, now_ns: int) -> Estimate:
        """The operating point as of ``now_ns``."""
        ages = {c: (None if f.last_ns is None else (now_ns - f.last_ns) * 1e-9)
                for c, f in self._filters.items()}
        missing = tuple(c for c in REQUIRED_CHANNELS if self._filters[c].value is None)
        fastest, worst = None, 0.0
        for c, f in self._filters.items():
            if f.value is None:
                continue
            scale = max(abs(f.value), _SCALE_FLOOR[c])
            change = abs(f.rate) * self.settings.quasistatic_horizon / scale
            if change > worst:
                fastest, worst = c, change
        op = None
        if not missing:
            v = {c: self._filters[c].value for c in CHANNELS}
            op = OperatingPoint(
                speed=v["speed"], roll=v["roll"], swingarm_angle=v["swingarm_angle"],
                fx=v["fx"], fy=v["fy"], fz=v["fz"], yaw_rate=v["yaw_rate"],
                wheel_speed=v["wheel_speed"],
            )  # type: ignore[arg-type]
        quasistatic = worst <= self.settings.quasistatic_tolerance
        return Estimate(op=op, ages=ages, quasistatic=quasistatic, fastest=fastest,
                        relative_change=worst, missing=missing, now_ns=now_ns)
