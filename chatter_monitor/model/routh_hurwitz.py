"""Routh-Hurwitz stability of the linear model, and stability maps like the paper's Fig 8.

The eigenvalue verdict (``analyse``, ``ModeSet.stable``) and this module's verdict come from
the same matrices but by independent arithmetic: here the characteristic polynomial
det(s^2 M + s C + K) is expanded exactly (cofactor expansion with polynomial products of the
entries, no eigenvalues) and tested with the Routh array. The paper uses the criterion on
the normalised eq (16) to draw its stability regions in the plane of the nondimensional tyre
gradients (lambda_x1, gamma_xx), section 3.4 and Fig 8; :func:`stability_map` does the same
on the exact normalised matrices of :func:`chatter_monitor.model.normalised.normalise`.

Every function that takes matrices or coefficients also takes stacks of them (leading axes),
so a 200 x 200 map is a handful of array operations.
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


# ---------------------------------------------------------------------------------------------
# Characteristic polynomial
# ---------------------------------------------------------------------------------------------


def _pmul(a: NDArray, b: NDArray) -> NDArray:
    """Products of polynomials stored along the last axis (ascending powers), batched."""
    n, m = a.shape[-1], b.shape[-1]
    out = np.zeros((*np.broadcast_shapes(a.shape[:-1], b.shape[:-1]), n + m - 1))
    for i in range(n):
        out[..., i:i + m] += a[..., i:i + 1] * b
    return out


def characteristic_polynomial(M: ArrayLike, C: ArrayLike, K: ArrayLike) -> NDArray:
    """Coefficients of det(s^2 M + s C + K), highest power first.

    The determinant of the 3x3 polynomial matrix is expanded by cofactors along its first
    row, the entries' products being exact polynomial products (discrete convolutions of
    the coefficient vectors): no eigenvalue enters, so the Routh-Hurwitz verdict built on
    it is independent of the eigenvalue one.

    Parameters
    ----------
    M, C, K : array_like, shape (..., 3, 3)
        Mass, damping and stiffness matrices of M q'' + C q' + K q = 0; leading axes
        broadcast (a stack of models gives a stack of polynomials).

    Returns
    -------
    numpy.ndarray, shape (..., 7)
        Coefficients of s^6, s^5, ..., s^0. The leading one is det(M), the last det(K).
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
    """Characteristic polynomial of the paper's normalised eq (16), highest power first.

    Eq (16) reads M q'' + C 2 zeta omega_n q' + K omega_n^2 q = 0 (C and K there are the
    totals C + C_tyre and K + K_chain + K_tyre), so the polynomial is
    det(s^2 M + s 2 zeta omega_n C + omega_n^2 K). With ``omega_n = 1`` it is the
    polynomial in the nondimensional s / omega_n, whose roots are the eigenvalues divided
    by omega_n > 0: the same stability verdict, better scaled coefficients.

    Parameters
    ----------
    M, C, K : array_like, shape (..., 3, 3)
        The normalised matrices, e.g. ``NormalisedModel.M``, ``.C``, ``.K``.
    zeta : float
        Damping ratio of the normalisation, (A12).
    omega_n : float, optional
        Natural frequency of the normalisation, (A12) (rad/s); 1 for nondimensional time.

    Returns
    -------
    numpy.ndarray, shape (..., 7)
        Coefficients of s^6, ..., s^0.
    """
    c_scale, k_scale = 2.0 * zeta * omega_n, omega_n**2
    return characteristic_polynomial(M, c_scale * np.asarray(C, dtype=float),
                                     k_scale * np.asarray(K, dtype=float))


# ---------------------------------------------------------------------------------------------
# Routh array
# ---------------------------------------------------------------------------------------------


