"""Routh-Hurwitz stability of the linear model, and stability maps like the paper's Fig 8.

The characteristic polynomial det(s^2 M + s C + K) is expanded exactly (no eigenvalues) and
tested with the Routh array: a verdict independent of the eigenvalues'. :func:`stability_map`
draws the paper's stability regions in the (lambda_x1, gamma_xx) plane (section 3.4, Fig 8)
on the exact normalised matrices of :func:`~.normalised.normalise`. Every function takes
stacks of matrices or coefficients (leading axes).
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

import numpy as np

from chatter_monitor.model.normalised import NormalisedModel, paper_blocks

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from chatter_monitor.model.normalised import CompactTerms

__all__ = [
    "VARIABLE_PARAMETERS",
    "characteristic_polynomial",
    "critical_lambda_x1",
    "gradient_directions",
    "normalised_characteristic_polynomial",
    "perturbed_matrices",
    "routh_first_column",
    "routh_hurwitz_stable",
    "routh_hurwitz_stable_array",
    "stability_map",
    "stable_beyond",
    "vary",
]

#: A first-column entry whose magnitude is below this fraction of the magnitudes that formed
#: it is rounding noise: it is reported as a zero (marginal, not stable).
DEFAULT_RTOL = 1e-12

#: The nondimensional parameters of eq (16) that :func:`vary` can scale (paper Fig 8).
VARIABLE_PARAMETERS = ("I_theta", "Phi_c", "nu_x", "xi_R", "sigma", "zeta")


# Characteristic polynomial


def _pmul(a: NDArray, b: NDArray) -> NDArray:
    """Products of polynomials stored along the last axis (ascending powers), batched."""
    n, m = a.shape[-1], b.shape[-1]
    out = np.zeros((*np.broadcast_shapes(a.shape[:-1], b.shape[:-1]), n + m - 1))
    for i in range(n):
        out[..., i:i + m] += a[..., i:i + 1] * b
    return out


def characteristic_polynomial(M: ArrayLike, C: ArrayLike, K: ArrayLike) -> NDArray:
    """Coefficients (..., 7) of det(s^2 M + s C + K), s^6 first; M, C, K (..., 3, 3).

    Cofactor expansion along the first row with exact polynomial products of the entries.
    """
    m, c, k = (np.asarray(x, dtype=float) for x in (M, C, K))
    if m.shape[-2:] != (3, 3) or c.shape[-2:] != (3, 3) or k.shape[-2:] != (3, 3):
        raise ValueError(f"expected 3x3 matrices, got shapes {m.shape}, {c.shape}, {k.shape}")
    # entry (i, j) as the ascending coefficients (K_ij, C_ij, M_ij) along the last axis
    p = np.stack(np.broadcast_arrays(k, c, m), axis=-1)

    def e(i: int, j: int) -> NDArray:
        return p[..., i, j, :]

    minor0 = _pmul(e(1, 1), e(2, 2)) - _pmul(e(1, 2), e(2, 1))
    minor1 = _pmul(e(1, 0), e(2, 2)) - _pmul(e(1, 2), e(2, 0))
    minor2 = _pmul(e(1, 0), e(2, 1)) - _pmul(e(1, 1), e(2, 0))
    det = _pmul(e(0, 0), minor0) - _pmul(e(0, 1), minor1) + _pmul(e(0, 2), minor2)
    return det[..., ::-1].copy()


def normalised_characteristic_polynomial(
    M: ArrayLike, C: ArrayLike, K: ArrayLike, zeta: float, omega_n: float = 1.0
) -> NDArray:
    """det(s^2 M + s 2 zeta omega_n C + omega_n^2 K) of eq (16), s^6 first.

    ``zeta``, ``omega_n`` of (A12); ``omega_n = 1``: in the nondimensional s / omega_n.
    """
    c_scale, k_scale = 2.0 * zeta * omega_n, omega_n**2
    return characteristic_polynomial(M, c_scale * np.asarray(C, dtype=float),
                                     k_scale * np.asarray(K, dtype=float))


# Routh array


def routh_first_column(coeffs: ArrayLike, rtol: float = DEFAULT_RTOL) -> NDArray:
    """First column (..., n + 1) of the Routh array of ``coeffs`` (..., n + 1), s^n first.

    The coefficients are signed so the column starts positive: Hurwitz exactly when every
    entry is positive. A zero entry (within ``rtol`` of the magnitudes it was formed from)
    is returned as 0.0 and the rest as NaN (the marginal case). A single polynomial may
    have leading zeros; in a batch the leading coefficient must be nonzero.
    """
    c = np.asarray(coeffs, dtype=float)
    if c.ndim == 1:
        c = np.trim_zeros(c, "f")
        if c.size == 0:
            raise ValueError("the zero polynomial has no Routh array")
    if c.ndim == 0 or c.shape[-1] == 0:
        raise ValueError("expected at least one coefficient")
    if not np.all(np.isfinite(c)):
        raise ValueError("coefficients must be finite")
    lead = c[..., 0]
    if np.any(lead == 0.0):
        raise ValueError("leading coefficient is zero (trim it, or pass a single polynomial)")
    c = c * np.sign(lead)[..., None]
    n = c.shape[-1] - 1
    width = n // 2 + 1
    batch = c.shape[:-1]
    prev = np.zeros((*batch, width))
    cur = np.zeros((*batch, width))
    prev[..., : (n + 2) // 2] = c[..., 0::2]
    cur[..., : (n + 1) // 2] = c[..., 1::2]
    column = np.full((*batch, n + 1), np.nan)
    column[..., 0] = prev[..., 0]
    if n == 0:
        return column
    dead = cur[..., 0] == 0.0  # a1 = 0: the array stops at row s^(n-1)
    column[..., 1] = cur[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        for row in range(2, n + 1):
            pivot = cur[..., :1]
            num = pivot * prev[..., 1:] - prev[..., :1] * cur[..., 1:]
            scale = np.abs(pivot * prev[..., 1:]) + np.abs(prev[..., :1] * cur[..., 1:])
            nxt = np.zeros_like(cur)
            nxt[..., :-1] = num / pivot
            zero = np.abs(num[..., 0]) <= rtol * scale[..., 0]
            entry = np.where(zero, 0.0, nxt[..., 0])
            column[..., row] = np.where(dead, np.nan, entry)
            dead = dead | zero
            prev, cur = cur, nxt
    return column


def routh_hurwitz_stable_array(coeffs: ArrayLike, rtol: float = DEFAULT_RTOL) -> NDArray:
    """Per polynomial of ``coeffs`` (..., n + 1): every root in the open left half-plane."""
    c = np.asarray(coeffs, dtype=float)
    if c.ndim == 1:
        c = np.trim_zeros(c, "f")
    column = routh_first_column(c, rtol)  # checks the coefficients
    signed = c * np.sign(c[..., :1])
    # the necessary condition too: all coefficients of a Hurwitz polynomial share one sign
    necessary = np.all(signed > 0.0, axis=-1)
    return necessary & np.all(column > 0.0, axis=-1)


def stable_beyond(masses: NDArray, C: NDArray, K: NDArray, shift: NDArray,
                  rtol: float = 1e-9) -> NDArray:
    """Every root of det(s^2 M + s C + K) left of -``shift``, per stacked model (bool).

    M diagonal (``masses`` (..., 3)), C and K (..., 3, 3): with s = mu - shift the
    polynomial is det(mu^2 M + mu (C - 2 shift M) + (K - shift C + shift^2 M)), whose
    Routh-Hurwitz verdict this is. False for a model that is not finite.
    """
    m = np.zeros(C.shape)
    for i in range(3):
        m[..., i, i] = masses[..., i]
    h = shift[..., None, None]
    c_shift = C - 2.0 * h * m
    k_shift = K - h * C + h * h * m
    finite = np.isfinite(c_shift).all(axis=(-2, -1)) & np.isfinite(k_shift).all(axis=(-2, -1))
    out = np.zeros(finite.shape, dtype=bool)
    if finite.any():
        coeffs = characteristic_polynomial(m[finite], c_shift[finite], k_shift[finite])
        out[finite] = routh_hurwitz_stable_array(coeffs, rtol)
    return out


def routh_hurwitz_stable(coeffs: ArrayLike, rtol: float = DEFAULT_RTOL) -> bool:
    """Whether every root of one polynomial (highest power first) has a negative real part."""
    return bool(routh_hurwitz_stable_array(np.ravel(coeffs), rtol))


# Stability maps in the tyre-gradient plane (paper section 3.4, Fig 8)


def _tyre_damping(t: CompactTerms) -> NDArray:
    """The tyre damping block as the exact linearisation has it: nu_x times eq (17)'s C_tyre.

    (docs/model.md: the slip velocities divide by R_R0 omega0 = V_fx / nu_x, not V_fx.)
    """
    return t.nu_x * paper_blocks(t)["C_tyre"]


def _chain_block(t: CompactTerms) -> NDArray:
    """The chain block as the exact linearisation has it, less its curvature term (held)."""
    return t.Phi_c * np.array([
        [t.sigma**2 / t.xi_R, t.delta * t.sigma, 0.0],
        [t.delta * t.sigma / t.xi_R, 1.0, 0.0],
        [0.0, 0.0, 0.0],
    ])


def gradient_directions(t: CompactTerms) -> tuple[NDArray, NDArray]:
    """dK/dlambda_x1 and dC/dgamma_xx (3, 3) of eq (16)'s normalised matrices, eq (17).

    Exact: the closed forms are linear in both (derivation in docs/model.md).
    """
    d_gamma_x = t.nu_x + t.tau_phi * t.l_f * t.nu_psi  # (A10)
    d_k = np.zeros((3, 3))
    d_k[:, 0] = (t.tau_a, -1.0, 0.0)  # K_tyre, eq (17)
    d_c = t.nu_x * np.array([  # C_tyre, eq (17), with the exact model's factor nu_x
        [-t.tau_a**2, t.tau_a * d_gamma_x, 0.0],
        [t.tau_a, -d_gamma_x, 0.0],
        [0.0, 0.0, 0.0],
    ])
    return d_k, d_c


def perturbed_matrices(
    nm: NormalisedModel, lambda_x1: ArrayLike, gamma_xx: ArrayLike
) -> tuple[NDArray, NDArray, NDArray]:
    """``nm``'s M, C, K (..., 3, 3) moved to other lambda_x1, gamma_xx (broadcast), eq (17).

    Along :func:`gradient_directions`, all other terms held (the two independent, as in Fig 8).
    """
    t = nm.terms
    d_k, d_c = gradient_directions(t)
    dl, dg = np.broadcast_arrays(np.asarray(lambda_x1, dtype=float) - t.lambda_x1,
                                 np.asarray(gamma_xx, dtype=float) - t.gamma_xx)
    K = nm.K + dl[..., None, None] * d_k
    C = nm.C + dg[..., None, None] * d_c
    M = np.broadcast_to(nm.M, K.shape)
    return M, C, K


def stability_map(
    nm: NormalisedModel, lambda_x1_grid: ArrayLike, gamma_xx_grid: ArrayLike,
    rtol: float = DEFAULT_RTOL,
) -> NDArray:
    """Routh-Hurwitz stability over a grid of (lambda_x1 (A4), gamma_xx (A9)), Fig 8.

    ``out[i, j]`` (bool) is the verdict at ``lambda_x1_grid[i]``, ``gamma_xx_grid[j]``
    (marginal points False); for ``matplotlib.contour(x, y, z)`` pass ``z = out.T``.
    """
    lx = np.asarray(lambda_x1_grid, dtype=float).ravel()
    gx = np.asarray(gamma_xx_grid, dtype=float).ravel()
    L, G = np.meshgrid(lx, gx, indexing="ij")
    M, C, K = perturbed_matrices(nm, L, G)
    coeffs = normalised_characteristic_polynomial(M, C, K, nm.terms.zeta, 1.0)  # eq (16)
    return routh_hurwitz_stable_array(coeffs, rtol)


def critical_lambda_x1(
    nm: NormalisedModel, gamma_xx: float, lo: float = -1.0, hi: float = 3.0,
    tol: float = 1e-7,
) -> float:
    """The lambda_x1 where :func:`stability_map`'s boundary crosses gamma_xx = const.

    Bisection to ``tol`` between ``lo`` (stable) and ``hi`` (unstable); NaN if they are not.
    """

    def stable(lam: float) -> bool:
        M, C, K = perturbed_matrices(nm, lam, gamma_xx)
        return routh_hurwitz_stable(
            normalised_characteristic_polynomial(M, C, K, nm.terms.zeta))  # eq (16)

    if not stable(lo) or stable(hi):
        return math.nan
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    return 0.5 * (lo + hi)


def vary(nm: NormalisedModel, parameter: str, factor: float) -> NormalisedModel:
    """The normalised model with one of :data:`VARIABLE_PARAMETERS` times ``factor``.

    The matrices change by what the parameter's entries change in eq (17)'s closed forms,
    placed as the exact linearisation has them, everything else held (Fig 8's +-10 %); what
    each parameter moves is in docs/model.md.
    """
    if parameter not in VARIABLE_PARAMETERS:
        raise ValueError(f"unknown parameter {parameter!r}; expected one of "
                         f"{', '.join(VARIABLE_PARAMETERS)}")
    t = nm.terms
    M, C, K = nm.M.copy(), nm.C.copy(), nm.K.copy()
    stiffness, damping = dict(nm.stiffness), dict(nm.damping)
    if parameter == "zeta":
        return dataclasses.replace(nm, terms=dataclasses.replace(t, zeta=factor * t.zeta))
    if parameter == "I_theta":
        M[1, 1] *= factor
        new_t = dataclasses.replace(t, I_theta=factor * t.I_theta)
    elif parameter == "Phi_c":
        chain = nm.stiffness["chain"]
        K = K + (factor - 1.0) * chain
        stiffness["chain"] = factor * chain
        new_t = dataclasses.replace(t, Phi_c=factor * t.Phi_c)
    elif parameter == "nu_x":
        nu_x = factor * t.nu_x
        d_nu = nu_x - t.nu_x
        new_t = dataclasses.replace(  # (A10), (A11)
            t, nu_x=nu_x, Gamma_x=t.Gamma_x + t.gamma_xx * d_nu,
            Gamma_y=t.Gamma_y + t.gamma_yx * d_nu)
        change = _tyre_damping(new_t) - _tyre_damping(t)
        C = C + change
        damping["tangential"] = damping["tangential"] + change
    else:  # xi_R, sigma
        new_t = dataclasses.replace(t, **{parameter: factor * getattr(t, parameter)})
        change = _chain_block(new_t) - _chain_block(t)
        K = K + change
        stiffness["chain"] = stiffness["chain"] + change
    return dataclasses.replace(nm, M=M, C=C, K=K, stiffness=stiffness, damping=damping,
                               terms=new_t)

