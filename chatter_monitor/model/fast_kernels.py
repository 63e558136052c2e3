"""The fast path's arithmetic: the equilibrium's linear model in closed form, shared by both paths.

The reference path (``equilibrium.py`` -> ``linear.py``) differentiates eqs (1)-(14) by
complex step on numpy arrays: exact, general and ~0.5 ms per operating point. Here the same
derivatives are written out by hand (chain rule through eqs (5)-(14) and the Magic Formula of
``tyre.py``), so one operating point costs a few hundred float operations. The functions
are built by :func:`make_kernels` from a set of elementary functions: with ``math`` they
run on Python floats (the online path, :mod:`chatter_monitor.model.fast`), with numpy
ufuncs on arrays of operating points (the offline path, :mod:`chatter_monitor.model.batched`;
also one point over an array of speeds: the online critical speed's full-search grid).
The arithmetic is the same text in both, so the two paths give the same numbers; the tests
(``test/model/test_fast.py``) check both against the reference ``linearise`` and
``tyre_gradients`` to rounding.

The linear model splits in two parts:

- ``static``: what depends on the measured state only (geometry, chain, the normal load, the
  tyre force gradients, the stationary tyre forces): the same at every forward speed;
- ``kinematic``: what the forward speed changes (yaw rate, wheel spin, the slips'
  derivatives, the tangential tyre terms, the gyroscopic coupling). A critical-speed search
  re-evaluates only this part.

Entries are named ``<part><row><column>`` with rows and columns 0, 1, 2 for alpha, theta,
phi (stiffness) or their rates (damping), as ``linear.LinearModel`` keeps them by source.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from functools import partial
from types import ModuleType
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from chatter_monitor.model import geometry

if TYPE_CHECKING:
    from chatter_monitor.model.parameters import MotorcycleParameters
    from chatter_monitor.model.tyre import TyreParameters

__all__ = [
    "Constants",
    "Kernels",
    "Kinematic",
    "Static",
    "TyreCoefficients",
    "TyreEvaluation",
    "constants",
    "make_kernels",
    "parameter_values",
]

class Constants(NamedTuple):
    """Parameter values and the combinations of them that the kernels use (SI)."""

    g: float
    J_why: float
    R_r: float
    rho_r: float
    k_z: float
    eta: float
    l_sa: float
    x_f: float
    h_f: float
    z_f_upright: float
    k_s: float
    c_s: float
    k_f: float
    c_f: float
    k_c: float
    r_c: float
    l_p: float
    beta_p: float
    r_p: float
    J_phi0: float
    """J_fxx + J_whx, the constant part of eq (A14)"""
    J_sax: float
    J_saz: float
    J_alpha: float
    """eq (A13)"""
    m_a: float
    """m_wh + eta_sa m_sa, the mass the swingarm carries at its axle"""
    m_t: float
    """m_wh + m_sa + eta_fr m_fr, the mass of eq (3)'s gravity term"""
    rpc: float
    """r_p - r_c"""
    r_off: float
    """R_r - rho_r"""
    tyre: TyreParameters


def parameter_values(p: MotorcycleParameters) -> dict[str, float]:
    """The plain (non-tyre) parameter values by name, what :func:`constants` reads."""
    return {n: float(getattr(p, n)) for n in p.scalar_names() if not n.startswith("tyre.")}


def constants(
    p: MotorcycleParameters, values: Mapping[str, float] | None = None,
    tyre: TyreParameters | None = None,
) -> Constants:
    """The kernels' constants of a parameter set.

    ``values`` (default :func:`parameter_values` of ``p``) and ``tyre`` (default ``p.tyre``)
    stand in for ``p``'s own: ``constants(p, {**parameter_values(p), "k_c": x})`` is
    ``constants(p.replace(k_c=x))`` without building the parameter set.
    """
    v = parameter_values(p) if values is None else values
    l_sa, m_wh, m_sa, eta_sa = v["l_sa"], v["m_wh"], v["m_sa"], v["eta_sa"]
    return Constants(
        g=v["g"], J_why=v["J_why"], R_r=v["R_r"], rho_r=v["rho_r"], k_z=v["k_z"],
        eta=v["eta"], l_sa=l_sa, x_f=v["x_f"], h_f=v["h_f"], z_f_upright=v["z_f_upright"],
        k_s=v["k_s"], c_s=v["c_s"], k_f=v["k_f"], c_f=v["c_f"], k_c=v["k_c"], r_c=v["r_c"],
        l_p=v["l_p"], beta_p=v["beta_p"], r_p=v["r_p"],
        J_phi0=v["J_fxx"] + v["J_whx"], J_sax=v["J_sax"], J_saz=v["J_saz"],
        # eq (A13)
        J_alpha=v["J_say"] + l_sa**2 * (m_sa * eta_sa**2 + m_wh),
        m_a=m_wh + eta_sa * m_sa, m_t=m_wh + m_sa + v["eta_fr"] * v["m_fr"],
        rpc=v["r_p"] - v["r_c"], r_off=v["R_r"] - v["rho_r"],
        tyre=p.tyre if tyre is None else tyre,
    )


