"""Observed chatter: the 17-22 Hz band amplitude of the raw signals, and an onset detector.

What the data show, to set against what the model predicted (the method:
docs/offline_analysis.md, "Observed chatter"). A signal chatters where its band amplitude
stays above a threshold in its own unit (the wheel speed's is the node's
``thresholds.observed_chatter_amplitude``) and the rise into it is a growth (fitted by
:func:`chatter_monitor.model.simulate.fit_oscillation`): never relative to the session's own
quiet level, which a road-excited session does not have. The report's observed chatter also
holds where the node's verdict does ("chatter observed": the observed mode's significant
growth, :mod:`chatter_monitor.observed_mode`); :func:`with_verdict` joins the two. The
envelope is computed a block of the grid at a time (:class:`_Envelope`) and only its
decimation to ``envelope_rate_hz`` is kept, so memory does not grow with the session. No ROS
here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from chatter_monitor.model.simulate import fit_oscillation

if TYPE_CHECKING:
    from collections.abc import Callable, Iterable, Iterator

    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "DetectorSettings",
    "GrowthFit",
    "ObservedChatter",
    "SignalChatter",
    "band_envelope",
    "intervals_above",
    "observe_chatter",
    "signal_gaps",
    "with_verdict",
]

Interval = tuple[float, float]

_BLOCK = 1 << 16
"""grid samples of envelope computed at once (131 s at 500 Hz): what bounds the filter's
temporaries, whatever the session's length"""
_DECAY_NEPERS = 40.0
"""the overlap either side of a block lets the filter's start-up transient decay by
e^-40 (4e-18) before the block"""
_CACHED_BLOCKS = 2
"""blocks kept computed (an interval's look-ups fall in one or two)"""
_NO_STRETCH = "no stretch without gaps long enough to filter"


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
    """length of the stretches whose median envelope may be the quiet level (s): the
    figure's reference, not the threshold"""
    thresholds: Mapping[str, float] = field(default_factory=lambda: {"wheel_speed": 0.5})
    """band amplitude (the signal's unit) above which a growing signal chatters; the wheel
    speed's is the node's ``thresholds.observed_chatter_amplitude``. A signal without one is
    described (envelope, peak), not judged"""
    min_duration_s: float = 1.0
    """shortest sustained excess that counts as chatter (s)"""
    sustain_ratio: float = 0.8
    """chatter: somewhere in the excess, ``min_duration_s`` on, the envelope is at least this
    part of its largest since (a steady decay that fast, about 0.22 1/s, is a ringing)"""
    merge_gap_s: float = 0.2
    """intervals closer than this merge (s)"""
    min_signals: int = 1
    """judged signals that must chatter at once for the session to (all when fewer are)"""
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
    """the lowest median of the envelope over ``quiet_window_s`` (the figure's reference)"""
    threshold: float
    """the amplitude threshold (signal unit); NaN: the signal is not judged"""
    intervals: tuple[Interval, ...]
    """chatter intervals (s)"""
    transients: tuple[Interval, ...]
    """excursions above the threshold that died out (ringing) or did not rise as a
    growth, not chatter (s)"""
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
    """the session's chatter (s): where at least ``min_signals`` judged signals chatter, or
    the verdict held "chatter observed" (:func:`with_verdict`)"""
    settings: DetectorSettings
    skipped: dict[str, str]
    """signals not used, with why"""
    growth: GrowthFit | None = None
    verdict_intervals: tuple[Interval, ...] = ()
    """where the node's verdict held "chatter observed" (s): the observed mode's growth"""
    envelope_intervals: tuple[Interval, ...] = ()
    """where the signals' band amplitude rule found chatter (s)"""

    @property
    def onset_s(self) -> float | None:
        """The observed chatter onset (s), None when none is observed."""
        return self.intervals[0][0] if self.intervals else None

    @property
    def onset_rule(self) -> str | None:
        """Which rule the onset comes from: ``observed mode`` or ``band amplitude``."""
        onset = self.onset_s
        if onset is None:
            return None
        if self.verdict_intervals and self.verdict_intervals[0][0] <= onset + 1e-9:
            return "observed mode"
        return "band amplitude"


