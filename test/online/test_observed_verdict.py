"""The verdict's observed-mode rules: each fires and clears, holds, and has its hysteresis.

The observed mode is the estimator's own ObservedMode with figures chosen so that each rule
can be driven to its threshold and back.
"""

import functools
import math

import pytest

from chatter_monitor.health import DampingTrend, HealthMonitor, Level, Thresholds
from chatter_monitor.observed_mode import ObservedMode
from chatter_monitor.online import CycleResult

TIMEOUTS = {"speed": 0.5}
FRESH = {"speed": 0.01}
SECOND = 1_000_000_000
T = Thresholds()


Mode = functools.partial(
    ObservedMode, frequency_hz=18.7, frequency_hz_se=0.02, damping_ratio=0.02,
    damping_ratio_se=0.002, real_part=-2.35, real_part_se=0.25, amplitude=0.1, status="",
    window_end_ns=0)
"""An ObservedMode: a stable, lightly ringing driveline unless the keywords say otherwise."""


def _result(mode=None, real_part=-2.35, damping=0.02, analysed=True):
    if not analysed:
        return CycleResult("no_contact", "rear wheel unloaded", observed=mode)
    return CycleResult(status="ok", reason="", frequency_hz=18.7, damping_ratio=damping,
                       real_part=real_part, critical_speed=90.0, speed_margin=30.0,
                       chatter_risk=0.0, crossing="found", report=object(), observed=mode)


def _judge(monitor, k, mode=None, **model):
    """Cycle ``k`` at 10 Hz: the mode stamped with that instant."""
    t_ns = k * SECOND // 10
    if mode is not None and mode.window_end_ns is not None:
        mode = Mode(**{**mode.__dict__, "window_end_ns": t_ns})
    return monitor.update(_result(mode, **model), FRESH, TIMEOUTS, t_ns=t_ns)


def test_a_usable_well_damped_observation_agreeing_with_the_model_is_ok():
    assert _judge(HealthMonitor(), 1, Mode()) == (Level.OK, "driveline stable")


def test_significant_growth_is_chatter_observed_whatever_the_model_says():
    monitor = HealthMonitor()
    growing = Mode(damping_ratio=-4 * 0.002, real_part=0.94, amplitude=0.05)
    level, message = _judge(monitor, 1, growing, real_part=-0.6, damping=0.005)
    assert level is Level.ERROR
    assert message.startswith("chatter observed (growth 4.0 se below zero)")
    # the model cannot say (the wheel lifts off): the data still do
    level, message = _judge(monitor, 2, growing, analysed=False)
    assert (level, message.split(" (")[0]) == (Level.ERROR, "chatter observed")


def test_growth_within_its_standard_errors_is_not_chatter():
    mode = Mode(damping_ratio=-2 * 0.002, amplitude=0.05)
    level, message = _judge(HealthMonitor(), 1, mode)
    assert level is Level.WARN  # low damping, observed
    assert "chatter observed" not in message


def test_ringing_above_the_amplitude_threshold_with_any_growth_is_chatter():
    mode = Mode(damping_ratio=-0.0005, amplitude=T.observed_chatter_amplitude + 0.01)
    level, message = _judge(HealthMonitor(), 1, mode)
    assert level is Level.ERROR
    assert "ringing above" in message
    # ringing as strongly but decaying is not chatter
    decaying = Mode(damping_ratio=0.02, amplitude=T.observed_chatter_amplitude + 0.01)
    assert _judge(HealthMonitor(), 1, decaying)[0] is Level.OK


def test_chatter_is_held_while_the_limit_cycle_rings_and_clears_below_the_band():
    monitor = HealthMonitor()
    assert _judge(monitor, 1, Mode(damping_ratio=-0.01, amplitude=0.2))[0] is Level.ERROR
    # a limit cycle: the growth has stopped (damping ~ 0) but the ringing is strong
    cycle = Mode(damping_ratio=0.0001, amplitude=3.0, real_part=-0.01)
    for k in range(2, 40):
        level, message = _judge(monitor, k, cycle, real_part=-0.6)
        assert level is Level.ERROR
        assert "held while the ringing lasts" in message
    # inside the band below the threshold: still held
    inside = Mode(damping_ratio=0.0001,
                  amplitude=T.observed_chatter_amplitude - 0.5 * T.hysteresis_observed_amplitude)
    assert _judge(monitor, 40, inside)[0] is Level.ERROR
    below = Mode(damping_ratio=0.02,
                 amplitude=T.observed_chatter_amplitude - 2 * T.hysteresis_observed_amplitude)
    assert _judge(monitor, 41, below)[0] is Level.OK


