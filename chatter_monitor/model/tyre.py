"""Rear-tyre force model: a simplified motorcycle Magic Formula, its gradients and inverse.

Conventions follow the paper: SAE axes (x forward, y right, z down) and *theoretical* slips

* ``sigma_x = V_sx / V_r`` with ``V_sx = V_cx - V_r`` (contact-point forward speed minus
  rolling speed), so braking gives ``sigma_x > 0`` and ``Fx < 0``;
* ``sigma_y = V_sy / V_r`` with ``V_sy = V_cy`` (lateral speed of the contact point, positive
  to the right), so a contact point sliding right gives ``Fy < 0``.

Pacejka's *practical* slips are ``kappa = -sigma_x / (1 + sigma_x)`` and
``alpha = -arctan(sigma_y / (1 + sigma_x))``. ``fz`` is the SAE normal force of the ground on
the tyre, negative under load (``load = -fz``). ``camber`` is the roll angle ``phi`` (rad),
positive right side down, and gives positive camber thrust.

The force functions use only analytic numpy operations (``np.sin``, ``np.cos``,
``np.arctan``, arithmetic), so they accept float or complex scalars and arrays unchanged;
:func:`tyre_gradients` uses that for exact complex-step derivatives.
"""

from __future__ import annotations

import cmath
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple, TypeAlias

import numpy as np
import numpy.typing as npt

from chatter_monitor.model.errors import TyreInverseError

__all__ = [
    "EXAMPLE_TYRE",
    "PracticalGradients",
    "TyreGradients",
    "TyreParameters",
    "gradients_from_practical_eq18",
    "inverse_slips",
    "practical_gradients",
    "practical_slips",
    "theoretical_slips",
    "tyre_forces",
    "tyre_gradients",
]

Numeric: TypeAlias = float | complex | np.number[Any] | npt.NDArray[Any]
"""A float or complex scalar or numpy array (every tyre function is elementwise)."""

_Fn: TypeAlias = Callable[[Any], Any]

#: Complex-step size: ``df/dx = imag(f(x + i h)) / h`` (no subtractive cancellation).
_H = 1e-30
_HALF_PI = 0.5 * math.pi
#: A slip large enough to stand for "infinite" when probing the end of a branch.
_HUGE = 1e15


@dataclass(frozen=True, slots=True)
class TyreParameters:
    """Coefficients of the simplified motorcycle Magic Formula (SI units).

    The model is the one written out in :func:`tyre_forces`. The values are not checked
    here (``chatter_monitor.model.parameters`` validates them); the shape factors ``c_x``,
    ``c_y``, ``c_gamma`` must be non-zero and the curvatures ``e_x``, ``e_y`` at most 1.
    """

    fz_nominal: float
    """Nominal load F_z0 (N), the reference of the load sensitivity."""
    mu_x0: float
    """Peak longitudinal friction at nominal load and zero camber (-)."""
    mu_y0: float
    """Peak lateral friction at nominal load and zero camber (-)."""
    mu_load: float
    """Friction load sensitivity: mu scaled by (1 + mu_load*dfz), dfz = (load - F_z0)/F_z0."""
    mu_camber: float
    """Friction camber sensitivity: mu scaled by 1/(1 + mu_camber*camber**2) (1/rad^2)."""
    kx0: float
    """Longitudinal slip stiffness per unit load, K_x/load at zero camber (N/N)."""
    kx_camber: float
    """Camber sensitivity of K_x: scaled by 1/(1 + kx_camber*camber**2) (1/rad^2)."""
    c_x: float
    """Longitudinal shape factor C_x (-)."""
    e_x: float
    """Longitudinal curvature factor E_x (-)."""
    ky0: float
    """Cornering stiffness per unit load, K_y/load (1/rad)."""
    c_y: float
    """Lateral shape factor C_y (-)."""
    e_y: float
    """Lateral curvature factor E_y (-)."""
    kgamma0: float
    """Camber stiffness per unit load, K_gamma/load (1/rad)."""
    c_gamma: float
    """Camber shape factor C_gamma (-)."""
    b_xa: float
    """Combined slip: stiffness factor of the weighting of Fx by slip angle (1/rad)."""
    c_xa: float
    """Combined slip: shape factor of the weighting of Fx by slip angle (-)."""
    b_yk: float
    """Combined slip: stiffness factor of the weighting of Fy by kappa (-)."""
    c_yk: float
    """Combined slip: shape factor of the weighting of Fy by kappa (-)."""


