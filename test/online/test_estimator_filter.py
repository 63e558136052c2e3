"""The operating-point estimator's low-pass: its rejection of the chatter band, its delay, its
exact discretisation for each sample's step, and the sample loop against the bulk path.

The response is measured by feeding the filter sines and ramps at the sensors' rates; the
discretisation is checked against scipy's matrix exponential of each section's state space.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal
from scipy.linalg import expm

from chatter_monitor.estimator import EstimatorSettings, LowPass

DEFAULT = EstimatorSettings()
BAND = np.linspace(17.0, 22.0, 21)


def _stamps(fs: float, n: int, t0_ns: int = 0) -> np.ndarray:
    return t0_ns + np.round(np.arange(n) / fs * 1e9).astype(np.int64)


def _gain(settings_: EstimatorSettings, fs: float, f: float) -> float:
    """The steady amplitude of the filter's output for a unit sine of f Hz sampled at fs."""
    n = int(4.0 * fs)
    t = _stamps(fs, n)
    values, _ = LowPass(settings_).update_run(t, np.sin(2 * np.pi * f * t * 1e-9))
    return float(np.max(np.abs(values[n // 2:])))


@pytest.mark.parametrize("fs", [100.0, 200.0, 500.0, 1000.0])
def test_the_chatter_band_is_cut_by_at_least_40_db_at_every_sensor_rate(fs):
    worst = max(_gain(DEFAULT, fs, f) for f in BAND)
    assert 20 * math.log10(worst) < -40.0
    # and the slow part passes: within 1 % below 1 Hz (the inverse Chebyshev's flat passband)
    assert _gain(DEFAULT, fs, 1.0) == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("fs", [100.0, 500.0])
def test_the_estimate_lags_a_ramp_by_the_filters_delay_under_a_tenth_of_a_second(fs):
    assert DEFAULT.delay_s < 0.1
    n = int(3.0 * fs)
    t = _stamps(fs, n)
    values, rates = LowPass(DEFAULT).update_run(t, t * 1e-9)
    # the analog design's delay, less up to half a step a section (each holds its input at the
    # new sample over the step)
    lag = t[-1] * 1e-9 - values[-1]
    assert DEFAULT.delay_s - 0.5 * len(DEFAULT.design.sections) / fs < lag < DEFAULT.delay_s
    assert rates[-1] == pytest.approx(1.0, rel=1e-9)


def test_a_butterworth_is_3_db_down_at_its_corner():
    bw = EstimatorSettings(filter="butterworth", cutoff_hz=5.0, order=4)
    assert 20 * math.log10(_gain(bw, 1000.0, 5.0)) == pytest.approx(-3.01, abs=0.1)
    assert 20 * math.log10(max(_gain(bw, 1000.0, f) for f in BAND)) < -40.0


@pytest.mark.parametrize("dt", [1e-3, 2e-3, 1e-2, 0.0137])
def test_each_section_is_the_exact_discretisation_for_its_step(dt):
    """b / a of each section against e^(A dt) of its own state space (the input held at the
    new sample: H(z) = z C (z I - Phi)^-1 Gamma + D)."""
    for sec in DEFAULT.design.sections:
        b0, b1, b2, a1, a2 = sec.discrete(dt)[:5]
        if sec.first_order:
            num, den = [1.0], [sec.tau, 1.0]
        else:
            num, den = [sec.d, sec.c1 + sec.d * sec.a1, sec.c0 + sec.d * sec.a0], \
                [1.0, sec.a1, sec.a0]
        a, b, c, d = signal.tf2ss(num, den)
        k = a.shape[0]
        m = expm(np.block([[a, b], [np.zeros((1, k + 1))]]) * dt)
        phi, gamma = m[:k, :k], m[:k, k:]
        for f in (0.5, 5.0, 19.0, 0.3 / dt):
            z = np.exp(2j * np.pi * f * dt)
            exact = (z * c @ np.linalg.solve(z * np.eye(k) - phi, gamma))[0, 0] + d[0, 0]
            ours = (b0 + b1 / z + b2 / z**2) / (1.0 + a1 / z + a2 / z**2)
            assert ours == pytest.approx(exact, rel=1e-9, abs=1e-12)


def test_a_constant_stays_put_when_the_step_changes():
    """The sections' states carry over as their continuous states: no jump at a new rate."""
    lp = LowPass(DEFAULT)
    steps = [2_000_000] * 50 + [10_000_000] * 30 + [1_003_417, 998_001, 1_500_000] * 20
    t = np.cumsum([0, *steps]).astype(np.int64)
    values, rates = lp.update_run(t, np.full(t.size, 3.25))
    assert np.max(np.abs(values - 3.25)) < 1e-12
    assert np.max(np.abs(rates)) < 1e-9


@settings(max_examples=40, deadline=None)
@given(st.lists(st.sampled_from([1_000_000, 2_000_000, 5_000_000, 10_000_000, 0]),
                min_size=3, max_size=12),
       st.integers(0, 2**31))
def test_the_bulk_path_is_the_sample_loop_bit_for_bit(pieces, seed):
    """Stretches at one step (through lfilter) and jittered ones, split anyhow into calls."""
    rng = np.random.default_rng(seed)
    steps = []
    for step in pieces:  # 0: a jittered stretch, a sender's clock
        length = int(rng.integers(1, 60))
        steps += (rng.integers(990_000, 1_010_000, length).tolist() if step == 0
                  else [step] * length)
    t = np.cumsum([10**12, *steps]).astype(np.int64)
    x = 100.0 + rng.standard_normal(t.size)
    bulk = LowPass(DEFAULT).update_run(t, x)
    one = LowPass(DEFAULT)
    singles = np.array([one.update_run(t[k:k + 1], x[k:k + 1]) for k in range(t.size)])
    assert np.array_equal(bulk[0], singles[:, 0, 0])
    assert np.array_equal(bulk[1], singles[:, 1, 0])
    cuts = np.sort(rng.choice(np.arange(1, t.size), size=min(3, t.size - 1), replace=False))
    parts = LowPass(DEFAULT)
    split = [parts.update_run(t[a:b], x[a:b])
             for a, b in zip([0, *cuts], [*cuts, t.size], strict=True)]
    assert np.array_equal(np.concatenate([s[0] for s in split]), bulk[0])
    assert np.array_equal(np.concatenate([s[1] for s in split]), bulk[1])


def test_an_unknown_design_is_refused():
    with pytest.raises(ValueError, match="filter 'bessel'"):
        EstimatorSettings(filter="bessel")
    with pytest.raises(ValueError, match="order 0"):
        EstimatorSettings(order=0)


def test_a_step_of_a_nanosecond_or_of_many_seconds_keeps_the_filter_finite():
    lp = LowPass(EstimatorSettings(settle_time=60.0))
    t = np.cumsum([0, 1, 2_000_000, 1, 30 * 10**9, 2_000_000, 45 * 10**9, 1]).astype(np.int64)
    values, rates = lp.update_run(t, np.full(t.size, -132.0))
    assert np.all(np.isfinite(values))
    assert np.all(np.isfinite(rates))
    assert np.max(np.abs(values + 132.0)) < 1e-9


def test_the_response_figure_is_drawn_from_the_running_filters_coefficients(tmp_path):
    from validation import __main__ as figures
    from validation import estimator_response

    assert "estimator_response" in figures.FIGURES
    assert estimator_response.make(tmp_path).stat().st_size > 10_000
    # its curve at 100 Hz samples is what the filter does to a sine there
    h = estimator_response.discrete_response(DEFAULT, 100.0, np.array([19.0]))
    assert abs(h[0]) == pytest.approx(_gain(DEFAULT, 100.0, 19.0), rel=0.02)


@pytest.mark.parametrize(("kind", "order", "stopband_db"), [
    ("chebyshev2", 5, 62.0), ("chebyshev2", 4, 50.0), ("butterworth", 4, 0.0),
    ("butterworth", 3, 0.0)])
def test_the_design_is_scipys_analog_butter_and_cheby2(kind, order, stopband_db):
    """The estimator's own zeros and poles (it does not import scipy.signal) are scipy's."""
    from chatter_monitor.estimator import _zeros_poles

    w = 2 * math.pi * 17.0
    zeros, poles = _zeros_poles(kind, order, w, stopband_db)
    ref = (signal.cheby2(order, stopband_db, w, analog=True, output="zpk")
           if kind == "chebyshev2" else signal.butter(order, w, analog=True, output="zpk"))
    np.testing.assert_allclose(np.sort_complex(zeros), np.sort_complex(ref[0]), rtol=1e-12)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(ref[1]), rtol=1e-12)


def test_the_overshoot_of_a_step_is_held_within_the_bounds():
    """A speed stepping from 60 m/s to 0 overshoots below 0 in the filter; the estimate
    stays at the bound (the gate's limits, from the node parameters)."""
    from chatter_monitor.estimator import CHANNELS, OperatingPointEstimator
    from chatter_monitor.node_config import config_from_values

    bounds = {c: (lo, hi) for c, lo, hi in config_from_values({}).estimator.bounds}
    assert set(CHANNELS) - {"wheel_speed"} <= set(bounds)
    est = OperatingPointEstimator(EstimatorSettings(bounds=(("speed", 0.0, 120.0),)))
    point = {"speed": 60.0, "roll": 0.3, "yaw_rate": 0.07, "swingarm_angle": 0.2,
             "fx": -300.0, "fy": 400.0, "fz": -1200.0}
    lowest, raw = math.inf, math.inf
    for k in range(400):
        t = 10**12 + k * 10_000_000
        for c, v in point.items():
            est.update(c, t, 0.0 if (c == "speed" and k >= 200) else v)
        lowest = min(lowest, est.estimate(t).op.speed)
        raw = min(raw, est.held()["speed"][0])
    assert raw < -1.0  # the filter itself overshoots the step (about 12 % of it)
    assert lowest == 0.0
