import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from chatter_monitor.model import (
    EquilibriumError,
    OperatingPointError,
    geometry,
    solve_equilibrium,
)
from chatter_monitor.model.equations import contact_forces, generalised_forces
from chatter_monitor.model.equilibrium import inconsistent_measurements


def _all_points(region, extra):
    return [*region.points, *extra]


def test_nonlinear_equations_balance_at_the_equilibrium(params, region, extra_points):
    for op in _all_points(region, extra_points):
        eq = solve_equilibrium(op, params)
        sources = generalised_forces((eq.alpha0, 0.0, eq.phi0), (0.0, 0.0, 0.0), eq.inputs,
                                     params)
        scale = max(float(np.max(np.abs(s))) for s in sources)
        # eqs (1)-(3) with zero velocities and accelerations: the residual is rounding and
        # the tyre inverse's tolerance, against terms of size `scale`
        assert np.max(np.abs(sources.total())) <= 1e-9 * scale + 1e-7, op


def test_kinematic_slips_reproduce_the_measured_forces(params, region, extra_points):
    for op in _all_points(region, extra_points):
        eq = solve_equilibrium(op, params)
        fx, fy, fz = contact_forces((eq.alpha0, 0.0, eq.phi0), (0.0, 0.0, 0.0), eq.inputs,
                                    params)
        assert_allclose([fx, fy, fz], [op.fx, op.fy, op.fz], rtol=1e-9, atol=1e-6)


def test_chain_stretch_is_eq_20_under_engine_braking(params, region):
    for op in region.points:
        eq = solve_equilibrium(op, params)
        assert eq.inputs.delta == 1.0
        assert_allclose(eq.chain_stretch, eq.R_c0 * abs(op.fx) / (params.k_c * params.r_c),
                        rtol=1e-12)  # eq (20)


def test_drive_loads_the_other_branch_and_the_chain_stays_taut(params, extra_points):
    eq = solve_equilibrium(extra_points[1], params)
    assert eq.inputs.delta == -1.0
    assert eq.chain_stretch > 0.0


def test_missing_swingarm_angle_comes_from_the_load_by_eq_19(params, extra_points):
    op = extra_points[1]
    eq = solve_equilibrium(op, params)
    assert eq.inputs.z_f == pytest.approx(float(geometry.roll_joint_height(op.roll, params)))
    z = geometry.penetration(eq.alpha0, op.roll, eq.inputs.z_f, params)
    assert_allclose(-params.k_z * z, op.fz, rtol=1e-12)


def test_steady_turn_yaw_rate_is_the_default(params, region):
    op = region.points[-1]
    eq = solve_equilibrium(op, params)
    assert_allclose(eq.inputs.Omega_fz, params.g * math.tan(op.roll) / op.speed, rtol=1e-15)


def test_measured_wheel_speed_that_disagrees_is_reported(params, region):
    eq = solve_equilibrium(region.points[0], params)
    agreeing = solve_equilibrium(region.points[0].replace(wheel_speed=eq.omega0), params)
    assert inconsistent_measurements(agreeing) == {}
    off = solve_equilibrium(region.points[0].replace(wheel_speed=1.1 * eq.omega0), params)
    assert inconsistent_measurements(off) == {"wheel_speed": pytest.approx(0.1)}


@pytest.mark.parametrize(("change", "field"), [
    ({"fz": 10.0}, "fz"),
    ({"speed": -3.0}, "speed"),
    ({"roll": 1.3}, "roll"),
    ({"fx": math.nan}, "fx"),
])
def test_invalid_operating_point_names_the_field(params, region, change, field):
    with pytest.raises(OperatingPointError, match=f"'{field}'"):
        solve_equilibrium(region.points[0].replace(**change), params)


def test_force_beyond_the_tyre_grip_is_an_equilibrium_error(params, region):
    with pytest.raises(EquilibriumError, match="grip"):
        solve_equilibrium(region.points[0].replace(fx=-400.0), params)
