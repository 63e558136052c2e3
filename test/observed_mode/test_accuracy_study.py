"""The accuracy study's arithmetic: the summary of a cell and Au's law."""

import math

import numpy as np
import pytest

from validation.observed_mode_accuracy import Z90, au_bound, summarise

LAM = complex(-1.0, 2 * math.pi * 19.0)  # zeta = 1 / |lambda|


def test_au_law_is_the_coefficient_of_variation_times_the_value():
    f_sd, zeta_sd = au_bound(LAM, 4.0)
    zeta = 1.0 / abs(LAM)
    cycles = 19.0 * 4.0
    assert f_sd == pytest.approx(19.0 * math.sqrt(zeta / (2 * math.pi * cycles)))
    assert zeta_sd == pytest.approx(math.sqrt(zeta / (2 * math.pi * 19.0 * 4.0)))
    assert au_bound(LAM, 16.0)[1] == pytest.approx(zeta_sd / 2)  # 1 / sqrt(T)


def test_a_cell_counts_bias_spread_and_coverage_of_the_usable_windows():
    f0, z0 = 19.0, 1.0 / abs(LAM)
    rng = np.random.default_rng(3)
    n = 4000
    rows = np.column_stack([f0 + 0.01 + 0.1 * rng.standard_normal(n), np.full(n, 0.1),
                            z0 + 0.002 * rng.standard_normal(n), np.full(n, 0.001)])
    rows[:10] = np.nan  # unusable windows
    s = summarise(rows, LAM)
    assert (s.windows, s.usable) == (n, n - 10)
    assert s.f_bias == pytest.approx(0.01, abs=0.005)
    assert s.f_sd == pytest.approx(0.1, rel=0.05)
    assert s.f_cover == pytest.approx(0.90, abs=0.02)  # se = sd: 90 % inside +- Z90 se
    assert s.z_cover == pytest.approx(math.erf(Z90 / 2 / math.sqrt(2)), abs=0.02)  # se = sd/2
    assert s.z_se == pytest.approx(0.001)


def test_a_cell_without_a_usable_window_is_nan():
    s = summarise(np.full((3, 4), np.nan), LAM)
    assert s.usable == 0
    assert math.isnan(s.f_bias)
