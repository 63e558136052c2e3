"""The chatter risk with the inputs' own measurement uncertainty (and without any sd at all).

The oracle is independent of the code under test: draws of the operating point and of the
parameters, each re-solved by the reference path (analysis.analyse: the full equilibrium, no
point model, no finite difference of a state matrix), against the first-order sd and risk.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from chatter_monitor.config_paths import reference_parameters_path, reference_region_path
from chatter_monitor.model import analyse, load_parameters, load_region
from chatter_monitor.model.analysis import analyse_points
from chatter_monitor.model.assessment import assess
from chatter_monitor.model.errors import ParameterError
from chatter_monitor.model.operating_point import OperatingPoints
from chatter_monitor.model.point_analysis import PointModel
from chatter_monitor.model.risk import (
    chatter_risk,
    real_part_sd,
    real_part_sds,
    risk_basis,
    uncertain_inputs,
)
from chatter_monitor.model.sensitivity import INPUT_NAMES

P = load_parameters(reference_parameters_path())
P_NO_SD = dataclasses.replace(P, sd={})
REGION = load_region(reference_region_path())

#: Input sds large enough that the inputs carry a good part of the variance (so that the
#: Monte Carlo can tell them from the parameters'), small enough for first order to hold.
INPUT_SD = {"speed": 0.5, "roll": 0.02, "swingarm_angle": 0.01, "fx": 3.0, "fy": 5.0,
            "fz": 4.0}


def _near_boundary_index() -> int:
    re = [abs(analyse(op, P).modes.driveline.real_part) for op in REGION.points]
    return int(np.argmin(re))


NEAR = _near_boundary_index()


def _draws(p, input_sd, n: int, seed: int, index: int = NEAR) -> np.ndarray:
    """Re(lambda_driveline) for ``n`` draws of the parameters and the operating point."""
    op = REGION.points[index]
    nominal = analyse(op, p)
    rng = np.random.default_rng(seed)
    names = sorted(p.sd)
    out = np.empty(n)
    for k in range(n):
        params = p.replace(**{name: p.value(name) + p.sd[name] * rng.standard_normal()
                              for name in names}) if names else p
        moved = op.replace(**{q: getattr(op, q) + sd * rng.standard_normal()
                              for q, sd in input_sd.items()})
        out[k] = analyse(moved, params, previous=nominal.modes).modes.driveline.real_part
    return out


def _check_against_draws(report, samples: np.ndarray) -> None:
    n = samples.size
    s = report.real_part_sd
    risk_mc = float(np.mean(samples > 0.0))
    se = math.sqrt(report.chatter_risk * (1.0 - report.chatter_risk) / n)
    assert abs(risk_mc - report.chatter_risk) < 3.0 * se
    assert abs(samples.mean() - report.real_part) < 3.0 * s / math.sqrt(n)
    assert abs(samples.std(ddof=1) - s) < 3.0 * s / math.sqrt(2.0 * n)


def test_combined_variance_against_monte_carlo():
    report = chatter_risk(REGION.points[NEAR], P, input_sd=INPUT_SD)
    parameters_only = chatter_risk(REGION.points[NEAR], P).real_part_sd
    n = 800
    samples = _draws(P, INPUT_SD, n, seed=21)
    _check_against_draws(report, samples)
    # the inputs matter here: the parameters' sd alone is refuted by the same draws
    assert abs(samples.std(ddof=1) - parameters_only) > 3.0 * report.real_part_sd / math.sqrt(
        2.0 * n)
    inputs_share = sum(v for k, v in report.contributions.items() if k.startswith("input."))
    assert 0.2 < inputs_share < 0.9
    assert sum(report.contributions.values()) == pytest.approx(1.0)


def test_a_parameter_file_without_sd_still_gives_a_probability():
    op = REGION.points[NEAR]
    plain = chatter_risk(op, P_NO_SD)
    assert plain.real_part_sd == 0.0
    assert plain.chatter_risk in (0.0, 1.0)
    report = chatter_risk(op, P_NO_SD, input_sd=INPUT_SD)
    assert 0.05 < report.chatter_risk < 0.95
    assert set(report.terms) == {f"input.{q}" for q in INPUT_SD}
    samples = _draws(P_NO_SD, INPUT_SD, 800, seed=22)
    _check_against_draws(report, samples)
    assert risk_basis(P_NO_SD, INPUT_SD).startswith("input sd only (6 quantities)")
    assert "no sd" in risk_basis(P_NO_SD, INPUT_SD)


@pytest.mark.parametrize("quantity", INPUT_NAMES)
def test_each_input_term_is_the_reference_path_s_slope(quantity):
    op = REGION.points[NEAR]
    sd = INPUT_SD[quantity]
    term = chatter_risk(op, P_NO_SD, input_sd={quantity: sd}).terms[f"input.{quantity}"]
    # the reference path, a wide central difference (its own step: a tenth of the sd)
    h = 0.1 * sd
    value = getattr(op, quantity)
    up = analyse(op.replace(**{quantity: value + h}), P).modes.driveline.real_part
    down = analyse(op.replace(**{quantity: value - h}), P).modes.driveline.real_part
    assert term == pytest.approx((up - down) / (2.0 * h) * sd, rel=2e-3, abs=1e-9)


def test_a_derived_swingarm_angle_is_no_input():
    op = REGION.points[NEAR].replace(swingarm_angle=None)
    assert "swingarm_angle" not in uncertain_inputs(INPUT_SD, op)
    report = chatter_risk(op, P_NO_SD, input_sd=INPUT_SD)
    assert "input.swingarm_angle" not in report.terms
    without = {q: sd for q, sd in INPUT_SD.items() if q != "swingarm_angle"}
    assert report.real_part_sd == chatter_risk(op, P_NO_SD, input_sd=without).real_part_sd


@pytest.mark.parametrize("p", [P, P_NO_SD], ids=["with_parameter_sd", "without"])
def test_point_and_array_paths_give_the_reference_sd(p):
    # every second point without a measured swingarm angle (eq (19)), one with a yaw rate
    ops = [op.replace(swingarm_angle=None) if k % 2 else op
           for k, op in enumerate(REGION.points)]
    ops[3] = ops[3].replace(yaw_rate=0.3)
    model = PointModel(p)
    batch = analyse_points(OperatingPoints.from_points(ops), p)
    assert batch.ok.all()
    arrays = real_part_sds(model, batch.equilibria, batch.mode_eigenvalues[:, 2],
                           input_sd=INPUT_SD)
    for k, op in enumerate(ops):
        point = real_part_sd(model, model.analyse(op), input_sd=INPUT_SD)
        reference = chatter_risk(op, p, input_sd=INPUT_SD).real_part_sd
        assert point == pytest.approx(reference, rel=1e-6)
        assert arrays[k] == pytest.approx(point, rel=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.dictionaries(st.sampled_from(INPUT_NAMES),
                       st.floats(0.0, 1.0, allow_nan=False), min_size=1))
def test_more_input_uncertainty_never_narrows_the_band(fractions):
    op = REGION.points[NEAR]
    sd = {q: f * INPUT_SD[q] for q, f in fractions.items()}
    model = PointModel(P)
    point = model.analyse(op)
    base = real_part_sd(model, point)
    with_inputs = real_part_sd(model, point, input_sd=sd)
    assert with_inputs >= base * (1.0 - 1e-12)
    doubled = real_part_sd(model, point, input_sd={q: 2.0 * v for q, v in sd.items()})
    # the inputs' part of the variance scales with the square of their sds, to the
    # one-sided difference's O(step) error (the step is a fraction of the sd, so it doubles
    # too): below 1e-3 of the slope, far below what first order itself neglects
    assert doubled ** 2 - base ** 2 == pytest.approx(4.0 * (with_inputs ** 2 - base ** 2),
                                                     rel=1e-3, abs=1e-15)


def test_the_basis_names_what_the_risk_rests_on():
    assert risk_basis(P, INPUT_SD).startswith(f"parameter file sd ({len(P.sd)} parameters) "
                                              "and input sd (6 quantities)")
    assert risk_basis(P, dict.fromkeys(INPUT_SD, 0.0)).startswith(
        f"parameter file sd only ({len(P.sd)} parameters)")
    none = risk_basis(P_NO_SD, {"fx": 0.0})
    assert none.startswith("none")
    assert "0 or 1" in none
    assert risk_basis(P_NO_SD, None) == none


@pytest.mark.parametrize(("sd", "match"), [({"wheel_speed": 1.0}, "wheel_speed"),
                                           ({"fz": -1.0}, "fz"),
                                           ({"roll": math.nan}, "roll"),
                                           ({"speed": math.inf}, "speed")])
def test_bad_input_standard_deviations(sd, match):
    with pytest.raises(ParameterError, match=match):
        chatter_risk(REGION.points[0], P, input_sd=sd)
    model = PointModel(P)
    with pytest.raises(ParameterError, match=match):
        real_part_sd(model, model.analyse(REGION.points[0]), input_sd=sd)
    with pytest.raises(ParameterError, match=match):
        risk_basis(P, sd)


def test_the_one_point_assessment_says_what_its_risk_rests_on():
    op = REGION.points[NEAR]
    plain = assess(op, P_NO_SD).to_dict()
    assert plain["chatter_risk"] in (0.0, 1.0)
    assert plain["risk"]["basis"].startswith("none")
    spread = assess(op, P_NO_SD, input_sd=INPUT_SD).to_dict()
    assert spread["risk"]["basis"].startswith("input sd only")
    assert spread["chatter_risk"] == pytest.approx(
        chatter_risk(op, P_NO_SD, input_sd=INPUT_SD).chatter_risk, rel=1e-9)
    assert set(spread["risk"]["contributions"]) == {f"input.{q}" for q in INPUT_SD}
