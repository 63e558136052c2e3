"""The operating-point estimator as the node runs it: the chatter band stays out of the op.

A 19 Hz oscillation, more tones across 17-22 Hz and broadband noise are added to every
input; the estimated operating point must stay on the true one, and the driveline figures
computed from it on the exact ones. The quasistatic flag holds for a steady point under
chatter and drops, naming the channel, when the point itself moves fast.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from chatter_monitor.estimator import OperatingPointEstimator
from chatter_monitor.model import analyse

CHANNELS = ("speed", "roll", "yaw_rate", "swingarm_angle", "fx", "fy", "fz")
AMPLITUDE = {"speed": 2.0, "roll": 0.02, "yaw_rate": 0.01, "swingarm_angle": 0.01,
             "fx": 20.0, "fy": 20.0, "fz": 40.0}
"""Oscillation amplitudes: large (a tenth to a third of the values, fx half of it)."""
T0_NS = 5_000_000_000


@pytest.fixture
def op(region, params):
    op = region.points[0]
    return op.replace(yaw_rate=params.g * math.tan(op.roll) / op.speed)


def disturbed(op, rate_hz, seconds, noise, seed=19):
    """Per channel: t (s) and the samples, op + A (19 Hz + 17-22 Hz tones) + noise A."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * rate_hz)) / rate_hz
    out = {}
    for c in CHANNELS:
        freqs, phases = rng.uniform(17.0, 22.0, 4), rng.uniform(0.0, 2 * np.pi, 4)
        tones = np.sin(2 * np.pi * 19.0 * t) + np.sum(
            np.sin(2 * np.pi * freqs[:, None] * t + phases[:, None]), axis=0) / 4
        out[c] = getattr(op, c) + AMPLITUDE[c] * (tones + noise * rng.standard_normal(t.size))
    return t, out


def run(estimator, t, samples, settle_s=1.5):
    """Feed the samples; the estimates after ``settle_s`` (the filters start on sample one)."""
    estimates = []
    for i, ti in enumerate(t):
        stamp = T0_NS + round(ti * 1e9)
        for c in CHANNELS:
            assert estimator.update(c, stamp, float(samples[c][i]))
        if ti >= settle_s:
            estimates.append(estimator.estimate(stamp))
    return estimates


@pytest.mark.parametrize("rate_hz", [1000.0, 100.0])
def test_the_chatter_band_does_not_leak_into_the_operating_point(op, params, rate_hz):
    t, samples = disturbed(op, rate_hz, 4.0, noise=0.0)
    estimates = run(OperatingPointEstimator(), t, samples)
    for c in CHANNELS:
        worst = max(abs(getattr(e.op, c) - getattr(op, c)) for e in estimates)
        # > 40 dB down (the defaults: >= 47 dB at 100 Hz, >= 58 dB at 500 Hz and above, for a
        # peak of up to twice the amplitude: the five tones in phase)
        assert worst < 1e-2 * AMPLITUDE[c], c
    assert all(e.quasistatic for e in estimates)
    exact, got = analyse(op, params).modes.driveline, analyse(estimates[-1].op, params)
    assert got.modes.driveline.frequency_hz == pytest.approx(exact.frequency_hz, abs=1e-4)
    # what leaks of the 20 N fx swing (a 1 N swing moves it by about 0.05 1/s): <= 0.01 1/s
    assert got.modes.driveline.real_part == pytest.approx(exact.real_part, abs=1e-2)


def test_broadband_noise_is_cut_to_a_small_fraction(op):
    noise = 0.05  # sd, as a fraction of the oscillation amplitude
    t, samples = disturbed(op, 1000.0, 4.0, noise=noise)
    estimates = run(OperatingPointEstimator(), t, samples)
    for c in CHANNELS:
        worst = max(abs(getattr(e.op, c) - getattr(op, c)) for e in estimates)
        # what is left is the noise below the passband's edge (~10 Hz of the 500 Hz Nyquist
        # band: a seventh of its sd), at its peak over 2.5 s
        assert worst < 0.5 * noise * AMPLITUDE[c], c


def test_without_filtering_the_same_oscillation_would_flip_the_verdict(op, params):
    # the reason for the filter: the fx swing alone moves the real part by more than 1/s
    exact = analyse(op, params).modes.driveline.real_part
    swung = analyse(op.replace(fx=op.fx + AMPLITUDE["fx"]), params).modes.driveline.real_part
    assert abs(swung - exact) > 1.0


def test_a_fast_change_of_the_operating_point_is_not_quasistatic(op):
    est = OperatingPointEstimator()
    rate_hz, stamp = 500.0, T0_NS
    flags, fastest = [], set()
    for i in range(int(3.0 * rate_hz)):
        ti = i / rate_hz
        stamp = T0_NS + round(ti * 1e9)
        ramp = min(max(ti - 1.0, 0.0), 0.5) / 0.5  # fz -155 N -> -55 N between 1 and 1.5 s
        for c in CHANNELS:
            value = getattr(op, c) + (100.0 * ramp if c == "fz" else 0.0)
            est.update(c, stamp, value)
        e = est.estimate(stamp)
        flags.append((ti, e.quasistatic))
        if not e.quasistatic:
            fastest.add(e.fastest)
    assert all(q for ti, q in flags if ti < 1.0)
    assert not all(q for ti, q in flags if 1.0 <= ti <= 1.8)
    assert fastest == {"fz"}
    assert all(q for ti, q in flags if ti > 2.8)  # settled again on the new point
