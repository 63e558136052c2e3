import itertools

import pytest

from chatter_monitor.model import OperatingPoint, analyse
from chatter_monitor.model.critical_speed import Crossing, critical_speed, driveline_real_part


def test_driveline_is_neutral_at_the_critical_speed(params, region):
    for op in (region.points[0], region.points[5], region.points[-1]):
        result = critical_speed(op, params)
        assert result.crossing is Crossing.FOUND
        assert abs(driveline_real_part(op, params, result.speed)) < 1e-3
        # stable just below, unstable just above
        assert driveline_real_part(op, params, result.speed - 1.0) < 0.0
        assert driveline_real_part(op, params, result.speed + 1.0) > 0.0


def test_speed_margin_sign_matches_the_verdict(params, region):
    for op in region.points:
        result = critical_speed(op, params)
        stable = analyse(op, params).modes.driveline.real_part < 0.0
        assert result.speed_margin == pytest.approx(result.speed - op.speed)
        assert (result.speed_margin > 0.0) == stable


def test_critical_speed_falls_as_roll_rises_along_the_region(params, region):
    speeds = [critical_speed(op, params).speed for op in region.points]
    assert all(b < a for a, b in itertools.pairwise(speeds))


def test_no_crossing_in_range_is_reported_not_guessed(params):
    loaded = OperatingPoint(speed=40.0, roll=0.0, fx=-900.0, fy=0.0, fz=-1500.0)
    result = critical_speed(loaded, params)
    assert result.crossing is Crossing.STABLE_THROUGHOUT
    assert result.speed is None
    assert result.speed_margin is None


def test_unstable_throughout_a_narrow_range_is_reported(params, region):
    result = critical_speed(region.points[-1], params, speed_range=(60.0, 80.0))
    assert result.crossing is Crossing.UNSTABLE_THROUGHOUT
    assert result.speed is None


def test_bad_range_is_rejected(params, region):
    with pytest.raises(ValueError, match="speed range"):
        critical_speed(region.points[0], params, speed_range=(50.0, 10.0))
