"""Independent re-derivations of the model, the oracles the tests hold the product to.

- :func:`tyre_gradients`, :func:`practical_gradients`: the tyre's gradients by complex step
  through :func:`~chatter_monitor.model.tyre.tyre_forces` (the product's are closed forms);
- :func:`reference_equilibrium`: the equilibrium balanced on the nonlinear eqs (1)-(14) the
  simulation integrates, with the complex-step gradients;
- :func:`linearise`: eqs (1)-(3) linearised by complex step, f'(x) = Im f(x + ih) / h with
  h = 1e-30, on the same functions the simulator integrates: exact to rounding, split by
  physical source as the product's :class:`~chatter_monitor.model.linearisation.LinearModel`;
- :func:`reference_analyse`: the three together, with the product's mode labels;
- the paper's printed forms, to set against the exact ones: eq (12)'s linearised Fx row
  (:func:`paper_fx_row`) and eq (18)'s gradients (:func:`gradients_from_practical_eq18`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from chatter_monitor.model import geometry
from chatter_monitor.model.equations import (
    SteadyInputs,
    contact_forces,
    generalised_forces,
    mass_diagonal,
    tyre_levers,
)
from chatter_monitor.model.equilibrium import Equilibrium
from chatter_monitor.model.errors import EquilibriumError, TyreInverseError
from chatter_monitor.model.linearisation import LinearModel
from chatter_monitor.model.modes import ModeSet, modal_analysis
from chatter_monitor.model.normalised import CompactTerms
from chatter_monitor.model.operating_point import OperatingPoint
from chatter_monitor.model.parameters import MotorcycleParameters
from chatter_monitor.model.point_analysis import PointReport
from chatter_monitor.model.tyre import (
    Numeric,
    PracticalGradients,
    TyreGradients,
    TyreParameters,
    theoretical_slips,
    tyre_forces,
)
from chatter_monitor.model.tyre_inverse import inverse_slips


def tyre_gradients(sigma_x: float, sigma_y: float, fz: float, camber: float,
                   p: TyreParameters) -> TyreGradients:
    """The paper's tyre force gradients, exact to rounding (complex-step differentiation).

    One vectorised call of :func:`tyre_forces` on length-4 complex arrays, entry ``j``
    carrying the perturbation ``i h`` (``h = 1e-30``) of input ``j``; then
    ``df/dx_j = imag(f_j) / h``.

    Parameters
    ----------
    sigma_x, sigma_y : float
        Theoretical slips (-).
    fz : float
        SAE normal force (N), negative under load.
    camber : float
        Camber = roll angle (rad).
    p : TyreParameters
        Tyre coefficients.

    Returns
    -------
    TyreGradients
        The eight partial derivatives of Fx and Fy.
    """
    x0 = np.array([float(sigma_x), float(sigma_y), float(fz), float(camber)])
    perturbed = x0[:, None] + 1j * _H * np.eye(4)  # row j: input j, entry k perturbs input k
    fx, fy = tyre_forces(perturbed[0], perturbed[1], perturbed[2], perturbed[3], p)
    gx = fx.imag / _H
    gy = fy.imag / _H
    return TyreGradients(
        c_sx_x=float(gx[0]), c_sy_x=float(gx[1]), c_fz_x=float(gx[2]), c_phi_x=float(gx[3]),
        c_sx_y=float(gy[0]), c_sy_y=float(gy[1]), c_fz_y=float(gy[2]), c_phi_y=float(gy[3]),
    )


def practical_gradients(kappa: float, alpha_slip: float, fz: float, camber: float,
                        p: TyreParameters) -> PracticalGradients:
    """Force gradients with respect to the practical slips (complex step, exact to rounding).

    Parameters
    ----------
    kappa : float
        Practical longitudinal slip (-).
    alpha_slip : float
        Slip angle (rad).
    fz : float
        SAE normal force (N), negative under load.
    camber : float
        Camber = roll angle (rad).
    p : TyreParameters
        Tyre coefficients.

    Returns
    -------
    PracticalGradients
        ``(C_kappa,x, C_alpha,x, C_kappa,y, C_alpha,y)``, a named tuple.
    """
    step = np.array([1j * _H, 0.0])
    fx, fy = tyre_forces(*theoretical_slips(float(kappa) + step, float(alpha_slip) + step[::-1]),
                         float(fz), float(camber), p)
    return PracticalGradients(
        c_kappa_x=float(fx[0].imag / _H), c_alpha_x=float(fx[1].imag / _H),
        c_kappa_y=float(fy[0].imag / _H), c_alpha_y=float(fy[1].imag / _H),
    )


def reference_equilibrium(op: OperatingPoint, p: MotorcycleParameters) -> Equilibrium:
    """The quasistatic equilibrium from the nonlinear eqs (1)-(14) and the geometry functions.

    Raises
    ------
    OperatingPointError
        The operating point is invalid (names the field).
    EquilibriumError
        The tyre cannot give the measured forces, or the preloads cannot balance.
    """
    op.validate()
    phi0 = op.roll
    z0 = geometry.deflection(op.fz, p)
    if op.swingarm_angle is None:
        z_f = geometry.roll_joint_height(phi0, p, math)
        alpha0 = geometry.swingarm_angle_from_load(op.fz, phi0, z_f, p)
    else:
        alpha0 = op.swingarm_angle
        z_f = geometry.roll_joint_height_at(alpha0, phi0, z0, p, math)
    try:
        sigma_x0, sigma_y0 = inverse_slips(op.fx, op.fy, op.fz, phi0, p.tyre)
    except TyreInverseError as err:
        raise EquilibriumError(f"equilibrium: {err}") from err
    omega_fz = op.yaw_rate if op.yaw_rate is not None else p.g * math.tan(phi0) / op.speed
    l_r0 = geometry.toroid_centre_depth(alpha0, p, math)
    r_c0 = geometry.loaded_radius(z0, phi0, p, math)
    r_r0 = geometry.rolling_radius(z0, phi0, p, math)
    v_cx0 = op.speed + omega_fz * l_r0 * math.sin(phi0)
    v_r0 = v_cx0 / (1.0 + sigma_x0)
    if v_r0 <= 0.0:
        raise EquilibriumError(f"equilibrium: rolling speed {v_r0:.4g} m/s is not positive "
                               f"(contact point speed {v_cx0:.4g} m/s, slip {sigma_x0:.4g})")
    omega0 = v_r0 / r_r0
    v_fy = sigma_y0 * v_r0 + omega_fz * (p.x_f + p.l_sa * math.cos(alpha0))
    consistency: dict[str, float] = {}
    if op.wheel_speed is not None:
        consistency["wheel_speed"] = op.wheel_speed / omega0 - 1.0
    if op.lateral_speed is not None:
        consistency["lateral_speed"] = (op.lateral_speed - v_fy) / op.speed

    # eq (2) at rest: -delta r_c k_c Delta_l - R_c F_x - M_brake = 0
    drive_moment = r_c0 * op.fx + op.brake_moment
    delta = geometry.chain_branch(drive_moment)
    stretch = geometry.chain_stretch(drive_moment, delta, p)
    l_fc = float(geometry.chain_length(alpha0, 0.0, delta, p)) - stretch

    # the springs' preloads balance what is left of eqs (1) and (3)
    unloaded = SteadyInputs(V_fx=op.speed, V_fy=v_fy, Omega_fz=omega_fz, omega_s=omega0,
                            z_f=z_f, delta=delta, l_fc=l_fc, alpha_s0=alpha0, phi_f0=phi0,
                            M_brake=op.brake_moment)
    residual = generalised_forces((alpha0, 0.0, phi0), (0.0, 0.0, 0.0), unloaded, p).total()
    if p.k_f == 0.0 and abs(residual[2]) > 1e-9:
        raise EquilibriumError("equilibrium: the roll moment does not balance and k_f = 0 "
                               "leaves nothing to balance it")
    inputs = SteadyInputs(
        V_fx=op.speed, V_fy=v_fy, Omega_fz=omega_fz, omega_s=omega0, z_f=z_f, delta=delta,
        l_fc=l_fc,
        alpha_s0=alpha0 - float(np.real(residual[0])) / p.k_s,
        phi_f0=phi0 - float(np.real(residual[2])) / p.k_f,
        M_brake=op.brake_moment,
    )
    return Equilibrium(
        op=op, alpha0=alpha0, phi0=phi0, inputs=inputs, sigma_x0=sigma_x0, sigma_y0=sigma_y0,
        omega0=omega0, z0=z0, R_c0=r_c0, R_R0=r_r0, L_R0=l_r0,
        psi0=geometry.chain_angle(alpha0, delta, p, math), chain_stretch=stretch,
        gradients=tyre_gradients(sigma_x0, sigma_y0, op.fz, phi0, p.tyre),
        consistency=consistency,
    )


_H = 1e-30


def _perturbed_states(x0: NDArray) -> NDArray:
    """Six copies of the state, copy j with i*h added to component j: shape (6, 6)."""
    return x0[:, None] + 1j * _H * np.eye(6)


def linearise(eq: Equilibrium, p: MotorcycleParameters) -> LinearModel:
    """Linearise eqs (1)-(3) about ``eq``, keeping every term."""
    u = eq.inputs
    x = _perturbed_states(np.array([eq.alpha0, 0.0, eq.phi0, 0.0, 0.0, 0.0]))
    q, qd = (x[0], x[1], x[2]), (x[3], x[4], x[5])

    # d Q_source / d x for each source: columns are the 6 state directions
    sources = generalised_forces(q, qd, u, p)
    jac = {name: np.imag(np.asarray(val)) / _H for name, val in sources._asdict().items()}

    # tyre terms split into the force variation (B0 dF) and the stationary part (dB F0)
    f_pert = np.array(contact_forces(q, qd, u, p))  # (3 forces, 6 directions)
    d_f = np.imag(f_pert) / _H
    f0 = np.real(f_pert[:, 0])
    b_pert = tyre_levers(x[0], x[2], u, p)  # (3 rows, 3 forces, 6 directions)
    b0 = np.real(b_pert[..., 0])
    d_b = np.imag(b_pert) / _H
    normal_var = b0[:, 2:3] @ d_f[2:3]
    normal_stat = d_b[:, 2, :] * f0[2]
    tang_var = b0[:, :2] @ d_f[:2]
    tang_stat = d_b[:, 0, :] * f0[0] + d_b[:, 1, :] * f0[1]

    def k_of(j: NDArray) -> NDArray:
        return -j[:, :3]

    def c_of(j: NDArray) -> NDArray:
        return -j[:, 3:]

    stiffness = {
        "suspension": k_of(jac["suspension"]),
        "gravity": k_of(jac["gravity"]),
        "normal": k_of(normal_var),
        "normal_stationary": k_of(normal_stat),
        "chain": k_of(jac["chain"]),
        "tangential": k_of(tang_var),
        "tangential_stationary": k_of(tang_stat),
    }
    damping = {
        "suspension": c_of(jac["suspension"]),
        "tangential": c_of(tang_var),
        "gyro": c_of(jac["gyro"]),
    }
    m = np.diag(np.real(mass_diagonal(eq.alpha0, p)).astype(float))
    return LinearModel(
        M=m,
        C=sum(damping.values(), start=np.zeros((3, 3))),
        K=sum(stiffness.values(), start=np.zeros((3, 3))),
        stiffness=stiffness,
        damping=damping,
        force_rows={"fx": d_f[0], "fy": d_f[1], "fz": d_f[2]},
    )


def reference_analyse(op: OperatingPoint, p: MotorcycleParameters,
                      previous: ModeSet | None = None) -> PointReport:
    """:func:`~chatter_monitor.model.analysis.analyse` on the oracles."""
    eq = reference_equilibrium(op, p)
    lm = linearise(eq, p)
    scale = (p.l_sa * math.cos(eq.alpha0), eq.R_R0, eq.L_R0 * math.cos(eq.phi0))
    return PointReport(eq, lm, modal_analysis(lm.A, scale, previous=previous))


def reference_sequence(ops: list[OperatingPoint], p: MotorcycleParameters) -> list[PointReport]:
    """:func:`reference_analyse` along points, each labelled after its predecessor."""
    out: list[PointReport] = []
    for op in ops:
        out.append(reference_analyse(op, p, previous=out[-1].modes if out else None))
    return out


def paper_fx_row(t: CompactTerms, gradients_c_sx_x: float, gradients_c_sy_x: float,
                 z_f: float) -> NDArray:
    """Eq (12): dF_x/d(alpha, theta, phi, alpha', theta', phi') as the paper prints it."""
    w = t.R_R0 * t.omega0
    # eq (12)
    return np.array([
        -t.l_a * t.k * t.lambda_x1,
        0.0,
        t.l_f * t.k * t.lambda_x2,
        t.l_a / w * (t.tau_a * gradients_c_sx_x - t.s_phi * gradients_c_sy_x),
        -t.chi_x / t.omega0,
        -z_f / w * gradients_c_sy_x,
    ])


def gradients_from_practical_eq18(
    c_kappa_x: Numeric, c_alpha_x: Numeric, c_kappa_y: Numeric, c_alpha_y: Numeric,
    kappa: Numeric, alpha_slip: Numeric,
) -> tuple[Any, Any, Any, Any]:
    """Theoretical-slip gradients from practical-slip ones, the paper's eq (18) as printed.

    Eq (18) uses ``dkappa/dsigma_x = -(kappa + 1)^2`` and
    ``dalpha/dsigma_y = -cos(alpha)^2 (kappa + 1)`` but drops the cross term
    ``dalpha/dsigma_x = sigma_y / ((1 + sigma_x)^2 + sigma_y^2)`` (alpha depends on
    sigma_x through ``1 + sigma_x``). ``C_sigma_y,*`` are therefore exact, while
    ``C_sigma_x,x`` and ``C_sigma_x,y`` are exact only at zero slip angle: they miss
    ``C_alpha,x dalpha/dsigma_x`` and ``C_alpha,y dalpha/dsigma_x``. The exact gradients
    come from :func:`make_tyre_kernels`.

    Parameters
    ----------
    c_kappa_x, c_alpha_x, c_kappa_y, c_alpha_y : float or numpy array
        ``dFx/dkappa``, ``dFx/dalpha``, ``dFy/dkappa``, ``dFy/dalpha``.
    kappa, alpha_slip : float or numpy array
        The practical slips where they were evaluated.

    Returns
    -------
    c_sx_x, c_sy_x, c_sx_y, c_sy_y : float or numpy array
        ``dFx/dsigma_x``, ``dFx/dsigma_y``, ``dFy/dsigma_x``, ``dFy/dsigma_y`` per eq (18).
    """
    # eq (18), exactly as printed in the paper (no dalpha/dsigma_x cross term).
    dk = -(kappa + 1.0) ** 2
    da = -np.cos(alpha_slip) ** 2 * (kappa + 1.0)
    return dk * c_kappa_x, da * c_alpha_x, dk * c_kappa_y, da * c_alpha_y
