"""Energy flow into the driveline mode, eqs (21)-(24) (paper section 3.3, Fig 6).

Along the mode the tyre's forces do work at the rate F_x V_sx + F_y V_sy, V_sx = a . q'
and V_sy = b . q' with a, b the levers of eqs (1)-(3) (eq (24)); the mean power over a cycle
is |F||V| cos(offset) / 2, energy flowing in while the phase offset is within +-90 deg. F_x
is split into its slip part (with the camber part) and its normal-load part C_Fz,x F_z.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from chatter_monitor.model.equations import tyre_levers

if TYPE_CHECKING:

    from chatter_monitor.model.parameters import MotorcycleParameters
    from chatter_monitor.model.point_analysis import PointReport

__all__ = ["EnergyFlow", "driveline_energy_flow"]

_NEGLIGIBLE = 1e-9


@dataclass(frozen=True)
class EnergyFlow:
    """Phases (deg, force relative to velocity, in (-180, 180]) and mean powers (relative)."""

    phase_x_deg: float
    """F_x against V_sx"""
    phase_y_deg: float | None
    """F_y against V_sy; None when the mode moves the contact point sideways not at all
    (upright with no side force: the lateral motion decouples)"""
    phase_x_slip_deg: float
    """the slip part of F_x against V_sx"""
    phase_x_load_deg: float
    """the normal-load part of F_x against V_sx"""
    power_x: float
    """mean power of F_x into the mode, per unit |V_sx|^2 (N s/m); > 0 feeds it"""
    power_y: float | None
    """the same for F_y; None with ``phase_y_deg``"""


def _phase_deg(force: complex, velocity: complex) -> float:
    return math.degrees(float(np.angle(force / velocity)))


def driveline_energy_flow(report: PointReport, p: MotorcycleParameters) -> EnergyFlow:
    """The energy analysis of eq (24) for the driveline mode of ``report``."""
    eq, lm = report.equilibrium, report.linear
    lam = report.modes.driveline.eigenvalue
    values, vectors = np.linalg.eig(lm.A)
    x = vectors[:, int(np.argmin(np.abs(values - lam)))]  # (q, q') along the mode
    qd = x[3:]
    levers = np.real(tyre_levers(eq.alpha0, eq.phi0, eq.inputs, p))
    # eq (24): V_sx = a . q', V_sy = b . q' with a, b the levers of F_x, F_y
    v_sx, v_sy = levers[:, 0] @ qd, levers[:, 1] @ qd
    f_x, f_y = lm.force_rows["fx"] @ x, lm.force_rows["fy"] @ x
    f_z = lm.force_rows["fz"] @ x
    load_part = eq.gradients.c_fz_x * f_z
    # a lateral slip velocity at rounding level has no phase worth reporting
    lateral = abs(v_sy) > _NEGLIGIBLE * max(abs(v_sx), abs(v_sy))
    return EnergyFlow(
        phase_x_deg=_phase_deg(f_x, v_sx),
        phase_y_deg=_phase_deg(f_y, v_sy) if lateral else None,
        phase_x_slip_deg=_phase_deg(f_x - load_part, v_sx),
        phase_x_load_deg=_phase_deg(load_part, v_sx),
        power_x=float(np.real(f_x * np.conj(v_sx))) / (2.0 * abs(v_sx) ** 2),
        power_y=float(np.real(f_y * np.conj(v_sy))) / (2.0 * abs(v_sy) ** 2) if lateral
        else None,
    )
