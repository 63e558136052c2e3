"""Observed chatter: the 17-22 Hz band power of the raw signals, and an onset detector.

What the data show, to set against what the model predicted. Each signal (swingarm angle,
wheel spin speed, rear normal force Fz, as sampled) is resampled on an even grid at its
own median rate, band-passed to the chatter band (Butterworth, forward and backward:
zero phase, so the envelope is not delayed) and its RMS taken over a sliding window; the
amplitude envelope is sqrt(2) times that RMS (the amplitude of a sinusoid of that RMS).
Where the signal has a gap (no sample for longer than ``gap_s``: a chunk of the bag lost,
a sensor that stopped), the envelope is NaN over the gap and ``window_s`` either side of
it: no chatter is seen, and no quiet level taken, where there are no data.

Onset detector: the quiet level is the envelope's median over the session's quietest
stretch (the lowest median over sliding ``quiet_window_s`` windows: the noise floor,
without chatter); a signal chatters where its envelope stays above ``threshold_ratio``
times the quiet level (and above the signal's absolute floor) for at least
``min_duration_s`` without dying out: at the end of that time the envelope must still be
at least ``sustain_ratio`` of the largest it reached since the crossing. An excursion that
decays (a lightly damped mode ringing after a kick of the inputs, decaying faster than
about 0.3 1/s) is reported as a transient, not chatter. Intervals closer than
``merge_gap_s`` are merged. The session chatters where at least ``min_signals`` of the
signals do (all of them when fewer are there), and the observed onset is the start of the
first such interval.

Where chatter is observed, the growth of the first interval is fitted
(:func:`chatter_monitor.model.simulate.fit_oscillation` on the band-passed signal, from
where the envelope last was twice the quiet level to where it first reaches 30 % of its
peak, before the limit cycle slows it): the observed frequency and growth rate, to set
against the driveline mode's frequency and real part. No ROS here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from scipy.signal import butter, sosfiltfilt

from chatter_monitor.model.simulate import fit_oscillation

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "DetectorSettings",
    "GrowthFit",
    "ObservedChatter",
    "SignalChatter",
    "band_envelope",
    "intervals_above",
    "observe_chatter",
    "signal_gaps",
]

Interval = tuple[float, float]


@dataclass(frozen=True)
class DetectorSettings:
    """The detector's band, window and onset rule."""

    band_hz: tuple[float, float] = (17.0, 22.0)
    """the chatter band (Hz)"""
    filter_order: int = 4
    """Butterworth band-pass order (applied forward and backward)"""
    window_s: float = 0.25
    """RMS window (s): about five driveline periods"""
    quiet_window_s: float = 2.0
    """length of the stretches whose median envelope may be the quiet level (s)"""
    threshold_ratio: float = 4.0
    """chatter where the envelope exceeds this many times the quiet level (12 dB)"""
    min_duration_s: float = 1.0
    """shortest sustained excess that counts as chatter (s)"""
    sustain_ratio: float = 0.8
    """after ``min_duration_s`` the envelope must be at least this part of its peak so far"""
    merge_gap_s: float = 0.2
    """intervals closer than this merge (s)"""
    min_signals: int = 2
    """signals that must chatter at once for the session to (all when fewer are there)"""
    floors: Mapping[str, float] = field(default_factory=lambda: {
        "swingarm_angle": 2e-5, "wheel_speed": 0.02, "fz": 0.5})
    """absolute amplitude below which a signal is never said to chatter (its unit)"""
    envelope_rate_hz: float = 100.0
    """rate of the envelope kept for the report and the figure"""
    gap_s: float = 0.1
    """no sample for longer than this is a gap in the signal (s)"""


