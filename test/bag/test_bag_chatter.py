"""The observed-chatter detector on signals whose answer is known by construction."""

import math

import numpy as np
import pytest

from chatter_monitor.bag.chatter import (
    DetectorSettings,
    band_envelope,
    intervals_above,
    observe_chatter,
    quiet_level,
)

FS = 500.0


def noisy(duration, sd, seed):
    t = np.arange(int(duration * FS)) / FS
    return t, sd * np.random.default_rng(seed).standard_normal(t.size)


def growing(t, onset, growth, limit, f=19.0):
    """A 19 Hz oscillation growing at ``growth`` 1/s through ``limit``/100 at ``onset``,
    saturating at ``limit`` (logistic)."""
    e = np.exp(growth * (t - onset))
    a = 0.01 * limit * e / (1.0 + 0.01 * (e - 1.0))
    return a * np.sin(2 * math.pi * f * t)


def test_the_envelope_of_a_steady_sinusoid_is_its_amplitude():
    t = np.arange(int(4 * FS)) / FS
    _, _, amp, fs = band_envelope(t, 0.5 + 2e-3 * np.sin(2 * math.pi * 19.5 * t),
                                  DetectorSettings())
    assert fs == pytest.approx(FS)
    inner = amp[int(0.5 * FS):-int(0.5 * FS)]
    np.testing.assert_allclose(inner, 2e-3, rtol=0.05)  # ripple: window not whole periods


def test_out_of_band_motion_does_not_reach_the_envelope():
    t = np.arange(int(4 * FS)) / FS
    x = 0.05 * np.sin(2 * math.pi * 1.0 * t) + 0.05 * np.sin(2 * math.pi * 50.0 * t)
    _, _, amp, _ = band_envelope(t, x, DetectorSettings())
    assert np.max(amp[int(0.5 * FS):-int(0.5 * FS)]) < 0.01 * 0.05


def test_noise_alone_is_not_chatter():
    signals = {}
    for k, (name, sd) in enumerate((("swingarm_angle", 2e-5), ("wheel_speed", 0.02),
                                    ("fz", 2.0))):
        t, x = noisy(10.0, sd, seed=k)
        signals[name] = (t, x, "u")
    obs = observe_chatter(signals)
    assert obs.onset_s is None
    assert obs.intervals == ()


def test_a_growing_oscillation_is_found_where_it_crosses_the_threshold():
    t, n = noisy(10.0, 2e-5, seed=3)
    x = n + growing(t, onset=5.0, growth=3.0, limit=2e-3)
    settings = DetectorSettings(thresholds={"swingarm_angle": 1e-4})
    sc = observe_chatter({"swingarm_angle": (t, x, "rad")}, settings).signals["swingarm_angle"]
    # where the envelope first exceeds the threshold and stays: amplitude = threshold
    assert sc.onset_s is not None
    envelope_at_onset = np.interp(sc.onset_s, sc.t_s, sc.amplitude)
    assert envelope_at_onset == pytest.approx(sc.threshold, rel=0.3)
    assert 4.5 < sc.onset_s < 6.5
    assert sc.peak_amplitude == pytest.approx(2e-3, rel=0.1)


def test_the_session_chatters_where_two_signals_do_and_its_growth_is_fitted():
    t, n1 = noisy(10.0, 2e-5, seed=4)
    _, n2 = noisy(10.0, 0.02, seed=5)
    _, n3 = noisy(10.0, 2.0, seed=6)
    osc = growing(t, onset=5.0, growth=2.5, limit=1.0)
    settings = DetectorSettings(thresholds={"swingarm_angle": 1e-4, "wheel_speed": 0.1,
                                            "fz": 8.0}, min_signals=2)
    obs = observe_chatter({"swingarm_angle": (t, n1 + 2e-3 * osc, "rad"),
                           "wheel_speed": (t, n2 + 3.0 * osc, "rad/s"),
                           "fz": (t, n3, "N")}, settings)
    assert obs.signals["fz"].intervals == ()
    assert obs.onset_s is not None
    first_two = sorted(s.onset_s for s in obs.signals.values() if s.onset_s is not None)
    assert obs.onset_s == pytest.approx(first_two[1], abs=0.02)
    assert obs.growth is not None
    assert obs.growth.frequency_hz == pytest.approx(19.0, abs=0.1)
    assert obs.growth.growth_rate == pytest.approx(2.5, rel=0.25)


def test_a_ringing_that_dies_out_is_a_transient_not_chatter():
    t, n = noisy(10.0, 2e-5, seed=7)
    ring = np.where(t > 4.0, 1e-3 * np.exp(-1.0 * (t - 4.0)), 0.0) * np.sin(
        2 * math.pi * 19.0 * t)
    sc = observe_chatter({"swingarm_angle": (t, n + ring, "rad")},
                         DetectorSettings(thresholds={"swingarm_angle": 1e-4})
                         ).signals["swingarm_angle"]
    assert sc.intervals == ()
    assert len(sc.transients) == 1
    # zero-phase filtering spreads an abrupt start back by about the band's 1/width
    assert sc.transients[0][0] == pytest.approx(4.0, abs=0.5)


def test_too_slow_a_signal_is_skipped_with_the_reason():
    t = np.arange(0, 10, 1 / 40.0)
    obs = observe_chatter({"fz": (t, np.zeros_like(t), "N")})
    assert "too slow" in obs.skipped["fz"]
    assert obs.signals == {}


def test_the_quiet_level_is_the_quietest_stretch_not_the_session_median():
    t = np.arange(1000) / 100.0
    amp = np.where(t < 3.0, 1.0, 10.0)
    assert quiet_level(t, amp, 2.0) == pytest.approx(1.0)
    assert np.median(amp) == 10.0


def test_intervals_merge_across_short_gaps_and_drop_short_runs():
    t = np.arange(100) * 0.01
    above = np.zeros(100, bool)
    above[10:40] = above[45:70] = above[90:93] = True
    assert intervals_above(t, above, 0.1, 0.1) == ((0.1, 0.69),)


def test_a_signal_shorter_than_the_rms_window_is_skipped_with_the_reason():
    # 0.1 s at 500 Hz: long enough to filter, shorter than the 0.25 s window (an analysis
    # interrupted just after its start)
    t = np.arange(50) / 500.0
    obs = observe_chatter({"fz": (t, np.sin(2 * np.pi * 19.0 * t), "N")})
    assert obs.signals == {}
    assert "shorter than the 0.25 s RMS window" in obs.skipped["fz"]