def _differences(t_s: NDArray) -> Iterator[tuple[int, NDArray]]:
    """``np.diff(t_s)`` a block at a time: (index of the first, differences)."""
    last = t_s.size - 1
    for i in range(0, last, _BLOCK):
        j = min(i + _BLOCK, last)
        yield i, t_s[i + 1:j + 1] - t_s[i:j]


def signal_gaps(t_s: NDArray, gap_s: float) -> tuple[Interval, ...]:
    """Stretches longer than ``gap_s`` between consecutive (sorted) samples.

    >>> signal_gaps(np.array([0.0, 0.01, 0.02, 0.5, 0.51]), 0.1)
    ((0.02, 0.5),)
    """
    gaps: list[Interval] = []
    for i, d in _differences(t_s):
        k = i + np.flatnonzero(d > gap_s)
        gaps.extend((float(t_s[j]), float(t_s[j + 1])) for j in k)
    return tuple(gaps)


def _kth_smallest(chunks: Callable[[], Iterator[NDArray]], k: int) -> float:
    """The ``k``-th smallest (from 0) of the finite values ``chunks()`` yields, exactly.

    Bisects the range of values, counting a chunk at a time, until at most a block's worth
    of candidates is left (or one value): no copy of the whole.
    """
    lo, hi = math.inf, -math.inf
    count = 0
    for c in chunks():
        if c.size:
            lo, hi = min(lo, float(c.min())), max(hi, float(c.max()))
            count += c.size
    below, inside = 0, count  # values < lo; values in [lo, hi] (the k-th is one of them)
    while lo < hi and inside > _BLOCK:
        mid = lo + 0.5 * (hi - lo)
        if mid <= lo:  # lo and hi are neighbouring floats
            mid = hi
        low = sum(int(np.count_nonzero((c >= lo) & (c < mid))) for c in chunks())
        if k - below < low:
            hi, inside = float(np.nextafter(mid, -math.inf)), low
        else:
            lo, below, inside = mid, below + low, inside - low
    if lo == hi:
        return lo
    rest = np.concatenate([c[(c >= lo) & (c <= hi)] for c in chunks()])
    return float(np.partition(rest, k - below)[k - below])


