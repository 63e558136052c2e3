"""The detector's envelope by blocks equals the whole-length computation it replaced.

``_reference`` below is the detector as it was before the envelope was computed a block at
a time (whole-length arrays throughout); on sessions several blocks long, with gaps,
chatter, a transient and a large offset, the block-wise detector must give the same band
signal and envelope to 1e-9 of the signal's scale and the same answers (intervals, quiet
level, growth fit) to 1e-9; on a session of one block, exactly the same.
"""

import itertools
import math
import weakref
from collections.abc import Mapping
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.signal import butter, sosfiltfilt

from chatter_monitor.bag import chatter
from chatter_monitor.bag.chatter import (
    DetectorSettings,
    GrowthFit,
    ObservedChatter,
    SignalChatter,
    band_envelope,
    observe_chatter,
    quiet_level,
    signal_gaps,
)
from chatter_monitor.model.simulate import fit_oscillation

FS = 500.0


# --- the detector as it was: whole-length arrays ----------------------------------------

def _ref_band_envelope(t_s, x, settings):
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
    for a, b in _ref_gaps(t_s, settings.gap_s):
        amplitude[(grid > a - settings.window_s) & (grid < b + settings.window_s)] = np.nan
    if not np.any(np.isfinite(amplitude)):
        raise ValueError("no stretch without gaps long enough to filter")
    return grid, band, amplitude, fs


def _ref_gaps(t_s, gap_s):
    if t_s.size < 2:
        return ()
    k = np.flatnonzero(np.diff(t_s) > gap_s)
    return tuple((float(t_s[i]), float(t_s[i + 1])) for i in k)