class SignalChatter(NamedTuple):
    """One signal's band envelope and chatter intervals."""

    name: str
    unit: str
    t_s: NDArray
    """envelope times (s since the bag's start), at ``envelope_rate_hz``"""
    amplitude: NDArray
    """band amplitude envelope (signal unit)"""
    quiet_level: float
    threshold: float
    intervals: tuple[Interval, ...]
    """chatter intervals (s)"""
    transients: tuple[Interval, ...]
    """excursions above the threshold that died out (ringing), not chatter (s)"""
    peak_amplitude: float
    peak_time_s: float
    sample_rate_hz: float
    gaps: tuple[Interval, ...] = ()
    """stretches without samples (s), where the envelope is NaN"""

    @property
    def onset_s(self) -> float | None:
        """Start of the first interval, None without chatter."""
        return self.intervals[0][0] if self.intervals else None

    def power_db(self) -> NDArray:
        """Band power relative to the quiet level (dB)."""
        ratio = np.maximum(self.amplitude, 1e-300) / max(self.quiet_level, 1e-300)
        return 20.0 * np.log10(ratio)


class GrowthFit(NamedTuple):
    """A growing sinusoid fitted to the first observed chatter's rise."""

    signal: str
    window_s: Interval
    frequency_hz: float
    growth_rate: float
    """1/s, to set against the driveline real part"""


class ObservedChatter(NamedTuple):
    """What the data show."""

    signals: dict[str, SignalChatter]
    intervals: tuple[Interval, ...]
    """where at least ``min_signals`` signals chatter (s)"""
    settings: DetectorSettings
    skipped: dict[str, str]
    """signals not used, with why"""
    growth: GrowthFit | None = None

    @property
    def onset_s(self) -> float | None:
        """The observed chatter onset (s), None when none is observed."""
        return self.intervals[0][0] if self.intervals else None


def signal_gaps(t_s: NDArray, gap_s: float) -> tuple[Interval, ...]:
    """Stretches longer than ``gap_s`` between consecutive (sorted) samples.

    >>> signal_gaps(np.array([0.0, 0.01, 0.02, 0.5, 0.51]), 0.1)
    ((0.02, 0.5),)
    """
    if t_s.size < 2:
        return ()
    k = np.flatnonzero(np.diff(t_s) > gap_s)
    return tuple((float(t_s[i]), float(t_s[i + 1])) for i in k)


def band_envelope(t_s: NDArray, x: NDArray, settings: DetectorSettings
                  ) -> tuple[NDArray, NDArray, NDArray, float]:
    """Even grid, band-passed signal and its amplitude envelope (NaN around gaps).

    Returns (t, band_passed, amplitude, sample rate); ValueError if the signal is too
    short or sampled too slowly for the band.
    """
    t_s = np.asarray(t_s, dtype=float)
    x = np.asarray(x, dtype=float)
    order = np.argsort(t_s, kind="stable")
    t_s, x = t_s[order], x[order]
    keep = np.concatenate([[True], np.diff(t_s) > 0.0]) & np.isfinite(x)
    t_s, x = t_s[keep], x[keep]
    if t_s.size < 16:
        raise ValueError(f"{t_s.size} samples: too few")
    fs = 1.0 / float(np.median(np.diff(t_s)))
    lo, hi = settings.band_hz
    if fs < 2.5 * hi:
        raise ValueError(f"sampled at {fs:.0f} Hz: too slow for the {lo:g}-{hi:g} Hz band")
    n = math.floor((t_s[-1] - t_s[0]) * fs) + 1
    grid = t_s[0] + np.arange(n) / fs
    y = np.interp(grid, t_s, x)
    sos = butter(settings.filter_order, (lo, hi), btype="bandpass", fs=fs, output="sos")
    if n <= 3 * (2 * sos.shape[0] + 1):
        raise ValueError(f"{n} samples: too short to filter")
    band = sosfiltfilt(sos, y - np.mean(y))
    width = max(1, round(settings.window_s * fs))
    power = np.convolve(band * band, np.ones(width) / width, mode="same")
    amplitude = np.sqrt(2.0 * np.maximum(power, 0.0))
    for a, b in signal_gaps(t_s, settings.gap_s):
        amplitude[(grid > a - settings.window_s) & (grid < b + settings.window_s)] = np.nan
    if not np.any(np.isfinite(amplitude)):
        raise ValueError("no stretch without gaps long enough to filter")
    return grid, band, amplitude, fs


