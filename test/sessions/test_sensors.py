"""The sensor model: sample instants, noise streams, quantisation."""

from __future__ import annotations

import numpy as np
import pytest

from chatter_monitor.sessions.sensors import (
    QuantitySpec,
    measure,
    noise_generator,
    quantise,
    sample_offsets_ns,
)


def test_sample_instants_are_exact_multiples_of_the_period_both_ends_included():
    offsets = sample_offsets_ns(200.0, 1.6)
    assert offsets.dtype == np.int64
    assert offsets.size == 321
    assert np.all(np.diff(offsets) == 5_000_000)
    assert offsets[-1] == 1_600_000_000
    assert sample_offsets_ns(3.0, 1.0).tolist() == [0, 333_333_333, 666_666_667, 1_000_000_000]


def test_quantise_rounds_to_the_nearest_step_and_zero_leaves_values_alone():
    assert quantise([0.04, 0.06, -0.06, 1.249], 0.1) == pytest.approx([0.0, 0.1, -0.1, 1.2])
    values = np.array([0.123456789, -3.0])
    out = quantise(values, 0.0)
    assert np.array_equal(out, values)
    assert out is not values


def test_readings_carry_the_stated_noise_and_land_on_the_resolution_grid():
    true = np.full(20_000, 150.0)
    reading = measure(true, QuantitySpec(noise_sd=2.0, resolution=0.1),
                      noise_generator(1, "wrench", "fz"))
    assert np.std(reading) == pytest.approx(2.0, rel=0.03)
    assert np.mean(reading) == pytest.approx(150.0, abs=0.05)
    assert np.allclose(reading / 0.1, np.round(reading / 0.1), atol=1e-6)
    assert np.array_equal(measure(true, QuantitySpec(), noise_generator(1, "wrench", "fz")),
                          true)


def test_noise_streams_depend_on_seed_sensor_and_quantity_only():
    def draw(seed, sensor, quantity):
        return noise_generator(seed, sensor, quantity).standard_normal(5)

    assert np.array_equal(draw(1, "imu", "roll"), draw(1, "imu", "roll"))
    assert not np.array_equal(draw(1, "imu", "roll"), draw(2, "imu", "roll"))
    assert not np.array_equal(draw(1, "imu", "roll"), draw(1, "imu", "yaw_rate"))
    assert not np.array_equal(draw(1, "imu", "roll"), draw(1, "speed", "roll"))
