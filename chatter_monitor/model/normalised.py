"""The paper's normalised form, eqs (15)-(17), and its compact terms, (A1)-(A20).

``normalise`` scales the exact linear model into eq (16)'s form in eq (15)'s coordinates
(rows divided by m_alpha l_a, m_alpha R_c0, m_alpha l_f: the only choice giving eq (17)'s
M = diag(1, I_theta, I_phi), docs/model.md), the eigenvalues unchanged. ``compact_terms``
evaluates the appendix's symbols and ``paper_blocks`` eq (17)'s closed forms as printed,
which the Fig 8 maps move the matrices with.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from chatter_monitor.model.equations import roll_inertia, swingarm_inertia
from chatter_monitor.model.geometry import chain_length
from chatter_monitor.model.linearisation import state_matrix

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from chatter_monitor.model.equilibrium import Equilibrium
    from chatter_monitor.model.linearisation import LinearModel
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = [
    "CompactTerms",
    "NormalisedModel",
    "compact_terms",
    "normalise",
    "paper_blocks",
]


@dataclass(frozen=True)
class CompactTerms:
    """The appendix's compact notation at one equilibrium, (A1)-(A20), with eq (14), (15)."""

    l_a: float
    """l_alpha = l_sa cos(alpha0), eq (15) (m)"""
    l_f: float
    """l_phi = L_R cos(phi0), eq (15) (m)"""
    L_R: float
    """eq (14) (m)"""
    R_c0: float
    """loaded radius, eq (5) (m)"""
    R_R0: float
    """rolling radius (m)"""
    omega0: float
    """wheel spin speed (rad/s)"""
    nu_x: float
    """(A1)"""
    nu_y: float
    """(A1)"""
    nu_psi: float
    """(A1) (1/m)"""
    chi_x: float
    """(A2) (N)"""
    chi_y: float
    """(A3) (N)"""
    k: float
    """'total system stiffness', (A17) (N/m)"""
    m_alpha: float
    """J_alpha / l_a^2, (A15) (kg)"""
    omega_n: float
    """sqrt(k / m_alpha), (A12) (rad/s)"""
    zeta: float
    """c_s / (2 l_a^2 sqrt(k m_alpha)), (A12)"""
    I_theta: float
    """(A15)"""
    I_phi: float
    """(A15)"""
    psi_f: float
    """(A16)"""
    Phi_c: float
    """(A16)"""
    Phi_z: float
    """(A16)"""
    Phi_f: float
    """(A16)"""
    g_mphi: float
    """(A18)"""
    g_phi: float
    """(A19)"""
    xi_z: float
    """(A20)"""
    xi_R: float
    """(A20)"""
    sigma: float
    """chain geometry, (A8)"""
    sigma_p: float
    """sigma', (A8)"""
    lambda_x1: float
    """(A4)"""
    lambda_x2: float
    """(A5), with R'_c0 read as dR_c/dphi / tan(phi0) (see docs/model.md)"""
    lambda_y1: float
    """(A6)"""
    lambda_y2: float
    """(A7)"""
    gamma_xx: float
    """(A9)"""
    gamma_xy: float
    """(A9)"""
    gamma_yx: float
    """(A9)"""
    gamma_yy: float
    """(A9)"""
    Gamma_x: float
    """(A10)"""
    Gamma_y: float
    """(A11)"""
    tau_a: float
    """tan(alpha0)"""
    s_phi: float
    """sin(phi0)"""
    tau_phi: float
    """tan(phi0)"""
    delta: float
    """chain activation"""


