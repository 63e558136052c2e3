"""Rear geometry: the chain, eqs (7)-(10), (20), the toroidal tyre, eqs (5), (6), (11), (14), (19).

Each function is its equation once, on the elementary functions ``m`` it is given: numpy
(the default; arrays, complex arguments) or :mod:`math` (one point on floats). ``p`` carries
the parameters by name (a parameter set or the linearisation's Constants). ``alpha`` > 0
with the axle below the pivot, ``phi`` > 0 right side down (rad); lengths in m.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np

from chatter_monitor.model.errors import OperatingPointError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray


__all__ = [
    "chain_angle",
    "chain_branch",
    "chain_length",
    "chain_stretch",
    "deflection",
    "loaded_radius",
    "penetration",
    "roll_joint_height",
    "roll_joint_height_at",
    "rolling_radius",
    "sin_chain_angle",
    "sin_swingarm_angle_from_load",
    "sprocket_distance_sq",
    "swingarm_angle_from_load",
    "tangent_length",
    "toroid_centre_depth",
]


_P = Any
"""the parameters by name (MotorcycleParameters or linearisation.Constants)"""


def sprocket_distance_sq(alpha: ArrayLike, p: _P, m: ModuleType = np) -> NDArray:
    """d(alpha)^2, squared distance between the sprocket centres, eq (10)."""
    # eq (10)
    return p.l_sa**2 + p.l_p**2 + 2.0 * p.l_sa * p.l_p * m.cos(p.beta_p - alpha)


def tangent_length(alpha: ArrayLike, p: _P, m: ModuleType = np) -> NDArray:
    """l_tc(alpha), length of the chain's tangent branch, eq (9)."""
    # eq (9)
    return m.sqrt(sprocket_distance_sq(alpha, p, m) - (p.r_p - p.r_c) ** 2)


def sin_chain_angle(alpha: ArrayLike, delta: Any, p: _P, m: ModuleType = np) -> NDArray:
    """The sine of psi(alpha), eq (8); ``delta`` +1 with engine braking, -1 in drive."""
    d2 = sprocket_distance_sq(alpha, p, m)
    # eq (8)
    return (m.sqrt(d2 - (p.r_p - p.r_c) ** 2) * p.l_p * m.sin(p.beta_p - alpha)
            - delta * (p.r_p - p.r_c) * (p.l_sa + p.l_p * m.cos(p.beta_p - alpha))) / d2


def chain_angle(alpha: ArrayLike, delta: Any, p: _P, m: ModuleType = np) -> NDArray:
    """psi(alpha), angle between the loaded chain branch and the swingarm, eq (8)."""
    return m.asin(sin_chain_angle(alpha, delta, p, m))


def chain_length(alpha: ArrayLike, theta: ArrayLike, delta: Any, p: _P,
                 m: ModuleType = np) -> NDArray:
    """l_c(alpha, theta), stretched length of the chain, eq (7), up to a constant.

    With theta against the sprocket's imposed rotation, eq (7)'s ``r_p theta_p - r_c theta``
    is ``-r_c theta`` plus a constant, absorbed in l_fc (docs/model.md).
    """
    # eq (7), constant terms dropped (see docstring)
    return (
        tangent_length(alpha, p, m)
        - delta * (p.r_p - p.r_c) * (alpha + chain_angle(alpha, delta, p, m))
        + delta * p.r_c * theta
    )


def chain_branch(drive_moment: Any) -> Any:
    """The delta of eq (20): the loaded branch, +1 (engine braking) unless the moment drives.

    ``drive_moment`` is what the chain balances about the axle (R_c F_x + M_brake at rest):
    the branch that keeps the stretch positive (a chain cannot push).
    """
    return 1.0 - 2.0 * (drive_moment > 0.0)