def _ref_intervals_above(t, above, min_duration, merge_gap):
    if t.size == 0:
        return ()
    edges = np.diff(np.concatenate([[0], above.astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    runs = []
    for s, e in zip(starts, ends, strict=True):
        ts, te = float(t[s]), float(t[e])
        if runs and ts - runs[-1][1] <= merge_gap:
            runs[-1][1] = te
        else:
            runs.append([ts, te])
    return tuple((round(a, 6), round(b, 6)) for a, b in runs
                 if b - a >= min_duration - 1e-9)


def _ref_quiet_level(t, amplitude, window_s):
    if t.size < 2 or t[-1] - t[0] <= window_s:
        return float(np.nanmedian(amplitude))
    fs = 1.0 / (t[1] - t[0])
    width = max(2, round(window_s * fs))
    step = max(1, width // 10)
    starts = range(0, amplitude.size - width + 1, step)
    medians = [np.nanmedian(w) for i in starts
               if np.count_nonzero(np.isfinite(w := amplitude[i:i + width])) > width // 2]
    return float(min(medians)) if medians else float(np.nanmedian(amplitude))


def _ref_split_sustained(t, amplitude, intervals, min_duration, sustain_ratio):
    chatter_, transients = [], []
    for a, b in intervals:
        k0 = int(np.searchsorted(t, a))
        k1 = int(np.searchsorted(t, a + min_duration))
        k1 = min(max(k1, k0 + 1), amplitude.size - 1)
        peak = float(np.nanmax(amplitude[k0:k1 + 1]))
        (chatter_ if amplitude[k1] >= sustain_ratio * peak else transients).append((a, b))
    return tuple(chatter_), tuple(transients)


def _ref_decimate(grid, amplitude, rate_hz):
    fs = 1.0 / (grid[1] - grid[0]) if grid.size > 1 else rate_hz
    step = max(1, round(fs / rate_hz))
    n = (amplitude.size // step) * step
    if n == 0:
        return grid, amplitude
    blocks = np.fmax.reduce(amplitude[:n].reshape(-1, step), axis=1)
    return grid[:n:step], blocks


def _ref_signal_chatter(name, unit, t_s, x, settings):
    grid, band, amplitude, fs = _ref_band_envelope(t_s, x, settings)
    quiet = _ref_quiet_level(grid, amplitude, settings.quiet_window_s)
    threshold = float(settings.thresholds.get(name, math.nan))
    intervals, transients = (), ()
    if math.isfinite(threshold):  # judged: above the threshold, sustained, and growing
        excess = _ref_intervals_above(grid, amplitude > threshold, settings.min_duration_s,
                                      settings.merge_gap_s)
        intervals, transients = _ref_split_sustained(grid, amplitude, excess,
                                                     settings.min_duration_s,
                                                     settings.sustain_ratio)
        quiet_only = SimpleNamespace(quiet_level=quiet)
        growing = tuple(iv for iv in intervals if (
            g := _ref_growth(name, (grid, band, amplitude), quiet_only, iv)) is None
            or g.growth_rate > 0.0)
        transients = tuple(sorted((*transients, *(iv for iv in intervals
                                                  if iv not in growing))))
        intervals = growing
    k = int(np.nanargmax(amplitude))
    t_env, env = _ref_decimate(grid, amplitude, settings.envelope_rate_hz)
    gaps = _ref_gaps(np.sort(np.asarray(t_s, dtype=float)), settings.gap_s)
    sc = SignalChatter(name, unit, t_env, env, quiet, threshold, intervals, transients,
                       float(amplitude[k]), float(grid[k]), fs, gaps)
    return sc, (grid, band, amplitude)


def _ref_combined(signals, settings):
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
    return _ref_intervals_above(grid, count >= need, settings.min_duration_s,
                                settings.merge_gap_s)


def _ref_growth(name, full, sc, interval):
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
    if gap.size:
        k_start = max(k_start, int(gap[-1]) + 1)
    if k_end - k_start < 32:
        return None
    try:
        fit = fit_oscillation(grid[k_start:k_end], band[k_start:k_end], 19.5, band=0.2)
    except (ValueError, RuntimeError, np.linalg.LinAlgError):
        return None
    return GrowthFit(name, (float(grid[k_start]), float(grid[k_end])), fit.frequency_hz,
                     fit.growth_rate)


def _reference(signals, settings=None):
    settings = settings or DetectorSettings()
    out, bands, skipped = {}, {}, {}
    for name, (t_s, x, unit) in signals.items():
        try:
            out[name], bands[name] = _ref_signal_chatter(name, unit, t_s, x, settings)
        except ValueError as err:
            skipped[name] = str(err)
    intervals = _ref_combined(out, settings)
    growth = None
    if intervals:
        first = intervals[0]
        for name in ("swingarm_angle", "wheel_speed", "fz"):
            sc = out.get(name)
            if sc is None or not sc.intervals:
                continue
            own = next((iv for iv in sc.intervals if iv[1] >= first[0]), None)
            if own is not None:
                growth = _ref_growth(name, bands[name], sc, own)
                if growth is not None:
                    break
    return ObservedChatter(out, intervals, settings, skipped, growth,
                           envelope_intervals=intervals)


# --- sessions ------------------------------------------------------------------------------

def _burst(t, onset, growth, limit, end, f=19.3):
    """Grows at ``growth`` 1/s through 1 % of ``limit`` at ``onset``, saturates, and stops
    (decaying at 2 1/s) at ``end``."""
    e = np.exp(np.clip(growth * (t - onset), -50.0, 50.0))
    a = 0.01 * limit * e / (1.0 + 0.01 * (e - 1.0))
    a = np.where(t > end, a * np.exp(-2.0 * np.clip(t - end, 0.0, None)), a)
    return a * np.sin(2 * math.pi * f * t)


def _ringing(t, at, amplitude, decay=1.5, f=18.7):
    return np.where(t > at, amplitude * np.exp(-decay * (t - at)), 0.0) * np.sin(
        2 * math.pi * f * (t - at))


def long_session(duration=420.0, seed=11):
    """Several blocks (65 540 samples each) of three signals: noise, jitter, a gap across a
    block boundary, another lost stretch, chatter rising across a boundary, a ringing; Fz
    with a large offset and slow swings."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(duration * FS)) / FS + 3.25
    t = t + rng.uniform(-2e-5, 2e-5, t.size)  # stamp jitter
    lost = ((t > 262.0) & (t < 262.8)) | ((t > 60.0) & (t < 60.35))
    t = t[~lost]
    boundary = 3.25 + 65540 / FS  # the first block boundary
    osc = _burst(t, onset=boundary - 4.0, growth=2.2, limit=1.0, end=boundary + 30.0)
    ring = _ringing(t, 330.0, 0.5)
    return {
        "swingarm_angle": (t, 2e-5 * rng.standard_normal(t.size) + 2e-3 * (osc + ring)
                           + 0.01 * np.sin(0.3 * t), "rad"),
        "wheel_speed": (t, 0.02 * rng.standard_normal(t.size) + 3.0 * osc
                        + 150.0 + 5.0 * np.sin(0.05 * t), "rad/s"),
        "fz": (t, 2.0 * rng.standard_normal(t.size) + 40.0 * ring - 1500.0
               + 300.0 * np.sin(0.2 * t), "N"),
    }


JUDGED = DetectorSettings(thresholds={"swingarm_angle": 8e-5, "wheel_speed": 0.5, "fz": 3.0},
                          min_signals=2)
"""every signal judged (the default judges the wheel speed alone), two at once for the
session: so that the sessions exercise each signal's intervals, transients and growth"""


def _scale(x):
    return float(np.max(np.abs(x - np.mean(x))))


# --- the envelope ------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["swingarm_angle", "wheel_speed", "fz"])
def test_the_envelope_by_blocks_equals_the_whole_length_filtering(name):
    t, x, _ = long_session()[name]
    settings = DetectorSettings()
    grid, band, amp, fs = band_envelope(t, x, settings)
    r_grid, r_band, r_amp, r_fs = _ref_band_envelope(t, x, settings)
    assert grid.size > 3 * chatter._BLOCK  # several blocks
    assert fs == r_fs
    np.testing.assert_array_equal(grid, r_grid)
    scale = _scale(x)
    assert np.max(np.abs(band - r_band)) <= 1e-9 * scale
    np.testing.assert_array_equal(np.isnan(amp), np.isnan(r_amp))
    ok = np.isfinite(amp)
    assert np.max(np.abs(amp[ok] - r_amp[ok])) <= 1e-9 * scale
    assert np.isnan(amp[np.searchsorted(grid, 262.4)])  # the gap across a boundary


def test_a_session_of_one_block_is_filtered_exactly_as_before():
    t, x, _ = long_session(duration=60.0)["wheel_speed"]
    settings = DetectorSettings()
    for got, want in zip(band_envelope(t, x, settings), _ref_band_envelope(t, x, settings),
                         strict=True):
        np.testing.assert_array_equal(got, want)


def test_unsorted_and_repeated_samples_are_cleaned_as_before():
    t, x, _ = long_session(duration=200.0)["fz"]
    rng = np.random.default_rng(5)
    order = rng.permutation(t.size)
    t2, x2 = np.concatenate([t[order], t[:50]]), np.concatenate([x[order], x[:50]])
    x2[rng.integers(0, x2.size, 20)] = np.nan
    settings = DetectorSettings()
    got = band_envelope(t2, x2, settings)
    want = _ref_band_envelope(t2, x2, settings)
    np.testing.assert_array_equal(got[0], want[0])
    assert np.max(np.abs(got[1] - want[1])) <= 1e-9 * _scale(x)


# --- the answers -------------------------------------------------------------------------

def _assert_same(got: ObservedChatter, want: ObservedChatter):
    assert got.skipped == want.skipped
    assert got.intervals == want.intervals
    assert got.onset_s == want.onset_s
    assert set(got.signals) == set(want.signals)
    for name, w in want.signals.items():
        g = got.signals[name]
        assert g.intervals == w.intervals
        assert g.transients == w.transients
        assert g.gaps == w.gaps
        assert g.sample_rate_hz == w.sample_rate_hz
        assert g.quiet_level == pytest.approx(w.quiet_level, rel=1e-9, abs=0.0)
        assert g.threshold == pytest.approx(w.threshold, rel=1e-9, abs=0.0)
        assert g.peak_amplitude == pytest.approx(w.peak_amplitude, rel=1e-9, abs=0.0)
        assert g.peak_time_s == w.peak_time_s
        np.testing.assert_array_equal(g.t_s, w.t_s)
        np.testing.assert_array_equal(np.isnan(g.amplitude), np.isnan(w.amplitude))
        np.testing.assert_allclose(g.amplitude, w.amplitude, rtol=1e-9, atol=1e-12 * w.threshold)
    if want.growth is None:
        assert got.growth is None
    else:
        assert got.growth.signal == want.growth.signal
        assert got.growth.window_s == want.growth.window_s
        assert got.growth.frequency_hz == pytest.approx(want.growth.frequency_hz, rel=1e-9)
        assert got.growth.growth_rate == pytest.approx(want.growth.growth_rate, rel=1e-9)


def test_the_detector_by_blocks_gives_the_same_answers_on_a_long_session():
    signals = long_session()
    want = _reference(signals, JUDGED)
    # what the session was made to show, so that the comparison compares something
    boundary = 3.25 + 65540 / FS
    assert want.onset_s is not None
    assert want.onset_s < boundary < want.intervals[0][1]
    assert want.growth is not None
    assert want.signals["fz"].transients
    assert not want.signals["fz"].intervals
    assert want.signals["fz"].gaps
    _assert_same(observe_chatter(signals, JUDGED), want)


def short_chatter_session():
    """40 s (one block) with chatter from 20 s in the swingarm angle and wheel speed."""
    signals = long_session(duration=40.0, seed=3)
    t = signals["swingarm_angle"][0]
    osc = _burst(t, onset=20.0, growth=3.0, limit=1.0, end=60.0)
    signals["swingarm_angle"] = (t, signals["swingarm_angle"][1] + 2e-3 * osc, "rad")
    signals["wheel_speed"] = (t, signals["wheel_speed"][1] + 3.0 * osc, "rad/s")
    return signals


def test_the_detector_gives_exactly_the_same_answers_on_a_short_session():
    signals = short_chatter_session()
    got, want = observe_chatter(signals, JUDGED), _reference(signals, JUDGED)
    assert want.growth is not None
    assert got.intervals == want.intervals
    assert got.growth == want.growth
    for name, w in want.signals.items():
        g = got.signals[name]
        assert (g.quiet_level, g.threshold, g.peak_amplitude, g.intervals, g.transients) == (
            w.quiet_level, w.threshold, w.peak_amplitude, w.intervals, w.transients)
        np.testing.assert_array_equal(g.amplitude, w.amplitude)


def test_one_signal_at_a_time_is_held():
    signals = short_chatter_session()
    signals["no_samples"] = (np.zeros(10), np.zeros(10), "u")  # skipped, let go all the same

    class Lazy(Mapping):
        """Makes each signal's times when looked up, and counts those still held then."""

        def __init__(self):
            self.made, self.held = [], []

        def __getitem__(self, name):
            self.held.append(sum(ref() is not None for ref in self.made))
            t, x, unit = signals[name]
            t = t.copy()
            self.made.append(weakref.ref(t))
            return t, x, unit

        def __iter__(self):
            return iter(signals)

        def __len__(self):
            return len(signals)

    lazy = Lazy()
    observed = observe_chatter(lazy)
    assert "no_samples" in observed.skipped
    assert observed.growth is not None  # its signal was looked up again
    assert len(lazy.held) == 5
    assert lazy.held == [0] * len(lazy.held)


# --- the pieces --------------------------------------------------------------------------

@pytest.mark.parametrize("size", [chatter._BLOCK * 3 + 1, chatter._BLOCK * 3 + 2])
def test_the_median_step_is_exactly_numpys(size):
    rng = np.random.default_rng(size)
    steps = rng.choice([0.002, 0.002, 0.002, 0.0021, 0.0019, 0.04], size - 1)
    steps[::997] += rng.uniform(0.0, 1e-6, steps[::997].size)  # some distinct ones
    steps[5] = 60.0  # a long gap
    t = 100.0 + np.cumsum(np.concatenate([[0.0], steps]))
    assert chatter._median_step(t) == float(np.median(np.diff(t)))
    spread = np.cumsum(rng.uniform(1e-4, 1.0, size))
    assert chatter._median_step(spread) == float(np.median(np.diff(spread)))


def test_the_quiet_level_a_piece_at_a_time_is_the_same():
    rng = np.random.default_rng(2)
    t = np.arange(30_000) / 500.0
    amp = np.abs(rng.standard_normal(t.size)) * np.where((t > 20) & (t < 31), 10.0, 1.0)
    amp[3000:4500] = np.nan
    quiet = chatter._QuietLevel(500.0, 2.0)
    cuts = [0, 7, 1000, 1001, 12_345, 29_999, 30_000]
    for a, b in itertools.pairwise(cuts):
        quiet.add(a, amp[a:b])
    assert quiet.lowest == _ref_quiet_level(t, amp, 2.0) == quiet_level(t, amp, 2.0)


def test_the_gaps_are_found_across_blocks():
    t = np.arange(3 * chatter._BLOCK + 10) * 0.002
    t[chatter._BLOCK:] += 1.0  # between two blocks of differences
    t[2 * chatter._BLOCK + 5:] += 0.5
    assert signal_gaps(t, 0.1) == _ref_gaps(t, 0.1)
    assert len(signal_gaps(t, 0.1)) == 2
