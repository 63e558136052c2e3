"""Chatter risk: the driveline verdict with the parameters' uncertainty propagated.

With the standard deviations of ``p.sd`` (keyed ``k_c`` or ``tyre.kx0``), the parameters
independent, the real part's variance follows to first order from eqs (25)-(26)::

    var(Re lambda) = sum_i (dRe(lambda)/dtau_i * sd_i)^2

and the risk is P(Re lambda > 0) = Phi(mu / s) under the normal approximation (valid while
Re(lambda) is nearly linear over a few sds; the tests check it by Monte Carlo).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import special

from chatter_monitor.model.analysis import analyse, kinematic_at
from chatter_monitor.model.errors import ModelError, ParameterError
from chatter_monitor.model.linearisation import state_matrices
from chatter_monitor.model.sensitivity import (
    DEFAULT_RELATIVE_STEP,
    DrivelineSensitivity,
    driveline_sensitivity,
    eigenvalue_derivatives,
    point_sensitivities,
    state_matrix_derivatives,
)

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from chatter_monitor.model.equilibrium import Equilibria
    from chatter_monitor.model.modes import ModeSet
    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters
    from chatter_monitor.model.point_analysis import AnalysedPoint, PointModel

__all__ = [
    "RiskReport",
    "chatter_risk",
    "normal_quantile",
    "probability_unstable",
    "real_part_sd",
    "real_part_sds",
    "uncertain_parameters",
]

_SQRT2 = math.sqrt(2.0)


def _normal_cdf(x: float) -> float:
    """Phi(x), the standard normal distribution function."""
    return 0.5 * math.erfc(-x / _SQRT2)


def normal_quantile(prob: float) -> float:
    """Phi^-1(prob), the standard normal quantile (0 < prob < 1)."""
    if not 0.0 < prob < 1.0:
        raise ValueError(f"probability must be in (0, 1), got {prob!r}")
    return float(special.ndtri(prob))


def uncertain_parameters(p: MotorcycleParameters) -> dict[str, float]:
    """The parameters with a positive standard deviation in ``p.sd``, checked.

    Raises
    ------
    ParameterError
        A standard deviation is negative, non-finite or names an unknown parameter.
    """
    known = set(p.scalar_names())
    for name, sd in p.sd.items():
        if name not in known:
            raise ParameterError(f"risk: standard deviation for unknown parameter '{name}'")
        if not (math.isfinite(sd) and sd >= 0.0):
            raise ParameterError(f"risk: standard deviation of '{name}' must be finite and "
                                 f">= 0, got {sd!r}")
    return {n: float(sd) for n, sd in p.sd.items() if sd > 0.0}


def probability_unstable(real_part: float, real_part_sd: float) -> float:
    """P(Re lambda > 0) under the normal approximation; the plain verdict when sd = 0."""
    if real_part_sd > 0.0:
        return _normal_cdf(real_part / real_part_sd)
    return 1.0 if real_part > 0.0 else 0.0


@dataclass(frozen=True)
class RiskReport:
    """The driveline real part as a distribution, and the probability that it is positive."""

    real_part: float
    """mu: the nominal driveline real part Re(lambda) (1/s)"""
    real_part_sd: float
    """s: its first-order standard deviation from the parameters' sds (1/s)"""
    chatter_risk: float
    """P(Re lambda > 0) = Phi(mu / s); 0 or 1 by the sign of mu when s = 0"""
    band: tuple[float, float]
    """the real part's central interval, ``coverage`` wide: mu -+ z s (1/s)"""
    coverage: float
    """probability the band covers (default 0.90: the 5-95 % interval)"""
    terms: dict[str, float]
    """per uncertain parameter, dRe/dtau_i * sd_i: its signed share of s (1/s)"""
    contributions: dict[str, float]
    """per uncertain parameter, its fraction of var(Re), largest first (sums to 1)"""


