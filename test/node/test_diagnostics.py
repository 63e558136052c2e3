"""The /diagnostics status: key-values with units, levels as bytes, rates on a given clock."""

from __future__ import annotations

import math
import re

import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus

from chatter_monitor.driveline_status import STATUS_NAME, RateMeter, driveline_key_values
from chatter_monitor.estimator import OperatingPointEstimator
from chatter_monitor.health import Level
from chatter_monitor.online import OnlineAnalyzer
from chatter_monitor.ros.node import diagnostic_array

UNIT = re.compile(r"\((Hz|-|1/s|m/s|probability|rad|rad/s|N|s)\)$")
DIMENSIONLESS = ("observed damping ratio", "observed damping ratio se")
"""the observed mode's keys as the node and the results bag share them: no unit to name"""


def settled_estimate(op, stamp_ns=10**9):
    est = OperatingPointEstimator()
    for channel in ("speed", "roll", "yaw_rate", "swingarm_angle", "fx", "fy", "fz"):
        est.update(channel, stamp_ns, getattr(op, channel))
    return est.estimate(stamp_ns + round(est.settings.settle_s * 1e9))  # past settling


def test_every_figure_and_the_operating_point_carry_their_unit(params, region):
    op = region.points[0].replace(yaw_rate=0.02)
    estimate = settled_estimate(op)
    result = OnlineAnalyzer(params).cycle(estimate)
    kv = dict(driveline_key_values(result, estimate, {"speed": 0.02, "roll": None},
                                   {"speed": 100.0, "roll": math.nan}))
    for key in ("driveline frequency (Hz)", "driveline damping ratio (-)",
                "driveline real part (1/s)", "critical speed (m/s)", "speed margin (m/s)",
                "chatter risk (probability)", "operating point speed (m/s)",
                "operating point roll (rad)", "operating point yaw rate (rad/s)",
                "operating point fz (N)", "speed input age (s)", "speed input rate (Hz)"):
        assert key in kv
    numeric = [k for k, v in kv.items() if v not in ("none", "never", "")
               and re.fullmatch(r"[-+0-9.e]+|nan|inf", v)]
    unitless = [k for k in numeric if not UNIT.search(k) and k not in DIMENSIONLESS]
    assert not unitless
    assert float(kv["driveline frequency (Hz)"]) == result.frequency_hz  # exact, repr
    assert kv["roll input age (s)"] == "never"
    assert kv["roll input rate (Hz)"] == "nan"
    assert kv["operating point wheel speed (rad/s)"] == "none"
    assert kv["cycle status"] == "ok"


def test_no_crossing_is_nan_with_the_search_result_beside_it(params, region):
    op = region.points[0]
    p = params.replace(c_s=2000.0)  # heavily damped: stable throughout the range
    estimate = settled_estimate(op.replace(yaw_rate=0.02))
    result = OnlineAnalyzer(p).cycle(estimate)
    kv = dict(driveline_key_values(result, estimate, {}, {}))
    assert kv["critical speed (m/s)"] == "nan"
    assert kv["critical speed search"] == "stable_throughout"


def test_before_the_first_cycle_everything_is_absent():
    kv = dict(driveline_key_values(None, None, {"speed": None}, {}))
    assert kv["cycle status"] == "no cycle yet"
    assert kv["driveline frequency (Hz)"] == "nan"
    assert kv["operating point speed (m/s)"] == "none"


@pytest.mark.parametrize("level", list(Level))
def test_the_array_has_one_named_status_at_the_level_byte(level):
    array = diagnostic_array(Time(sec=12, nanosec=5), level, "msg", "rear", [("a (s)", "1")])
    [status] = array.status
    assert status.name == STATUS_NAME == "chatter_monitor: driveline"
    assert status.level == bytes([level.value])
    assert status.level == {Level.OK: DiagnosticStatus.OK, Level.WARN: DiagnosticStatus.WARN,
                            Level.ERROR: DiagnosticStatus.ERROR,
                            Level.STALE: DiagnosticStatus.STALE}[level]
    assert (array.header.stamp.sec, array.header.stamp.nanosec) == (12, 5)
    assert status.hardware_id == "rear"
    assert [(kv.key, kv.value) for kv in status.values] == [("a (s)", "1")]


def test_rate_meter_counts_per_second_of_the_clock_it_is_given():
    meter = RateMeter()
    assert math.isnan(meter.update(0, 0))
    assert meter.update(50, 1_000_000_000) == pytest.approx(50.0)
    assert meter.update(60, 3_000_000_000) == pytest.approx(5.0)  # slow replay: per bag second
    assert meter.update(60, 3_000_000_000) == pytest.approx(5.0)  # no time: last rate kept
    assert math.isnan(meter.update(70, 1_000_000_000))  # time went back
    assert meter.update(80, 2_000_000_000) == pytest.approx(10.0)


def test_rate_meter_waits_for_a_full_window():
    meter = RateMeter(min_window_s=0.9)
    meter.update(0, 0)
    assert meter.update(20, 1_000_000_000) == pytest.approx(20.0)
    assert meter.update(22, 1_050_000_000) == pytest.approx(20.0)  # a sliver: kept open
    assert meter.update(40, 2_000_000_000) == pytest.approx(20.0)  # over the whole second