def compact_terms(eq: Equilibrium, p: MotorcycleParameters) -> CompactTerms:
    """Evaluate (A1)-(A20) at an equilibrium."""
    a0, f0 = eq.alpha0, eq.phi0
    c_a, t_a = math.cos(a0), math.tan(a0)
    c_f, s_f, t_f = math.cos(f0), math.sin(f0), math.tan(f0)
    u, gr = eq.inputs, eq.gradients
    l_a = p.l_sa * c_a  # eq (15)
    l_f = eq.L_R0 * c_f  # eq (15)
    m_a = p.m_a
    v_r = eq.R_R0 * eq.omega0
    # (A1)
    nu_x, nu_y, nu_psi = u.V_fx / v_r, u.V_fy / v_r, u.Omega_fz / v_r
    yaw_lever = p.x_f + p.l_sa * c_a
    # (A2), (A3)
    chi_x = gr.c_sx_x * nu_x + gr.c_sy_x * nu_y + (
        gr.c_sx_x * s_f * eq.L_R0 - gr.c_sy_x * yaw_lever) * nu_psi
    chi_y = gr.c_sx_y * nu_x + gr.c_sy_y * nu_y + (
        gr.c_sx_y * s_f * eq.L_R0 - gr.c_sy_y * yaw_lever) * nu_psi
    # (A17)
    k = p.k_s / l_a**2 + p.k_z * c_f**2 + t_a * c_f * m_a * p.g / l_a
    # (A15), (A12)
    m_alpha = swingarm_inertia(p) / l_a**2
    omega_n = math.sqrt(k / m_alpha)
    zeta = p.c_s / (2.0 * l_a**2 * math.sqrt(k * m_alpha))
    # (A15)
    j_phi = roll_inertia(a0, p, math)
    i_theta = p.J_why / (m_alpha * eq.R_c0 * eq.R_R0)
    i_phi = j_phi / (m_alpha * l_f**2)
    # (A16), (A18), (A19), (A20)
    psi_f = p.c_f * l_a**2 / (p.c_s * l_f**2)
    phi_c = p.k_c * p.r_c**2 / (k * eq.R_c0 * eq.R_R0)
    phi_z = p.k_z / k
    phi_f = p.k_f / (k * l_f**2)
    g_mphi = m_a * p.g / (k * l_f)
    g_phi = c_f * (p.m_t * p.h_f + t_a * m_a * l_a) * p.g / (k * l_f**2)
    xi_z = u.z_f / l_f
    xi_r = eq.R_c0 / eq.R_R0
    # (A8)
    l_c0 = float(np.real(chain_length(a0, 0.0, eq.inputs.delta, p)))
    sigma = math.sin(eq.psi0) * eq.R_c0 / (c_a * p.r_c)
    sigma_p = (1.0 / l_c0 - 1.0 / (p.l_sa * math.cos(eq.psi0))) * eq.chain_stretch / (
        math.tan(eq.psi0) ** 2)
    # R'_c0: the loaded radius' roll derivative over tan(phi0), so that tau_phi R'_c0 is
    # dR_c/dphi (eq (5), (6)); the paper does not define it
    r_c_prime = c_f * (c_f * eq.L_R0 - p.rho_r + eq.z0)
    # (A4)-(A7)
    lambda_x1 = (c_f * gr.c_fz_x * phi_z - c_f**2 * p.eta / (k * eq.R_R0) * chi_x
                 - (s_f * gr.c_sx_x + t_a * gr.c_sy_x) * nu_psi / k)
    lambda_x2 = t_f * gr.c_fz_x * phi_z + (
        (gr.c_phi_x - t_f * p.eta * r_c_prime / eq.R_R0 * chi_x) / l_f + gr.c_sx_x * nu_psi) / k
    lambda_y1 = (c_f * gr.c_fz_y * phi_z - c_f**2 * p.eta / (k * eq.R_R0) * chi_y
                 - (s_f * gr.c_sx_y + t_a * gr.c_sy_y) * nu_psi / k)
    lambda_y2 = t_f * gr.c_fz_y * phi_z + (
        (gr.c_phi_y - t_f * p.eta * r_c_prime / eq.R_R0 * chi_y) / l_f + gr.c_sx_y * nu_psi) / k
    # (A9)
    g_scale = l_a**2 / (p.c_s * u.V_fx)
    gxx, gxy = gr.c_sx_x * g_scale, gr.c_sy_x * g_scale
    gyx, gyy = gr.c_sx_y * g_scale, gr.c_sy_y * g_scale
    # (A10), (A11); x_f + l_alpha is the yaw lever of the contact point
    gamma_x = gxx * nu_x + gxy * nu_y + (gxx * t_f * l_f - gxy * (p.x_f + l_a)) * nu_psi
    gamma_y = gyx * nu_x + gyy * nu_y + (gyx * t_f * l_f - gyy * (p.x_f + l_a)) * nu_psi
    return CompactTerms(
        l_a=l_a, l_f=l_f, L_R=eq.L_R0, R_c0=eq.R_c0, R_R0=eq.R_R0, omega0=eq.omega0,
        nu_x=nu_x, nu_y=nu_y, nu_psi=nu_psi, chi_x=chi_x, chi_y=chi_y, k=k, m_alpha=m_alpha,
        omega_n=omega_n, zeta=zeta, I_theta=i_theta, I_phi=i_phi, psi_f=psi_f, Phi_c=phi_c,
        Phi_z=phi_z, Phi_f=phi_f, g_mphi=g_mphi, g_phi=g_phi, xi_z=xi_z, xi_R=xi_r,
        sigma=sigma, sigma_p=sigma_p, lambda_x1=lambda_x1, lambda_x2=lambda_x2,
        lambda_y1=lambda_y1, lambda_y2=lambda_y2, gamma_xx=gxx, gamma_xy=gxy, gamma_yx=gyx,
        gamma_yy=gyy, Gamma_x=gamma_x, Gamma_y=gamma_y, tau_a=t_a, s_phi=s_f, tau_phi=t_f,
        delta=eq.inputs.delta,
    )


