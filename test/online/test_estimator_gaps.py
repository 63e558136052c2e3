"""Gaps in the estimator's inputs: a gap longer than the settling time restarts the channel,
and the estimate is ``settling`` until the (re)started channels have had that long.

The settling time is re-derived here from scipy's step response of the analog design and the
rate section's exponential, and checked on the estimator's own filter; the gaps are of random
length at random places (hypothesis), on the sample path and on the run path the bag analysis
feeds in bulk.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import signal

from chatter_monitor.estimator import (
    CHANNELS,
    REQUIRED_CHANNELS,
    Estimate,
    EstimatorSettings,
    LowPass,
    OperatingPointEstimator,
)
from chatter_monitor.online import STATUSES, OnlineAnalyzer

S = 1_000_000_000
T0 = 1_000 * S
STEP_NS = 10_000_000  # 100 Hz
OP = {"speed": 40.0, "roll": 0.3, "yaw_rate": 0.07, "swingarm_angle": 0.2,
      "fx": -300.0, "fy": 400.0, "fz": -1200.0}


def _step_settling(kind: str, order: int, cutoff_hz: float, stopband_db: float) -> float:
    """When the analog design's step response stays within 1 %, by scipy's own step."""
    w = 2 * math.pi * cutoff_hz
    if kind == "butterworth":
        b, a = signal.butter(order, w, analog=True)
    else:
        b, a = signal.cheby2(order, stopband_db, w, analog=True)
    t = np.linspace(0.0, 3.0, 300_001)
    _, y = signal.step((b / np.polyval(b, 0.0) * np.polyval(a, 0.0), a), T=t)
    return float(t[np.flatnonzero(np.abs(y - 1.0) > 0.01)[-1] + 1])


def _delay(settings: EstimatorSettings) -> float:
    """The low-pass's group delay near 0 Hz, from the analog design's phase."""
    w = 2 * math.pi * settings.cutoff_hz
    if settings.filter == "butterworth":
        b, a = signal.butter(settings.order, w, analog=True)
    else:
        b, a = signal.cheby2(settings.order, settings.stopband_db, w, analog=True)
    _, h = signal.freqs(b, a, worN=[0.01, 0.02])
    return float(-(np.angle(h[1]) - np.angle(h[0])) / 0.01)


@pytest.mark.parametrize(("kind", "cutoff_hz", "order", "stopband_db"), [
    ("chebyshev2", 17.0, 5, 62.0), ("chebyshev2", 15.0, 4, 50.0), ("butterworth", 5.0, 4, 0.0),
    ("butterworth", 6.0, 5, 0.0), ("butterworth", 2.0, 1, 0.0)])
def test_the_settling_time_is_the_filters_step_response_and_the_rates_section(
        kind, cutoff_hz, order, stopband_db):
    kwargs = {"stopband_db": stopband_db} if stopband_db else {}
    settings = EstimatorSettings(filter=kind, cutoff_hz=cutoff_hz, order=order, **kwargs)
    delay = _delay(settings)
    assert settings.delay_s == pytest.approx(delay, rel=1e-4)
    value_s = _step_settling(kind, order, cutoff_hz, stopband_db)
    # the rate's first-order section of the delay's time constant: e^(-t / delay) = 0.01
    assert settings.settle_s == pytest.approx(value_s + delay * math.log(100.0), abs=2e-4)
    # the estimator's own filter, from a restart on 0 and then a unit step at 1 kHz: within
    # 1 % by the step response's settling time, and not within it at half of it
    lp = LowPass(settings)
    t = np.arange(0, round(value_s * 1e3) + 30) * 1_000_000
    values, _ = lp.update_run(t, np.r_[0.0, np.ones(t.size - 1)])
    assert np.all(np.abs(1.0 - values[round(value_s * 1e3) + 2:]) < 0.01)
    assert np.any(np.abs(1.0 - values[round(value_s * 500):round(value_s * 1e3) - 2]) > 0.01)


def test_an_explicit_settle_time_overrides_the_derived_one():
    assert EstimatorSettings(settle_time=2.5).settle_s == 2.5
    assert EstimatorSettings().settle_s == pytest.approx(0.642, abs=1e-3)


def _feed(est: OperatingPointEstimator, stamps: range | list[int], channels=CHANNELS[:7],
          noise: np.random.Generator | None = None) -> None:
    for t in stamps:
        for c in channels:
            x = OP[c] * (1.0 + (0.0 if noise is None else 0.01 * noise.standard_normal()))
            assert est.update(c, t, x)


def test_the_session_start_is_settling_until_the_settling_time_has_passed():
    est = OperatingPointEstimator()
    settle_ns = round(est.settings.settle_s * S)
    _feed(est, range(T0, T0 + 2 * S, STEP_NS))
    early = est.estimate(T0 + settle_ns - STEP_NS, None)
    assert early.op is not None
    assert early.settling.endswith("started: its filters need 0.64 s of data to settle")
    assert est.estimate(T0 + settle_ns).settling == ""
    assert est.gap_restarts == 0


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gap_at=st.integers(20, 150), gap_s=st.floats(0.02, 4.0),
       silent=st.sampled_from([CHANNELS[:7], ("fz",), ("speed", "roll"), ("swingarm_angle",)]),
       seed=st.integers(0, 2**16))
def test_a_gap_longer_than_the_settling_time_restarts_the_silent_channels_alone(
        gap_at, gap_s, silent, seed):
    rng = np.random.default_rng(seed)
    est = OperatingPointEstimator()
    settle_ns = round(est.settings.settle_s * S)
    gap_ns = round(gap_s * S) // STEP_NS * STEP_NS + STEP_NS  # the step from the last sample
    start = T0 + gap_at * STEP_NS  # the gap's last sample
    resume = start + gap_ns
    end = resume + 2 * S
    others = [c for c in CHANNELS[:7] if c not in silent]
    for t in range(T0, end, STEP_NS):
        _feed(est, [t], others if start < t < resume else CHANNELS[:7], rng)
    restarted = gap_ns > settle_ns
    assert est.gap_restarts == (len(silent) if restarted else 0)
    for c in others:  # the channels that kept talking were never restarted
        assert est.held()[c][2] == end - STEP_NS
    after = est.estimate(resume + settle_ns - STEP_NS)
    assert est.estimate(resume + settle_ns).settling == ""
    if not restarted:
        assert after.settling == ""
        return
    assert f"restarted after a {gap_ns / S:.3f} s gap" in after.settling
    assert after.settling.split()[0] in silent
    assert est.last_reset.split(":")[0] in silent
    # a restart forgets the time before the gap: each restarted channel is now a fresh
    # filter of the samples since, bit for bit (the same noise draws, in the same order)
    fresh = OperatingPointEstimator()
    rng = np.random.default_rng(seed)
    for t in range(T0, end, STEP_NS):
        for c in others if start < t < resume else CHANNELS[:7]:
            x = OP[c] * (1.0 + 0.01 * rng.standard_normal())
            if c in silent and t >= resume:
                assert fresh.update(c, t, x)
    for c in silent:
        assert est.held()[c] == fresh.held()[c]


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(gaps=st.lists(st.tuples(st.integers(5, 300), st.integers(1, 300)), max_size=4),
       piece=st.integers(1, 200))
def test_runs_fed_in_bulk_give_what_sample_by_sample_gives_across_gaps(gaps, piece):
    """The bag analysis's run path: takes_run refuses a run with a gap in it (or before it),
    and the caller then feeds that run sample by sample, with the same outcome."""
    stamps, t = [], T0
    for length, gap_steps in [*gaps, (200, 0)]:
        stamps += [t + k * STEP_NS for k in range(length)]
        t = stamps[-1] + gap_steps * STEP_NS
    stamps_a = np.array(stamps, dtype=np.int64)
    rng = np.random.default_rng(len(stamps))
    values = {c: OP[c] * (1.0 + 0.01 * rng.standard_normal(stamps_a.size)) for c in CHANNELS[:7]}
    one, bulk = OperatingPointEstimator(), OperatingPointEstimator()
    for k in range(stamps_a.size):
        for c in CHANNELS[:7]:
            one.update(c, int(stamps_a[k]), float(values[c][k]))
    refused = 0
    for a in range(0, stamps_a.size, piece):
        run = slice(a, a + piece)
        for c in CHANNELS[:7]:
            if bulk.takes_run(c, stamps_a[run], values[c][run]):
                bulk.update_run(c, stamps_a[run], values[c][run])
            else:
                refused += 1
                for k in range(a, min(a + piece, stamps_a.size)):
                    bulk.update(c, int(stamps_a[k]), float(values[c][k]))
    assert bulk.held() == one.held()
    assert bulk.gap_restarts == one.gap_restarts
    settle_ns = one._settle_ns
    long_gaps = int(np.count_nonzero(np.diff(stamps_a) > settle_ns))
    assert one.gap_restarts == 7 * long_gaps
    assert refused >= (7 if long_gaps else 0)
    for t_ns in stamps_a[::37].tolist():
        assert bulk.estimate(t_ns) == one.estimate(t_ns)


def test_time_jumping_forward_in_the_stamps_is_a_gap():
    est = OperatingPointEstimator()
    _feed(est, range(T0, T0 + 2 * S, STEP_NS))
    jump = T0 + 2 * S + 5 * S
    _feed(est, range(jump, jump + S, STEP_NS))
    assert est.gap_restarts == 7
    assert est.resets == 0  # not time going back
    assert "no sample for 5.010 s" in est.last_reset
    assert "restarted after a 5.010 s gap" in est.estimate(jump + S // 2).settling
    assert est.estimate(jump + S).settling == ""


def test_time_going_back_says_so_while_settling():
    est = OperatingPointEstimator()
    _feed(est, range(T0 + 5 * S, T0 + 7 * S, STEP_NS))
    _feed(est, range(T0, T0 + S // 2, STEP_NS))
    assert est.resets == 1
    assert "restarted: time went back" in est.estimate(T0 + S // 2).settling


def test_a_settling_estimate_is_a_settling_cycle_with_no_figures(params, region):
    op = region.points[-1]
    analyzer = OnlineAnalyzer(params)
    why = "fz restarted after a 1.460 s gap: its filters need 0.64 s of data to settle"
    base = {"op": op, "ages": dict.fromkeys(REQUIRED_CHANNELS, 0.0), "quasistatic": True,
            "fastest": None, "relative_change": 0.0}
    result = analyzer.cycle(Estimate(**base, settling=why))
    assert "settling" in STATUSES
    assert (result.status, result.reason) == ("settling", why)
    assert not result.analysed
    assert math.isnan(result.speed_margin)
    assert math.isnan(result.real_part)
    assert analyzer.cycle(Estimate(**base)).analysed  # the same point, settled
