"""The observed-mode estimator on the linear model's own response: its oracle."""

import dataclasses
import itertools
import math

import numpy as np
import pytest

from chatter_monitor.model import OperatingPoint
from chatter_monitor.observed_mode import (
    DrivelineModeEstimator,
    ModeEstimatorSettings,
    ObservedMode,
)
from validation.linear_oracle import simulate_linear

# the middle of the reference braking region (config/reference_braking_region.yaml)
MID_REGION = OperatingPoint(speed=66.6667, roll=0.296706, swingarm_angle=0.217293, fx=-36.0,
                            fy=40.968, fz=-134.0)
SEED = 20261222


@pytest.fixture(scope="module")
def stable_run(params):
    p = dataclasses.replace(params, c_s=1000.0)
    return simulate_linear(MID_REGION, p, 8.5, SEED)


@pytest.fixture(scope="module")
def growing_run(params):
    p = dataclasses.replace(params, c_s=250.0)
    return simulate_linear(MID_REGION, p, 4.5, SEED + 1)


def fed(run, settings=None):
    est = DrivelineModeEstimator(settings)
    for c, v in run.channels.items():
        est.add_run(c, run.stamps_ns, v)
    return est


def estimates_fed_in_pieces(run, cuts, one_sample=False):
    """Fed in the pieces ``cuts`` makes, estimated as a node would at each 0.1 s cycle."""
    t = run.stamps_ns
    cycles = np.flatnonzero(np.diff(t // 10**8)) + 1  # the first sample of each 0.1 s
    edges = sorted({0, t.size, *cuts, *cycles.tolist()})
    est, out = DrivelineModeEstimator(), []
    for a, b in itertools.pairwise(edges):
        for c, v in run.channels.items():
            if one_sample:
                assert b == a + 1
                est.add_sample(c, int(t[a]), float(v[a]))
            else:
                est.add_run(c, t[a:b], v[a:b])
        if b in set(cycles.tolist()):
            out.append(est.estimate(int(t[b]) - 1))
    return out


def test_the_estimate_does_not_depend_on_how_the_samples_were_split(stable_run):
    rng = np.random.default_rng(SEED)
    n = stable_run.stamps_ns.size
    by_cycle = estimates_fed_in_pieces(stable_run, [])
    assert sum(m.usable for m in by_cycle) > 40
    assert estimates_fed_in_pieces(stable_run, range(n)) == by_cycle  # bit for bit
    assert estimates_fed_in_pieces(stable_run, range(n), one_sample=True) == by_cycle
    assert estimates_fed_in_pieces(stable_run, rng.integers(0, n, 200).tolist()) == by_cycle


def test_a_stable_driveline_is_found_within_its_standard_errors(stable_run):
    est = fed(stable_run)
    m = est.estimate(int(stable_run.stamps_ns[-1]))
    assert m.usable, m.status
    assert abs(m.frequency_hz - stable_run.frequency_hz) < 3.0 * m.frequency_hz_se
    assert abs(m.damping_ratio - stable_run.damping_ratio) < 3.0 * m.damping_ratio_se
    assert abs(m.frequency_hz - stable_run.frequency_hz) < 0.1
    assert 0.0 < m.frequency_hz_se < 0.15  # Au's law: 0.08 Hz for a 4 s window
    assert m.damping_ratio > 0.0
    assert m.real_part == pytest.approx(-m.damping_ratio * 2 * math.pi * m.frequency_hz
                                        / math.sqrt(1 - m.damping_ratio**2), rel=1e-9)
    # the wheel speed rings at ~0.08 rad/s RMS, most of it the driveline's
    assert 0.03 < m.amplitude < 0.2


def test_a_growing_mode_gives_a_negative_damping_ratio(growing_run):
    est = fed(growing_run)
    m = est.estimate(int(growing_run.stamps_ns[-1]))
    assert m.usable, m.status
    assert growing_run.damping_ratio < 0.0
    assert m.damping_ratio < -3.0 * m.damping_ratio_se
    assert m.real_part == pytest.approx(growing_run.eigenvalue.real, abs=0.3)
    assert m.frequency_hz == pytest.approx(growing_run.frequency_hz, abs=0.1)


def test_the_fit_is_redone_only_at_update_instants(stable_run):
    est = fed(stable_run)
    period = round(1e9 / est.settings.update_hz)
    t = int(stable_run.stamps_ns[-1]) // period * period
    first = est.estimate(t + 1)
    fits = est.fits
    assert est.estimate(t + period - 1) is first
    assert est.fits == fits
    later = est.estimate(t + period)
    assert est.fits == fits + 1
    margin = 20_000_000  # arrival_margin_s
    assert later.window_end_ns == t + period - margin
    assert first.window_end_ns == t - margin


def test_time_going_back_forgets_the_samples(stable_run):
    est = fed(stable_run)
    period = round(1e9 / est.settings.update_hz)
    t = int(stable_run.stamps_ns[-1])
    assert est.estimate(t).usable
    back = est.estimate(t - 10**9)  # a replay looping: the samples are another pass's
    assert back.status == "no wheel_speed samples"
    assert back.window_end_ns == (t - 10**9) // period * period - 20_000_000


def test_samples_stamped_after_the_window_do_not_change_it(stable_run):
    """The bag analysis feeds a block of samples before the cycles inside it."""
    t = stable_run.stamps_ns
    now = int(t[3000])
    early = DrivelineModeEstimator()
    for c, v in stable_run.channels.items():
        early.add_run(c, t[:2800], v[:2800])  # fills the first buffer: room is made later
        early.add_run(c, t[2800:], v[2800:])  # a block of 2.8 s, fed before its cycles
    on_time = DrivelineModeEstimator()
    for c, v in stable_run.channels.items():
        on_time.add_run(c, t[t <= now], v[t <= now])
    assert early.estimate(now) == on_time.estimate(now)
    assert early.estimate(now).usable


def test_a_window_not_full_says_how_much_it_has(stable_run):
    est = DrivelineModeEstimator()
    cut = 600  # 1.2 s at 500 Hz
    for c, v in stable_run.channels.items():
        est.add_run(c, stable_run.stamps_ns[:cut], v[:cut])
    m = est.estimate(int(stable_run.stamps_ns[cut - 1]) + 1)
    assert not m.usable
    assert m.status.startswith("window not full (1.")
    assert m.status.endswith("of 4.0 s)")
    assert math.isnan(m.frequency_hz)
    assert math.isnan(m.damping_ratio_se)


def test_without_wheel_speed_there_is_no_estimate(stable_run):
    est = DrivelineModeEstimator()
    for c, v in stable_run.channels.items():
        if c != "wheel_speed":
            est.add_run(c, stable_run.stamps_ns, v)
    assert est.estimate(int(stable_run.stamps_ns[-1])).status == "no wheel_speed samples"


def test_the_other_channels_are_optional(stable_run):
    est = DrivelineModeEstimator()
    est.add_run("wheel_speed", stable_run.stamps_ns, stable_run.channels["wheel_speed"])
    m = est.estimate(int(stable_run.stamps_ns[-1]))
    assert m.usable, m.status
    assert abs(m.frequency_hz - stable_run.frequency_hz) < 4.0 * m.frequency_hz_se


def with_gap(run, channel):
    est = DrivelineModeEstimator()
    t = run.stamps_ns
    keep = (t < t[-1] - 2 * 10**9) | (t > t[-1] - 17 * 10**8)  # 0.3 s missing
    for c, v in run.channels.items():
        if c == channel:
            est.add_run(c, t[keep], v[keep])
        else:
            est.add_run(c, t, v)
    return est.estimate(int(t[-1]))


def test_a_gap_in_the_wheel_speed_makes_the_window_unusable(stable_run):
    m = with_gap(stable_run, "wheel_speed")
    assert m.status.startswith("a 0.3")
    assert m.status.endswith("s gap in the wheel_speed samples")


def test_a_gap_in_another_channel_leaves_it_out_of_the_fit(stable_run):
    m = with_gap(stable_run, "fz")
    assert m.usable, m.status
    est = DrivelineModeEstimator(ModeEstimatorSettings(channels=("wheel_speed",
                                                                 "swingarm_angle")))
    for c, v in stable_run.channels.items():
        est.add_run(c, stable_run.stamps_ns, v)
    assert est.estimate(int(stable_run.stamps_ns[-1])) == m  # what the other two give


def test_a_band_without_the_mode_says_so(stable_run):
    est = fed(stable_run, ModeEstimatorSettings(band_hz=(30.0, 31.0)))
    assert est.estimate(int(stable_run.stamps_ns[-1])).status == "no mode in 30-31 Hz"


def test_bad_samples_are_dropped_and_counted_the_good_kept(stable_run):
    t, v = stable_run.stamps_ns, stable_run.channels["wheel_speed"].copy()
    clean = DrivelineModeEstimator()
    clean.add_run("wheel_speed", t, v)
    est = DrivelineModeEstimator()
    bad = v.copy()
    bad[100] = math.nan
    est.add_run("wheel_speed", t[:1000], bad[:1000])
    est.add_run("wheel_speed", t[990:995], v[990:995])  # already seen: out of order
    est.add_sample("wheel_speed", int(t[999]), float(v[999]))  # a duplicate
    est.add_sample("wheel_speed", int(t[2000]), math.inf)  # not finite
    est.add_run("wheel_speed", t[1000:], v[1000:])
    est.add_run("no_such_channel", t, v)  # not used: ignored
    assert est.dropped == 8
    now = int(t[-1])
    assert est.estimate(now) == clean.estimate(now)  # the NaN is long out of the window


def test_stamps_and_values_of_different_lengths_are_an_error():
    est = DrivelineModeEstimator()
    with pytest.raises(ValueError, match=r"add_run\('fz'\): 3 stamps but 2 values"):
        est.add_run("fz", np.arange(3, dtype=np.int64), np.zeros(2))


def test_reset_forgets_the_samples(stable_run):
    est = fed(stable_run)
    assert est.estimate(int(stable_run.stamps_ns[-1])).usable
    est.reset()
    assert est.estimate(int(stable_run.stamps_ns[-1])).status.startswith("no wheel_speed")


def test_unusable_is_all_nan():
    m = ObservedMode.unusable("fit ill-conditioned", 5)
    assert not m.usable
    assert m.window_end_ns == 5
    assert all(math.isnan(x) for x in (m.frequency_hz, m.frequency_hz_se, m.damping_ratio,
                                       m.damping_ratio_se, m.real_part, m.real_part_se,
                                       m.amplitude))


def test_settings_out_of_range_are_refused_by_name():
    with pytest.raises(ValueError, match="band_hz"):
        ModeEstimatorSettings(band_hz=(22.0, 17.0))
    with pytest.raises(ValueError, match="ar_order"):
        ModeEstimatorSettings(ar_order=1)


def test_settings_from_lists_are_tuples():
    s = ModeEstimatorSettings(band_hz=[17, 22], channels=["wheel_speed"])
    assert s.band_hz == (17.0, 22.0)
    assert s.channels == ("wheel_speed",)
    assert s == ModeEstimatorSettings(channels=("wheel_speed",))
