import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from chatter_monitor.model import MODE_NAMES, modal_analysis
from chatter_monitor.model.linearisation import state_matrix


def test_mode_figures_follow_their_definitions(region_reports):
    for report in region_reports:
        for mode in report.modes:
            lam = mode.eigenvalue
            assert lam.imag >= 0.0
            assert_allclose(mode.frequency_hz, lam.imag / (2 * math.pi), rtol=1e-15)
            assert_allclose(mode.damping_ratio, -lam.real / abs(lam), rtol=1e-15)
            assert_allclose(max(mode.magnitudes.values()), 1.0, rtol=1e-15)
        assert report.stable == all(m.real_part < 0.0 for m in report.modes)


def test_each_eigenvalue_is_an_eigenvalue_of_the_state_matrix(region_reports):
    for report in region_reports:
        a = report.linear.A
        for mode in report.modes:
            # the 6x6 system's determinant vanishes at the eigenvalue
            residual = np.linalg.svd(a - mode.eigenvalue * np.eye(6), compute_uv=False)[-1]
            assert residual < 1e-9 * np.abs(a).max()


def _rotating_pair(angle: float):
    """A 3-DOF system whose alpha/theta modes keep their frequencies (17 and 17.4 Hz) while
    their shapes rotate by `angle`: at 45 deg which coordinate dominates each mode flips."""
    w1, w2 = 2 * math.pi * 17.0, 2 * math.pi * 17.4
    c, s = math.cos(angle), math.sin(angle)
    rot = np.array([[c, -s], [s, c]])
    k = np.zeros((3, 3))
    k[:2, :2] = rot @ np.diag([w1**2, w2**2]) @ rot.T
    k[2, 2] = (2 * math.pi * 2.0) ** 2
    c_mat = 0.01 * np.sqrt(np.abs(k)) + np.diag([1.0, 0.5, 2.0])
    return state_matrix(np.eye(3), c_mat, k)


def test_tracking_keeps_labels_where_mode_shapes_turn_into_each_other():
    angles = np.radians(np.linspace(30.0, 60.0, 31))
    systems = [(_rotating_pair(a), (1.0, 1.0, 1.0)) for a in angles]
    modes = None
    tracked = []
    for a, s in systems:  # each point labelled from the previous one's modes
        modes = modal_analysis(a, s, previous=modes)
        tracked.append(modes.driveline.eigenvalue)
    fresh = [modal_analysis(a, s).driveline.eigenvalue for a, s in systems]
    # followed along the sequence, the driveline stays on one eigenvalue branch...
    assert np.max(np.abs(np.diff(tracked))) < 0.5
    # ...where labelling each point afresh by its dominant coordinate jumps branches
    assert np.max(np.abs(np.diff(fresh))) > 2.0


def test_labels_are_a_permutation_of_the_modes(region_reports):
    for report in region_reports:
        values = {m.eigenvalue for m in report.modes}
        assert len(values) == 3
        assert [m.name for m in report.modes] == list(MODE_NAMES)


@pytest.mark.parametrize("name", MODE_NAMES)
def test_mode_lookup_by_name(region_reports, name):
    assert region_reports[0].modes.by_name(name).name == name
