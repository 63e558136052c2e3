"""The full assessment of one operating point: verdict, margins, advice and risk.

What turns eigenvalues into advice (paper sections 3.3-3.8): the Routh-Hurwitz verdict,
the critical speed and speed margin, the driveline's sensitivity to every parameter with
the direction that stabilises, the energy flow, and the chatter risk from the parameter
file's uncertainties. Built on ``analysis.analyse``: the same path as everything else.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from chatter_monitor.model.analysis import analyse
from chatter_monitor.model.critical_speed import (
    DEFAULT_SPEED_RANGE,
    CriticalSpeed,
    critical_speed,
)
from chatter_monitor.model.energy import EnergyFlow, driveline_energy_flow
from chatter_monitor.model.point_analysis import PointReport
from chatter_monitor.model.risk import RiskReport, chatter_risk, risk_basis
from chatter_monitor.model.routh_hurwitz import characteristic_polynomial, routh_hurwitz_stable
from chatter_monitor.model.sensitivity import DrivelineSensitivity, driveline_sensitivity

if TYPE_CHECKING:
    from collections.abc import Mapping

    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = ["Assessment", "assess"]


@dataclass(frozen=True)
class Assessment:
    """Everything the one-point command reports."""

    report: PointReport
    routh_hurwitz_stable: bool
    critical: CriticalSpeed
    sensitivity: DrivelineSensitivity
    energy: EnergyFlow
    risk: RiskReport
    risk_basis: str
    """which sds the risk rests on (risk.risk_basis)"""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form: the point report's keys plus the analyses' (SI units)."""
        out = self.report.to_dict()
        out.update({
            "routh_hurwitz_stable": self.routh_hurwitz_stable,
            "critical_speed": self.critical.speed,
            "critical_speed_search": {
                "result": self.critical.crossing.value,
                "speed_range": list(self.critical.speed_range),
            },
            "speed_margin": self.critical.speed_margin,
            "sensitivities": {s.name: s.scaled for s in self.sensitivity.largest()},
            "energy": {
                "phase_x_deg": self.energy.phase_x_deg,
                "phase_y_deg": self.energy.phase_y_deg,
                "phase_x_slip_deg": self.energy.phase_x_slip_deg,
                "phase_x_load_deg": self.energy.phase_x_load_deg,
            },
            "chatter_risk": self.risk.chatter_risk,
            "risk": {
                "real_part": self.risk.real_part,
                "real_part_sd": self.risk.real_part_sd,
                "real_part_band": list(self.risk.band),
                "coverage": self.risk.coverage,
                "contributions": self.risk.contributions,
                "basis": self.risk_basis,
            },
        })
        return out


def assess(
    op: OperatingPoint,
    p: MotorcycleParameters,
    speed_range: tuple[float, float] = DEFAULT_SPEED_RANGE,
    input_sd: Mapping[str, float] | None = None,
) -> Assessment:
    """Run every analysis on one operating point (``input_sd``: the inputs' sds, for the risk)."""
    report = analyse(op, p)
    lm = report.linear
    sensitivity = driveline_sensitivity(op, p)
    return Assessment(
        report=report,
        # eq (16)'s characteristic polynomial, judged without eigenvalues
        routh_hurwitz_stable=routh_hurwitz_stable(characteristic_polynomial(lm.M, lm.C, lm.K)),
        critical=critical_speed(op, p, speed_range),
        sensitivity=sensitivity,
        energy=driveline_energy_flow(report, p),
        risk=chatter_risk(op, p, sensitivities=sensitivity, input_sd=input_sd),
        risk_basis=risk_basis(p, input_sd),
    )
