"""Plausibility limits and a robust gate on each input sample, in front of the low-pass.

:class:`InputGate` judges each sample of each estimator channel before the estimator takes
it, for the node and the bag analysis alike (through :class:`chatter_monitor.inputs.
InputDispatcher`):

- outside the quantity's limits ``[lo, hi]``, or changed from the channel's last taken sample
  by more than ``max_rate * dt + spread_floor``: the message is rejected (said why);
- in range but far from the median of a short trailing window of raw in-range samples (a
  causal Hampel identifier: ``|x - median| > threshold * max(1.4826 * MAD, spread_floor)``):
  the sample is replaced by that median, so a short burst of wild values does not drag the
  operating point, while a real step passes once it fills half the window.

Why a Hampel identifier and the floor on its spread: docs/node.md. The bulk path
(:meth:`InputGate.passes_run`, :meth:`InputGate.take_run`) decides with the same arithmetic
as the sample path, so both give the same values bit for bit. No ROS here.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Mapping

    from numpy.typing import NDArray

__all__ = ["DEFAULT_LIMITS", "MAD_TO_SD", "GateSettings", "InputGate", "Limits", "Verdict"]

MAD_TO_SD = 1.4826
"""The median absolute deviation of Gaussian samples times this is their standard deviation."""


@dataclass(frozen=True)
class Limits:
    """What one quantity's samples may be (its units, SAE)."""

    lo: float
    hi: float
    max_rate: float
    """largest credible rate of change between two samples (unit/s)"""
    spread_floor: float
    """smallest spread the Hampel identifier assumes (unit): noise and quantisation"""


DEFAULT_LIMITS: dict[str, Limits] = {
    # a racing motorcycle: up to 430 km/h; the rate is a fused speed's, which steps when the
    # GPS fix returns, far above the 2 g a motorcycle brakes or accelerates at
    "speed": Limits(-5.0, 120.0, 1000.0, 0.3),
    # lean up to 75 deg (racing: about 65), roll rates under 3 rad/s
    "roll": Limits(-1.3, 1.3, 30.0, 0.02),
    "yaw_rate": Limits(-10.0, 10.0, 100.0, 0.05),
    # the swingarm between its stops: at most 45 deg either side of the pivot's horizontal
    "swingarm_angle": Limits(-0.8, 0.8, 20.0, 0.01),
    # the rear tyre's forces: under 20 kN of load (SAE: fz < 0 is load), grip under 2 g of it
    "fx": Limits(-20000.0, 20000.0, 2.0e6, 100.0),
    "fy": Limits(-20000.0, 20000.0, 2.0e6, 100.0),
    "fz": Limits(-20000.0, 1000.0, 2.0e6, 100.0),
    # the rear wheel's spin relative to the frame: 120 m/s on a 0.3 m rolling radius
    "wheel_speed": Limits(-50.0, 500.0, 5000.0, 2.0),
}
"""Defaults of the ``limits.<quantity>.*`` parameters."""


@dataclass(frozen=True)
class GateSettings:
    """The gate's parameters (``limits.*``)."""

    limits: Mapping[str, Limits] = field(default_factory=lambda: dict(DEFAULT_LIMITS))
    window: int = 9
    """samples in the Hampel window, the one judged included"""
    threshold: float = 6.0
    """spreads (robust standard deviations) from the median beyond which a sample is wild"""
    max_gap: Mapping[str, float] = field(default_factory=dict)
    """channel -> a gap longer than this (s) starts its window and last sample afresh"""


class Verdict(NamedTuple):
    """What the gate makes of one message's samples."""

    reason: str | None
    """why the message is rejected, None if it is not"""
    kind: str | None
    """'limits' or 'rate' when rejected"""
    samples: tuple[tuple[str, float], ...]
    """the samples to feed: wild ones replaced by their window's median"""
    outliers: tuple[str, ...] = ()
    """the channels whose sample was replaced"""


class _Channel:
    """One channel's state: its trailing window of raw in-range samples and its last one."""

    __slots__ = ("last_ns", "last_value", "window")

    def __init__(self, keep: int) -> None:
        self.window: deque[float] = deque(maxlen=keep)
        self.last_ns: int | None = None
        self.last_value = 0.0


