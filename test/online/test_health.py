import math

import pytest

from chatter_monitor.health import HealthMonitor, Level, Thresholds
from chatter_monitor.online import CycleResult

TIMEOUTS = {"speed": 0.5, "fz": 0.5}
FRESH = {"speed": 0.01, "fz": 0.02}


def _result(real_part=-1.0, damping=0.01, margin=30.0, risk=0.0, status="ok", reason=""):
    # any report object marks the cycle as analysed
    return CycleResult(status=status, reason=reason, frequency_hz=18.8, damping_ratio=damping,
                       real_part=real_part, critical_speed=90.0, speed_margin=margin,
                       chatter_risk=risk, crossing="found", report=object())


def test_levels_follow_the_driveline():
    monitor = HealthMonitor()
    assert monitor.update(_result(), FRESH, TIMEOUTS)[0] is Level.OK
    level, message = monitor.update(_result(real_part=0.3, damping=-0.002), FRESH, TIMEOUTS)
    assert level is Level.ERROR
    assert "unstable" in message


@pytest.mark.parametrize(("change", "word"), [
    ({"margin": 5.0}, "speed margin"),
    ({"damping": 0.002}, "damping"),
    ({"risk": 0.5}, "risk"),
    ({"status": "not_quasistatic", "reason": "roll changes fast"}, "roll changes fast"),
])
def test_each_warning_names_its_cause(change, word):
    level, message = HealthMonitor().update(_result(**change), FRESH, TIMEOUTS)
    assert level is Level.WARN
    assert word in message


def test_an_old_or_missing_input_is_stale_and_named():
    monitor = HealthMonitor()
    level, message = monitor.update(_result(), {"speed": 0.01, "fz": 0.8}, TIMEOUTS)
    assert level is Level.STALE
    assert "fz" in message
    assert "speed" not in message
    assert monitor.update(_result(), {"speed": None, "fz": 0.0}, TIMEOUTS)[0] is Level.STALE


def test_an_unanalysed_cycle_warns_with_its_reason():
    result = CycleResult("no_contact", "rear wheel unloaded")
    level, message = HealthMonitor().update(result, FRESH, TIMEOUTS)
    assert level is Level.WARN
    assert "no_contact" in message


def test_hysteresis_keeps_a_level_until_the_figure_clears_by_the_band():
    t = Thresholds()
    monitor = HealthMonitor(t)
    assert monitor.update(_result(real_part=0.01), FRESH, TIMEOUTS)[0] is Level.ERROR
    # back below the threshold but inside the band: still ERROR
    inside = -0.5 * t.hysteresis_real_part
    assert monitor.update(_result(real_part=inside), FRESH, TIMEOUTS)[0] is Level.ERROR
    cleared = -2.0 * t.hysteresis_real_part
    assert monitor.update(_result(real_part=cleared), FRESH, TIMEOUTS)[0] is Level.OK
    # the same for a WARN
    assert monitor.update(_result(margin=9.0), FRESH, TIMEOUTS)[0] is Level.WARN
    assert monitor.update(_result(margin=11.0), FRESH, TIMEOUTS)[0] is Level.WARN
    assert monitor.update(_result(margin=13.0), FRESH, TIMEOUTS)[0] is Level.OK


def test_no_critical_speed_in_range_is_no_margin_warning():
    result = _result(margin=math.nan)
    assert HealthMonitor().update(result, FRESH, TIMEOUTS)[0] is Level.OK