def chatter_risk(
    op: OperatingPoint,
    p: MotorcycleParameters,
    sensitivities: DrivelineSensitivity | None = None,
    *,
    coverage: float = 0.90,
    previous: ModeSet | None = None,
) -> RiskReport:
    """The chatter risk at an operating point from the standard deviations of ``p.sd``.

    ``sensitivities``: eq (25) sensitivities already computed at ``op`` (the uncertain
    parameters missing from them are differentiated here). ``coverage``: the probability of
    the reported band (0.90: the 5-95 % interval). ``previous``: a neighbour's modes, to
    track the driveline label. With no sd that reaches the driveline the result is the plain
    verdict (sd 0, risk 0 or 1).

    Raises
    ------
    ParameterError
        A standard deviation is negative, non-finite or names an unknown parameter.
    ModelError
        The operating point cannot be analysed.
    """
    if not 0.0 < coverage < 1.0:
        raise ValueError(f"coverage must be in (0, 1), got {coverage!r}")
    uncertain = uncertain_parameters(p)

    have = {} if sensitivities is None else sensitivities.parameters
    missing = [n for n in uncertain if n not in have]
    if sensitivities is None and not uncertain:
        real_part = analyse(op, p, previous=previous).modes.driveline.real_part
    elif sensitivities is None or missing:
        # a zero-valued parameter is stepped on the scale of its sd
        extra = driveline_sensitivity(op, p, missing, step_scales=uncertain, previous=previous)
        real_part = extra.real_part
        have = {**have, **extra.parameters}
    if sensitivities is not None:
        real_part = sensitivities.real_part
    derivatives = {n: have[n].real_derivative for n in uncertain}  # eq (26)

    # first-order propagation, independent parameters
    terms = {n: derivatives[n] * uncertain[n] for n in uncertain}
    variance = math.fsum(t * t for t in terms.values())
    sd_re = math.sqrt(variance)
    risk = probability_unstable(real_part, sd_re)
    contributions = {n: terms[n] ** 2 / variance
                     for n in sorted(terms, key=lambda k: terms[k] ** 2, reverse=True)
                     } if sd_re > 0.0 else {}
    half = normal_quantile(0.5 + 0.5 * coverage) * sd_re
    return RiskReport(
        real_part=real_part, real_part_sd=sd_re, chatter_risk=risk,
        band=(real_part - half, real_part + half), coverage=coverage,
        terms=terms, contributions=contributions,
    )


def real_part_sd(
    model: PointModel, point: AnalysedPoint, rel_step: float = DEFAULT_RELATIVE_STEP,
) -> float:
    """:func:`chatter_risk`'s ``real_part_sd`` at the node's analysed ``point``.

    Raises
    ------
    ParameterError
        A standard deviation is negative, non-finite or names an unknown parameter.
    ModelError
        The point cannot be analysed with a parameter changed, or the driveline
        eigenvalue is defective.
    """
    uncertain = uncertain_parameters(model.params)
    if not uncertain:
        return 0.0
    _, d_lambda = point_sensitivities(model, point, list(uncertain), rel_step, uncertain)
    return _propagated_sd(d_lambda, uncertain)


def _propagated_sd(d_lambda: NDArray, uncertain: dict[str, float]) -> float:
    """sqrt(sum_i (dRe(lambda)/dtau_i * sd_i)^2): the module docstring's variance."""
    terms = d_lambda.real * np.array(list(uncertain.values()))
    return math.sqrt(math.fsum((terms * terms).tolist()))


def real_part_sds(
    model: PointModel, eqs: Equilibria, driveline: NDArray,
    rel_step: float = DEFAULT_RELATIVE_STEP,
) -> NDArray:
    """:func:`real_part_sd` of analysed points (``eqs``, driveline eigenvalues) on arrays.

    NaN where a perturbed equilibrium fails or the eigenvalue is defective.

    Raises
    ------
    ParameterError
        A standard deviation is negative, non-finite or names an unknown parameter.
    """
    uncertain = uncertain_parameters(model.params)
    m = len(eqs.rows)
    if not uncertain:
        return np.zeros(m)
    out = np.full(m, math.nan)
    if not m:
        return out
    d_a = state_matrix_derivatives(model, eqs, list(uncertain), rel_step, uncertain)
    c = model.c
    a, _, _, _ = state_matrices(c, eqs.s, kinematic_at(c, eqs, eqs.ops.speed), (m,))
    finite = np.isfinite(d_a).all(axis=(1, 2, 3)) & np.isfinite(a).all(axis=(1, 2))
    for j in np.flatnonzero(finite).tolist():
        try:
            _, d_lambda = eigenvalue_derivatives(a[j], d_a[j], complex(driveline[j]))
        except (ModelError, np.linalg.LinAlgError):
            continue
        out[j] = _propagated_sd(d_lambda, uncertain)
    return out