class TyreCoefficients(NamedTuple):
    """The Magic Formula's load and camber factors at one (fz, camber), with derivatives.

    Suffix ``_f``: d/dfz (SAE fz); ``_c``: d/dcamber.
    """

    load: Any
    mu_scale: Any
    d_x: Any
    d_x_f: Any
    d_x_c: Any
    d_y: Any
    d_y_f: Any
    d_y_c: Any
    b_x: Any
    b_x_f: Any
    b_x_c: Any
    b_y: Any
    b_y_f: Any
    b_y_c: Any
    theta_gamma: Any
    theta_gamma_f: Any
    theta_gamma_c: Any


class TyreEvaluation(NamedTuple):
    """Fx, Fy at theoretical slips and their eight gradients (``tyre.TyreGradients``)."""

    fx: Any
    fy: Any
    c_sx_x: Any
    c_sy_x: Any
    c_fz_x: Any
    c_phi_x: Any
    c_sx_y: Any
    c_sy_y: Any
    c_fz_y: Any
    c_phi_y: Any
    theta_x: Any
    """argument of Fx0's sine (the branch rises while |theta_x| < pi/2)"""
    theta_y: Any
    """argument of Fy0's sine"""
    alpha_slip: Any
    """the practical slip angle"""


class Static(NamedTuple):
    """The speed-independent part of the equilibrium and its linear model."""

    sa: Any
    ca: Any
    sp: Any
    cp: Any
    L_R: Any
    """eq (14) at alpha0 (m)"""
    z: Any
    """eq (6) at the equilibrium (m)"""
    R_c: Any
    """eq (5) at the equilibrium (m)"""
    R_R: Any
    """rolling radius at the equilibrium (m)"""
    z_f: Any
    J_phi: Any
    """eq (A14)"""
    sin_psi: Any
    """eq (8)"""
    l_tc: Any
    """eq (9) (m)"""
    stretch: Any
    """Delta l_c, eq (20) (m)"""
    fz0: Any
    """-k_z z: the normal force the linearisation sees (N)"""
    dz_a: Any
    dz_p: Any
    dRR_a: Any
    dRR_p: Any
    fx_a: Any
    """dFx/dalpha through the load: C_Fz,x dFz/dalpha"""
    fx_p: Any
    """dFx/dphi through the load and the camber"""
    fy_a: Any
    fy_p: Any
    # stiffness by source (only the entries that can be nonzero)
    grav00: Any
    grav02: Any
    grav20: Any
    grav22: Any
    norm00: Any
    norm02: Any
    norm20: Any
    norm22: Any
    nstat00: Any
    nstat02: Any
    nstat20: Any
    nstat22: Any
    chain00: Any
    chain01: Any
    chain10: Any
    chain11: Any
    tstat00: Any
    tstat02: Any
    tstat10: Any
    tstat12: Any
    # their sum with the springs' k_s, k_f
    K00: Any
    K01: Any
    K02: Any
    K10: Any
    K11: Any
    K12: Any
    K20: Any
    K22: Any