def intervals_above(t: NDArray, above: NDArray, min_duration: float,
                    merge_gap: float) -> tuple[Interval, ...]:
    """Runs of ``above`` as (start, end) times, merged across short gaps, short ones dropped.

    >>> t = np.arange(10) * 0.1
    >>> intervals_above(t, np.array([0, 1, 1, 1, 0, 0, 1, 1, 1, 1], bool), 0.25, 0.05)
    ((0.1, 0.3), (0.6, 0.9))
    """
    if t.size == 0:
        return ()
    edges = np.diff(np.concatenate([[0], above.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    runs: list[list[float]] = []
    for s, e in zip(starts, ends, strict=True):
        ts, te = float(t[s]), float(t[e])
        if runs and ts - runs[-1][1] <= merge_gap:
            runs[-1][1] = te
        else:
            runs.append([ts, te])
    return tuple((round(a, 6), round(b, 6)) for a, b in runs
                 if b - a >= min_duration - 1e-9)


def quiet_level(t: NDArray, amplitude: NDArray, window_s: float) -> float:
    """The lowest median of the envelope over sliding ``window_s`` stretches (step 1/10)."""
    if t.size < 2 or t[-1] - t[0] <= window_s:
        return float(np.nanmedian(amplitude))
    fs = 1.0 / (t[1] - t[0])
    width = max(2, round(window_s * fs))
    step = max(1, width // 10)
    starts = range(0, amplitude.size - width + 1, step)
    # stretches mostly in a gap (NaN) do not count
    medians = [np.nanmedian(w) for i in starts
               if np.count_nonzero(np.isfinite(w := amplitude[i:i + width])) > width // 2]
    return float(min(medians)) if medians else float(np.nanmedian(amplitude))


def split_sustained(t: NDArray, amplitude: NDArray, intervals: tuple[Interval, ...],
                    min_duration: float, sustain_ratio: float
                    ) -> tuple[tuple[Interval, ...], tuple[Interval, ...]]:
    """Split intervals into (chatter, transients).

    An interval is chatter if ``min_duration`` after it starts the envelope is still
    ``sustain_ratio`` of the largest it reached since; else it died out: a transient.
    """
    chatter, transients = [], []
    for a, b in intervals:
        k0 = int(np.searchsorted(t, a))
        k1 = int(np.searchsorted(t, a + min_duration))
        k1 = min(max(k1, k0 + 1), amplitude.size - 1)
        peak = float(np.nanmax(amplitude[k0:k1 + 1]))
        (chatter if amplitude[k1] >= sustain_ratio * peak else transients).append((a, b))
    return tuple(chatter), tuple(transients)


def _decimate(grid: NDArray, amplitude: NDArray, rate_hz: float) -> tuple[NDArray, NDArray]:
    fs = 1.0 / (grid[1] - grid[0]) if grid.size > 1 else rate_hz
    step = max(1, round(fs / rate_hz))
    # the largest value of each block, so that no peak is lost from the figure
    n = (amplitude.size // step) * step
    if n == 0:
        return grid, amplitude
    blocks = np.fmax.reduce(amplitude[:n].reshape(-1, step), axis=1)  # NaN: a gap
    return grid[:n:step], blocks


def _signal_chatter(name: str, unit: str, t_s: NDArray, x: NDArray,
                    settings: DetectorSettings
                    ) -> tuple[SignalChatter, tuple[NDArray, NDArray, NDArray]]:
    grid, band, amplitude, fs = band_envelope(t_s, x, settings)
    quiet = quiet_level(grid, amplitude, settings.quiet_window_s)
    threshold = max(settings.threshold_ratio * quiet, float(settings.floors.get(name, 0.0)))
    excess = intervals_above(grid, amplitude > threshold, settings.min_duration_s,
                             settings.merge_gap_s)
    intervals, transients = split_sustained(grid, amplitude, excess, settings.min_duration_s,
                                            settings.sustain_ratio)
    k = int(np.nanargmax(amplitude))
    t_env, env = _decimate(grid, amplitude, settings.envelope_rate_hz)
    gaps = signal_gaps(np.sort(np.asarray(t_s, dtype=float)), settings.gap_s)
    sc = SignalChatter(name, unit, t_env, env, quiet, threshold, intervals, transients,
                       float(amplitude[k]), float(grid[k]), fs, gaps)
    return sc, (grid, band, amplitude)


def _combined(signals: Mapping[str, SignalChatter], settings: DetectorSettings
              ) -> tuple[Interval, ...]:
    if not signals:
        return ()
    need = min(settings.min_signals, len(signals))
    t0 = min(float(s.t_s[0]) for s in signals.values())
    t1 = max(float(s.t_s[-1]) for s in signals.values())
    step = 1.0 / settings.envelope_rate_hz
    grid = t0 + np.arange(int((t1 - t0) / step) + 1) * step
    count = np.zeros(grid.size, dtype=int)
    for s in signals.values():
        on = np.zeros(grid.size, dtype=bool)
        for a, b in s.intervals:
            on |= (grid >= a - 0.5 * step) & (grid <= b + 0.5 * step)
        count += on
    return intervals_above(grid, count >= need, settings.min_duration_s, settings.merge_gap_s)


def _growth(name: str, full: tuple[NDArray, NDArray, NDArray], sc: SignalChatter,
            interval: Interval) -> GrowthFit | None:
    """Fit the rise into the first interval: from twice the quiet level to 30 % of the peak."""
    grid, band, amp = full
    start, end = interval
    inside = (grid >= start) & (grid <= end)
    if not np.any(inside):
        return None
    peak = float(np.max(amp[inside]))
    k_peak = int(np.flatnonzero(inside)[0] + np.argmax(amp[inside]))
    top = np.flatnonzero(amp[: k_peak + 1] >= 0.3 * peak)
    k_end = int(top[0]) if top.size else k_peak
    low = np.flatnonzero(amp[:k_end] <= 2.0 * sc.quiet_level)
    k_start = int(low[-1]) if low.size else max(0, k_end - int(1.0 / (grid[1] - grid[0])))
    gap = np.flatnonzero(~np.isfinite(amp[:k_end]))
    if gap.size:  # not back across a gap: the rise was not recorded there
        k_start = max(k_start, int(gap[-1]) + 1)
    if k_end - k_start < 32:
        return None
    try:
        fit = fit_oscillation(grid[k_start:k_end], band[k_start:k_end], 19.5, band=0.2)
    except (ValueError, RuntimeError, np.linalg.LinAlgError):
        return None
    return GrowthFit(name, (float(grid[k_start]), float(grid[k_end])), fit.frequency_hz,
                     fit.growth_rate)


def observe_chatter(signals: Mapping[str, tuple[NDArray, NDArray, str]],
                    settings: DetectorSettings | None = None) -> ObservedChatter:
    """Band power and chatter intervals of each signal, and of the session.

    Parameters
    ----------
    signals
        name -> (times (s), values, unit); names ``swingarm_angle``, ``wheel_speed``, ``fz``
        get their floors from the settings.
    """
    settings = settings or DetectorSettings()
    out: dict[str, SignalChatter] = {}
    bands: dict[str, tuple[NDArray, NDArray, NDArray]] = {}
    skipped: dict[str, str] = {}
    for name, (t_s, x, unit) in signals.items():
        try:
            out[name], bands[name] = _signal_chatter(name, unit, t_s, x, settings)
        except ValueError as err:
            skipped[name] = str(err)
    intervals = _combined(out, settings)
    growth = None
    if intervals:
        first = intervals[0]
        for name in ("swingarm_angle", "wheel_speed", "fz"):
            sc = out.get(name)
            if sc is None or not sc.intervals:
                continue
            own = next((iv for iv in sc.intervals if iv[1] >= first[0]), None)
            if own is not None:
                growth = _growth(name, bands[name], sc, own)
                if growth is not None:
                    break
    return ObservedChatter(out, intervals, settings, skipped, growth)