def chain_stretch(moment: Any, delta: Any, p: _P) -> Any:
    """Delta l_c, eq (20): the stretch whose chain force balances ``moment`` about the axle."""
    # eq (20), generalised to any moment the chain balances
    return -moment / (delta * p.r_c * p.k_c)


def deflection(fz: Any, p: _P) -> Any:
    """z0, the tyre's normal deflection under the SAE normal force ``fz``, eq (11)."""
    # eq (11): F_z = -k_z z
    return -fz / p.k_z


def toroid_centre_depth(alpha: ArrayLike, p: _P, m: ModuleType = np) -> NDArray:
    """L_R(alpha) = h_f + l_sa sin(alpha) + R_r - rho_r: F to the toroid centre, eq (14)."""
    # eq (14), at any alpha (the paper evaluates it at alpha0)
    return p.h_f + p.l_sa * m.sin(alpha) + p.R_r - p.rho_r


def penetration(alpha: ArrayLike, phi: ArrayLike, z_f: ArrayLike, p: _P,
                m: ModuleType = np) -> NDArray:
    """z(alpha, phi), the tyre's normal deflection (positive into the ground), eq (6)."""
    # eq (6)
    return m.cos(phi) * toroid_centre_depth(alpha, p, m) - z_f + p.rho_r


def roll_joint_height_at(alpha: ArrayLike, phi: ArrayLike, z: ArrayLike, p: _P,
                         m: ModuleType = np) -> NDArray:
    """z_f given the swingarm angle and the deflection: eq (6) solved for z_f."""
    # eq (6), solved for z_f
    return m.cos(phi) * toroid_centre_depth(alpha, p, m) + p.rho_r - z


def loaded_radius(z: ArrayLike, phi: ArrayLike, p: _P, m: ModuleType = np) -> NDArray:
    """R_c, axle to contact point projected in the wheel plane, eq (5); z from eq (6)."""
    # eq (5)
    return p.R_r - p.rho_r + m.cos(phi) * (p.rho_r - z)


def rolling_radius(z: ArrayLike, phi: ArrayLike, p: _P, m: ModuleType = np) -> NDArray:
    """R_R, the effective rolling radius: eq (5) with only a fraction eta of the deflection.

    The paper leaves the law open (its eta of (A4)-(A7)); the reading is in docs/model.md.
    """
    return p.R_r - p.rho_r + m.cos(phi) * (p.rho_r - p.eta * z)


def roll_joint_height(phi: ArrayLike, p: _P, m: ModuleType = np) -> NDArray:
    """z_f(phi), height of F when the swingarm angle is not measured.

    A frame point at height z_f_upright on a motorcycle rolling on toroidal tyres sits at
    rho_r + (z_f_upright - rho_r) cos(phi): it rolls about the crown centres' line.
    """
    return p.rho_r + (p.z_f_upright - p.rho_r) * m.cos(phi)


def sin_swingarm_angle_from_load(fz: ArrayLike, phi: ArrayLike, z_f: ArrayLike, p: _P,
                                 m: ModuleType = np) -> NDArray:
    """sin(alpha0) from the normal load, eq (19): eq (6) with z = -F_z0 / k_z, eq (11)."""
    # eq (19)
    return ((deflection(fz, p) - p.rho_r + z_f) / m.cos(phi) - p.h_f - p.R_r + p.rho_r) / p.l_sa


def swingarm_angle_from_load(fz: float, phi: float, z_f: float, p: _P) -> float:
    """alpha0 from the normal load, eq (19); raises where no swingarm angle gives it."""
    s = sin_swingarm_angle_from_load(fz, phi, z_f, p, math)
    if not -1.0 < s < 1.0:
        raise OperatingPointError(
            f"swingarm angle from eq (19): sin(alpha0) = {s:.4g} is outside (-1, 1) for "
            f"fz = {fz:.4g} N, roll = {phi:.4g} rad, z_f = {z_f:.4g} m: the load and the roll "
            f"joint height are inconsistent with the geometry"
        )
    return math.asin(s)