EXAMPLE_TYRE = TyreParameters(
    fz_nominal=1500.0, mu_x0=1.35, mu_y0=1.35, mu_load=-0.05, mu_camber=0.3,
    kx0=20.0, kx_camber=1.65, c_x=1.6, e_x=0.0, ky0=13.0, c_y=1.3, e_y=-0.5,
    kgamma0=0.9, c_gamma=0.6, b_xa=8.0, c_xa=1.0, b_yk=6.0, c_yk=1.0,
)
"""A plausible rear racing tyre, for tests and documentation (not a fitted tyre)."""


@dataclass(frozen=True, slots=True)
class TyreGradients:
    """The paper's tyre force gradients at one operating point (SAE, theoretical slips)."""

    c_sx_x: float
    """C_sigma_x,x = dFx/dsigma_x (N)."""
    c_sy_x: float
    """C_sigma_y,x = dFx/dsigma_y (N)."""
    c_fz_x: float
    """C_Fz,x = dFx/dFz, with the SAE fz (negative under load) (-)."""
    c_phi_x: float
    """C_phi,x = dFx/dcamber (N/rad)."""
    c_sx_y: float
    """C_sigma_x,y = dFy/dsigma_x (N)."""
    c_sy_y: float
    """C_sigma_y,y = dFy/dsigma_y (N)."""
    c_fz_y: float
    """C_Fz,y = dFy/dFz, with the SAE fz (negative under load) (-)."""
    c_phi_y: float
    """C_phi,y = dFy/dcamber (N/rad)."""


class PracticalGradients(NamedTuple):
    """Force gradients with respect to the practical slips (Pacejka's kappa and alpha)."""

    c_kappa_x: float
    """C_kappa,x = dFx/dkappa (N)."""
    c_alpha_x: float
    """C_alpha,x = dFx/dalpha (N/rad)."""
    c_kappa_y: float
    """C_kappa,y = dFy/dkappa (N)."""
    c_alpha_y: float
    """C_alpha,y = dFy/dalpha (N/rad)."""


# ---------------------------------------------------------------------------------------------
# The model. One implementation, run with numpy (arrays) or cmath/math (fast scalars).
# ---------------------------------------------------------------------------------------------


class _Coefficients(NamedTuple):
    """The load- and camber-dependent Magic Formula factors at one (fz, camber)."""

    load: Any
    d_x: Any
    d_y: Any
    b_x: Any
    b_y: Any
    theta_gamma: Any


def _coefficients(fz: Any, camber: Any, p: TyreParameters, atan: _Fn) -> _Coefficients:
    """Peak values D, stiffness factors B and the camber part of the lateral sine argument.

    ``B = K / (C D)`` is formed from the per-unit-load values (``K/load`` and ``D/load``),
    which is algebraically the same and stays finite at zero load (the forces are then 0).
    """
    load = -fz
    dfz = (load - p.fz_nominal) / p.fz_nominal
    camber_sq = camber * camber
    # rational camber laws: they fall with camber and never change sign
    mu_scale = (1.0 + p.mu_load * dfz) / (1.0 + p.mu_camber * camber_sq)
    mu_x = p.mu_x0 * mu_scale
    mu_y = p.mu_y0 * mu_scale
    b_x = p.kx0 / (1.0 + p.kx_camber * camber_sq) / (p.c_x * mu_x)
    b_y = p.ky0 / (p.c_y * mu_y)
    b_g = p.kgamma0 / (p.c_gamma * mu_y)
    return _Coefficients(load, mu_x * load, mu_y * load, b_x, b_y, p.c_gamma * atan(b_g * camber))


def _sine_arguments(kappa: Any, alpha: Any, c: _Coefficients, p: TyreParameters,
                    atan: _Fn) -> tuple[Any, Any]:
    """Arguments of the sines of Fx0 and Fy0 (the branch is rising while they are < pi/2)."""
    bk = c.b_x * kappa
    ba = c.b_y * alpha
    theta_x = p.c_x * atan(bk - p.e_x * (bk - atan(bk)))
    theta_y = p.c_y * atan(ba - p.e_y * (ba - atan(ba))) + c.theta_gamma
    return theta_x, theta_y