def test_growth_hysteresis_keeps_the_error_until_the_growth_is_clearly_gone():
    monitor = HealthMonitor()
    se = 0.002
    assert _judge(monitor, 1, Mode(damping_ratio=-3.5 * se, amplitude=0.05))[0] is Level.ERROR
    held = -(T.observed_growth_sigma - 0.5 * T.hysteresis_observed_growth_sigma) * se
    assert _judge(monitor, 2, Mode(damping_ratio=held, amplitude=0.05))[0] is Level.ERROR
    gone = -(T.observed_growth_sigma - 1.5 * T.hysteresis_observed_growth_sigma) * se
    level, message = _judge(monitor, 3, Mode(damping_ratio=gone, amplitude=0.05))
    assert level is Level.WARN
    assert "chatter observed" not in message


def test_an_unusable_estimate_holds_chatter_for_a_trend_window_then_lets_it_go():
    monitor = HealthMonitor()
    assert _judge(monitor, 1, Mode(damping_ratio=-0.01, amplitude=2.0))[0] is Level.ERROR
    bad = Mode(status="fit ill-conditioned")
    level, message = _judge(monitor, 5, bad)
    assert level is Level.ERROR
    assert "fit ill-conditioned" in message
    later = 1 + round(10 * T.observed_trend_window_s) + 1
    assert _judge(monitor, later, bad)[0] is Level.OK


def test_low_observed_damping_warns_with_hysteresis():
    monitor = HealthMonitor()
    low = Mode(damping_ratio=T.observed_damping_warn - 0.0005)
    level, message = _judge(monitor, 1, low)
    assert level is Level.WARN
    assert message.startswith("driveline damping low (observed)")
    inside = Mode(damping_ratio=T.observed_damping_warn + 0.5 * T.hysteresis_observed_damping)
    assert _judge(monitor, 2, inside)[0] is Level.WARN
    above = Mode(damping_ratio=T.observed_damping_warn + 2 * T.hysteresis_observed_damping)
    assert _judge(monitor, 3, above)[0] is Level.OK


def test_a_damping_trend_reaching_zero_within_the_horizon_warns():
    monitor = HealthMonitor()
    # well above the WARN level, but falling by 0.01 per second: zero within 2 s of the end
    level = Level.OK
    for k in range(0, 31):
        zeta = 0.04 - 0.001 * k
        level, message = _judge(monitor, k, Mode(damping_ratio=zeta, damping_ratio_se=0.001))
    assert zeta > T.observed_damping_warn
    assert level is Level.WARN
    assert "trend reaches zero within 2 s" in message
    # flat again for a trend window: cleared
    for k in range(31, 31 + round(10 * T.observed_trend_window_s) + 1):
        level, _ = _judge(monitor, k, Mode(damping_ratio=0.02, damping_ratio_se=0.001))
    assert level is Level.OK


def test_a_steady_damping_ratio_has_no_trend_warning():
    monitor = HealthMonitor()
    for k in range(60):
        zeta = 0.012 + 0.001 * math.sin(k)  # scatter of its se, no trend
        assert _judge(monitor, k, Mode(damping_ratio=zeta, damping_ratio_se=0.001))[0] \
            is Level.OK


def test_the_trend_line_and_its_standard_error_are_the_weighted_fit():
    trend = DampingTrend()
    for k, zeta in enumerate((0.03, 0.02, 0.01)):
        trend.add(Mode(damping_ratio=zeta, damping_ratio_se=0.01, window_end_ns=k * SECOND),
                  10.0)
    # a repeated fit (same window end) is not a new point
    trend.add(Mode(damping_ratio=0.5, window_end_ns=2 * SECOND), 10.0)
    value, se = trend.projection(1.0, 1.0)
    assert value == pytest.approx(0.0, abs=1e-12)  # 0.03 - 0.01 t at t = 3
    # var = se^2 (1/n + (t - t_bar)^2 / sum (t - t_bar)^2) = 1e-4 (1/3 + 4/2)
    assert se == pytest.approx(0.01 * math.sqrt(1 / 3 + 2.0))


