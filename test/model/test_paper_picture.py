"""The paper's picture (section 3.2, Fig 5) with the reference set."""

import math

import pytest

from chatter_monitor.model import OperatingPoint, analyse


def test_bounce_is_a_low_frequency_roll_mode(region_reports):
    for report in region_reports:
        bounce = report.modes.bounce
        assert bounce.frequency_hz < 5.0
        assert max(bounce.magnitudes, key=bounce.magnitudes.get) == "phi"
        assert bounce.real_part < 0.0


def test_bounce_gains_swingarm_motion_as_the_region_goes_on(region_reports):
    # Fig 5b: "an increased presence of swingarm angle as the manoeuvre progresses"
    shares = [r.modes.bounce.magnitudes["alpha"] for r in region_reports]
    assert shares == sorted(shares)
    assert shares[-1] > 2 * shares[0]


def test_rear_hop_is_14_to_17_hz_and_swingarm_dominated(region_reports):
    for report in region_reports:
        hop = report.modes.rear_hop
        assert 14.0 <= hop.frequency_hz <= 17.0
        assert max(hop.magnitudes, key=hop.magnitudes.get) == "alpha"
        assert hop.real_part < 0.0


def test_driveline_is_17_to_22_hz_and_wheel_spin_dominated(region_reports):
    for report in region_reports:
        drive = report.modes.driveline
        assert 17.0 <= drive.frequency_hz <= 22.0
        assert max(drive.magnitudes, key=drive.magnitudes.get) == "theta"
        # "a small contribution from the swingarm oscillations", little roll
        assert 0.02 < drive.magnitudes["alpha"] < 0.3
        assert drive.magnitudes["phi"] < 0.05


def test_driveline_starts_stable_and_turns_unstable_inside_the_region(region_reports):
    real_parts = [r.modes.driveline.real_part for r in region_reports]
    assert real_parts[0] < 0.0 < real_parts[-1]
    crossings = [i for i in range(1, len(real_parts))
                 if (real_parts[i - 1] < 0.0) != (real_parts[i] < 0.0)]
    assert len(crossings) == 1
    assert 1 < crossings[0] < len(real_parts) - 1  # inside, not at an end
    assert [r.stable for r in region_reports] == [x < 0.0 for x in real_parts]


@pytest.mark.parametrize(("speed", "roll_deg", "fz", "fx_share"), [
    (40.0, 0.0, -1200.0, 0.6),    # straight, hard on the rear brake's share of the load
    (60.0, 0.0, -1500.0, 0.3),
    (30.0, 20.0, -1100.0, 0.4),   # leaned
    (70.0, 8.0, -2000.0, 0.2),
])
def test_heavily_loaded_rear_is_stable(params, speed, roll_deg, fz, fx_share):
    roll = math.radians(roll_deg)
    op = OperatingPoint(speed=speed, roll=roll, fx=fx_share * fz, fy=-fz * math.tan(roll), fz=fz)
    report = analyse(op, params)
    assert report.stable
    assert report.modes.driveline.damping_ratio > 0.01