def _forces(kappa: Any, alpha: Any, c: _Coefficients, p: TyreParameters,
            sin: _Fn, cos: _Fn, atan: _Fn) -> tuple[Any, Any]:
    """Combined-slip forces from practical slips and precomputed coefficients."""
    theta_x, theta_y = _sine_arguments(kappa, alpha, c, p, atan)
    g_xa = cos(p.c_xa * atan(p.b_xa * alpha))
    g_yk = cos(p.c_yk * atan(p.b_yk * kappa))
    return g_xa * (c.d_x * sin(theta_x)), g_yk * (c.d_y * sin(theta_y))


def _practical(sigma_x: Any, sigma_y: Any, atan: _Fn) -> tuple[Any, Any]:
    """Practical slips from theoretical ones (shared by the numpy and scalar paths)."""
    one_plus = 1.0 + sigma_x
    return -sigma_x / one_plus, -atan(sigma_y / one_plus)


def _as_numeric(x: Any) -> Any:
    """Lists and tuples become arrays; scalars and arrays pass unchanged (complex kept)."""
    return np.asarray(x) if isinstance(x, list | tuple) else x


def _forces_from_practical(kappa: Numeric, alpha_slip: Numeric, fz: Numeric, camber: Numeric,
                           p: TyreParameters) -> tuple[Any, Any]:
    """Fx, Fy (N) from practical slips: the model of :func:`tyre_forces` without the slip map."""
    kappa, alpha_slip = _as_numeric(kappa), _as_numeric(alpha_slip)
    c = _coefficients(_as_numeric(fz), _as_numeric(camber), p, np.arctan)
    return _forces(kappa, alpha_slip, c, p, np.sin, np.cos, np.arctan)


def tyre_forces(sigma_x: Numeric, sigma_y: Numeric, fz: Numeric, camber: Numeric,
                p: TyreParameters) -> tuple[Any, Any]:
    """Longitudinal and lateral tyre forces of the simplified motorcycle Magic Formula.

    With ``load = -fz``, ``dfz = (load - fz_nominal)/fz_nominal`` and the practical slips
    ``kappa``, ``alpha`` of :func:`practical_slips`::

        mu_x = mu_x0 (1 + mu_load dfz)/(1 + mu_camber camber^2),   D_x = mu_x load
        K_x  = kx0 load/(1 + kx_camber camber^2),                B_x = K_x / (c_x D_x)
        Fx0  = D_x sin(c_x arctan(B_x kappa - e_x (B_x kappa - arctan(B_x kappa))))
        Fx   = cos(c_xa arctan(b_xa alpha)) Fx0
        mu_y = mu_y0 (1 + mu_load dfz)/(1 + mu_camber camber^2),   D_y = mu_y load
        B_y  = ky0 load / (c_y D_y),   B_g = kgamma0 load / (c_gamma D_y)
        Fy0  = D_y sin(c_y arctan(B_y alpha - e_y (B_y alpha - arctan(B_y alpha)))
                       + c_gamma arctan(B_g camber))
        Fy   = cos(c_yk arctan(b_yk kappa)) Fy0

    Parameters
    ----------
    sigma_x, sigma_y : float, complex or numpy array
        Theoretical longitudinal and lateral slips (-), ``sigma_x > -1``.
    fz : float, complex or numpy array
        SAE normal force of the ground on the tyre (N), negative under load.
    camber : float, complex or numpy array
        Camber = roll angle (rad), positive right side down.
    p : TyreParameters
        Tyre coefficients.

    Returns
    -------
    fx, fy : same kind as the inputs (broadcast)
        SAE longitudinal and lateral forces (N). Only analytic operations are used, so complex
        inputs give the complex extension (complex-step differentiation). Nothing is checked:
        ``fz > 0`` gives meaningless (sign-reversed) forces and ``fz = 0`` gives zero.
    """
    kappa, alpha = _practical(_as_numeric(sigma_x), _as_numeric(sigma_y), np.arctan)
    return _forces_from_practical(kappa, alpha, fz, camber, p)


def practical_slips(sigma_x: Numeric, sigma_y: Numeric) -> tuple[Any, Any]:
    """Pacejka's practical slips from the paper's theoretical slips.

    Parameters
    ----------
    sigma_x, sigma_y : float, complex or numpy array
        Theoretical slips (-), ``sigma_x > -1``.

    Returns
    -------
    kappa, alpha_slip : same kind as the inputs
        ``kappa = -sigma_x/(1 + sigma_x)`` (braking: ``kappa < 0``) and the slip angle
        ``alpha_slip = -arctan(sigma_y/(1 + sigma_x))`` (rad).
    """
    return _practical(_as_numeric(sigma_x), _as_numeric(sigma_y), np.arctan)


