"""Diagnostic levels from cycle results, with thresholds and hysteresis (no ROS).

When each level is given: docs/node.md. A raised condition clears only once its figure is past
the threshold by the hysteresis band, so a figure hovering on a threshold does not flicker.
The verdict weighs the model's figures and the driveline mode as observed in the signals
(``CycleResult.observed``, :mod:`chatter_monitor.observed_mode`): chatter the data show is an
ERROR whatever the model says.
"""

from __future__ import annotations

import enum
import math
from collections import deque
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from collections.abc import Mapping

    from chatter_monitor.observed_mode import ObservedMode
    from chatter_monitor.online import CycleResult

__all__ = ["DampingTrend", "HealthMonitor", "Level", "ModelHistory", "Thresholds"]


class Level(enum.IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels, same byte values."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


@dataclass(frozen=True)
class Thresholds:
    """Where WARN and ERROR start, and the bands that clear them: ``thresholds.<field>``."""

    warn_speed_margin: float = 10.0
    warn_damping_ratio: float = 0.005
    warn_chatter_risk: float = 0.2
    error_real_part: float = 0.0
    hysteresis_speed_margin: float = 2.0
    hysteresis_damping_ratio: float = 0.001
    hysteresis_chatter_risk: float = 0.05
    hysteresis_real_part: float = 0.05
    observed_growth_sigma: float = 3.0
    """ERROR when the observed damping ratio is this many of its se below zero"""
    hysteresis_observed_growth_sigma: float = 1.0
    """the growth ERROR holds while the damping ratio is this many se less below zero"""
    observed_chatter_amplitude: float = 0.5
    """rad/s of wheel-speed ringing: ERROR above it with any growth, held while above it"""
    hysteresis_observed_amplitude: float = 0.1
    """rad/s below the amplitude threshold that ends the hold"""
    observed_damping_warn: float = 0.005
    """WARN below this observed damping ratio"""
    hysteresis_observed_damping: float = 0.001
    """band that clears the observed-damping WARNs (the level and the trend's)"""
    observed_trend_window_s: float = 4.0
    """the usable estimates of the last so many seconds make the damping trend (s)"""
    observed_trend_horizon_s: float = 2.0
    """WARN when the damping trend reaches zero within this (s)"""
    disagreement_sigma: float = 4.0
    """model and observation apart by more than this many observed se ..."""
    hysteresis_disagreement_sigma: float = 1.0
    """(back within this many se less ends it) ..."""
    disagreement_s: float = 1.0
    """... for longer than this (s): WARN"""
    observed_window_s: float = 4.0
    """the observed mode's window (s; ``observed_mode.window_s``, not a ``thresholds.*``
    parameter): the model's figures are averaged over the same span before they are compared"""


class DampingTrend:
    """The observed damping ratio's trend: a weighted line through the recent usable estimates.

    The flutter-margin idea (track damping towards the boundary, extrapolate where it reaches
    zero) on the estimator's own refits: each distinct estimate weighted by its 1/se^2, the
    line's value ``horizon_s`` after the newest one with its standard error from the fit's
    covariance (the estimates are taken as independent; overlapping windows make them less
    so, which is why the WARN asks the value to be below zero by its standard error).
    """

    def __init__(self) -> None:
        self._points: deque[tuple[float, float, float]] = deque()  # (t_s, zeta, weight)
        self._last_end_ns: int | None = None

    def clear(self) -> None:
        """Forget every estimate (the clock went back, or the estimates went unusable long)."""
        self._points.clear()
        self._last_end_ns = None

    def add(self, mode: ObservedMode, window_s: float) -> None:
        """Take ``mode`` if it is a new usable fit; drop the ones older than ``window_s``."""
        end = mode.window_end_ns
        if end is None or not mode.usable or end == self._last_end_ns:
            return
        if self._last_end_ns is not None and end < self._last_end_ns:
            self.clear()
        self._last_end_ns = end
        se = mode.damping_ratio_se
        if math.isfinite(mode.damping_ratio) and math.isfinite(se) and se > 0.0:
            self._points.append((end * 1e-9, mode.damping_ratio, 1.0 / (se * se)))
        t_new = end * 1e-9
        while self._points and self._points[0][0] < t_new - window_s:
            self._points.popleft()

    def projection(self, horizon_s: float, min_span_s: float) -> tuple[float, float] | None:
        """The line's damping ratio ``horizon_s`` after the newest estimate, and its se.

        None while fewer than three estimates spanning ``min_span_s`` s make the line.
        """
        pts = self._points
        if len(pts) < 3 or pts[-1][0] - pts[0][0] < min_span_s:
            return None
        sw = sum(w for _, _, w in pts)
        t_bar = sum(t * w for t, _, w in pts) / sw
        z_bar = sum(z * w for _, z, w in pts) / sw
        sxx = sum(w * (t - t_bar) ** 2 for t, _, w in pts)
        if sxx <= 0.0:
            return None
        slope = sum(w * (t - t_bar) * (z - z_bar) for t, z, w in pts) / sxx
        dt = pts[-1][0] + horizon_s - t_bar
        return z_bar + slope * dt, math.sqrt(1.0 / sw + dt * dt / sxx)


class ModelHistory:
    """The model's driveline figures over the recent cycles, averaged over an observed window.

    An observed estimate stands for its whole window (centred half a window behind its end);
    the model's figure at the cycle is for that instant. Comparing the two while the operating
    point moves would find them apart by the change alone, so the model is averaged over the
    window's cycles first.
    """

    def __init__(self) -> None:
        self._cycles: deque[tuple[int, float, float]] = deque()  # (t_ns, real part, freq)
        self._mean: tuple[int, float, float, float] | None = None  # (end, span, re, f)

    def clear(self) -> None:
        """Forget every cycle (the clock went back)."""
        self._cycles.clear()
        self._mean = None

    def add(self, t_ns: int, real_part: float, frequency_hz: float, keep_s: float) -> None:
        """Take one analysed cycle's figures; drop those older than ``keep_s`` before it."""
        if math.isfinite(real_part) and math.isfinite(frequency_hz):
            self._cycles.append((t_ns, real_part, frequency_hz))
        oldest = t_ns - round(keep_s * 1e9)
        while self._cycles and self._cycles[0][0] < oldest:
            self._cycles.popleft()

    def mean(self, end_ns: int, window_s: float) -> tuple[float, float, float]:
        """(part of the window covered, mean real part, mean frequency) over (end - window, end].

        The coverage is 0 and the figures NaN without a cycle in the window.
        """
        if self._mean is not None and self._mean[0] == end_ns:
            return self._mean[1:]
        start = end_ns - round(window_s * 1e9)
        inside = [(t, re, f) for t, re, f in self._cycles if start < t <= end_ns]
        if not inside:
            return 0.0, math.nan, math.nan
        span = (inside[-1][0] - inside[0][0]) * 1e-9 / window_s
        n = len(inside)
        got = (span, sum(c[1] for c in inside) / n, sum(c[2] for c in inside) / n)
        self._mean = (end_ns, *got)
        return got


class HealthMonitor:
    """Turns each cycle's result and the inputs' ages into a level and a message."""

    def __init__(self, thresholds: Thresholds | None = None) -> None:
        self.thresholds = thresholds or Thresholds()
        self._active: set[str] = set()
        self.level = Level.STALE
        self.message = "no data yet"
        self.trend = DampingTrend()
        self.model_history = ModelHistory()
        self._last_usable_ns: int | None = None
        """the cycle time of the last usable observed estimate"""
        self._apart_since_ns: int | None = None
        """since when model and observation are apart (None: they are not)"""
        self._last_t_ns: int | None = None

    def _latch(self, name: str, raised: bool, cleared: bool) -> bool:
        """Hysteresis: set when ``raised``, keep until ``cleared``."""
        if raised:
            self._active.add(name)
        elif cleared:
            self._active.discard(name)
        return name in self._active

    def update(
        self,
        result: CycleResult,
        ages: Mapping[str, float | None],
        timeouts: Mapping[str, float],
        notes: Mapping[str, str] | None = None,
        faulty: Mapping[str, str] | None = None,
        t_ns: int | None = None,
    ) -> tuple[Level, str]:
        """The level and its message for this cycle; ``ages`` and ``timeouts`` in s.

        ``notes``: role -> what is wrong with it (for STALE); ``faulty``: role -> why (ERROR);
        ``t_ns``: the cycle's instant, which times the disagreement (default: the observed
        estimate's window end).
        """
        self.level, self.message = self._judge(result, ages, timeouts, notes or {},
                                               faulty or {}, t_ns)
        return self.level, self.message

    def _judge(self, result: CycleResult, ages: Mapping[str, float | None],
               timeouts: Mapping[str, float], notes: Mapping[str, str],
               faulty: Mapping[str, str], t_ns: int | None) -> tuple[Level, str]:
        if broken := [f"{role} ({why})" for role, why in faulty.items() if why]:
            return Level.ERROR, "input faulty: " + ", ".join(broken)
        stale = [name for name, timeout in timeouts.items()
                 if ages.get(name) is None or ages[name] > timeout]  # type: ignore[operator]
        if stale:
            return Level.STALE, "no recent data on " + ", ".join(
                f"{n} ({'never' if ages.get(n) is None else f'{ages[n]:.2f} s old'}"
                f"{'; ' + notes[n] if notes.get(n) else ''})"
                for n in stale)
        t = self.thresholds
        chatter, observed_warnings = self._observed(result, result.observed, t_ns)
        if chatter:
            return Level.ERROR, chatter
        if not result.analysed:
            return Level.WARN, "; ".join([f"{result.status}: {result.reason}",
                                          *observed_warnings])
        unstable = self._latch("unstable", result.real_part > t.error_real_part,
                               result.real_part < t.error_real_part - t.hysteresis_real_part)
        margin = result.speed_margin
        low_margin = self._latch(
            "margin", not math.isnan(margin) and margin < t.warn_speed_margin,
            math.isnan(margin) or margin > t.warn_speed_margin + t.hysteresis_speed_margin)
        low_damping = self._latch(
            "damping", result.damping_ratio < t.warn_damping_ratio,
            result.damping_ratio > t.warn_damping_ratio + t.hysteresis_damping_ratio)
        risky = self._latch("risk", result.chatter_risk > t.warn_chatter_risk,
                            result.chatter_risk < t.warn_chatter_risk - t.hysteresis_chatter_risk)
        if unstable:
            return Level.ERROR, (f"driveline unstable: grows at {result.real_part:+.2f} 1/s at "
                                 f"{result.frequency_hz:.1f} Hz (chatter)")
        reasons = [text for flag, text in (
            (low_margin, f"speed margin {margin:.1f} m/s"),
            (low_damping, f"driveline damping ratio {result.damping_ratio:.4f}"),
            (risky, f"chatter risk {100 * result.chatter_risk:.0f} %"),
            (result.status != "ok", result.reason),
        ) if flag] + observed_warnings
        if reasons:
            return Level.WARN, "; ".join(reasons)
        return Level.OK, "driveline stable"

    def _observed(self, result: CycleResult, mode: ObservedMode | None,
                  t_ns: int | None) -> tuple[str, list[str]]:
        """The observed mode's verdict: the ERROR's message ('' if none) and the WARNs'."""
        if mode is None:
            return "", []
        t = self.thresholds
        now = t_ns if t_ns is not None else mode.window_end_ns
        if now is not None and self._last_t_ns is not None and now < self._last_t_ns:
            self._forget_observed()  # the clock went back: a replay restarted
        self._last_t_ns = now
        if now is not None and result.analysed:
            self.model_history.add(now, result.real_part, result.frequency_hz,
                                   t.observed_window_s + 1.0)
        if not mode.usable:
            self._apart_since_ns = None
            self._active.discard("disagree")
            stale_for = (None if now is None or self._last_usable_ns is None
                         else (now - self._last_usable_ns) * 1e-9)
            if stale_for is None or stale_for > t.observed_trend_window_s:
                self._forget_observed()  # nothing recent enough to go on
            held = "chatter" in self._active
            return (f"chatter observed (held: {mode.status}, the last usable estimate "
                    f"{stale_for:.1f} s ago)" if held and stale_for is not None else ""), []
        self._last_usable_ns = now
        zeta, se, amp = mode.damping_ratio, mode.damping_ratio_se, mode.amplitude
        sigmas = -zeta / se if se > 0.0 else (math.inf if zeta < 0.0 else 0.0)
        significant = sigmas > t.observed_growth_sigma
        ringing = amp >= t.observed_chatter_amplitude and zeta < 0.0
        chatter = self._latch(
            "chatter", significant or ringing,
            sigmas <= t.observed_growth_sigma - t.hysteresis_observed_growth_sigma
            and amp < t.observed_chatter_amplitude - t.hysteresis_observed_amplitude)
        figures = (f"ringing {amp:.3g} rad/s at {mode.frequency_hz:.1f} Hz, damping ratio "
                   f"{zeta:+.4f} +- {se:.4f}")
        message = ""
        if chatter:
            why = (f"growth {sigmas:.1f} se below zero" if significant
                   else f"ringing above {t.observed_chatter_amplitude:g} rad/s and growing"
                   if ringing else "held while the ringing lasts")
            message = f"chatter observed ({why}): {figures}"
        warnings = []
        low = self._latch("observed damping", zeta < t.observed_damping_warn,
                          zeta > t.observed_damping_warn + t.hysteresis_observed_damping)
        if low:
            warnings.append(f"driveline damping low (observed): damping ratio {zeta:+.4f} "
                            f"+- {se:.4f}")
        self.trend.add(mode, t.observed_trend_window_s)
        projection = self.trend.projection(t.observed_trend_horizon_s,
                                           0.5 * t.observed_trend_window_s)
        falling = self._latch(
            "observed trend",
            projection is not None and projection[0] + projection[1] < 0.0,
            projection is None or projection[0] > t.hysteresis_observed_damping)
        if falling and projection is not None and not low:
            warnings.append(f"driveline damping low (observed): its trend reaches zero within "
                            f"{t.observed_trend_horizon_s:g} s ({projection[0]:+.4f} "
                            f"+- {projection[1]:.4f} then)")
        disagreement = self._disagreement(result, mode, now)
        if disagreement:
            warnings.append(disagreement)
        return message, warnings

    def _disagreement(self, result: CycleResult, mode: ObservedMode, now: int | None) -> str:
        """WARN text when model and observation are apart long enough, else ''."""
        t = self.thresholds
        end = mode.window_end_ns
        covered, real_part, frequency_hz = ((0.0, math.nan, math.nan) if end is None else
                                            self.model_history.mean(end, t.observed_window_s))
        if not result.analysed or now is None or covered < 0.5:
            self._apart_since_ns = None
            self._active.discard("disagree")
            return ""
        gaps = [(abs(obs - model) / se, name, model, obs, se, unit) for name, model, obs, se, unit
                in (("real part", real_part, mode.real_part, mode.real_part_se, "1/s"),
                    ("frequency", frequency_hz, mode.frequency_hz, mode.frequency_hz_se, "Hz"))
                if se > 0.0 and math.isfinite(obs - model)]
        if not gaps:
            self._apart_since_ns = None
            self._active.discard("disagree")
            return ""
        worst = max(gaps)
        held = "disagree" in self._active or self._apart_since_ns is not None
        limit = t.disagreement_sigma - (t.hysteresis_disagreement_sigma if held else 0.0)
        if worst[0] <= limit:
            self._apart_since_ns = None
            self._active.discard("disagree")
            return ""
        if self._apart_since_ns is None:
            self._apart_since_ns = now
        apart_s = (now - self._apart_since_ns) * 1e-9
        if apart_s < t.disagreement_s:
            return ""
        self._active.add("disagree")
        sigmas, name, model, obs, se, unit = worst
        return (f"model disagrees with the data: {name} {model:+.3g} {unit} (model, over the "
                f"window) against {obs:+.3g} +- {se:.2g} {unit} (observed), {sigmas:.1f} se "
                f"apart for {apart_s:.1f} s")

    def _forget_observed(self) -> None:
        self.trend.clear()
        self.model_history.clear()
        self._last_usable_ns = None
        self._apart_since_ns = None
        for name in ("chatter", "observed damping", "observed trend", "disagree"):
            self._active.discard(name)
