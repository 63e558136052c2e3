"""One analysis cycle, as the node and the offline tool both run it.

estimate -> operating point -> equilibrium -> linear model -> modes -> critical speed -> risk,
warm-started from the previous cycle (the risk's sd: docs/node.md, "The chatter risk"). Every
failure becomes a status with a reason, never an exception and never an unexplained NaN.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from chatter_monitor.model.critical_speed import (
    DEFAULT_SPEED_RANGE,
    Crossing,
    warm_critical_speed,
)
from chatter_monitor.model.errors import ModelError, OperatingPointError
from chatter_monitor.model.point_analysis import AnalysedPoint, PointModel, PointReport
from chatter_monitor.model.risk import (
    probability_unstable,
    real_part_sd,
    risk_basis,
    unavailable_basis,
)

if TYPE_CHECKING:
    from collections.abc import Mapping

    from chatter_monitor.estimator import Estimate
    from chatter_monitor.model.parameters import MotorcycleParameters
    from chatter_monitor.observed_mode import ObservedMode

__all__ = ["STATUSES", "CycleResult", "OnlineAnalyzer", "WarmStart", "failure_status"]

STATUSES = ("ok", "no_contact", "invalid_input", "not_quasistatic", "solver_failed",
            "settling")
"""What a cycle's ``status`` may be; every status other than ok has a ``reason``."""

_NAN = math.nan

_EXPECTED_FAILURES = (ModelError, ArithmeticError, ValueError, np.linalg.LinAlgError)
"""what the model raises where an operating point or a parameter set defeats it"""


def failure_status(err: BaseException) -> tuple[str, str] | None:
    """The status (``invalid_input``, ``solver_failed``) and reason of an analysis raising ``err``.

    None if the error was not expected.
    """
    if isinstance(err, OperatingPointError):
        return "invalid_input", str(err)
    if isinstance(err, _EXPECTED_FAILURES):
        return "solver_failed", str(err) or type(err).__name__
    return None


@dataclass(frozen=True)
class CycleResult:
    """One cycle's figures. NaN figures always come with a status saying why."""

    status: str
    reason: str
    frequency_hz: float = _NAN
    """the driveline's (Hz)"""
    damping_ratio: float = _NAN
    real_part: float = _NAN
    """the driveline's (1/s)"""
    critical_speed: float = _NAN
    """m/s; NaN when no crossing in the searched range (see ``crossing``)"""
    speed_margin: float = _NAN
    """critical minus current speed (m/s)"""
    chatter_risk: float = _NAN
    """probability that the driveline is unstable"""
    risk_basis: str = ""
    crossing: str = ""
    """the critical-speed search's result (critical_speed.Crossing value)"""
    report: PointReport | None = field(default=None, repr=False)
    observed: ObservedMode | None = field(default=None, repr=False)
    """the driveline mode as observed in the signals at this cycle (None: not estimated)"""

    @property
    def analysed(self) -> bool:
        """The model was solved this cycle (figures are numbers)."""
        return self.report is not None


@dataclass
class WarmStart:
    """What the critical-speed search carries from one cycle to the next.

    The critical speed moves smoothly (the operating point is low-passed), so last cycle's
    root plus its last change starts the Newton step within rounding of this cycle's root.
    """

    critical: float | None = None
    """the last critical speed found (a FOUND crossing), m/s"""
    trend: float | None = None
    """its change between the two cycles before, m/s"""
    found_at: int = -1
    """the cycle whose search found ``critical``"""
    stable_before: bool = False

    def guess(self, cycle: int) -> float | None:
        """Where cycle ``cycle``'s search starts (None: a full search)."""
        if self.critical is None or self.found_at != cycle - 1 or self.trend is None:
            return self.critical
        return self.critical + self.trend

    def remember(self, cycle: int, crossing: Crossing, speed: float | None) -> None:
        """Keep what cycle ``cycle``'s search found, for the next one."""
        found = speed if crossing is Crossing.FOUND else None
        consecutive = self.found_at == cycle - 1
        self.trend = (found - self.critical if found is not None and consecutive
                      and self.critical is not None else None)
        self.critical = found
        if found is not None:
            self.found_at = cycle
        self.stable_before = crossing is Crossing.STABLE_THROUGHOUT

    def forget(self) -> None:
        """The search failed: the next one starts afresh."""
        self.critical = self.trend = None
        self.stable_before = False