def theoretical_slips(kappa: Numeric, alpha_slip: Numeric) -> tuple[Any, Any]:
    """The paper's theoretical slips from practical ones (inverse of :func:`practical_slips`).

    Parameters
    ----------
    kappa : float, complex or numpy array
        Practical longitudinal slip (-), ``kappa > -1``.
    alpha_slip : float, complex or numpy array
        Slip angle (rad), ``|alpha_slip| < pi/2``.

    Returns
    -------
    sigma_x, sigma_y : same kind as the inputs
        ``sigma_x = -kappa/(1 + kappa)`` and ``sigma_y = -tan(alpha_slip)/(1 + kappa)``.
    """
    kappa, alpha_slip = _as_numeric(kappa), _as_numeric(alpha_slip)
    one_plus = 1.0 + kappa
    return -kappa / one_plus, -np.tan(alpha_slip) / one_plus


# ---------------------------------------------------------------------------------------------
# Gradients
# ---------------------------------------------------------------------------------------------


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
    fx, fy = _forces_from_practical(float(kappa) + step, float(alpha_slip) + step[::-1],
                                    float(fz), float(camber), p)
    return PracticalGradients(
        c_kappa_x=float(fx[0].imag / _H), c_alpha_x=float(fx[1].imag / _H),
        c_kappa_y=float(fy[0].imag / _H), c_alpha_y=float(fy[1].imag / _H),
    )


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
    come from :func:`tyre_gradients`.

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


# ---------------------------------------------------------------------------------------------
# Inverse: slips from measured forces
# ---------------------------------------------------------------------------------------------


def _branch_limit(d: float, theta: float) -> float:
    """The force ``d sin(theta)`` at the end of a branch, or the peak ``+-d`` if passed."""
    if theta >= _HALF_PI:
        return d
    if theta <= -_HALF_PI:
        return -d
    return d * math.sin(theta)


def _inverse_error(fx: float, fy: float, fz: float, camber: float, why: str) -> TyreInverseError:
    """The error of :func:`inverse_slips`, naming the operating point and the cause."""
    return TyreInverseError(
        f"no tyre slips for fx={fx:.6g} N, fy={fy:.6g} N at fz={fz:.6g} N, "
        f"camber={camber:.6g} rad: {why}"
    )