def routh_first_column(coeffs: ArrayLike, rtol: float = DEFAULT_RTOL) -> NDArray:
    """First column of the Routh array, for inspection.

    The coefficients are first multiplied by the sign of the leading one, so the column
    starts positive; the polynomial is Hurwitz (all roots with negative real part) exactly
    when every entry is positive, and without zeros the number of sign changes is the
    number of roots in the right half-plane. An entry that is zero (a coefficient exactly,
    a computed entry to within ``rtol`` of the magnitudes it was formed from) makes the
    array undefined below it: the entry is returned as 0.0 and the rest as NaN, the
    marginal case (roots on or, within rounding, at the imaginary axis).

    Parameters
    ----------
    coeffs : array_like, shape (..., n + 1)
        Polynomial coefficients, highest power first, leading axes a batch. A single
        polynomial (1-D) may have leading zeros (they are dropped); in a batch the leading
        coefficient must be nonzero.
    rtol : float, optional
        Relative size below which a computed first-column entry counts as zero.

    Returns
    -------
    numpy.ndarray, shape (..., n + 1)
        The first column, row s^n first.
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
    """Routh-Hurwitz verdicts for a batch of polynomials (last axis: coefficients).

    Parameters
    ----------
    coeffs : array_like, shape (..., n + 1)
        Coefficients, highest power first, leading coefficient nonzero.
    rtol : float, optional
        See :func:`routh_first_column`.

    Returns
    -------
    numpy.ndarray of bool, shape (...)
        True where every root has a negative real part; marginal cases are False.
    """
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
    """Whether every root of one polynomial has a negative real part (Routh array).

    Parameters
    ----------
    coeffs : array_like, shape (n + 1,)
        Coefficients, highest power first; leading zeros are dropped, the sign of the
        leading coefficient does not matter.
    rtol : float, optional
        See :func:`routh_first_column`.

    Returns
    -------
    bool
        True if Hurwitz. A zero in the first column (a root on the imaginary axis, or a
        pair of roots symmetric about the origin) is reported as not stable.
    """
    c = np.trim_zeros(np.asarray(coeffs, dtype=float).ravel(), "f")
    if c.size == 0:
        raise ValueError("the zero polynomial has no roots to judge")
    return bool(routh_hurwitz_stable_array(c, rtol))


# ---------------------------------------------------------------------------------------------
# Stability maps in the tyre-gradient plane (paper section 3.4, Fig 8)
# ---------------------------------------------------------------------------------------------


def _tyre_damping(t: CompactTerms) -> NDArray:
    """The tyre damping block as the exact linearisation has it: nu_x times eq (17)'s C_tyre.

    The exact normalised tyre damping is nu_x times eq (17)'s C_tyre with (A9)'s gamma_ij,
    entry by entry: the slip velocities are divided by the rolling speed
    R_R0 omega0 = V_fx / nu_x where (A9) divides by V_fx (docs/model.md; eq (27)'s
    2 zeta nu_x omega_n prefactor carries the same extra nu_x).
    """
    return t.nu_x * paper_blocks(t)["C_tyre"]


def _chain_block(t: CompactTerms) -> NDArray:
    """The chain block as the exact linearisation has it, less its chain-curvature term.

    Phi_c [[sigma^2 / xi_R, delta sigma, 0], [delta sigma / xi_R, 1, 0], [0, 0, 0]]: xi_R
    divides where eq (17) prints it as a factor (docs/model.md); the [0, 0] curvature term
    (eq (17)'s sigma' part) does not depend on xi_R or sigma and is left out, so that it is
    held when they vary.
    """
    return t.Phi_c * np.array([
        [t.sigma**2 / t.xi_R, t.delta * t.sigma, 0.0],
        [t.delta * t.sigma / t.xi_R, 1.0, 0.0],
        [0.0, 0.0, 0.0],
    ])


def gradient_directions(t: CompactTerms) -> tuple[NDArray, NDArray]:
    """How eq (16)'s normalised matrices change with lambda_x1 and with gamma_xx.

    lambda_x1 (A4) enters only K_tyre's alpha column, (tau_a lambda_x1 - s_phi lambda_y1,
    -lambda_x1, -xi_z lambda_y1), eq (17), so dK/dlambda_x1 has the column (tau_a, -1, 0).
    gamma_xx (A9) enters C_tyre directly and through Gamma_x (A10), with
    dGamma_x/dgamma_xx = nu_x + tau_phi l_phi nu_psi =: G, so eq (17) gives dC/dgamma_xx
    rows (-tau_a^2, tau_a G, 0), (tau_a, -G, 0), (0, 0, 0); these are multiplied by nu_x,
    the factor by which the exact linearisation's tyre damping exceeds eq (17)'s printed
    C_tyre (see ``_tyre_damping``). The closed forms are linear in lambda_x1 and
    affine in gamma_xx, so the directions are exact for them.

    Parameters
    ----------
    t : CompactTerms
        The compact terms at the operating point.

    Returns
    -------
    dK_dlambda_x1, dC_dgamma_xx : numpy.ndarray, shape (3, 3)
        In eq (16)'s normalisation (C multiplies 2 zeta omega_n, K omega_n^2).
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
    """The exact normalised matrices moved to other values of lambda_x1 and gamma_xx.

    M, C, K of ``nm`` (the exact linearisation, normalised) plus the change that eq (17)'s
    closed forms give for lambda_x1 - nm.terms.lambda_x1 and gamma_xx - nm.terms.gamma_xx
    (see :func:`gradient_directions`, with the exact model's factor nu_x on C_tyre); all
    other terms are held. At the model's own values
    the matrices are ``nm``'s unchanged. lambda_x1 and gamma_xx are treated as independent
    coordinates, as the paper's Fig 8 does.

    Parameters
    ----------
    nm : NormalisedModel
        The normalised model at the operating point.
    lambda_x1, gamma_xx : array_like
        Target values; broadcast against each other.

    Returns
    -------
    M, C, K : numpy.ndarray, shape (..., 3, 3)
        Eq (16)'s normalised matrices (C to multiply 2 zeta omega_n, K omega_n^2).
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
    """Routh-Hurwitz stability over a grid of (lambda_x1, gamma_xx), as in the paper's Fig 8.

    At each grid point the exact normalised matrices are moved by
    :func:`perturbed_matrices` and the characteristic polynomial of eq (16) (in
    nondimensional time s / omega_n) is tested with the Routh array.

    Parameters
    ----------
    nm : NormalisedModel
        The normalised model at the operating point (possibly :func:`vary`-ed).
    lambda_x1_grid, gamma_xx_grid : array_like, 1-D
        Grid values of lambda_x1 (A4) and gamma_xx (A9).
    rtol : float, optional
        See :func:`routh_first_column`.

    Returns
    -------
    numpy.ndarray of bool, shape (len(lambda_x1_grid), len(gamma_xx_grid))
        ``out[i, j]`` is True where the model with ``lambda_x1_grid[i]`` and
        ``gamma_xx_grid[j]`` is stable (marginal points are False). For
        ``matplotlib.contour(x, y, z)`` pass ``z = out.T``.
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
    """The lambda_x1 at which the Routh-Hurwitz verdict turns unstable, at one gamma_xx.

    Bisection on the verdict of :func:`perturbed_matrices` between ``lo`` and ``hi``: the
    point where the boundary of :func:`stability_map` crosses the line gamma_xx = const.

    Parameters
    ----------
    nm : NormalisedModel
        The normalised model (possibly :func:`vary`-ed).
    gamma_xx : float
        The line of the plane to search along.
    lo, hi : float, optional
        Bracket: ``lo`` must be stable and ``hi`` unstable, otherwise the result is NaN.
    tol : float, optional
        Width of the final bracket.

    Returns
    -------
    float
        The critical lambda_x1, or NaN if the bracket does not straddle the boundary.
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
    """The normalised model with one nondimensional parameter of eq (16) scaled.

    The exact matrices change by what the parameter's entries change in eq (17)'s closed
    forms, in the placement the exact linearisation has them (docs/model.md), everything
    else held (the paper's practice in Fig 8 of varying one parameter by +-10 %):

    * ``I_theta`` (the paper's J_theta, (A15)): M[1, 1];
    * ``Phi_c`` (A16): the whole (exact) chain block, K_chain being proportional to it;
    * ``nu_x`` (A1): Gamma_x and Gamma_y, (A10)-(A11), in C_tyre's theta column, and the
      factor nu_x of the whole exact C_tyre (see :func:`gradient_directions`); its small
      eta-weighted part in lambda_ij through chi_x, chi_y of (A2)-(A7) is held;
    * ``xi_R`` (A20) and ``sigma`` (A8): their entries of K_chain, with xi_R dividing the
      [1, 0] and sigma^2 [0, 0] entries as in the exact model (eq (17) prints it as a
      factor: the two agree at xi_R = 1 but move in opposite directions), the chain
      curvature term (sigma') held;
    * ``zeta`` (A12): the damping of eq (16) as a whole, (C + C_tyre) 2 zeta omega_n, at
      fixed nondimensional tyre gradients.

    Parameters
    ----------
    nm : NormalisedModel
        The normalised model.
    parameter : str
        One of :data:`VARIABLE_PARAMETERS`.
    factor : float
        Multiplier, e.g. 1.1 for +10 %.

    Returns
    -------
    NormalisedModel
        A copy with M, C, K, the changed source block and ``terms`` updated (``A`` stays
        consistent with them).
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

