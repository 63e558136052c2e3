"""The quasistatic equilibrium behind an operating point (paper section 2.4).

From the measured speed, roll, swingarm angle and tyre forces: the roll joint height
(eq (6) with eq (11)) or the swingarm angle (eq (19)), the slips that give the measured
forces (the tyre's inverse), the wheel speed, the chain stretch (eq (20)) and the spring
preloads that make eqs (1)-(3) balance: :func:`solve_equilibrium` for one point, from the
nonlinear eqs (1)-(14) the simulation integrates, and :func:`solve_equilibria` for arrays of
points, with the closed forms of :mod:`.linearisation` (:func:`rest_residuals`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from chatter_monitor.model import geometry
from chatter_monitor.model.equations import SteadyInputs, generalised_forces
from chatter_monitor.model.errors import (
    EquilibriumError,
    ModelError,
    OperatingPointError,
    TyreInverseError,
)
from chatter_monitor.model.linearisation import LINEAR_ON_ARRAYS
from chatter_monitor.model.operating_point import take_rows
from chatter_monitor.model.tyre import TYRE_ON_ARRAYS, TyreGradients, tyre_gradients
from chatter_monitor.model.tyre_inverse import (
    inverse_slips,
    inverse_slips_array,
    warm_inverse_slips,
)

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from chatter_monitor.model.linearisation import Constants, Static
    from chatter_monitor.model.operating_point import OperatingPoint, OperatingPoints
    from chatter_monitor.model.parameters import MotorcycleParameters
    from chatter_monitor.model.tyre import TyreEvaluation

__all__ = [
    "Equilibria",
    "Equilibrium",
    "inconsistent_measurements",
    "rest_residuals",
    "solve_equilibria",
    "solve_equilibrium",
]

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


def rest_residuals(c: Constants, s: Static, te: TyreEvaluation, brake: float,
                   ) -> tuple[float, float]:
    """Eqs (1) and (3) at rest with the springs at their preload angles: what they balance.

    The closed forms' equilibrium (``s``: :class:`~.linearisation.Static`, ``te`` the tyre
    there); the preloads are the angles less these over k_s and k_f.
    """
    l_sa, sa, ca, sp, cp = c.l_sa, s.sa, s.ca, s.sp, s.cp
    res0 = (l_sa * ca * cp * c.m_a * c.g - l_sa * s.sin_psi * c.k_c * s.stretch
            + l_sa * ca * cp * s.fz0 + l_sa * sa * te.fx - l_sa * ca * sp * te.fy - brake)
    res2 = (-sp * (c.h_f * c.m_t + l_sa * sa * c.m_a) * c.g - s.L_R * sp * s.fz0
            - s.z_f * te.fy)
    return res0, res2


class Equilibria(NamedTuple):
    """The equilibria of many operating points and their linear models' static parts.

    Only the rows that could be solved; ``rows`` says which of the input they are.
    """

    rows: NDArray
    """indices into the input of the rows below"""
    ops: OperatingPoints
    alpha0: NDArray
    phi: NDArray
    sx: NDArray
    sy: NDArray
    te: TyreEvaluation
    s: Static
    r_r0: NDArray
    yaw_given: NDArray
    scale: tuple[NDArray, NDArray, NDArray]

    def take(self, keep: NDArray) -> Equilibria:
        """The rows ``keep`` (indices or a mask) of these equilibria."""
        return Equilibria(
            rows=self.rows[keep], ops=self.ops.take(keep), alpha0=self.alpha0[keep],
            phi=self.phi[keep], sx=self.sx[keep], sy=self.sy[keep],
            te=take_rows(self.te, keep), s=take_rows(self.s, keep), r_r0=self.r_r0[keep],
            yaw_given=self.yaw_given[keep],
            scale=tuple(x[keep] for x in self.scale))  # type: ignore[arg-type]


def solve_equilibria(ops: OperatingPoints, p: MotorcycleParameters, c: Constants,
                     ) -> tuple[Equilibria, NDArray, dict[int, str]]:
    """The equilibrium of every row that has one, as :func:`solve_equilibrium` finds it.

    Returns the equilibria, each row's status (``ok``, ``invalid_input`` or
    ``solver_failed``, as the online cycle names them) and why the failed rows failed. The
    tyre inverse is :func:`~.tyre_inverse.inverse_slips_array`, its leftover rows finished by
    :func:`~.tyre_inverse.warm_inverse_slips` (from cold).
    """
    n = len(ops)
    status = np.full(n, "ok", dtype="<U13")
    reasons: dict[int, str] = {}
    valid = ops.valid_rows()
    for r in np.flatnonzero(~valid).tolist():
        try:
            ops.point(r).validate()
            why = "operating point: invalid"  # pragma: no cover - the checks are the same
        except OperatingPointError as err:
            why = str(err)
        status[r], reasons[r] = "invalid_input", why
    rows = np.arange(n)
    o = ops
    if not valid.all():
        rows = rows[valid]
        o = ops.take(rows)
    phi = o.roll
    z0 = geometry.deflection(o.fz, c)
    measured = ~np.isnan(o.swingarm_angle)
    z_f = np.empty_like(phi)
    alpha0 = o.swingarm_angle.copy()
    if not measured.all():
        z_f_load = geometry.roll_joint_height(phi, c)
        with np.errstate(invalid="ignore"):
            sin_a = geometry.sin_swingarm_angle_from_load(o.fz, phi, z_f_load, c)
        bad = ~measured & ~((sin_a > -1.0) & (sin_a < 1.0))
        for k in np.flatnonzero(bad).tolist():
            r = int(rows[k])
            try:
                geometry.swingarm_angle_from_load(float(o.fz[k]), float(phi[k]),
                                                  float(z_f_load[k]), p)
                why = "swingarm angle from eq (19) failed"  # pragma: no cover
            except OperatingPointError as err:
                why = str(err)
            status[r], reasons[r] = "invalid_input", why
        from_load = ~measured & ~bad
        alpha0[from_load] = np.arcsin(sin_a[from_load])
        z_f[~measured] = z_f_load[~measured]
        if bad.any():
            keep = ~bad
            rows, o, phi, z0 = rows[keep], o.take(keep), phi[keep], z0[keep]
            measured, alpha0, z_f = measured[keep], alpha0[keep], z_f[keep]
    z_f = np.where(measured, geometry.roll_joint_height_at(alpha0, phi, z0, c), z_f)
    # the tyre inverse: vectorised Newton, the scalar one for the rows it leaves
    sx, sy, done, te = inverse_slips_array(c.tyre, o.fx, o.fy, o.fz, phi)
    if not done.all():
        te = None
        unsolved = []
        for k in np.flatnonzero(~done).tolist():
            try:
                sx[k], sy[k], _, _ = warm_inverse_slips(
                    c.tyre, float(o.fx[k]), float(o.fy[k]), float(o.fz[k]), float(phi[k]), None)
            except ModelError as err:
                r = int(rows[k])
                status[r], reasons[r] = "solver_failed", f"equilibrium: {err}"
                unsolved.append(k)
        if unsolved:
            keep = np.ones(len(rows), dtype=bool)
            keep[unsolved] = False
            rows, o, phi, z0 = rows[keep], o.take(keep), phi[keep], z0[keep]
            alpha0, z_f, sx, sy = alpha0[keep], z_f[keep], sx[keep], sy[keep]
    if te is None:
        te = TYRE_ON_ARRAYS.forces(c.tyre, TYRE_ON_ARRAYS.coefficients(c.tyre, o.fz, phi), sx, sy)
    r_c0 = geometry.loaded_radius(z0, phi, c)
    r_r0 = geometry.rolling_radius(z0, phi, c)
    drive_moment = r_c0 * o.fx + o.brake_moment
    delta = geometry.chain_branch(drive_moment)
    stretch = geometry.chain_stretch(drive_moment, delta, c)
    s = LINEAR_ON_ARRAYS.static(c, alpha0, phi, z_f, delta, stretch, te)
    solved = Equilibria(rows=rows, ops=o, alpha0=alpha0, phi=phi, sx=sx, sy=sy, te=te, s=s,
                     r_r0=r_r0, yaw_given=o.yaw_rate,
                     scale=(c.l_sa * s.ca, r_r0, s.L_R * s.cp))
    return solved, status, reasons