def inverse_slips(fx: float, fy: float, fz: float, camber: float, p: TyreParameters,
                  tol: float = 1e-9, *, max_iterations: int = 50) -> tuple[float, float]:
    """Theoretical slips that give measured forces, on the rising (pre-peak) branch.

    Damped Newton on ``(sigma_x, sigma_y)`` with the complex-step Jacobian, from the linear
    guess ``kappa = fx/K_x``, ``alpha = (fy - Fy(alpha=0))/(dFy/dalpha at alpha=0)`` (camber
    thrust removed). Every iterate is kept on the rising branch: both sine arguments of the
    Magic Formula (``c_x arctan(...)`` and, for Fy, ``c_y arctan(...) + c_gamma arctan(B_g
    camber)``) stay strictly inside ``(-pi/2, pi/2)``, with ``sigma_x > -1`` and
    ``|alpha| < pi/2``, and inside the combined-slip grip envelope, where the Jacobian
    determinant is positive (beyond its fold the same forces have a second, larger-slip
    preimage). A step that would leave that region or not reduce the residual is halved.
    Typically 3-6 iterations.

    Parameters
    ----------
    fx, fy : float
        Measured SAE longitudinal and lateral forces (N).
    fz : float
        SAE normal force (N); must be negative (tyre loaded).
    camber : float
        Camber = roll angle (rad).
    p : TyreParameters
        Tyre coefficients.
    tol : float, optional
        Converged when ``hypot(Fx - fx, Fy - fy) <= tol * max(-fz, 1 N)``.
    max_iterations : int, optional
        Newton iterations before giving up.

    Returns
    -------
    sigma_x, sigma_y : float
        Theoretical slips (-).

    Raises
    ------
    TyreInverseError
        Non-finite input, no contact (``fz >= 0``), a model that is degenerate at this load
        and camber, a force beyond the available grip, or no convergence (typically a force
        pair inside the pure-slip limits but beyond the combined-slip grip).
    """
    fx, fy, fz, camber, tol = float(fx), float(fy), float(fz), float(camber), float(tol)

    def fail(why: str) -> TyreInverseError:
        """Error naming this call's inputs."""
        return _inverse_error(fx, fy, fz, camber, why)

    if not all(map(math.isfinite, (fx, fy, fz, camber))):
        raise fail("non-finite input")
    if fz >= 0.0:
        raise fail("no contact: fz >= 0 (SAE fz is negative under load)")
    if not (tol > 0.0 and math.isfinite(tol)):
        raise ValueError(f"tol must be positive and finite, got {tol!r}")

    c = _coefficients(fz, camber, p, math.atan)
    if not (c.d_x > 0.0 and c.d_y > 0.0):
        raise fail(f"non-positive peak force (D_x={c.d_x:.6g} N, D_y={c.d_y:.6g} N): the "
                   "friction load/camber scaling is outside its valid range")
    if not (c.b_x > 0.0 and c.b_y > 0.0):
        raise fail(f"non-positive slip stiffness (B_x={c.b_x:.6g}, B_y={c.b_y:.6g}; "
                   f"kx_camber*camber**2 = {p.kx_camber * camber * camber:.6g}): the model "
                   "is invalid at this load and camber")

    # Pure-slip grip on the rising branch: the peak D, or the force at the end of the slip
    # range (kappa -> -1 locked wheel, kappa -> inf, |alpha| -> pi/2) if the peak lies beyond.
    th_x_lo, th_y_lo = _sine_arguments(-1.0, -_HALF_PI, c, p, math.atan)
    th_x_hi, th_y_hi = _sine_arguments(_HUGE, _HALF_PI, c, p, math.atan)
    fx_lo, fx_hi = _branch_limit(c.d_x, th_x_lo), _branch_limit(c.d_x, th_x_hi)
    fy_lo, fy_hi = _branch_limit(c.d_y, th_y_lo), _branch_limit(c.d_y, th_y_hi)
    if not fx_lo <= fx <= fx_hi:
        raise fail(f"requested |Fx| exceeds the available grip mu_x*load = {c.d_x:.6g} N "
                   f"(pre-peak range {fx_lo:.6g} .. {fx_hi:.6g} N)")
    if not fy_lo <= fy <= fy_hi:
        raise fail(f"requested Fy is outside the available lateral grip, pre-peak range "
                   f"{fy_lo:.6g} .. {fy_hi:.6g} N (mu_y*load = {c.d_y:.6g} N)")

    def inside(kappa: float, alpha: float) -> bool:
        """Whether practical slips are on the rising branch of both pure-slip curves."""
        if not (kappa > -1.0 and -_HALF_PI < alpha < _HALF_PI):
            return False
        th_x, th_y = _sine_arguments(kappa, alpha, c, p, math.atan)
        return -_HALF_PI < th_x < _HALF_PI and -_HALF_PI < th_y < _HALF_PI

    # A point on the rising branch to pull outside guesses towards: kappa = 0 and the slip
    # angle that cancels the camber part of the lateral sine argument if camber alone is
    # past the peak (possible only with c_gamma > 1).
    anchor_alpha = 0.0
    if not inside(0.0, 0.0):
        lo, hi = -_HALF_PI, _HALF_PI
        for _ in range(60):
            anchor_alpha = 0.5 * (lo + hi)
            if _sine_arguments(0.0, anchor_alpha, c, p, math.atan)[1] > 0.0:
                hi = anchor_alpha
            else:
                lo = anchor_alpha
        if not inside(0.0, anchor_alpha):
            raise fail("camber thrust alone is beyond the peak lateral force")

    # Linear guess. dFx/dkappa = K_x = B_x c_x D_x at zero slip; dFy/dalpha at alpha = 0 is
    # B_y c_y D_y cos(theta_gamma) and Fy(alpha = 0) = D_y sin(theta_gamma).
    kappa = fx / (c.b_x * p.c_x * c.d_x)
    cos_g = math.cos(c.theta_gamma)
    alpha = anchor_alpha
    if cos_g > 0.0:
        alpha += (fy - c.d_y * math.sin(c.theta_gamma)) / (c.b_y * p.c_y * c.d_y * cos_g)
    ih = 1j * _H
    f_tol = tol * max(c.load, 1.0)

    def evaluate(sx: float, sy: float) -> tuple[float, float, float, float, float, float]:
        """Residual and Jacobian (rx, ry, dFx/dsx, dFx/dsy, dFy/dsx, dFy/dsy)."""
        k1, a1 = _practical(sx + ih, sy, cmath.atan)
        fx1, fy1 = _forces(k1, a1, c, p, cmath.sin, cmath.cos, cmath.atan)
        k2, a2 = _practical(sx, sy + ih, cmath.atan)
        fx2, fy2 = _forces(k2, a2, c, p, cmath.sin, cmath.cos, cmath.atan)
        return (fx1.real - fx, fy1.real - fy,
                fx1.imag / _H, fx2.imag / _H, fy1.imag / _H, fy2.imag / _H)

    # Pull the guess towards the anchor until it is on the rising branch (see ``inside``) and
    # inside the combined-slip envelope (det J > 0).
    t = 1.0
    for _ in range(60):
        kappa_t, alpha_t = t * kappa, anchor_alpha + t * (alpha - anchor_alpha)
        if inside(kappa_t, alpha_t):
            sx = -kappa_t / (1.0 + kappa_t)
            sy = -math.tan(alpha_t) / (1.0 + kappa_t)
            rx, ry, a11, a12, a21, a22 = evaluate(sx, sy)
            if a11 * a22 - a12 * a21 > 0.0:
                break
        t *= 0.5
    else:
        raise fail("no starting point on the rising branch")
    def polished(sx: float, sy: float, rx: float, ry: float, a11: float, a12: float,
                 a21: float, a22: float) -> tuple[float, float]:
        """One more Newton step past the tolerance, kept if it lowers the residual.

        Newton converges quadratically here, so the step takes the residual to rounding:
        what finite differences through the equilibrium (the sensitivities) need.
        """
        det = a11 * a22 - a12 * a21
        if det == 0.0 or not math.isfinite(det):
            return sx, sy
        sx_new = sx + (a12 * ry - a22 * rx) / det
        sy_new = sy + (a21 * rx - a11 * ry) / det
        if 1.0 + sx_new <= 0.0:
            return sx, sy
        rx_n, ry_n, *_ = evaluate(sx_new, sy_new)
        if rx_n * rx_n + ry_n * ry_n < rx * rx + ry * ry:
            return sx_new, sy_new
        return sx, sy

    norm2 = rx * rx + ry * ry
    for _ in range(max_iterations):
        if norm2 <= f_tol * f_tol:
            return polished(sx, sy, rx, ry, a11, a12, a21, a22)
        det = a11 * a22 - a12 * a21
        if not (det != 0.0 and math.isfinite(det)):
            raise fail(f"singular Jacobian at sigma_x={sx:.6g}, sigma_y={sy:.6g} (at the "
                       "combined-slip grip limit?)")
        dsx = (a12 * ry - a22 * rx) / det
        dsy = (a21 * rx - a11 * ry) / det
        t = 1.0
        while True:
            sx_new, sy_new = sx + t * dsx, sy + t * dsy
            one_plus = 1.0 + sx_new
            if one_plus > 0.0 and inside(-sx_new / one_plus, -math.atan(sy_new / one_plus)):
                rx_n, ry_n, b11, b12, b21, b22 = evaluate(sx_new, sy_new)
                norm2_new = rx_n * rx_n + ry_n * ry_n
                # Stay inside the combined-slip envelope (det J > 0: beyond its fold the same
                # forces have a second, larger-slip preimage); Armijo condition on |r|^2.
                if b11 * b22 - b12 * b21 > 0.0 and (
                        norm2_new <= (1.0 - 1e-4 * t) * norm2 or norm2_new <= f_tol * f_tol):
                    break
            t *= 0.5
            if t < 1e-6:
                raise fail(f"Newton stalled at sigma_x={sx:.6g}, sigma_y={sy:.6g} with "
                           f"residual {math.sqrt(norm2):.3g} N: the forces are probably "
                           "beyond the combined-slip grip")
        sx, sy, norm2 = sx_new, sy_new, norm2_new
        rx, ry, a11, a12, a21, a22 = rx_n, ry_n, b11, b12, b21, b22
    if norm2 <= f_tol * f_tol:
        return polished(sx, sy, rx, ry, a11, a12, a21, a22)
    raise fail(f"did not converge in {max_iterations} iterations (residual "
               f"{math.sqrt(norm2):.3g} N > {f_tol:.3g} N); the forces are probably beyond "
               "the combined-slip grip")
