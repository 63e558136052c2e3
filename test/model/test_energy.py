"""Energy flow, eq (24), against the paper's section 3.3 findings."""

import math

import numpy as np
import pytest

from chatter_monitor.model import analyse
from chatter_monitor.model.critical_speed import critical_speed
from chatter_monitor.model.energy import driveline_energy_flow


@pytest.fixture(scope="module")
def boundary(params, region):
    """The region's middle point moved to its critical speed: the stability boundary."""
    op = region.points[5]
    return analyse(op.replace(speed=critical_speed(op, params).speed), params)


def test_longitudinal_force_feeds_the_mode_at_the_boundary(boundary, params):
    flow = driveline_energy_flow(boundary, params)
    assert abs(flow.phase_x_deg) < 90.0
    assert flow.power_x > 0.0


def test_lateral_force_is_near_quadrature_and_negligible(boundary, params):
    # the paper: 90.8 deg, "an insignificant energy dissipation"
    flow = driveline_energy_flow(boundary, params)
    assert 88.0 < abs(flow.phase_y_deg) < 92.0
    assert abs(math.cos(math.radians(flow.phase_y_deg))) < 0.05


def test_slip_part_dissipates_and_load_part_carries_the_instability(boundary, params):
    flow = driveline_energy_flow(boundary, params)
    assert abs(flow.phase_x_slip_deg) > 170.0  # the paper: 180 deg
    assert abs(flow.phase_x_load_deg) < 90.0


def test_energy_balance_matches_the_growth_rate_sign(params, region):
    # the mean power of the tyre forces minus the damper's dissipation has the sign of the
    # real part: a check that the phases are taken along the right mode
    for op in (region.points[0], region.points[-1]):
        report = analyse(op, params)
        lm = report.linear
        values, vectors = np.linalg.eig(lm.A)
        lam = report.modes.driveline.eigenvalue
        x = vectors[:, int(np.argmin(np.abs(values - lam)))]
        qd = x[3:]
        # d/dt (q'^H M q' + q^H K_sym q) / 2 = -Re(q'^H C q') - Re(q'^H K_asym q), and
        # along a mode it is 2 Re(lambda) times the (positive) energy
        k_asym = 0.5 * (lm.K - lm.K.T)
        power = -np.real(np.conj(qd) @ lm.C @ qd) - np.real(np.conj(qd) @ k_asym @ x[:3])
        assert np.sign(power) == np.sign(report.modes.driveline.real_part)