@dataclass(frozen=True)
class NormalisedModel:
    """Eq (16): M q'' + C 2 zeta omega_n q' + K omega_n^2 q = 0 in eq (15)'s coordinates.

    ``stiffness`` and ``damping`` are the dimensional model's source blocks, normalised.
    """

    M: NDArray
    C: NDArray
    K: NDArray
    stiffness: dict[str, NDArray]
    damping: dict[str, NDArray]
    terms: CompactTerms

    @property
    def A(self) -> NDArray:  # noqa: N802 - the state matrix's usual symbol
        """First-order state matrix in (q, q') of eq (15): same eigenvalues as the model's."""
        t = self.terms
        return state_matrix(self.M, 2.0 * t.zeta * t.omega_n * self.C, t.omega_n**2 * self.K)


def normalise(lm: LinearModel, eq: Equilibrium, p: MotorcycleParameters) -> NormalisedModel:
    """Scale the dimensional linear model into the paper's eq (16) form."""
    t = compact_terms(eq, p)
    rows = 1.0 / (t.m_alpha * np.array([t.l_a, t.R_c0, t.l_f]))
    cols = 1.0 / np.array([t.l_a, t.R_R0, t.l_f])  # q_dimensional = cols * q, eq (15)

    def scaled(x: NDArray, factor: float) -> NDArray:
        return rows[:, None] * x * cols[None, :] / factor

    c_unit, k_unit = 2.0 * t.zeta * t.omega_n, t.omega_n**2
    return NormalisedModel(
        M=scaled(lm.M, 1.0),
        C=scaled(lm.C, c_unit),
        K=scaled(lm.K, k_unit),
        stiffness={name: scaled(b, k_unit) for name, b in lm.stiffness.items()},
        damping={name: scaled(b, c_unit) for name, b in lm.damping.items()},
        terms=t,
    )


def paper_blocks(t: CompactTerms) -> dict[str, NDArray]:
    """The closed forms of eq (17): M, C, C_tyre, K, K_chain, K_tyre as printed."""
    s, ta, tf, xz = t.s_phi, t.tau_a, t.tau_phi, t.xi_z
    gxx, gxy, gyx, gyy = t.gamma_xx, t.gamma_xy, t.gamma_yx, t.gamma_yy
    k13 = -s * (t.Phi_z - t.g_mphi)
    # eq (17)
    return {
        "M": np.diag([1.0, t.I_theta, t.I_phi]),
        "C": np.diag([1.0, 0.0, t.psi_f]),
        "C_tyre": np.array([
            [-ta**2 * gxx + ta * s * (gxy + gyx) - s**2 * gyy, ta * t.Gamma_x - s * t.Gamma_y,
             xz * (ta * gxy - s * gyy)],
            [ta * gxx - s * gxy, -t.Gamma_x, -xz * gxy],
            [xz * (ta * gyx - s * gyy), -xz * t.Gamma_y, -xz**2 * gyy],
        ]),
        "K": np.array([
            [1.0, 0.0, k13],
            [0.0, 0.0, 0.0],
            [k13, 0.0, t.Phi_f + tf**2 * t.Phi_z + t.g_phi],
        ]),
        "K_chain": t.Phi_c * np.array([
            [t.xi_R * t.sigma**2 * (1.0 + t.sigma_p), t.delta * t.sigma, 0.0],
            [t.delta * t.xi_R * t.sigma, 1.0, 0.0],
            [0.0, 0.0, 0.0],
        ]),
        "K_tyre": np.array([
            [ta * t.lambda_x1 - s * t.lambda_y1, 0.0, -(ta * t.lambda_x2 - s * t.lambda_y2)],
            [-t.lambda_x1, 0.0, t.lambda_x2],
            [-xz * t.lambda_y1, 0.0, xz * t.lambda_y2],
        ]),
    }
