"""The one path from an operating point to a report.

operating point -> equilibrium -> linear model -> modes -> verdict. The command-line tools
and the node call these functions and nothing else, so they cannot disagree.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from chatter_monitor.model.equilibrium import (
    Equilibrium,
    inconsistent_measurements,
    solve_equilibrium,
)
from chatter_monitor.model.linear import LinearModel, linearise
from chatter_monitor.model.modes import DOF_NAMES, MODE_NAMES, ModeSet, modal_analysis

if TYPE_CHECKING:
    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = ["PointReport", "analyse", "analyse_sequence", "onset_fraction"]


@dataclass(frozen=True)
class PointReport:
    """Everything the model says about one operating point."""

    equilibrium: Equilibrium
    linear: LinearModel
    modes: ModeSet

    @property
    def stable(self) -> bool:
        """All modes decay (eigenvalues of the 6x6 system in the left half-plane)."""
        return self.modes.stable

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (SI units; angles in rad)."""
        eq = self.equilibrium
        modes = {}
        for name in MODE_NAMES:
            mode = self.modes.by_name(name)
            modes[name] = {
                "frequency_hz": mode.frequency_hz,
                "damping_ratio": mode.damping_ratio,
                "real_part": mode.real_part,
                "eigenvalue": [mode.eigenvalue.real, mode.eigenvalue.imag],
                "eigenvector": {d: mode.magnitudes[d] for d in DOF_NAMES},
            }
        g = eq.gradients
        return {
            "stable": self.stable,
            "modes": modes,
            "operating_point": dict(vars(eq.op)),
            "equilibrium": {
                "swingarm_angle": eq.alpha0,
                "roll_joint_height": eq.inputs.z_f,
                "sigma_x": eq.sigma_x0,
                "sigma_y": eq.sigma_y0,
                "wheel_speed": eq.omega0,
                "lateral_speed": eq.inputs.V_fy,
                "yaw_rate": eq.inputs.Omega_fz,
                "chain_stretch": eq.chain_stretch,
                "chain_angle": eq.psi0,
                "chain_branch": "braking" if eq.inputs.delta > 0 else "drive",
                "loaded_radius": eq.R_c0,
                "rolling_radius": eq.R_R0,
                "tyre_gradients": {k: getattr(g, k) for k in (
                    "c_sx_x", "c_sy_x", "c_fz_x", "c_phi_x",
                    "c_sx_y", "c_sy_y", "c_fz_y", "c_phi_y")},
            },
            "warnings": [
                f"measured {k} differs from the one the tyre forces imply by {v:+.1%}"
                for k, v in inconsistent_measurements(eq).items()
            ],
        }


def _scale(eq: Equilibrium, p: MotorcycleParameters) -> tuple[float, float, float]:
    """The lengths of eq (15): l_a = l_sa cos(alpha0), R_R0, l_f = L_R cos(phi0)."""
    return (p.l_sa * math.cos(eq.alpha0), eq.R_R0, eq.L_R0 * math.cos(eq.phi0))


def analyse(
    op: OperatingPoint, p: MotorcycleParameters, previous: ModeSet | None = None
) -> PointReport:
    """Analyse one operating point; ``previous`` makes mode labels follow a neighbour's."""
    eq = solve_equilibrium(op, p)
    lm = linearise(eq, p)
    return PointReport(eq, lm, modal_analysis(lm.A, _scale(eq, p), previous=previous))


def analyse_sequence(ops: Iterable[OperatingPoint], p: MotorcycleParameters) -> list[PointReport]:
    """Analyse operating points in order, tracking the modes from one to the next."""
    out: list[PointReport] = []
    for op in ops:
        out.append(analyse(op, p, previous=out[-1].modes if out else None))
    return out


def onset_fraction(points: list[OperatingPoint], p: MotorcycleParameters) -> float | None:
    """Where the driveline first turns unstable, 0..1 along the points, linearly interpolated.

    None when it does not cross from stable to unstable inside the sequence.
    """
    real = [r.modes.driveline.real_part for r in analyse_sequence(points, p)]
    where = np.linspace(0.0, 1.0, len(real))
    for i in range(1, len(real)):
        if real[i - 1] < 0.0 <= real[i]:
            return float(where[i - 1] + (where[i] - where[i - 1]) * -real[i - 1]
                         / (real[i] - real[i - 1]))
    return None