class Kinematic(NamedTuple):
    """The speed-dependent part: frame motion, wheel spin and the tangential tyre terms."""

    yaw_rate: Any
    v_r: Any
    """rolling speed R_R0 omega0 (m/s)"""
    omega: Any
    """wheel spin speed (rad/s)"""
    v_fy: Any
    """frame lateral speed (m/s)"""
    dfx: tuple[Any, ...]
    """dFx/d(alpha, theta, phi, alpha', theta', phi')"""
    dfy: tuple[Any, ...]
    """dFy/d(...)"""
    # tangential stiffness (alpha and phi columns) and damping, and the gyroscopic damping
    tan00: Any
    tan02: Any
    tan10: Any
    tan12: Any
    tan20: Any
    tan22: Any
    ctan00: Any
    ctan01: Any
    ctan02: Any
    ctan10: Any
    ctan11: Any
    ctan12: Any
    ctan20: Any
    ctan21: Any
    ctan22: Any
    gyro12: Any


class Kernels(NamedTuple):
    """The closed-form functions, bound to one set of elementary functions."""

    tyre_coefficients: Callable[..., TyreCoefficients]
    tyre: Callable[..., TyreEvaluation]
    static: Callable[..., Static]
    kinematic: Callable[..., Kinematic]


def make_kernels(m: ModuleType) -> Kernels:
    """Bind the closed forms to elementary functions (:mod:`math` or numpy)."""
    sin, cos, atan, sqrt = m.sin, m.cos, m.atan, m.sqrt
    # the records are built positionally: a 50-field NamedTuple by keyword costs ~4 us
    _tyrecoefficients = partial(tuple.__new__, TyreCoefficients)
    _tyreevaluation = partial(tuple.__new__, TyreEvaluation)
    _static = partial(tuple.__new__, Static)
    _kinematic = partial(tuple.__new__, Kinematic)

    def tyre_coefficients(t: TyreParameters, fz: Any, camber: Any) -> TyreCoefficients:
        """``tyre._coefficients`` with its fz and camber derivatives."""
        load = -fz
        f0 = t.fz_nominal
        dfz = (load - f0) / f0
        cs = camber * camber
        num = 1.0 + t.mu_load * dfz
        den = 1.0 + t.mu_camber * cs
        ms = num / den
        # d(mu_scale)/dfz and /dcamber, and relative to mu_scale
        ms_f = -t.mu_load / (f0 * den)
        ms_c = -ms * (2.0 * t.mu_camber * camber) / den
        rf = ms_f / ms
        rc = ms_c / ms
        mu_x = t.mu_x0 * ms
        mu_y = t.mu_y0 * ms
        kden = 1.0 + t.kx_camber * cs
        b_x = t.kx0 / kden / (t.c_x * mu_x)
        b_y = t.ky0 / (t.c_y * mu_y)
        b_g = t.kgamma0 / (t.c_gamma * mu_y)
        bgc = b_g * camber
        w_g = t.c_gamma / (1.0 + bgc * bgc)
        return _tyrecoefficients((
            load,
            ms,  # mu_scale
            mu_x * load,  # d_x
            t.mu_x0 * (ms_f * load - ms),  # d_x_f
            t.mu_x0 * ms_c * load,  # d_x_c
            mu_y * load,  # d_y
            t.mu_y0 * (ms_f * load - ms),  # d_y_f
            t.mu_y0 * ms_c * load,  # d_y_c
            b_x,
            -b_x * rf,  # b_x_f
            -b_x * (2.0 * t.kx_camber * camber / kden + rc),  # b_x_c
            b_y,
            -b_y * rf,  # b_y_f
            -b_y * rc,  # b_y_c
            t.c_gamma * atan(bgc),  # theta_gamma
            w_g * (-b_g * rf) * camber,  # theta_gamma_f
            w_g * ((-b_g * rc) * camber + b_g),  # theta_gamma_c
        ))

    def weight(c: float, b: float, x: Any) -> tuple[Any, Any]:
        """cos(c atan(b x)) and its x derivative; with c = 1, cos(atan(u)) = 1/sqrt(1+u^2)."""
        u = b * x
        w = 1.0 / (1.0 + u * u)
        if c == 1.0:
            g = sqrt(w)
            return g, -u * g * w * b
        ang = c * atan(u)
        return cos(ang), -sin(ang) * c * b * w

    def tyre(t: TyreParameters, co: TyreCoefficients, sx: Any, sy: Any, full: bool = True,
             ) -> TyreEvaluation:
        """``tyre.tyre_forces`` and ``tyre.tyre_gradients`` in one pass (forward mode).

        With ``full`` False only the slip gradients are formed (what a Newton step on the
        slips needs); the load and camber ones are None.
        """
        one_plus = 1.0 + sx
        kappa = -sx / one_plus
        k_sx = -1.0 / (one_plus * one_plus)
        u = sy / one_plus
        alpha = -atan(u)
        a_u = -1.0 / (1.0 + u * u)
        a_sx = a_u * (-u / one_plus)
        a_sy = a_u / one_plus
        # the sine arguments and their derivatives with respect to B_x kappa, B_y alpha:
        # theta = c atan(b - e (b - atan(b))) (the same in fewer steps where e = 0)
        bk = co.b_x * kappa
        e = t.e_x
        if e == 0.0:
            th_x, w_x = t.c_x * atan(bk), t.c_x / (1.0 + bk * bk)
        else:
            inner = bk - e * (bk - atan(bk))
            th_x = t.c_x * atan(inner)
            w_x = t.c_x / (1.0 + inner * inner) * (1.0 - e * (1.0 - 1.0 / (1.0 + bk * bk)))
        th_x_sx = w_x * co.b_x * k_sx
        ba = co.b_y * alpha
        e = t.e_y
        if e == 0.0:
            th_y, w_y = t.c_y * atan(ba), t.c_y / (1.0 + ba * ba)
        else:
            inner = ba - e * (ba - atan(ba))
            th_y = t.c_y * atan(inner)
            w_y = t.c_y / (1.0 + inner * inner) * (1.0 - e * (1.0 - 1.0 / (1.0 + ba * ba)))
        th_y = th_y + co.theta_gamma
        wb_y = w_y * co.b_y
        th_y_sx = wb_y * a_sx
        th_y_sy = wb_y * a_sy
        # combined-slip weights g = cos(c atan(b x)) and dg/dx
        g_xa, g_xa_a = weight(t.c_xa, t.b_xa, alpha)
        g_yk, g_yk_k = weight(t.c_yk, t.b_yk, kappa)
        s_x, c_x = sin(th_x), cos(th_x)
        s_y, c_y = sin(th_y), cos(th_y)
        f0x = co.d_x * s_x
        f0y = co.d_y * s_y
        gdc_x = g_xa * co.d_x * c_x
        gdc_y = g_yk * co.d_y * c_y
        gf_x = g_xa_a * f0x
        if full:
            wk_x = w_x * kappa
            wa_y = w_y * alpha
            c_fz_x = g_xa * co.d_x_f * s_x + gdc_x * (wk_x * co.b_x_f)
            c_phi_x = g_xa * co.d_x_c * s_x + gdc_x * (wk_x * co.b_x_c)
            c_fz_y = g_yk * co.d_y_f * s_y + gdc_y * (wa_y * co.b_y_f + co.theta_gamma_f)
            c_phi_y = g_yk * co.d_y_c * s_y + gdc_y * (wa_y * co.b_y_c + co.theta_gamma_c)
        else:
            c_fz_x = c_phi_x = c_fz_y = c_phi_y = None
        return _tyreevaluation((
            g_xa * f0x,  # fx
            g_yk * f0y,  # fy
            gf_x * a_sx + gdc_x * th_x_sx,  # c_sx_x
            gf_x * a_sy,  # c_sy_x
            c_fz_x,
            c_phi_x,
            g_yk_k * k_sx * f0y + gdc_y * th_y_sx,  # c_sx_y
            gdc_y * th_y_sy,  # c_sy_y
            c_fz_y,
            c_phi_y,
            th_x,  # theta_x
            th_y,  # theta_y
            alpha,  # alpha_slip
        ))

    def static(c: Constants, alpha: Any, phi: Any, z_f: Any, delta: Any, stretch: Any,
               te: TyreEvaluation) -> Static:
        """The speed-independent equilibrium quantities and stiffness parts.

        ``delta`` and ``stretch`` are eq (20)'s chain branch and stretch; ``te`` is the tyre
        at the equilibrium slips, load and camber (its Fx, Fy are the stationary forces).
        """
        l_sa = c.l_sa
        sa, ca = sin(alpha), cos(alpha)
        sp, cp = sin(phi), cos(phi)
        # eq (14), (6), (5), rolling radius; their alpha and phi derivatives
        l_r = geometry.toroid_centre_depth(alpha, c, m)
        z = geometry.penetration(alpha, phi, z_f, c, m)
        r_c = geometry.loaded_radius(z, phi, c, m)
        r_r = geometry.rolling_radius(z, phi, c, m)
        lca = l_sa * ca
        dz_a = cp * lca
        dz_p = -sp * l_r
        drc_a = -cp * dz_a
        drc_p = -sp * (c.rho_r - z) - cp * dz_p
        drr_a = -cp * c.eta * dz_a
        drr_p = -sp * (c.rho_r - c.eta * z) - cp * c.eta * dz_p
        # eq (11): Fz = -k_z z
        fz0 = -c.k_z * z
        dfz_a = -c.k_z * dz_a
        dfz_p = -c.k_z * dz_p
        fx0, fy0 = te.fx, te.fy
        # chain, eqs (7)-(10): psi(alpha) and the stretch's alpha derivative
        bma = c.beta_p - alpha
        sb, cb = sin(bma), cos(bma)
        l_p = c.l_p
        d2 = geometry.sprocket_distance_sq(alpha, c, m)
        d2_a = 2.0 * l_sa * l_p * sb
        l_tc = geometry.tangent_length(alpha, c, m)
        l_tc_a = 0.5 * d2_a / l_tc
        num_a = l_tc_a * l_p * sb - l_tc * l_p * cb - delta * c.rpc * l_p * sb
        sin_psi = geometry.sin_chain_angle(alpha, delta, c, m)
        sin_psi_a = (num_a - sin_psi * d2_a) / d2
        cos_psi = sqrt(1.0 - sin_psi * sin_psi)
        ds_a = l_tc_a - delta * c.rpc * (1.0 + sin_psi_a / cos_psi)
        kc_s = c.k_c * stretch
        chain00 = l_sa * (sin_psi_a * kc_s + sin_psi * c.k_c * ds_a)
        chain01 = l_sa * sin_psi * c.k_c * delta * c.r_c
        chain10 = delta * c.r_c * c.k_c * ds_a
        chain11 = c.r_c * c.r_c * c.k_c * (delta * delta)
        # gravity, eqs (1) and (3)
        mg = c.m_a * c.g
        grav00 = l_sa * sa * cp * mg
        grav02 = lca * sp * mg
        grav20 = sp * lca * mg
        grav22 = cp * (c.h_f * c.m_t + l_sa * sa * c.m_a) * c.g
        # the normal force through its levers: variation and stationary part
        b_az = lca * cp
        b_pz = -l_r * sp
        norm00 = -b_az * dfz_a
        norm02 = -b_az * dfz_p
        norm20 = -b_pz * dfz_a
        norm22 = -b_pz * dfz_p
        nstat00 = l_sa * sa * cp * fz0
        nstat02 = lca * sp * fz0
        nstat20 = lca * sp * fz0
        nstat22 = l_r * cp * fz0
        # the stationary tangential forces times their levers' derivatives
        tstat00 = -(lca * fx0 + l_sa * sa * sp * fy0)
        tstat02 = lca * cp * fy0
        tstat10 = drc_a * fx0
        tstat12 = drc_p * fx0
        return _static((
            sa,
            ca,
            sp,
            cp,
            l_r,  # L_R
            z,
            r_c,  # R_c
            r_r,  # R_R
            z_f,
            c.J_phi0 + c.J_sax * ca * ca + c.J_saz * sa * sa,  # J_phi
            sin_psi,
            l_tc,
            stretch,
            fz0,
            dz_a,
            dz_p,
            drr_a,  # dRR_a
            drr_p,  # dRR_p
            te.c_fz_x * dfz_a,  # fx_a
            te.c_fz_x * dfz_p + te.c_phi_x,  # fx_p
            te.c_fz_y * dfz_a,  # fy_a
            te.c_fz_y * dfz_p + te.c_phi_y,  # fy_p
            grav00,
            grav02,
            grav20,
            grav22,
            norm00,
            norm02,
            norm20,
            norm22,
            nstat00,
            nstat02,
            nstat20,
            nstat22,
            chain00,
            chain01,
            chain10,
            chain11,
            tstat00,
            tstat02,
            tstat10,
            tstat12,
            c.k_s + grav00 + norm00 + nstat00 + chain00 + tstat00,  # K00
            chain01,  # K01
            grav02 + norm02 + nstat02 + tstat02,  # K02
            chain10 + tstat10,  # K10
            chain11,  # K11
            tstat12,  # K12
            grav20 + norm20 + nstat20,  # K20
            c.k_f + grav22 + norm22 + nstat22,  # K22
        ))

    def kinematic(c: Constants, s: Static, speed: Any, yaw_rate: Any, sx: Any, sy: Any,
                  te: TyreEvaluation) -> Kinematic:
        """The speed-dependent quantities at forward speed ``speed`` and ``yaw_rate``.

        ``sx``, ``sy`` are the equilibrium slips (speed-independent: the forces fix them).
        The rolling speed is returned unchecked (the caller rejects v_r <= 0).
        """
        l_sa, sp, ca, sa = c.l_sa, s.sp, s.ca, s.sa
        v_cx = speed + yaw_rate * s.L_R * sp
        v_r = v_cx / (1.0 + sx)
        omega = v_r / s.R_R
        lcas = l_sa * ca * sp
        v_fy = sy * v_r + yaw_rate * (c.x_f + l_sa * ca)
        # slips' derivatives: sigma_x = v_cx / v_r - 1, sigma_y = v_cy / v_r
        inv = 1.0 / v_r
        opx = 1.0 + sx
        dvr_a = s.dRR_a * omega
        dvr_p = s.dRR_p * omega
        dsx_a = (yaw_rate * l_sa * ca * sp - opx * dvr_a) * inv
        dsx_p = (yaw_rate * s.L_R * s.cp - opx * dvr_p) * inv
        dsx_ad = l_sa * sa * inv
        dsx_td = -opx * s.R_R * inv
        dsy_a = (yaw_rate * l_sa * sa - sy * dvr_a) * inv
        dsy_p = -sy * dvr_p * inv
        dsy_ad = -lcas * inv
        dsy_td = -sy * s.R_R * inv
        dsy_pd = -s.z_f * inv
        xs, xy = te.c_sx_x, te.c_sy_x
        ys, yy = te.c_sx_y, te.c_sy_y
        fx_a = xs * dsx_a + xy * dsy_a + s.fx_a
        fx_p = xs * dsx_p + xy * dsy_p + s.fx_p
        fx_ad = xs * dsx_ad + xy * dsy_ad
        fx_td = xs * dsx_td + xy * dsy_td
        fx_pd = xy * dsy_pd
        fy_a = ys * dsx_a + yy * dsy_a + s.fy_a
        fy_p = ys * dsx_p + yy * dsy_p + s.fy_p
        fy_ad = ys * dsx_ad + yy * dsy_ad
        fy_td = ys * dsx_td + yy * dsy_td
        fy_pd = yy * dsy_pd
        # the levers B0: row alpha (l_sa sin, -l_sa cos sin), theta (-R_c), phi (-z_f)
        ba_x = l_sa * sa
        zf, rc = s.z_f, s.R_c
        zero = 0.0 * speed
        return _kinematic((
            yaw_rate,
            v_r,
            omega,
            v_fy,
            (fx_a, zero, fx_p, fx_ad, fx_td, fx_pd),  # dfx
            (fy_a, zero, fy_p, fy_ad, fy_td, fy_pd),  # dfy
            -(ba_x * fx_a - lcas * fy_a),  # tan00
            -(ba_x * fx_p - lcas * fy_p),  # tan02
            rc * fx_a,  # tan10
            rc * fx_p,  # tan12
            zf * fy_a,  # tan20
            zf * fy_p,  # tan22
            -(ba_x * fx_ad - lcas * fy_ad),  # ctan00
            -(ba_x * fx_td - lcas * fy_td),  # ctan01
            -(ba_x * fx_pd - lcas * fy_pd),  # ctan02
            rc * fx_ad,  # ctan10
            rc * fx_td,  # ctan11
            rc * fx_pd,  # ctan12
            zf * fy_ad,  # ctan20
            zf * fy_td,  # ctan21
            zf * fy_pd,  # ctan22
            -c.J_why * s.cp * yaw_rate,  # gyro12
        ))

    return Kernels(tyre_coefficients, tyre, static, kinematic)


SCALAR = make_kernels(math)
"""The kernels on Python floats (the online path)."""

ARRAY = make_kernels(np)
"""The kernels on numpy arrays (the offline path, and the online critical-speed grid)."""
