"""Tests of the nonlinear simulator: the nonlinear check against the linear eigenvalues,
the limit cycle of unilateral contact, time-varying inputs and the oscillation fit."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from oracles import linearise

from chatter_monitor.model import (
    analyse,
)
from chatter_monitor.model.simulate import (
    STATE_NAMES,
    Constant,
    PiecewiseLinear,
    SimulationInputs,
    equilibrium_state,
    fit_oscillation,
    perturbed_state,
    simulate,
)

DT = 1e-3  # output sampling (s)


def _period(report) -> float:
    return 1.0 / report.modes.driveline.frequency_hz


# --------------------------------------------------------------------------- fixed point


def test_equilibrium_is_a_fixed_point_of_the_bilateral_nonlinear_model(params, region):
    eq = analyse(region.points[0], params).equilibrium
    x0 = equilibrium_state(eq)
    res = simulate(x0, (0.0, 1.0), SimulationInputs.constant(eq.inputs), params,
                   t_eval=np.arange(0.0, 1.0, DT), unilateral=False)
    drift = res.x - x0[:, None]
    assert_allclose(drift[:3], 0.0, atol=1e-12)  # rad
    assert_allclose(drift[3:], 0.0, atol=1e-10)  # rad/s
    # and it carries the operating point's ground forces
    op = region.points[0]
    assert_allclose(np.stack([res.fx, res.fy, res.fz]),
                    np.broadcast_to([[op.fx], [op.fy], [op.fz]], res.x[:3].shape), rtol=1e-9)


# --------------------------------------------------------------------------- nonlinear check


@pytest.mark.parametrize(("index", "stable"), [(0, True), (-1, False)],
                         ids=["first_point_stable", "last_point_unstable"])
def test_small_oscillation_matches_the_linear_driveline_eigenvalue(params, region, index,
                                                                   stable):
    report = analyse(region.points[index], params)
    eigenvalue = report.modes.driveline.eigenvalue
    assert (eigenvalue.real < 0.0) is stable
    eq = report.equilibrium
    t_end = 2.0
    # 1 mrad/s of wheel spin rate: the normal load moves by under 1 N, contact holds
    res = simulate(perturbed_state(eq, 1e-3), (0.0, t_end), SimulationInputs.constant(eq.inputs),
                   params, t_eval=np.arange(0.0, t_end, DT))
    assert res.unilateral
    assert np.all(res.fz < 0.0)
    # after 0.2 s the rear hop (~50 1/s) has died out; theta' is then the driveline
    late = res.t >= 0.2
    f_guess = eigenvalue.imag / (2.0 * math.pi)
    fit = fit_oscillation(res.t[late], res.state("theta_d")[late], f_guess)
    assert_allclose(fit.frequency_hz, eigenvalue.imag / (2.0 * math.pi), rtol=0.01)
    assert_allclose(fit.growth_rate, eigenvalue.real,
                    atol=max(0.1 * abs(eigenvalue.real), 0.2))
    assert (fit.growth_rate < 0.0) is stable


# --------------------------------------------------------------------------- limit cycle


def test_unstable_driveline_grows_into_a_limit_cycle_with_the_tyre_leaving_the_ground(
        params, region):
    # a more unstable setup than the reference end point (+0.33 1/s): the suspension
    # damping c_s lowered from 505 to 150 N m s/rad gives about +3.4 1/s there, so the
    # oscillation saturates within about two seconds of simulated time
    p = params.replace(c_s=150.0)
    report = analyse(region.points[-1], p)
    growth = report.modes.driveline.real_part
    assert growth > 2.0
    eq = report.equilibrium
    t_end = 3.0
    res = simulate(perturbed_state(eq, 0.05), (0.0, t_end),
                   SimulationInputs.constant(eq.inputs), p, t_eval=np.arange(0.0, t_end, DT))
    theta_d = res.state("theta_d")

    def peak_to_peak(t0: float, t1: float) -> float:
        keep = (res.t >= t0) & (res.t < t1)
        return float(np.ptp(theta_d[keep]))

    start, late, last = peak_to_peak(0.2, 0.4), peak_to_peak(2.0, 2.5), peak_to_peak(2.5, 3.0)
    # it grew by an order of magnitude, then saturated far below the linear exp(s t)
    assert late > 10.0 * start
    assert late < 0.1 * start * math.exp(growth * 2.0)
    assert_allclose(last, late, rtol=0.01)
    # the tyre is off the ground (F_z = 0, z < 0) for part of every driveline cycle
    period = _period(report)
    for k in range(int(0.5 / period)):
        cycle = (res.t >= 2.5 + k * period) & (res.t < 2.5 + (k + 1) * period)
        assert np.any(res.fz[cycle] == 0.0)
        assert np.any(res.fz[cycle] < 0.0)
    assert_allclose(res.airborne, res.fz == 0.0)
    airborne_share = float(np.mean(res.airborne[res.t >= 2.5]))
    assert 0.1 < airborne_share < 0.7
    # no force without contact
    assert np.all(res.fx[res.airborne] == 0.0)
    assert np.all(res.fy[res.airborne] == 0.0)


def test_bilateral_contact_lets_the_same_oscillation_pull_the_tyre(params, region):
    p = params.replace(c_s=150.0)
    eq = analyse(region.points[-1], p).equilibrium
    res = simulate(perturbed_state(eq, 0.5), (0.0, 1.0), SimulationInputs.constant(eq.inputs),
                   p, t_eval=np.arange(0.0, 1.0, DT), unilateral=False)
    assert not res.unilateral
    assert np.max(res.fz) > 0.0  # the ground pulls: only the linearisation's smooth law does


# --------------------------------------------------------------------------- inputs


def test_constant_inputs_reproduce_the_steady_inputs(params, region):
    u = analyse(region.points[3], params).equilibrium.inputs
    inputs = SimulationInputs.constant(u)
    for t in (0.0, 1.7, 1e4):
        assert inputs.at(t) == u
    assert inputs.spin_rate_term(2.0, 0.4) == 0.0
    sampled = inputs.sampled([0.0, 1.0, 2.0])
    assert_allclose(sampled.V_fx, [u.V_fx] * 3)
    assert_allclose(sampled.l_fc, [u.l_fc] * 3)


def test_replace_changes_only_the_named_inputs(params, region):
    u = analyse(region.points[0], params).equilibrium.inputs
    inputs = SimulationInputs.constant(u)
    changed = dataclasses.replace(inputs, M_brake=Constant(5.0))
    assert changed.at(0.0).M_brake == 5.0
    assert changed.at(0.0).V_fx == u.V_fx
    with pytest.raises(TypeError, match="speed"):
        dataclasses.replace(inputs, speed=Constant(1.0))


def test_a_road_under_the_tyre_deflects_it_by_its_height_and_a_drive_moment_spins_it(
        params, region):
    """eq (6) from the road's surface: the road's height h adds h to the tyre's deflection
    (and -k_z h to F_z); a drive moment on the wheel alone speeds its spin at M / J_why."""
    eq = analyse(region.points[0], params).equilibrium
    x0 = equilibrium_state(eq)
    smooth = SimulationInputs.constant(eq.inputs)
    h = 1.0e-4
    road = dataclasses.replace(smooth, road=Constant(h))
    t = np.arange(0.0, 0.002, DT)
    a = simulate(x0, (0.0, 0.002), smooth, params, t_eval=t, unilateral=False)
    b = simulate(x0, (0.0, 0.002), road, params, t_eval=t, unilateral=False)
    assert b.z[0] == pytest.approx(a.z[0] + h, abs=1e-15)
    assert b.fz[0] - a.fz[0] == pytest.approx(-params.k_z * h, rel=1e-9)
    u_smooth, u_road = smooth.at(0.3), road.at(0.3)
    assert u_road.z_f == pytest.approx(u_smooth.z_f - h, abs=1e-15)
    assert dataclasses.replace(u_road, z_f=u_smooth.z_f) == u_smooth
    moment = 2.0
    driven = dataclasses.replace(smooth, M_drive=Constant(moment))
    rhs_a = simulate(x0, (0.0, 1e-6), smooth, params, unilateral=False)
    rhs_b = simulate(x0, (0.0, 1e-6), driven, params, unilateral=False)
    dv = (rhs_b.x[4, -1] - rhs_a.x[4, -1]) / (rhs_b.t[-1] - rhs_b.t[0])
    assert dv == pytest.approx(moment / params.J_why, rel=1e-3)


def test_piecewise_linear_interpolates_holds_and_knows_its_rate():
    ramp = PiecewiseLinear((1.0, 3.0), (10.0, 14.0))
    assert_allclose([ramp(0.0), ramp(1.0), ramp(2.0), ramp(3.0), ramp(9.0)],
                    [10.0, 10.0, 12.0, 14.0, 14.0])
    assert_allclose([ramp.rate(0.5), ramp.rate(2.0), ramp.rate(3.5)], [0.0, 2.0, 0.0])
    with pytest.raises(ValueError, match="increase"):
        PiecewiseLinear((1.0, 1.0), (0.0, 1.0))
    with pytest.raises(ValueError, match="as many"):
        PiecewiseLinear((1.0, 2.0), (0.0,))


def test_more_speed_at_the_same_wheel_speed_brakes_harder_and_winds_the_chain(params, region):
    report = analyse(region.points[0], params)
    eq = report.equilibrium
    u = eq.inputs
    # V_fx up by 0.5 m/s over 1 s with omega_s held: more longitudinal slip
    inputs = dataclasses.replace(
        SimulationInputs.constant(u), V_fx=PiecewiseLinear((0.2, 1.2), (u.V_fx, u.V_fx + 0.5)))
    t_end = 3.0
    res = simulate(equilibrium_state(eq), (0.0, t_end), inputs, params,
                   t_eval=np.arange(0.0, t_end, DT))
    assert_allclose(res.inputs.V_fx(t_end), u.V_fx + 0.5)
    late = res.t > t_end - 4 * _period(report)  # four driveline cycles average the ringing
    d_sigma = res.sigma_x[late].mean() - res.sigma_x[0]
    d_fx = res.fx[late].mean() - res.fx[0]
    d_theta = res.theta[late].mean()
    assert_allclose(d_sigma, 0.5 / (eq.R_R0 * u.omega_s), rtol=0.05)
    assert d_fx < -5.0  # more braking force (SAE: F_x < 0 brakes)
    # the wheel winds forward against the chain until eq (2) balances again:
    # r_c k_c r_c d_theta = -R_c d_fx, the swingarm's part of the chain stretch aside
    assert d_theta > 0.0
    assert_allclose(d_theta, -eq.R_c0 * d_fx / (params.k_c * params.r_c**2), rtol=0.1)


def test_deceleration_loads_the_chain_by_the_wheel_inertia(params, region):
    # a braking manoeuvre scaled so that the slips stay at the equilibrium's: every speed
    # falls by the same factor, with a smooth onset so that the driveline barely rings.
    # The only load left is the wheel's inertia against the falling omega_s, eq (2)'s
    # -J_why d(omega_s)/dt (plus sin(phi) d(Omega_fz)/dt): the static offset K dq = b.
    # Plain functions: the rates come from the central difference.
    report = analyse(region.points[0], params)
    eq = report.equilibrium
    u = eq.inputs
    decel, tau = 0.1, 0.2  # 1/s (about 7 m/s^2 at 260 km/h), s

    def scale(t: float) -> float:
        return 1.0 - decel * (t - tau * (1.0 - math.exp(-t / tau)))

    def scaled(value: float):
        return lambda t: value * scale(t)

    ramped = {name: scaled(getattr(u, name)) for name in ("V_fx", "V_fy", "Omega_fz", "omega_s")}
    inputs = dataclasses.replace(SimulationInputs.constant(u), **ramped)
    t_end = 2.0
    res = simulate(equilibrium_state(eq), (0.0, t_end), inputs, params,
                   t_eval=np.arange(0.0, t_end, DT))
    period = _period(report)
    late = res.t > t_end - 4 * period
    t_mid = t_end - 2 * period
    assert_allclose(inputs.spin_rate_term(t_mid, 0.0), -decel * u.omega_s, rtol=1e-3)
    b = np.array([0.0, -params.J_why * inputs.spin_rate_term(t_mid, eq.phi0), 0.0])
    expected = np.linalg.solve(linearise(eq, params).K, b)
    offset = res.x[:3, late].mean(axis=1) - np.array([eq.alpha0, 0.0, eq.phi0])
    assert expected[1] > 0.0  # the wheel runs ahead of the slowing drivetrain
    assert_allclose(offset, expected, rtol=0.02)
    assert_allclose(res.sigma_x[late].mean(), eq.sigma_x0, rtol=0.02)
    assert_allclose(res.wheel_speed, inputs.omega_s(0.0) * np.vectorize(scale)(res.t)
                    + res.state("theta_d"), rtol=1e-12)


# --------------------------------------------------------------------------- states


def test_perturbed_state_adds_the_amplitude_to_one_component(params, region):
    eq = analyse(region.points[0], params).equilibrium
    base = equilibrium_state(eq)
    assert_allclose(base, [eq.alpha0, 0.0, eq.phi0, 0.0, 0.0, 0.0])
    assert_allclose(perturbed_state(eq, 0.3) - base, [0, 0, 0, 0, 0.3, 0])
    assert_allclose(perturbed_state(eq, 0.01, "alpha") - base, [0.01, 0, 0, 0, 0, 0])
    assert STATE_NAMES[4] == "theta_d"
    with pytest.raises(ValueError, match="omega"):
        perturbed_state(eq, 0.1, "omega")


def test_simulate_rejects_a_state_of_the_wrong_shape(params, region):
    eq = analyse(region.points[0], params).equilibrium
    with pytest.raises(ValueError, match="shape"):
        simulate(np.zeros(3), (0.0, 0.1), SimulationInputs.constant(eq.inputs), params)


# --------------------------------------------------------------------------- fit


def test_fit_recovers_a_decaying_sinusoid_beside_a_slow_mode_and_noise():
    rng = np.random.default_rng(1)
    t = np.arange(0.2, 3.0, DT)
    fast = 0.04 * np.exp(-0.98 * t) * np.cos(2 * np.pi * 18.76 * t + 0.7)
    slow = 0.002 * np.exp(-5.2 * t) * np.cos(2 * np.pi * 1.89 * t)
    y = fast + slow + 0.3 + 1e-4 * rng.standard_normal(t.size)
    fit = fit_oscillation(t, y, 19.0)
    assert_allclose(fit.frequency_hz, 18.76, rtol=1e-4)
    assert_allclose(fit.growth_rate, -0.98, atol=0.02)
    assert_allclose(fit.offset, 0.3, atol=1e-3)
    assert_allclose(fit.amplitude, 0.04 * math.exp(-0.98 * 0.2), rtol=0.02)
    assert_allclose(fit.eigenvalue, complex(fit.growth_rate, 2 * np.pi * fit.frequency_hz))


def test_fit_recovers_a_growing_sinusoid_without_a_frequency_guess():
    t = np.arange(0.0, 1.5, DT)
    y = 2.0 * np.exp(2.5 * t) * np.cos(2 * np.pi * 21.3 * t - 2.0)
    fit = fit_oscillation(t, y)
    assert_allclose([fit.frequency_hz, fit.growth_rate, fit.amplitude, fit.phase],
                    [21.3, 2.5, 2.0, -2.0], rtol=1e-6)
    assert_allclose(fit(t), y, atol=1e-6)
    assert fit.rms_residual < 1e-6


def test_fit_rejects_mismatched_samples():
    with pytest.raises(ValueError, match="same length"):
        fit_oscillation(np.arange(10.0), np.arange(9.0))
