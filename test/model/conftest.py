"""Shared fixtures of the physics-core tests: the reference parameters and region."""

from __future__ import annotations

import pytest

from chatter_monitor.model import (
    MotorcycleParameters,
    OperatingPoint,
    PointReport,
    analyse_sequence,
    load_parameters,
    load_region,
    reference_parameters_path,
    reference_region_path,
)
from chatter_monitor.model.region import Region

EXTRA_POINTS = [
    # straight braking, heavily loaded rear
    OperatingPoint(speed=40.0, roll=0.0, fx=-900.0, fy=0.0, fz=-1500.0),
    # drive out of a left-hand corner: chain drive branch, swingarm from eq (19)
    OperatingPoint(speed=30.0, roll=-0.6, fx=600.0, fy=-900.0, fz=-1400.0, yaw_rate=-0.2),
    # with a rear brake moment and a measured lateral speed
    OperatingPoint(speed=55.0, roll=0.2, swingarm_angle=0.2, fx=-300.0, fy=100.0, fz=-700.0,
                   brake_moment=40.0, lateral_speed=0.3),
]


@pytest.fixture(scope="session")
def extra_points() -> list[OperatingPoint]:
    """Operating points off the reference region, for checks that must hold everywhere."""
    return EXTRA_POINTS


@pytest.fixture(scope="session")
def params() -> MotorcycleParameters:
    return load_parameters(reference_parameters_path())


@pytest.fixture(scope="session")
def region() -> Region:
    return load_region(reference_region_path())


@pytest.fixture(scope="session")
def region_reports(params: MotorcycleParameters, region: Region) -> list[PointReport]:
    return analyse_sequence(region.points, params)
