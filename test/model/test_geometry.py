import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from chatter_monitor.model import geometry

H = 1e-30


@pytest.mark.parametrize("alpha", [0.05, 0.2, 0.3])
@pytest.mark.parametrize("delta", [1.0, -1.0])
def test_chain_length_derivatives_are_the_levers_of_eqs_1_and_2(params, alpha, delta):
    # with theta relative to the rolling frame, dl_c/dalpha = l_sa sin(psi)
    # and dl_c/dtheta = delta r_c, exactly; eqs (1) and (2) use these levers
    dl_da = np.imag(geometry.chain_length(alpha + 1j * H, 0.0, delta, params)) / H
    dl_dt = np.imag(geometry.chain_length(alpha, 1j * H, delta, params)) / H
    psi = geometry.chain_angle(alpha, delta, params)
    assert_allclose(dl_da, params.l_sa * math.sin(psi), rtol=1e-12)
    assert_allclose(dl_dt, delta * params.r_c, rtol=1e-15)


def test_sprocket_distance_matches_coordinates(params):
    # eq (10) against explicit coordinates: axle behind and below S, sprocket ahead and above
    alpha = 0.22
    axle = params.l_sa * np.array([-math.cos(alpha), -math.sin(alpha)])
    sprocket = params.l_p * np.array([math.cos(params.beta_p), math.sin(params.beta_p)])
    d = np.linalg.norm(axle - sprocket)
    assert_allclose(geometry.sprocket_distance_sq(alpha, params), d**2, rtol=1e-14)


def test_chain_angle_is_a_few_degrees_in_the_region(params):
    # psi about 4 deg in braking; the paper's frozen sigma is 0.23
    psi = [math.degrees(geometry.chain_angle(a, 1.0, params)) for a in (0.185, 0.25)]
    assert all(3.0 < x < 6.0 for x in psi)


@pytest.mark.parametrize(("fz", "phi"), [(-134.0, 0.3), (-1500.0, 0.0), (-400.0, -0.6)])
def test_eq_19_inverts_eqs_6_and_11(params, fz, phi):
    z_f = float(geometry.roll_joint_height(phi, params))
    alpha0 = geometry.swingarm_angle_from_load(fz, phi, z_f, params)
    z = geometry.penetration(alpha0, phi, z_f, params)
    assert_allclose(-params.k_z * z, fz, rtol=1e-12)  # eq (11)


def test_radii_at_zero_camber_reduce_to_the_flat_tyre(params):
    z = 0.004
    assert_allclose(geometry.loaded_radius(z, 0.0, params), params.R_r - z, rtol=1e-15)
    assert_allclose(geometry.rolling_radius(z, 0.0, params), params.R_r - params.eta * z,
                    rtol=1e-15)


@pytest.mark.parametrize("phi", [0.0, 0.3, 0.8])
def test_rolling_radius_lies_between_loaded_and_free_radius(params, phi):
    z = 0.003
    r_c = geometry.loaded_radius(z, phi, params)
    r_r = geometry.rolling_radius(z, phi, params)
    r_free = geometry.loaded_radius(0.0, phi, params)
    assert r_c <= r_r <= r_free


def test_inconsistent_load_and_height_is_a_clear_error(params):
    from chatter_monitor.model import OperatingPointError

    with pytest.raises(OperatingPointError, match="eq \\(19\\)"):
        geometry.swingarm_angle_from_load(-134.0, 0.2, 5.0, params)
