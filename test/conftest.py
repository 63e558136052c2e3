"""Shared pytest set-up: the ROS environment `make test` exports, and the model fixtures."""

import os
import sys

import pytest

from chatter_monitor.config_paths import reference_parameters_path, reference_region_path
from chatter_monitor.model import (
    MotorcycleParameters,
    OperatingPoint,
    PointReport,
    analyse_sequence,
    load_parameters,
    load_region,
)
from chatter_monitor.model.region import Region

# The venv is the ament prefix (see tools/install_ament_layout.py). Append rather than prepend
# so that an explicitly set AMENT_PREFIX_PATH (e.g. the Makefile's) keeps precedence.
_prefixes = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
if sys.prefix not in _prefixes:
    os.environ['AMENT_PREFIX_PATH'] = os.pathsep.join([*_prefixes, sys.prefix])

# Keep DDS discovery on loopback: nothing a test starts talks on the machine's network.
os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')


# The physics core's shared fixtures: the reference parameters and region.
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


@pytest.fixture
def labelled_grids(monkeypatch: pytest.MonkeyPatch) -> list[object]:
    """The points whose critical-speed search labelled its grid's eigen-analyses, in order.

    (``AnalysedPoint._real_parts``: what the clearly-stable shortcut spares.)
    """
    from chatter_monitor.model.point_analysis import AnalysedPoint

    seen: list[object] = []
    original = AnalysedPoint._real_parts

    def counting(self: AnalysedPoint, *args: object) -> object:
        seen.append(self)
        return original(self, *args)  # type: ignore[arg-type]

    monkeypatch.setattr(AnalysedPoint, "_real_parts", counting)
    return seen
