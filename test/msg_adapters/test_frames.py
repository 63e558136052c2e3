"""REP-103 -> SAE, worked by hand: vectors flip y and z, yaw rates flip, roll keeps its sign."""

from __future__ import annotations

import math

import pytest

from msg_adapters import quaternion_roll, rep103_to_sae_vector, rep103_to_sae_yaw_rate


def test_a_vector_keeps_x_and_flips_y_and_z():
    assert rep103_to_sae_vector(1.0, 2.0, 3.0) == (1.0, -2.0, -3.0)


def test_the_ground_force_on_a_loaded_braking_rear_tyre_in_a_right_hand_turn():
    # REP-103 (x forward, y left, z up): the ground pushes the tyre back (braking), up
    # (load) and to the right (a right-hand turn's centripetal force), i.e. -y.
    fx, fy, fz = rep103_to_sae_vector(-42.0, -21.784, 155.0)
    # SAE (x forward, y right, z down): fx < 0 braking, fy > 0 to the right, fz < 0 under load
    assert (fx, fy, fz) == (-42.0, 21.784, -155.0)


def test_a_right_hand_turn_is_a_negative_rep103_yaw_rate_and_a_positive_sae_one():
    # clockwise seen from above: about z up that is negative, about z down positive
    assert rep103_to_sae_yaw_rate(-0.2) == 0.2
    assert rep103_to_sae_yaw_rate(0.2) == -0.2


def test_roll_of_a_pure_x_rotation():
    # +30 deg about x: REP-103 turns y (left) towards z (up), the left side rises; SAE turns
    # y (right) towards z (down): the right side goes down. Positive roll, right side down,
    # in both.
    half = math.radians(30.0) / 2
    assert quaternion_roll(math.sin(half), 0.0, 0.0, math.cos(half)) == pytest.approx(
        math.radians(30.0), abs=1e-15)
    assert quaternion_roll(-math.sin(half), 0.0, 0.0, math.cos(half)) == pytest.approx(
        -math.radians(30.0), abs=1e-15)


def test_roll_ignores_heading_and_pitch_in_the_yaw_pitch_roll_order():
    roll, pitch, yaw = math.radians(20.0), math.radians(10.0), math.radians(90.0)
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    # q = q_z(yaw) q_y(pitch) q_x(roll), written out
    w = cy * cp * cr + sy * sp * sr
    x = cy * cp * sr - sy * sp * cr
    y = cy * sp * cr + sy * cp * sr
    z = sy * cp * cr - cy * sp * sr
    assert quaternion_roll(x, y, z, w) == pytest.approx(roll, abs=1e-12)


def test_identity_is_upright():
    assert quaternion_roll(0.0, 0.0, 0.0, 1.0) == 0.0
