"""The quasistatic equilibrium behind an operating point (paper section 2.4).

From the measured speed, roll, swingarm angle and tyre forces: the roll joint height
(eq (6) with eq (11)) or the swingarm angle (eq (19)), the slips that give the measured
forces (the tyre's inverse), the wheel speed, the chain stretch (eq (20)) and the spring
preloads that make eqs (1)-(3) balance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from chatter_monitor.model import geometry
from chatter_monitor.model.equations import SteadyInputs, generalised_forces
from chatter_monitor.model.errors import EquilibriumError, TyreInverseError
from chatter_monitor.model.tyre import TyreGradients, inverse_slips, tyre_gradients

if TYPE_CHECKING:
    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = ["Equilibrium", "solve_equilibrium"]

# A measured wheel or lateral speed further than this from the one the forces imply is
# reported: the operating point is then not self-consistent.
_CONSISTENCY_TOL = 0.02


@dataclass(frozen=True)
class Equilibrium:
    """A complete quasistatic state, ready to linearise."""

    op: OperatingPoint
    """the operating point it was solved from"""
    alpha0: float
    """swingarm angle (rad)"""
    phi0: float
    """roll angle (rad)"""
    inputs: SteadyInputs
    """frame motion, preloads and chain held constant during the motion"""
    sigma_x0: float
    """theoretical longitudinal slip"""
    sigma_y0: float
    """theoretical lateral slip"""
    omega0: float
    """wheel spin speed (rad/s)"""
    z0: float
    """tyre deflection (m)"""
    R_c0: float
    """loaded radius, eq (5) (m)"""
    R_R0: float
    """rolling radius (m)"""
    L_R0: float
    """eq (14) (m)"""
    psi0: float
    """chain angle, eq (8) (rad)"""
    chain_stretch: float
    """Delta l_c, eq (20) (m)"""
    gradients: TyreGradients
    """the tyre force gradients at this state"""
    consistency: dict[str, float]
    """relative mismatch of measured wheel / lateral speed against the implied ones"""

    @property
    def q0(self) -> tuple[float, float, float]:
        """Equilibrium coordinates (alpha0, theta0 = 0, phi0)."""
        return (self.alpha0, 0.0, self.phi0)


def solve_equilibrium(op: OperatingPoint, p: MotorcycleParameters) -> Equilibrium:
    """Solve the quasistatic equilibrium of an operating point.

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


def inconsistent_measurements(eq: Equilibrium) -> dict[str, float]:
    """The measured speeds that disagree with the forces by more than 2 %."""
    return {k: v for k, v in eq.consistency.items() if abs(v) > _CONSISTENCY_TOL}