def _median_step(t_s: NDArray) -> float:
    """``np.median(np.diff(t_s))`` (the same float), without whole-length copies."""
    m = t_s.size - 1
    if m <= _BLOCK:
        return float(np.median(np.diff(t_s)))

    def steps() -> Iterator[NDArray]:
        return (d for _, d in _differences(t_s))

    if m % 2:
        return _kth_smallest(steps, m // 2)
    # as np.median: the mean of the two middle values
    return (_kth_smallest(steps, m // 2 - 1) + _kth_smallest(steps, m // 2)) / 2.0


def _increasing_and_finite(t_s: NDArray, x: NDArray) -> bool:
    """Times strictly increasing and values finite (checked a block at a time)."""
    return (all(bool(np.all(d > 0.0)) for _, d in _differences(t_s))
            and all(bool(np.all(np.isfinite(x[i:i + _BLOCK])))
                    for i in range(0, x.size, _BLOCK)))


def _clean(t_s: ArrayLike, x: ArrayLike) -> tuple[NDArray, NDArray, bool]:
    """Samples sorted by time, one per time, finite; and whether they were already.

    Already clean (the usual case) they are returned as they are, not copied.
    """
    t_s = np.asarray(t_s, dtype=float)
    x = np.asarray(x, dtype=float)
    if _increasing_and_finite(t_s, x):
        return t_s, x, True
    order = np.argsort(t_s, kind="stable")
    t_s, x = t_s[order], x[order]
    del order
    keep = np.concatenate([[True], np.diff(t_s) > 0.0]) & np.isfinite(x)
    return t_s[keep], x[keep], False


class _Envelope:
    """A signal's band-passed signal and amplitude envelope on its even grid, by blocks.

    Each block of ``block`` samples is filtered forward and backward with ``overlap``
    samples either side, long enough for the filter's start-up transient to decay by
    e^-``_DECAY_NEPERS`` before the block and wider than the RMS window, so each block
    equals the whole-length filtering to rounding. A signal of one block is filtered whole.
    """

    def __init__(self, t_s: NDArray, x: NDArray, settings: DetectorSettings) -> None:
        """``t_s``, ``x``: clean samples (:func:`_clean`); ValueError if unusable."""
        if t_s.size < 16:
            raise ValueError(f"{t_s.size} samples: too few")
        fs = 1.0 / _median_step(t_s)
        lo, hi = settings.band_hz
        if fs < 2.5 * hi:
            raise ValueError(f"sampled at {fs:.0f} Hz: too slow for the {lo:g}-{hi:g} Hz band")
        n = math.floor((t_s[-1] - t_s[0]) * fs) + 1
        from scipy.signal import butter  # loaded when a signal is analysed, not on import

        sos = butter(settings.filter_order, (lo, hi), btype="bandpass", fs=fs, output="sos")
        if n <= 3 * (2 * sos.shape[0] + 1):
            raise ValueError(f"{n} samples: too short to filter")
        self.t_s, self.x, self.settings = t_s, x, settings
        self.fs, self.n, self.sos = fs, n, sos
        self.t0 = float(t_s[0])
        self.width = max(1, round(settings.window_s * fs))
        if n < self.width:  # the RMS window would be longer than the signal
            raise ValueError(f"{n} samples: shorter than the {settings.window_s:g} s RMS "
                             "window")
        self.gaps = signal_gaps(t_s, settings.gap_s)
        # the rate the grid's own spacing gives (as a grid array's t[1] - t[0] would)
        self.grid_fs = 1.0 / (self.at(1) - self.at(0)) if n > 1 else settings.envelope_rate_hz
        self.decimation = max(1, round(self.grid_fs / settings.envelope_rate_hz))
        self.block = self.decimation * -(-_BLOCK // self.decimation)  # whole decimation steps
        poles = np.concatenate([np.roots(s[3:]) for s in sos])
        slowest = -math.log(float(np.max(np.abs(poles))))  # nepers a sample
        self.overlap = math.ceil(_DECAY_NEPERS / slowest) + self.width
        self.blocks = -(-n // self.block)
        self.mean = 0.0
        if self.blocks > 1:  # the resampled signal's mean, subtracted before filtering
            total = math.fsum(float(np.sum(np.interp(self.times(i, min(n, i + self.block)),
                                                     t_s, x)))
                              for i in range(0, n, self.block))
            self.mean = total / n
        self._cache: dict[int, tuple[NDArray, NDArray]] = {}

    def at(self, k: int) -> float:
        """Grid time ``k`` (s): the same float as element ``k`` of the whole grid."""
        return self.t0 + k / self.fs

    def times(self, i: int, j: int) -> NDArray:
        """Grid times ``i`` to ``j`` (excluded)."""
        return self.t0 + np.arange(i, j) / self.fs

    def search(self, v: float, side: str = "left") -> int:
        """``np.searchsorted(grid, v, side)`` on the grid, without it."""
        def past(k: int) -> bool:  # grid[k] is at or (right) after v
            return self.at(k) > v if side == "right" else self.at(k) >= v

        k = min(max(math.ceil((v - self.t0) * self.fs), 0), self.n)
        while k > 0 and past(k - 1):
            k -= 1
        while k < self.n and not past(k):
            k += 1
        return k

    def _compute(self, m: int) -> tuple[NDArray, NDArray]:
        c0, c1 = m * self.block, min(self.n, (m + 1) * self.block)
        e0, e1 = max(0, c0 - self.overlap), min(self.n, c1 + self.overlap)
        grid = self.times(e0, e1)
        y = np.interp(grid, self.t_s, self.x)
        from scipy.signal import sosfiltfilt

        band = sosfiltfilt(self.sos, y - (np.mean(y) if self.blocks == 1 else self.mean))
        del y
        w = self.width
        power = np.convolve(band * band, np.ones(w) / w, mode="same")[c0 - e0:c1 - e0]
        amplitude = np.sqrt(2.0 * np.maximum(power, 0.0))
        grid = grid[c0 - e0:c1 - e0]
        ws = self.settings.window_s
        for a, b in self.gaps:
            if b + ws > grid[0] and a - ws < grid[-1]:
                amplitude[(grid > a - ws) & (grid < b + ws)] = np.nan
        # a copy: the block's part only, not the overlap around it
        return band[c0 - e0:c1 - e0].copy(), amplitude

    def _get(self, m: int) -> tuple[NDArray, NDArray]:
        got = self._cache.pop(m, None)
        if got is None:
            got = self._compute(m)
            while len(self._cache) >= _CACHED_BLOCKS:
                self._cache.pop(next(iter(self._cache)))
        self._cache[m] = got  # the most recent last
        return got

    def pieces(self, start: int = 0, stop: int | None = None
               ) -> Iterator[tuple[int, NDArray, NDArray]]:
        """(first index, band-passed, amplitude) of consecutive pieces of [start, stop)."""
        stop = self.n if stop is None else min(stop, self.n)
        start = max(0, start)
        for m in range(start // self.block, -(-stop // self.block)):
            band, amplitude = self._get(m)
            c0 = m * self.block
            i, j = max(start, c0) - c0, min(stop, c0 + amplitude.size) - c0
            yield c0 + i, band[i:j], amplitude[i:j]

    def band(self, i: int, j: int) -> NDArray:
        """The band-passed signal from grid index ``i`` to ``j`` (excluded)."""
        return np.concatenate([np.zeros(0), *(b for _, b, _ in self.pieces(i, j))])

    def amplitude(self, i: int, j: int) -> NDArray:
        """The amplitude envelope from grid index ``i`` to ``j`` (excluded)."""
        return np.concatenate([np.zeros(0), *(a for _, _, a in self.pieces(i, j))])


def band_envelope(t_s: NDArray, x: NDArray, settings: DetectorSettings
                  ) -> tuple[NDArray, NDArray, NDArray, float]:
    """Even grid, band-passed signal and its amplitude envelope (NaN around gaps).

    Returns (t, band_passed, amplitude, sample rate); ValueError if the signal is too
    short or sampled too slowly for the band. Whole-length arrays: the detector itself
    (:func:`observe_chatter`) goes through the envelope a block at a time instead.
    """
    env = _Envelope(*_clean(t_s, x)[:2], settings)
    band, amplitude = env.band(0, env.n), env.amplitude(0, env.n)
    if not np.any(np.isfinite(amplitude)):
        raise ValueError(_NO_STRETCH)
    return env.times(0, env.n), band, amplitude, env.fs


def _merge_runs(bounds: Iterable[Interval], min_duration: float, merge_gap: float
                ) -> tuple[Interval, ...]:
    """Runs (start, end) merged across gaps up to ``merge_gap``, shorter ones dropped."""
    runs: list[list[float]] = []
    for ts, te in bounds:
        if runs and ts - runs[-1][1] <= merge_gap:
            runs[-1][1] = te
        else:
            runs.append([ts, te])
    return tuple((round(a, 6), round(b, 6)) for a, b in runs
                 if b - a >= min_duration - 1e-9)


def intervals_above(t: NDArray, above: NDArray, min_duration: float,
                    merge_gap: float) -> tuple[Interval, ...]:
    """Runs of ``above`` as (start, end) times, merged across short gaps, short ones dropped.

    >>> t = np.arange(10) * 0.1
    >>> intervals_above(t, np.array([0, 1, 1, 1, 0, 0, 1, 1, 1, 1], bool), 0.15, 0.05)
    ((0.1, 0.3), (0.6, 0.9))
    >>> intervals_above(t, np.array([0, 1, 1, 1, 0, 0, 1, 1, 1, 1], bool), 0.25, 0.05)
    ((0.6, 0.9),)
    """
    if t.size == 0:
        return ()
    edges = np.diff(np.concatenate([[0], above.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    return _merge_runs(((float(t[s]), float(t[e])) for s, e in zip(starts, ends, strict=True)),
                       min_duration, merge_gap)


def _runs_above(env: _Envelope, threshold: float) -> Iterator[Interval]:
    """(start, end) grid times of the runs of the envelope above ``threshold``, in order."""
    start: int | None = None  # of the run open at the end of the previous piece
    for i, _, amplitude in env.pieces():
        above = amplitude > threshold  # NaN (a gap) is not
        edges = np.diff(above.astype(np.int8), prepend=np.int8(start is not None))
        starts = list(i + np.flatnonzero(edges == 1))
        ends = list(i - 1 + np.flatnonzero(edges == -1))
        if start is not None:
            starts.insert(0, start)
        start = starts.pop() if len(starts) > len(ends) else None
        for s, e in zip(starts, ends, strict=True):
            yield env.at(int(s)), env.at(int(e))
    if start is not None:
        yield env.at(start), env.at(env.n - 1)


def quiet_level(t: NDArray, amplitude: NDArray, window_s: float) -> float:
    """The lowest median of the envelope over sliding ``window_s`` stretches (step 1/10)."""
    if t.size < 2 or t[-1] - t[0] <= window_s:
        return float(np.nanmedian(amplitude))
    quiet = _QuietLevel(1.0 / (t[1] - t[0]), window_s)
    quiet.add(0, amplitude)
    return float(np.nanmedian(amplitude)) if quiet.lowest is None else quiet.lowest


class _QuietLevel:
    """The lowest median over sliding windows of an envelope given a piece at a time.

    The windows are those of the whole envelope (``width`` samples from every
    ``step``-th), each median taken of the same samples in the same order; stretches
    mostly in a gap (NaN) do not count. Holds less than a window between pieces.
    """

    def __init__(self, fs: float, window_s: float) -> None:
        self.width = max(2, round(window_s * fs))
        self.step = max(1, self.width // 10)
        self.start = 0  # grid index of the next window and of ``self.held``'s first sample
        self.held = np.zeros(0)
        self.lowest: float | None = None
        """the lowest median; None while no window counted"""

    def add(self, i: int, amplitude: NDArray) -> None:
        """The next piece, from grid index ``i`` (just after the previous one)."""
        have = np.concatenate([self.held, amplitude]) if self.held.size else amplitude
        end = i + amplitude.size  # of what ``have`` holds, from ``self.start``
        k, width = self.start, self.width
        while k + width <= end:
            w = have[k - self.start:k - self.start + width]
            if np.count_nonzero(np.isfinite(w)) > width // 2:
                m = float(np.nanmedian(w))
                self.lowest = m if self.lowest is None else min(self.lowest, m)
            k += self.step
        self.held = have[k - self.start:].copy()  # k <= end: the step is under a window
        self.start = k


def _held(amplitude: NDArray, width: int, sustain_ratio: float) -> bool:
    """Whether the envelope held its level instead of dying out.

    True if at the end of some ``width + 1`` consecutive samples (all of them, if fewer) it
    is ``sustain_ratio`` of the largest among them.
    """
    a = np.nan_to_num(amplitude)
    if a.size <= width:
        return bool(a[-1] >= sustain_ratio * np.max(a))
    from scipy.ndimage import maximum_filter1d

    size = width + 1
    centred = maximum_filter1d(a, size=size, mode="nearest")
    # the largest of the ``size`` samples up to each one (from the first whole stretch on)
    trailing = centred[size // 2:a.size - size + 1 + size // 2]
    return bool(np.any(a[width:] >= sustain_ratio * trailing))


def _split_env(env: _Envelope, intervals: tuple[Interval, ...], min_duration: float,
               sustain_ratio: float) -> tuple[tuple[Interval, ...], tuple[Interval, ...]]:
    """Split intervals into (chatter, transients).

    An interval is chatter if somewhere in it the envelope, ``min_duration`` after some
    instant, is still ``sustain_ratio`` of the largest it reached since (a growth, or a
    limit cycle holding its level, after an overshoot too); else it decayed all along,
    as a stable mode rings down after a kick: a transient, died out.
    """
    chatter, transients = [], []
    width = max(1, round(min_duration * env.fs))
    for a, b in intervals:
        k0 = env.search(a)
        k1 = min(max(env.search(b, side="right") - 1, env.search(a + min_duration), k0 + 1),
                 env.n - 1)
        held = _held(env.amplitude(k0, k1 + 1), width, sustain_ratio)
        (chatter if held else transients).append((a, b))
    return tuple(chatter), tuple(transients)


def _signal_chatter(name: str, unit: str, t_s: NDArray, x: NDArray,
                    settings: DetectorSettings) -> SignalChatter:
    t_clean, x_clean, as_given = _clean(t_s, x)
    env = _Envelope(t_clean, x_clean, settings)
    # first pass: peak, quiet level and the decimated envelope kept
    quiet = _QuietLevel(env.grid_fs, settings.quiet_window_s)
    short = env.n < 2 or env.at(env.n - 1) - env.at(0) <= settings.quiet_window_s
    k_peak, peak = -1, -math.inf
    kept_t: list[NDArray] = []
    kept: list[NDArray] = []
    for i, _, amplitude in env.pieces():
        finite = np.isfinite(amplitude)
        if np.any(finite):
            k = int(np.nanargmax(amplitude))
            if amplitude[k] > peak:  # the first of equal peaks, as np.nanargmax
                k_peak, peak = i + k, float(amplitude[k])
        if not short:
            quiet.add(i, amplitude)
        # the largest value of each step (NaN: a gap), so that no peak is lost from the figure
        m = amplitude.size // env.decimation * env.decimation
        if m == 0:  # shorter than one step: kept whole
            t_dec, a_dec = env.times(i, i + amplitude.size), amplitude
        else:  # blocks are whole steps: as decimating the whole envelope
            t_dec = env.t0 + np.arange(i, i + m, env.decimation) / env.fs
            a_dec = np.fmax.reduce(amplitude[:m].reshape(-1, env.decimation), axis=1)
        kept_t.append(t_dec)
        kept.append(a_dec)
    if k_peak < 0:
        raise ValueError(_NO_STRETCH)
    level = None if short else quiet.lowest
    if level is None:  # as quiet_level: the whole envelope's median
        level = float(np.nanmedian(env.amplitude(0, env.n)))
    threshold = float(settings.thresholds.get(name, math.nan))
    intervals: tuple[Interval, ...] = ()
    transients: tuple[Interval, ...] = ()
    if math.isfinite(threshold):  # second pass: the runs above the threshold
        excess = _merge_runs(_runs_above(env, threshold), settings.min_duration_s,
                             settings.merge_gap_s)
        intervals, transients = _split_env(env, excess, settings.min_duration_s,
                                           settings.sustain_ratio)
        growing = [iv for iv in intervals if _grows(name, env, level, iv)]
        transients = tuple(sorted((*transients, *(iv for iv in intervals
                                                  if iv not in growing))))
        intervals = tuple(growing)
    if as_given:  # sorted already: the gaps are the envelope's
        gaps = env.gaps
    else:
        gaps = signal_gaps(np.sort(np.asarray(t_s, dtype=float)), settings.gap_s)
    t_env = np.concatenate(kept_t) if len(kept_t) > 1 else kept_t[0]
    env_amplitude = np.concatenate(kept) if len(kept) > 1 else kept[0]
    return SignalChatter(name, unit, t_env, env_amplitude, level, threshold, intervals,
                         transients, peak, env.at(k_peak), env.fs, gaps)


def _grows(name: str, env: _Envelope, quiet: float, interval: Interval) -> bool:
    """Whether the rise into ``interval`` is a growth: not fitted as a decay.

    A rise too quick to fit (under 32 samples from twice the quiet level to 30 % of the
    peak) is faster than any ringing of the mode: a growth.
    """
    fit = _growth(name, env, quiet, interval)
    return fit is None or fit.growth_rate > 0.0


def _combined(signals: Mapping[str, SignalChatter], settings: DetectorSettings
              ) -> tuple[Interval, ...]:
    signals = {n: s for n, s in signals.items() if math.isfinite(s.threshold)}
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


def _growth(name: str, env: _Envelope, quiet: float, interval: Interval
            ) -> GrowthFit | None:
    """Fit the rise into the first interval: from twice the quiet level to 30 % of the peak."""
    start, end = interval
    k0, k1 = env.search(start), env.search(end, side="right")  # inside the interval
    if k1 <= k0:
        return None
    inside = env.amplitude(k0, k1)
    peak = float(np.max(inside))
    k_peak = k0 + int(np.argmax(inside))
    del inside
    # the first sample from the start at 30 % of the peak; the last quiet one and the
    # last in a gap before it (a piece at a time: the rise may come late in the session)
    k_end, k_low, k_gap = k_peak, -1, -1
    for i, _, amp in env.pieces(0, k_peak + 1):
        top = np.flatnonzero(amp >= 0.3 * peak)
        if top.size:
            k_end = i + int(top[0])
            amp = amp[:top[0]]
        elif i + amp.size > k_peak:  # none (a NaN peak): up to the peak, excluded
            amp = amp[:-1]
        low = np.flatnonzero(amp <= 2.0 * quiet)
        gap = np.flatnonzero(~np.isfinite(amp))
        k_low = i + int(low[-1]) if low.size else k_low
        k_gap = i + int(gap[-1]) if gap.size else k_gap
        if top.size:
            break
    k_start = k_low if k_low >= 0 else max(0, k_end - int(1.0 / (env.at(1) - env.at(0))))
    if k_gap >= 0:  # not back across a gap: the rise was not recorded there
        k_start = max(k_start, k_gap + 1)
    if k_end - k_start < 32:
        return None
    try:
        fit = fit_oscillation(env.times(k_start, k_end), env.band(k_start, k_end), 19.5,
                              band=0.2)
    except (ValueError, RuntimeError, np.linalg.LinAlgError):
        return None
    return GrowthFit(name, (env.at(k_start), env.at(k_end)), fit.frequency_hz,
                     fit.growth_rate)


def observe_chatter(signals: Mapping[str, tuple[ArrayLike, ArrayLike, str]],
                    settings: DetectorSettings | None = None) -> ObservedChatter:
    """Band power and chatter intervals of each signal, and of the session.

    Parameters
    ----------
    signals
        name -> (times (s), values, unit); a name with a threshold in the settings
        (``wheel_speed``'s by default) is judged, the others described. Each signal is
        looked up when it is analysed (and the growth's again after): a mapping that makes
        the arrays on demand keeps one signal's in memory at a time.
    """
    settings = settings or DetectorSettings()
    out: dict[str, SignalChatter] = {}
    skipped: dict[str, str] = {}
    for name in signals:
        t_s, x, unit = signals[name]
        try:
            out[name] = _signal_chatter(name, unit, t_s, x, settings)
        except ValueError as err:
            skipped[name] = str(err)
        del t_s, x  # before the next signal's are made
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
                t_s, x, _ = signals[name]
                growth = _growth(name, _Envelope(*_clean(t_s, x)[:2], settings),
                                 sc.quiet_level, own)
                del t_s, x
                if growth is not None:
                    break
    return ObservedChatter(out, intervals, settings, skipped, growth,
                           envelope_intervals=intervals)


def with_verdict(observed: ObservedChatter, verdict: tuple[Interval, ...]) -> ObservedChatter:
    """``observed`` with the verdict's "chatter observed" intervals joined to its own."""
    runs = sorted((*observed.envelope_intervals, *verdict))
    merged: list[list[float]] = []
    for a, b in runs:
        if merged and a <= merged[-1][1] + observed.settings.merge_gap_s:
            merged[-1][1] = max(merged[-1][1], b)
        else:
            merged.append([a, b])
    return observed._replace(intervals=tuple((a, b) for a, b in merged),
                             verdict_intervals=tuple(verdict))
