"""The nonlinear 3-DOF model, eqs (1)-(14): generalised forces, slips and accelerations.

q = (alpha, theta, phi): swingarm angle, wheel angle against the sprocket's imposed rotation
(docs/model.md), roll; the frame moves at the stationary V_fx, V_fy, Omega_fz. numpy ufuncs
only, so arrays broadcast and complex arguments pass (the tests' complex-step check of
:mod:`.linearisation`). M_cent, M_cor, M_gyro are dropped as in the paper, except eq (2)'s
gyroscopic term, with the derived sign, and the velocity terms J_phi(alpha) brings into
Lagrange's equations (``ForceSources.inertial``; zero at rest, so the linear model has none).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from chatter_monitor.model import geometry
from chatter_monitor.model.tyre import tyre_forces

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = [
    "ForceSources",
    "SteadyInputs",
    "accelerations",
    "contact_forces",
    "generalised_forces",
    "mass_diagonal",
    "roll_inertia",
    "roll_inertia_slope",
    "slips",
    "swingarm_inertia",
    "tyre_levers",
]


@dataclass(frozen=True)
class SteadyInputs:
    """What the model holds constant during the motion: frame motion, preloads, chain."""

    V_fx: float
    """frame forward speed (m/s)"""
    V_fy: float
    """frame lateral speed (m/s)"""
    Omega_fz: float
    """frame yaw rate (rad/s)"""
    omega_s: float
    """steady wheel spin speed imposed through the chain (rad/s)"""
    z_f: float
    """height of the roll joint F above the ground (m)"""
    delta: float
    """chain activation: +1 engine braking, -1 drive"""
    l_fc: float
    """free chain length, on the same constant as geometry.chain_length (m)"""
    alpha_s0: float
    """suspension spring preload angle (rad)"""
    phi_f0: float
    """roll spring preload angle (rad)"""
    M_brake: float = 0.0
    """rear brake moment (N m)"""
    M_drive: float = 0.0
    """drive-torque ripple on the rear wheel about its axle (N m), eq (2)'s theta row alone;
    zero in the linear model (the sessions' road section can add one)"""


class ForceSources(NamedTuple):
    """Generalised forces (Q_alpha, Q_theta, Q_phi) of eqs (1)-(3), by physical source."""

    gravity: NDArray
    suspension: NDArray
    """springs and dampers at S and F"""
    chain: NDArray
    normal: NDArray
    """the tyre's normal force F_z through F_R and the roll lever"""
    tangential: NDArray
    """the tyre's F_x and F_y"""
    gyro: NDArray
    brake: NDArray
    """the brake moment (eqs (1), (2)) and the drive-torque ripple (eq (2))"""
    inertial: NDArray
    """the velocity terms of Lagrange's equations for J_phi(alpha): (J_phi' phi'^2 / 2, 0,
    -J_phi' alpha' phi'), zero at rest (docs/model.md)"""

    def total(self) -> NDArray:
        """Sum over the sources."""
        return sum(self[1:], start=self[0])  # type: ignore[no-any-return]


def swingarm_inertia(p: Any) -> float:
    """J_alpha, the swingarm's and the wheel's inertia about the pivot, eq (A13)."""
    # eq (A13)
    return p.J_say + p.l_sa**2 * (p.m_sa * p.eta_sa**2 + p.m_wh)


def roll_inertia(alpha: ArrayLike, p: Any, m: ModuleType = np) -> NDArray:
    """J_phi(alpha), the rear's inertia about the roll axis through F, eq (A14).

    ``p.roll_inertia`` 'printed': (A14) as printed; 'consistent' (the default): plus the
    wheel's and the swingarm's m d^2, d their distances from the roll axis that eq (3)'s
    gravity term uses (docs/model.md).
    """
    s_a = m.sin(alpha)
    # eq (A14)
    printed = p.J_fxx + p.J_whx + p.J_sax * m.cos(alpha) ** 2 + p.J_saz * s_a**2
    if p.roll_inertia == "printed":
        return printed
    # eq (3)'s lever arms: the axle h_f + l_sa sin(alpha), the swingarm's centre of mass
    # h_f + eta_sa l_sa sin(alpha) below F
    return (printed + p.m_wh * (p.h_f + p.l_sa * s_a) ** 2
            + p.m_sa * (p.h_f + p.eta_sa * p.l_sa * s_a) ** 2)


def roll_inertia_slope(alpha: ArrayLike, p: Any, m: ModuleType = np) -> NDArray:
    """dJ_phi/dalpha of :func:`roll_inertia` (kg m^2/rad)."""
    s_a, c_a = m.sin(alpha), m.cos(alpha)
    printed = 2.0 * (p.J_saz - p.J_sax) * s_a * c_a
    if p.roll_inertia == "printed":
        return printed
    return printed + 2.0 * p.l_sa * c_a * (
        p.m_wh * (p.h_f + p.l_sa * s_a) + p.m_sa * p.eta_sa * (p.h_f + p.eta_sa * p.l_sa * s_a))


def mass_diagonal(alpha: ArrayLike, p: MotorcycleParameters) -> NDArray:
    """(J_alpha, J_why, J_phi): the model's diagonal inertia, eqs (A13), (A14)."""
    alpha = np.asarray(alpha)
    return np.stack(np.broadcast_arrays(swingarm_inertia(p) + 0 * alpha, p.J_why + 0 * alpha,
                                        roll_inertia(alpha, p)))


def slips(
    alpha: ArrayLike, phi: ArrayLike, alpha_d: ArrayLike, theta_d: ArrayLike,
    phi_d: ArrayLike, u: SteadyInputs, p: MotorcycleParameters,
) -> tuple[NDArray, NDArray]:
    """Theoretical slips (sigma_x, sigma_y) at the contact point, eqs (12)-(13) unlinearised.

    The kinematics are in docs/model.md (the paper prints only their linearisation).
    """
    l_r = geometry.toroid_centre_depth(alpha, p)
    # contact point velocity, frame axes; eq (12)-(13)'s alpha_dot, phi_dot levers
    v_cx = u.V_fx + u.Omega_fz * l_r * np.sin(phi) + p.l_sa * np.sin(alpha) * alpha_d
    v_cy = (
        u.V_fy
        - u.Omega_fz * (p.x_f + p.l_sa * np.cos(alpha))
        - p.l_sa * np.cos(alpha) * np.sin(phi) * alpha_d
        - u.z_f * phi_d
    )
    z = geometry.penetration(alpha, phi, u.z_f, p)
    v_r = geometry.rolling_radius(z, phi, p) * (u.omega_s + theta_d)
    return (v_cx - v_r) / v_r, v_cy / v_r


def contact_forces(
    q: tuple[ArrayLike, ArrayLike, ArrayLike],
    qd: tuple[ArrayLike, ArrayLike, ArrayLike],
    u: SteadyInputs,
    p: MotorcycleParameters,
    *,
    unilateral: bool = False,
    tangential: bool = True,
) -> tuple[NDArray, NDArray, NDArray]:
    """Ground forces (F_x, F_y, F_z) on the tyre in SAE axes, eqs (11) and the tyre model.

    With ``unilateral`` the tyre leaves the ground when z < 0 (F = 0), as a simulation
    needs; the default is the smooth bilateral law the linearisation differentiates.
    ``tangential`` False: F_x = F_y = 0, the radial spring alone (an energy check's tyre).
    """
    alpha, _theta, phi = q
    alpha_d, theta_d, phi_d = qd
    z = geometry.penetration(alpha, phi, u.z_f, p)
    if unilateral:
        z = np.maximum(z, 0.0)
    # eq (11)
    fz = -p.k_z * z
    if not tangential:
        return 0.0 * fz, 0.0 * fz, fz
    sigma_x, sigma_y = slips(alpha, phi, alpha_d, theta_d, phi_d, u, p)
    if unilateral:
        # no load, no force; keep the Magic Formula away from its 0/0 at zero load
        safe_fz = np.where(fz < 0.0, fz, -1.0)
        fx, fy = tyre_forces(sigma_x, sigma_y, safe_fz, phi, p.tyre)
        fx, fy = np.where(fz < 0.0, fx, 0.0), np.where(fz < 0.0, fy, 0.0)
    else:
        fx, fy = tyre_forces(sigma_x, sigma_y, fz, phi, p.tyre)
    return fx, fy, fz


def tyre_levers(
    alpha: ArrayLike, phi: ArrayLike, u: SteadyInputs, p: MotorcycleParameters
) -> NDArray:
    """The 3x3 map B(q) from (F_x, F_y, F_z) to (Q_alpha, Q_theta, Q_phi), eqs (1)-(5).

    Row alpha: l_sa sin(alpha) F_x - l_sa cos(alpha) F_R with F_R of eq (4);
    row theta: -R_c F_x with R_c of eq (5); row phi: -z_f F_y - L_R sin(phi) F_z, eq (3).
    Shape (3, 3, ...) broadcast over the inputs.
    """
    alpha, phi = np.broadcast_arrays(np.asarray(alpha), np.asarray(phi))
    zero = 0.0 * alpha
    z = geometry.penetration(alpha, phi, u.z_f, p)
    r_c = geometry.loaded_radius(z, phi, p)
    l_r = geometry.toroid_centre_depth(alpha, p)
    s_a, c_a, s_p, c_p = np.sin(alpha), np.cos(alpha), np.sin(phi), np.cos(phi)
    # eq (1) with F_R = sin(phi) F_y - cos(phi) F_z, eq (4)
    row_alpha = [p.l_sa * s_a, -p.l_sa * c_a * s_p, p.l_sa * c_a * c_p]
    # eq (2) with R_c of eq (5)
    row_theta = [-r_c, zero, zero]
    # eq (3): (h_f + l_sa sin(alpha) + R_t - rho_t) is L_R(alpha) of eq (14)
    row_phi = [zero, zero - u.z_f, -l_r * s_p]
    return np.array([np.broadcast_arrays(*row) for row in (row_alpha, row_theta, row_phi)])


def generalised_forces(
    q: tuple[ArrayLike, ArrayLike, ArrayLike],
    qd: tuple[ArrayLike, ArrayLike, ArrayLike],
    u: SteadyInputs,
    p: MotorcycleParameters,
    *,
    unilateral: bool = False,
    tangential: bool = True,
) -> ForceSources:
    """Right-hand sides of eqs (1)-(3) by source; ``p`` a parameter set or the Constants.

    ``tangential`` False: the tyre gives its normal force alone (F_x = F_y = 0).
    """
    alpha, theta, phi = (np.asarray(x) for x in q)
    alpha_d, _theta_d, phi_d = (np.asarray(x) for x in qd)
    zero = 0.0 * (alpha + theta + phi + alpha_d + phi_d)
    # eq (1) and eq (3), gravity terms
    gravity = np.array([
        p.l_sa * np.cos(alpha) * np.cos(phi) * p.m_a * p.g + zero,
        zero,
        -np.sin(phi) * (p.h_f * p.m_t + p.l_sa * np.sin(alpha) * p.m_a) * p.g,
    ])
    # eq (1) k_s, c_s; eq (3) k_f, c_f
    suspension = np.array([
        -p.k_s * (alpha - u.alpha_s0) - p.c_s * alpha_d,
        zero,
        -p.k_f * (phi - u.phi_f0) - p.c_f * phi_d,
    ])
    # eq (1) and (2) chain terms: Q = -k_c (l_c - l_fc) dl_c/dq, with eq (1)'s lever
    stretch = geometry.chain_length(alpha, theta, u.delta, p) - u.l_fc
    psi = geometry.chain_angle(alpha, u.delta, p)
    chain = np.array([
        -p.l_sa * np.sin(psi) * p.k_c * stretch,
        -u.delta * p.r_c * p.k_c * stretch,
        zero,
    ])
    fx, fy, fz = contact_forces((alpha, theta, phi), qd, u, p, unilateral=unilateral,
                                tangential=tangential)
    levers = tyre_levers(alpha, phi, u, p)
    normal = levers[:, 2] * fz
    tangential_forces = levers[:, 0] * fx + levers[:, 1] * fy
    # eq (2)'s gyroscopic term, with the sign the SAE axes give (docs/model.md): the wheel's
    # spin about its axle is omega_s + theta' - Omega_fz sin(phi)
    gyro = np.array([zero, p.J_why * np.cos(phi) * u.Omega_fz * phi_d, zero])
    # eq (1) and (2), brake moment; a drive-torque ripple turns the wheel alone
    brake = np.array([zero - u.M_brake, zero - u.M_brake + u.M_drive, zero])
    # Lagrange's equations of 1/2 J_phi(alpha) phi'^2: d/dt(J_phi phi') - dT/dalpha
    slope = roll_inertia_slope(alpha, p)
    inertial = np.array([0.5 * slope * phi_d**2 + zero, zero, -slope * alpha_d * phi_d + zero])
    return ForceSources(gravity, suspension, chain, normal, tangential_forces, gyro, brake,
                        inertial)


def accelerations(
    q: tuple[ArrayLike, ArrayLike, ArrayLike],
    qd: tuple[ArrayLike, ArrayLike, ArrayLike],
    u: SteadyInputs,
    p: MotorcycleParameters,
    *,
    unilateral: bool = False,
    tangential: bool = True,
) -> NDArray:
    """(alpha_dd, theta_dd, phi_dd) from eqs (1)-(3) (``tangential`` as generalised_forces)."""
    forces = generalised_forces(q, qd, u, p, unilateral=unilateral,
                                tangential=tangential).total()
    return forces / mass_diagonal(q[0], p)
