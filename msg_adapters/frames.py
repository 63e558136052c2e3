"""REP-103 to the paper's SAE convention, in one place.

REP-103 (ROS): x forward, y left, z up. SAE (the paper): x forward, y right, z down. A
vector changes sign in y and z; a yaw rate (about z) changes sign; a roll angle (about x,
which both share) keeps its sign: positive roll is right side down in both.
"""

from __future__ import annotations

import math

__all__ = ["quaternion_roll", "rep103_to_sae_vector", "rep103_to_sae_yaw_rate"]


def rep103_to_sae_vector(x: float, y: float, z: float) -> tuple[float, float, float]:
    """A REP-103 vector in SAE axes: (x, -y, -z)."""
    return (x, -y, -z)


def rep103_to_sae_yaw_rate(wz: float) -> float:
    """A REP-103 yaw rate (about z up) in SAE (about z down): -wz."""
    return -wz


def quaternion_roll(x: float, y: float, z: float, w: float) -> float:
    """Roll (rad) of a unit quaternion, the x rotation of the z-y'-x'' (yaw-pitch-roll) order.

    The same in REP-103 and SAE: positive right side down.
    """
    return math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
