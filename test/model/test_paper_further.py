"""The paper's section 3.5-3.8 findings with the reference set (issue: analyses, item 6)."""

import numpy as np
import pytest

from chatter_monitor.model import analyse_sequence
from chatter_monitor.model.analysis import onset_fraction
from chatter_monitor.model.linearisation import state_matrix


def _later_or_removed(reference, changed):
    return changed is None or changed > reference


@pytest.mark.parametrize("label", ["k_c up", "r_c up, r_p scaled", "J_why down", "c_s up"])
def test_stabilising_changes_move_the_onset_later_or_remove_it(params, region, label):
    changed = {
        "k_c up": params.replace(k_c=1.1 * params.k_c),
        "r_c up, r_p scaled": params.replace(r_c=1.1 * params.r_c, r_p=1.1 * params.r_p),
        "J_why down": params.replace(J_why=0.9 * params.J_why),
        "c_s up": params.replace(c_s=1.2 * params.c_s),
    }[label]
    reference = onset_fraction(list(region.points), params)
    assert reference is not None
    assert _later_or_removed(reference, onset_fraction(list(region.points), changed))


def test_final_drive_ratio_is_kept_when_both_sprockets_grow(params):
    scaled = params.replace(r_c=1.1 * params.r_c, r_p=1.1 * params.r_p)
    assert scaled.r_c / scaled.r_p == pytest.approx(params.r_c / params.r_p)


def test_chain_parallel_to_the_swingarm_is_stable_throughout(params, region):
    # sigma = 0 (psi = 0): the chain force has no lever on the swingarm, so the chain's
    # alpha row and column (K_chain's sigma terms of eq (17)) vanish
    for report in analyse_sequence(region.points, params):
        lm = report.linear
        k = lm.K - lm.stiffness["chain"]
        k[1, 1] += lm.stiffness["chain"][1, 1]
        real = np.linalg.eigvals(state_matrix(lm.M, lm.C, k)).real
        assert real.max() < 0.0


def test_raising_suspension_damping_is_stabilising_all_along(params, region):
    damped = params.replace(c_s=1.1 * params.c_s)
    for a, b in zip(analyse_sequence(region.points, params),
                    analyse_sequence(region.points, damped), strict=True):
        assert b.modes.driveline.real_part < a.modes.driveline.real_part