class InputGate:
    """Judges samples against their limits and their recent past; see the module docstring."""

    def __init__(self, settings: GateSettings | None = None) -> None:
        self.settings = settings or GateSettings()
        self._channels: dict[str, _Channel] = {}

    def reset(self) -> None:
        """Forget every channel's past (the estimator restarted)."""
        self._channels.clear()

    def keep_state_of(self, other: InputGate) -> None:
        """Carry ``other``'s past over (the same inputs, other settings)."""
        keep = self.settings.window - 1
        for channel, old in other._channels.items():
            state = self._channels[channel] = _Channel(keep)
            state.window.extend(old.window)
            state.last_ns, state.last_value = old.last_ns, old.last_value

    def _past(self, channel: str, stamp_ns: int) -> _Channel | None:
        """The channel's state if it has a past to judge ``stamp_ns`` against, else None.

        None before its first sample, for a stamp not after its last (the estimator judges
        the order) and after a gap longer than ``max_gap``.
        """
        state = self._channels.get(channel)
        if state is None or state.last_ns is None or stamp_ns <= state.last_ns:
            return None
        gap = self.settings.max_gap.get(channel)
        if gap is not None and (stamp_ns - state.last_ns) * 1e-9 > gap:
            return None
        return state

    def judge(self, stamp_ns: int, samples: tuple[tuple[str, float], ...]) -> Verdict:
        """What to do with one message's (finite) samples; changes nothing."""
        s = self.settings
        replaced: list[tuple[str, float]] | None = None
        outliers: list[str] = []
        for k, (channel, x) in enumerate(samples):
            lim = s.limits.get(channel)
            if lim is None:
                continue
            if not lim.lo <= x <= lim.hi:
                return Verdict(f"{channel} = {x!r} outside its limits [{lim.lo:g}, {lim.hi:g}]",
                               "limits", samples)
            state = self._past(channel, stamp_ns)
            if state is None:
                continue
            assert state.last_ns is not None
            dt = (stamp_ns - state.last_ns) * 1e-9
            if abs(x - state.last_value) > lim.max_rate * dt + lim.spread_floor:
                return Verdict(f"{channel} changed by {x - state.last_value:+.6g} in "
                               f"{1e3 * dt:.1f} ms, faster than its limit {lim.max_rate:g}/s",
                               "rate", samples)
            if len(state.window) + 1 < s.window:
                continue
            ordered = sorted([*state.window, x])
            half = len(ordered) // 2
            median = ordered[half]
            deviation = abs(x - median)
            # the spread is at least the floor: within threshold floors, never wild
            if deviation <= s.threshold * lim.spread_floor:
                continue
            mad = sorted([abs(v - median) for v in ordered])[half]
            if deviation > s.threshold * max(MAD_TO_SD * mad, lim.spread_floor):
                if replaced is None:
                    replaced = list(samples)
                replaced[k] = (channel, median)
                outliers.append(channel)
        return Verdict(None, None, samples if replaced is None else tuple(replaced),
                       tuple(outliers))

    def take(self, stamp_ns: int, samples: tuple[tuple[str, float], ...]) -> None:
        """Remember one message's raw samples, the estimator having taken them."""
        for channel, x in samples:
            if channel not in self.settings.limits:
                continue
            state = self._channels.get(channel)
            if state is None:
                state = self._channels[channel] = _Channel(self.settings.window - 1)
            elif state.last_ns is not None and self._past(channel, stamp_ns) is None:
                state.window.clear()  # time went back, or after a gap: afresh
            state.window.append(x)
            state.last_ns, state.last_value = stamp_ns, x

    def passes_run(self, channel: str, stamps_ns: NDArray, values: NDArray) -> bool:
        """Whether :meth:`judge` would pass every sample of this run unchanged, in order.

        The stamps rising, no gap past ``max_gap``; the same comparisons as :meth:`judge`,
        element by element.
        """
        s = self.settings
        lim = s.limits.get(channel)
        if lim is None:
            return True
        if not ((values >= lim.lo) & (values <= lim.hi)).all():
            return False
        state = self._channels.get(channel)
        past = [] if state is None else list(state.window)
        t = stamps_ns
        x = values
        if state is not None and state.last_ns is not None:
            if stamps_ns[0] <= state.last_ns:
                return False
            t = np.concatenate(([state.last_ns], stamps_ns))
            x = np.concatenate(([state.last_value], values))
        steps = np.diff(t) * 1e-9
        gap = s.max_gap.get(channel)
        if (steps <= 0).any() or (gap is not None and (steps > gap).any()):
            return False
        if (np.abs(np.diff(x)) > lim.max_rate * steps + lim.spread_floor).any():
            return False
        w = s.window
        series = np.concatenate((np.asarray(past, dtype=float), values))
        if series.size < w:
            return True
        windows = np.sort(np.lib.stride_tricks.sliding_window_view(series, w), axis=1)
        median = windows[:, w // 2]
        mad = np.sort(np.abs(windows - median[:, None]), axis=1)[:, w // 2]
        spread = s.threshold * np.maximum(MAD_TO_SD * mad, lim.spread_floor)
        return not (np.abs(series[w - 1:] - median) > spread).any()

    def take_run(self, channel: str, stamps_ns: NDArray, values: NDArray) -> None:
        """:meth:`take` for each sample of a run :meth:`passes_run` passed."""
        if channel not in self.settings.limits:
            return
        keep = self.settings.window - 1
        state = self._channels.get(channel)
        if state is None:
            state = self._channels[channel] = _Channel(keep)
        state.window.extend(values[-keep:].tolist())
        state.last_ns, state.last_value = int(stamps_ns[-1]), float(values[-1])