WINDOW = round(10 * T.observed_window_s)  # cycles at 10 Hz in an observed window


def _agreeing_window(monitor):
    """A window of cycles in which the model and the observation agree."""
    for k in range(1, WINDOW + 1):
        assert _judge(monitor, k, Mode())[0] is Level.OK
    return WINDOW + 1


def test_model_and_observation_apart_longer_than_the_time_warn_then_clear():
    monitor = HealthMonitor()
    k0 = _agreeing_window(monitor)
    # the model says -2.35 1/s, the data +0.15 +- 0.25: 10 se apart (the damping is the
    # observed one's, well above the WARN level and with a wide se: only the disagreement)
    apart = Mode(real_part=-2.35 + 10 * 0.25, damping_ratio=0.015, damping_ratio_se=0.01)
    steps = round(10 * T.disagreement_s)
    for k in range(k0, k0 + steps):
        assert _judge(monitor, k, apart)[0] is Level.OK  # not yet for long enough
    level, message = _judge(monitor, k0 + steps, apart)
    assert level is Level.WARN
    assert message.startswith("model disagrees with the data: real part")
    # within k - hysteresis se: cleared
    near = Mode(real_part=-2.35 + (T.disagreement_sigma - 1.5 * T.hysteresis_disagreement_sigma)
                * 0.25, damping_ratio=0.015, damping_ratio_se=0.01)
    assert _judge(monitor, k0 + steps + 1, near)[0] is Level.OK


def test_a_short_disagreement_does_not_warn():
    monitor = HealthMonitor()
    k0 = _agreeing_window(monitor)
    apart = Mode(frequency_hz=18.7 + 10 * 0.02)
    steps = round(10 * T.disagreement_s) - 1
    for k in range(k0, k0 + steps):
        assert _judge(monitor, k, apart)[0] is Level.OK
    assert _judge(monitor, k0 + steps, Mode())[0] is Level.OK
    for k in range(k0 + steps + 1, k0 + 2 * steps + 1):
        assert _judge(monitor, k, apart)[0] is Level.OK


def test_the_model_is_compared_over_the_observed_window_not_at_its_end():
    """A model real part falling by 1 1/s per second: the observation, the window's mean,
    is 2 1/s (8 se) off the model's latest figure, but agrees with its mean over the window."""
    monitor = HealthMonitor()
    half = T.observed_window_s / 2
    for k in range(1, 3 * WINDOW):
        t_s = k / 10
        model = -2.0 - 1.0 * t_s
        observed = Mode(real_part=-2.0 - 1.0 * (t_s - half), real_part_se=0.25)
        level, message = _judge(monitor, k, observed, real_part=model)
        assert level is Level.OK, (t_s, message)


def test_no_disagreement_before_the_model_covers_half_the_window():
    monitor = HealthMonitor()
    apart = Mode(real_part=+3.0, damping_ratio=0.015, damping_ratio_se=0.01)
    for k in range(1, WINDOW // 2):
        assert _judge(monitor, k, apart)[0] is Level.OK


def test_the_clock_going_back_forgets_the_observed_history():
    monitor = HealthMonitor()
    assert _judge(monitor, 100, Mode(damping_ratio=-0.01, amplitude=2.0))[0] is Level.ERROR
    assert _judge(monitor, 1, Mode())[0] is Level.OK


def test_faulty_and_stale_inputs_come_before_the_observed_verdict():
    monitor = HealthMonitor()
    chatter = _result(Mode(damping_ratio=-0.01, amplitude=2.0, window_end_ns=SECOND))
    assert monitor.update(chatter, {"speed": 2.0}, TIMEOUTS, t_ns=SECOND)[0] is Level.STALE
    assert monitor.update(chatter, FRESH, TIMEOUTS, faulty={"speed": "limits"},
                          t_ns=SECOND)[0] is Level.ERROR
    assert monitor.update(chatter, FRESH, TIMEOUTS, t_ns=SECOND)[1].startswith(
        "chatter observed")