class OnlineAnalyzer:
    """Runs the cycle, keeping what warm-starts the next one (modes, critical speed, risk)."""

    def __init__(
        self,
        p: MotorcycleParameters,
        *,
        risk_every: int = 10,
        speed_range: tuple[float, float] = DEFAULT_SPEED_RANGE,
        input_sd: Mapping[str, float] | None = None,
    ) -> None:
        self.risk_every = max(1, risk_every)
        self.speed_range = speed_range
        self._cycles = 0
        self._input_sd = dict(input_sd or {})
        self.set_parameters(p)

    def set_input_sd(self, sd: Mapping[str, float]) -> None:
        """Take the inputs' standard uncertainties (node ``risk.input_sd.*``) from now on."""
        self._input_sd = dict(sd)
        self.risk_basis = self._sd_basis = risk_basis(self.params, self._input_sd)
        self._risk_sd = None  # the next analysed cycle's band takes them

    def set_parameters(self, p: MotorcycleParameters) -> None:
        """Use a new parameter set from the next cycle on (warm starts are dropped)."""
        self.params = p
        self._model = PointModel(p)
        self._point: AnalysedPoint | None = None
        self._slope: float | None = None
        self._risk_sd: float | None = None
        self.risk_basis = risk_basis(p, self._input_sd)
        self._sd_basis = self.risk_basis  # the current band's: risk_basis, or why it has none
        self._warm = WarmStart()
        self._refresh_from: AnalysedPoint | None = None  # the deferred refresh's point

    def finish(self) -> None:
        """Do the last cycle's deferred work now (the risk band's refresh), if it has any."""
        point, self._refresh_from = self._refresh_from, None
        if point is not None:
            self._risk_sd = self._real_part_sd(point)

    def cycle(self, estimate: Estimate, observed: ObservedMode | None = None) -> CycleResult:
        """Analyse the estimator's current operating point; the result carries ``observed``.

        ``observed``: the mode estimator's figures at this cycle
        (``InputDispatcher.mode_estimator.estimate(t_ns)``), for the verdict.
        """
        self.finish()  # what the previous cycle's caller left for later
        self._cycles += 1
        op = estimate.op
        if op is None:
            return CycleResult("invalid_input", "no data yet on " + ", ".join(estimate.missing),
                               observed=observed)
        if estimate.settling:
            return CycleResult("settling", estimate.settling, observed=observed)
        if math.isfinite(op.fz) and op.fz >= 0.0:
            return CycleResult("no_contact", f"rear wheel unloaded (Fz = {op.fz:+.1f} N): no "
                                             "contact, no driveline mode to judge",
                               observed=observed)
        try:
            point = self._model.analyse(op, previous=self._point)
        except _EXPECTED_FAILURES as err:
            status, reason = failure_status(err) or ("solver_failed", str(err))
            return CycleResult(status, reason, observed=observed)
        self._point = point
        report = point.report  # built on first use
        try:
            crit, self._slope = warm_critical_speed(
                self._model, point, self.speed_range, guess=self._warm.guess(self._cycles),
                slope=self._slope, stable_before=self._warm.stable_before)
        except _EXPECTED_FAILURES as err:
            self._warm.forget()
            self._slope = None
            return CycleResult("solver_failed", f"critical speed search: {err}",
                               observed=observed)
        self._warm.remember(self._cycles, crit.crossing, crit.speed)
        risk = self._risk(point, point.real_part)
        status, reason = "ok", ""
        if not estimate.quasistatic:
            status = "not_quasistatic"
            reason = (f"{estimate.fastest} changes by {100 * estimate.relative_change:.0f} % "
                      "over the quasistatic horizon: the frozen-time verdict may not hold")
        return CycleResult(
            status=status, reason=reason, frequency_hz=point.frequency_hz,
            damping_ratio=point.damping_ratio, real_part=point.real_part,
            critical_speed=_NAN if crit.speed is None else crit.speed,
            speed_margin=_NAN if crit.speed_margin is None else crit.speed_margin,
            chatter_risk=risk, risk_basis=self._sd_basis, crossing=crit.crossing.value,
            report=report, observed=observed,
        )

    def _real_part_sd(self, point: AnalysedPoint) -> float:
        try:
            # risk.chatter_risk(op, p, previous=modes).real_part_sd on the point's closed forms
            sd = real_part_sd(self._model, point, input_sd=self._input_sd)
        except _EXPECTED_FAILURES as err:
            self._sd_basis = unavailable_basis(err)
            return 0.0  # the verdict stands without a band: the risk falls back to 0 or 1
        self._sd_basis = self.risk_basis
        return sd

    def _risk(self, point: AnalysedPoint, real_part: float) -> float:
        """P(Re > 0) with the current real part and the last refreshed standard deviation."""
        if self._risk_sd is None:  # the first analysed cycle has no band to go on yet
            self._risk_sd = self._real_part_sd(point)
        elif self._cycles % self.risk_every == 0:
            self._refresh_from = point  # for finish(): this cycle's figures go out first
        return probability_unstable(real_part, self._risk_sd)
