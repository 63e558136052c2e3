"""Rear geometry: the chain drive, eqs (7)-(10), and the toroidal tyre, eqs (5), (6), (11), (14).

Every function is a pure expression of numpy ufuncs, so it broadcasts over arrays and
accepts complex arguments: the linearisation differentiates these functions by complex
step, which gives derivatives exact to rounding.

Angles: ``alpha`` swingarm angle (positive with the axle below the pivot), ``phi`` roll
(positive right side down), both in rad. Lengths in m.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from chatter_monitor.model.errors import OperatingPointError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = [
    "chain_angle",
    "chain_length",
    "loaded_radius",
    "penetration",
    "roll_joint_height",
    "rolling_radius",
    "sprocket_distance_sq",
    "swingarm_angle_from_load",
    "tangent_length",
    "toroid_centre_depth",
]


def sprocket_distance_sq(alpha: ArrayLike, p: MotorcycleParameters) -> NDArray:
    """d(alpha)^2, squared distance between the sprocket centres, eq (10)."""
    # eq (10)
    return p.l_sa**2 + p.l_p**2 + 2.0 * p.l_sa * p.l_p * np.cos(p.beta_p - alpha)


def tangent_length(alpha: ArrayLike, p: MotorcycleParameters) -> NDArray:
    """l_tc(alpha), length of the chain's tangent branch, eq (9)."""
    # eq (9)
    return np.sqrt(sprocket_distance_sq(alpha, p) - (p.r_p - p.r_c) ** 2)


def chain_angle(alpha: ArrayLike, delta: float, p: MotorcycleParameters) -> NDArray:
    """psi(alpha), angle between the loaded chain branch and the swingarm, eq (8).

    ``delta`` is +1 with the branch loaded by engine braking, -1 in drive.
    """
    d2 = sprocket_distance_sq(alpha, p)
    l_tc = np.sqrt(d2 - (p.r_p - p.r_c) ** 2)
    # eq (8)
    sin_psi = (
        l_tc * p.l_p * np.sin(p.beta_p - alpha)
        - delta * (p.r_p - p.r_c) * (p.l_sa + p.l_p * np.cos(p.beta_p - alpha))
    ) / d2
    return np.arcsin(sin_psi)


def chain_length(
    alpha: ArrayLike, theta: ArrayLike, delta: float, p: MotorcycleParameters
) -> NDArray:
    """l_c(alpha, theta), stretched length of the chain, eq (7), up to a constant.

    theta is the wheel angle relative to the rolling frame, measured against the steady
    rotation that the (infinite-inertia) front sprocket imposes, so eq (7)'s
    ``r_p theta_p - r_c theta`` reduces to ``-r_c theta`` plus a constant. The constant,
    with eq (7)'s psi(0), is absorbed into the free length l_fc, which the equilibrium
    sets from the chain stretch of eq (20).
    """
    # eq (7), constant terms dropped (see docstring)
    return (
        tangent_length(alpha, p)
        - delta * (p.r_p - p.r_c) * (alpha + chain_angle(alpha, delta, p))
        + delta * p.r_c * theta
    )


def toroid_centre_depth(alpha: ArrayLike, p: MotorcycleParameters) -> NDArray:
    """L_R(alpha) = h_f + l_sa sin(alpha) + R_r - rho_r: F to the toroid centre, eq (14)."""
    # eq (14), at any alpha (the paper evaluates it at alpha0)
    return p.h_f + p.l_sa * np.sin(alpha) + p.R_r - p.rho_r


def penetration(
    alpha: ArrayLike, phi: ArrayLike, z_f: ArrayLike, p: MotorcycleParameters
) -> NDArray:
    """z(alpha, phi), the tyre's normal deflection (positive into the ground), eq (6)."""
    # eq (6)
    return np.cos(phi) * toroid_centre_depth(alpha, p) - z_f + p.rho_r


def loaded_radius(z: ArrayLike, phi: ArrayLike, p: MotorcycleParameters) -> NDArray:
    """R_c, axle to contact point projected in the wheel plane, eq (5); z from eq (6)."""
    # eq (5)
    return p.R_r - p.rho_r + np.cos(phi) * (p.rho_r - z)


def rolling_radius(z: ArrayLike, phi: ArrayLike, p: MotorcycleParameters) -> NDArray:
    """R_R, the effective rolling radius: eq (5) with only a fraction eta of the deflection.

    The paper leaves the law open (its eta of (A4)-(A7)). A cambered rigid torus rolls on
    its geometric radius R_r - rho_r + cos(phi) rho_r; a loaded tyre rolls on a radius
    between its free and loaded ones, so only ``eta`` of the normal deflection counts.
    At zero camber this is the usual R_R = R_r - eta z.
    """
    return p.R_r - p.rho_r + np.cos(phi) * (p.rho_r - p.eta * z)


def roll_joint_height(phi: ArrayLike, p: MotorcycleParameters) -> NDArray:
    """z_f(phi), height of F when the swingarm angle is not measured.

    A frame point at height z_f_upright on a motorcycle rolling on toroidal tyres sits at
    rho_r + (z_f_upright - rho_r) cos(phi): it rolls about the crown centres' line.
    """
    return p.rho_r + (p.z_f_upright - p.rho_r) * np.cos(phi)


def swingarm_angle_from_load(
    fz: float, phi: float, z_f: float, p: MotorcycleParameters
) -> float:
    """alpha0 from the normal load, eq (19): eq (6) with z = -F_z0 / k_z from eq (11)."""
    # eq (19)
    s = ((-fz / p.k_z - p.rho_r + z_f) / np.cos(phi) - p.h_f - p.R_r + p.rho_r) / p.l_sa
    if not -1.0 < s < 1.0:
        raise OperatingPointError(
            f"swingarm angle from eq (19): sin(alpha0) = {s:.4g} is outside (-1, 1) for "
            f"fz = {fz:.4g} N, roll = {phi:.4g} rad, z_f = {z_f:.4g} m: the load and the roll "
            f"joint height are inconsistent with the geometry"
        )
    return float(np.arcsin(s))
