"""One point on the closed forms (point_analysis) against the reference analysis and its parts."""

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from oracles import (
    linearise,
    reference_analyse,
    reference_equilibrium,
    reference_sequence,
    tyre_gradients,
)
from scipy.optimize import brentq

from chatter_monitor.model import (
    MODE_NAMES,
    OperatingPoint,
    PointReport,
)
from chatter_monitor.model.critical_speed import (
    Crossing,
    critical_speed,
    driveline_real_part,
    warm_critical_speed,
)
from chatter_monitor.model.errors import (
    EquilibriumError,
    OperatingPointError,
    ParameterError,
    TyreInverseError,
)
from chatter_monitor.model.linearisation import constants
from chatter_monitor.model.point_analysis import LazyPointReport, PointModel
from chatter_monitor.model.risk import chatter_risk, real_part_sd
from chatter_monitor.model.tyre import EXAMPLE_TYRE, TYRE_ON_FLOATS, tyre_forces
from chatter_monitor.model.tyre_inverse import Warm, inverse_slips, warm_inverse_slips

REL = 1e-9  # the brief's "equal to the reference to ~1e-9 relative"


def _points(region, extra):
    return [*region.points, *extra]


def _close(a, b, rel=REL):
    """Equal relative to the larger entry of b (entries that are zero in b stay ~0)."""
    a, b = np.asarray(a), np.asarray(b)
    scale = max(float(np.max(np.abs(b))), 1e-300)
    assert float(np.max(np.abs(a - b))) <= rel * scale, (a, b)


def test_linear_model_equals_the_reference_linearisation_by_source(params, region,
                                                                   extra_points):
    model = PointModel(params)
    for op in _points(region, extra_points):
        ref = linearise(reference_equilibrium(op, params), params)
        lm = model.analyse(op).report.linear
        for name in ("M", "C", "K", "A"):
            _close(getattr(lm, name), getattr(ref, name))
        assert lm.stiffness.keys() == ref.stiffness.keys()
        assert lm.damping.keys() == ref.damping.keys()
        for part in ref.stiffness:
            assert_allclose(lm.stiffness[part], ref.stiffness[part], rtol=REL,
                            atol=REL * np.abs(ref.K).max())
        for part in ref.damping:
            assert_allclose(lm.damping[part], ref.damping[part], rtol=REL,
                            atol=REL * np.abs(ref.C).max())
        for force, row in ref.force_rows.items():
            _close(lm.force_rows[force], row)


def test_equilibrium_equals_the_reference_one(params, region, extra_points):
    model = PointModel(params)
    for op in _points(region, extra_points):
        ref = reference_equilibrium(op, params)
        eq = model.analyse(op).report.equilibrium
        for name in ("alpha0", "phi0", "sigma_x0", "sigma_y0", "omega0", "z0", "R_c0",
                     "R_R0", "L_R0", "psi0", "chain_stretch"):
            assert getattr(eq, name) == pytest.approx(getattr(ref, name), rel=REL, abs=1e-15)
        for f in dataclasses.fields(ref.inputs):
            assert getattr(eq.inputs, f.name) == pytest.approx(getattr(ref.inputs, f.name),
                                                               rel=REL, abs=1e-13)
        for f in dataclasses.fields(ref.gradients):
            assert getattr(eq.gradients, f.name) == pytest.approx(
                getattr(ref.gradients, f.name), rel=REL, abs=1e-9)
        assert eq.consistency.keys() == ref.consistency.keys()
        for k, v in ref.consistency.items():
            assert eq.consistency[k] == pytest.approx(v, rel=REL, abs=1e-12)


def test_modes_and_labels_equal_the_reference_along_the_region(params, region):
    model = PointModel(params)
    reference = reference_sequence(region.points, params)
    previous = None
    for op, ref in zip(region.points, reference, strict=True):
        point = model.analyse(op, previous)
        for name in MODE_NAMES:
            mine, theirs = point.report.modes.by_name(name), ref.modes.by_name(name)
            assert mine.eigenvalue == pytest.approx(theirs.eigenvalue, rel=REL)
            assert mine.real_part == pytest.approx(theirs.real_part, rel=REL)
            assert_allclose(mine.eigenvector, theirs.eigenvector, atol=1e-9)
        assert point.real_part == pytest.approx(ref.modes.driveline.real_part, rel=REL)
        assert point.frequency_hz == pytest.approx(ref.modes.driveline.frequency_hz, rel=1e-12)
        assert point.damping_ratio == pytest.approx(ref.modes.driveline.damping_ratio, rel=REL)
        assert point.stable == ref.stable
        previous = point


def test_tracking_from_a_reference_mode_set_equals_the_reference(params, region):
    ref_prev = reference_analyse(region.points[3], params).modes
    ref = reference_analyse(region.points[4], params, previous=ref_prev)
    mine = PointModel(params).analyse(region.points[4], previous=ref_prev).report
    for name in MODE_NAMES:
        assert mine.modes.by_name(name).eigenvalue == pytest.approx(
            ref.modes.by_name(name).eigenvalue, rel=REL)


def test_the_report_is_a_point_report_with_the_reference_contents(params, region,
                                                                 extra_points):
    model = PointModel(params)
    for op in _points(region, extra_points):
        report = model.analyse(op).report
        assert isinstance(report, PointReport)
        assert isinstance(report, LazyPointReport)
        mine, ref = report.to_dict(), reference_analyse(op, params).to_dict()
        assert mine.keys() == ref.keys()
        assert mine["stable"] == ref["stable"]
        assert mine["warnings"] == ref["warnings"]
        assert mine["operating_point"] == ref["operating_point"]
        for name in MODE_NAMES:
            for key in ("frequency_hz", "damping_ratio", "real_part"):
                assert mine["modes"][name][key] == pytest.approx(ref["modes"][name][key],
                                                                 rel=REL)
        for key, value in ref["equilibrium"].items():
            if isinstance(value, dict):
                for k, v in value.items():
                    assert mine["equilibrium"][key][k] == pytest.approx(v, rel=REL, abs=1e-9)
            elif isinstance(value, str):
                assert mine["equilibrium"][key] == value
            else:
                assert mine["equilibrium"][key] == pytest.approx(value, rel=REL, abs=1e-15)
        assert report.linear is report.linear  # built once


def test_errors_are_the_references(params, region):
    model = PointModel(params)
    op = region.points[0]
    cases = [
        op.replace(speed=-1.0),
        op.replace(roll=math.nan),
        op.replace(fz=5.0),
        op.replace(swingarm_angle=2.0),
        op.replace(wheel_speed=-3.0),
        op.replace(swingarm_angle=None, fz=-1e5),  # eq (19): sin(alpha0) outside (-1, 1)
        op.replace(fx=-1e4),  # beyond the grip
    ]
    for bad in cases:
        with pytest.raises((OperatingPointError, EquilibriumError)) as ref:
            reference_equilibrium(bad, params)
        with pytest.raises(type(ref.value)) as mine:
            model.analyse(bad)
        assert str(mine.value) == str(ref.value)


def test_tyre_kernel_equals_the_reference_tyre_and_its_gradients():
    rng = np.random.default_rng(3)
    # the reference tyre, and one with every special case of the kernel switched off
    tyres = [EXAMPLE_TYRE, dataclasses.replace(EXAMPLE_TYRE, e_x=0.3, c_xa=1.2, c_yk=0.8)]
    for t in tyres:
        for _ in range(40):
            sx, sy = rng.uniform(-0.08, 0.08), rng.uniform(-0.1, 0.1)
            fz, camber = -rng.uniform(100.0, 2500.0), rng.uniform(-0.9, 0.9)
            te = TYRE_ON_FLOATS.forces(t, TYRE_ON_FLOATS.coefficients(t, fz, camber), sx, sy)
            fx, fy = tyre_forces(sx, sy, fz, camber, t)
            assert te.fx == pytest.approx(float(fx), rel=1e-12, abs=1e-9)
            assert te.fy == pytest.approx(float(fy), rel=1e-12, abs=1e-9)
            ref = tyre_gradients(sx, sy, fz, camber, t)
            for f in dataclasses.fields(ref):
                assert getattr(te, f.name) == pytest.approx(getattr(ref, f.name), rel=1e-11,
                                                            abs=1e-9)


def test_tyre_inverse_warm_or_cold_finds_the_reference_root(params, region):

    c = constants(params)
    previous = None
    for op in trajectory(region):
        ref = inverse_slips(op.fx, op.fy, op.fz, op.roll, params.tyre)
        for warm in (None, previous):
            sx, sy, te, correction = warm_inverse_slips(c.tyre, op.fx, op.fy, op.fz, op.roll, warm)
            assert sx == pytest.approx(ref[0], rel=1e-12)
            assert sy == pytest.approx(ref[1], rel=1e-12)
            assert te.fx == pytest.approx(op.fx, rel=1e-12)
        previous = Warm(op.fz, op.roll, sx, sy, te, correction)
    # a wild correction makes the Newton start off its path: the plain prediction takes over
    op = region.points[3]
    wild = Warm(op.fz, op.roll, *warm_inverse_slips(c.tyre, op.fx, op.fy, op.fz, op.roll,
                                                     None)[:3], (5.0, -5.0))
    ref = inverse_slips(op.fx, op.fy, op.fz, op.roll, params.tyre)
    assert warm_inverse_slips(c.tyre, op.fx, op.fy, op.fz, op.roll, wild)[0] == pytest.approx(
        ref[0], rel=1e-12)
    with pytest.raises(TyreInverseError, match="exceeds the available grip"):
        warm_inverse_slips(c.tyre, -1e4, 0.0, -100.0, 0.2, None)


def trajectory(region, n=60):
    """The region's points interpolated: what the node sees cycle by cycle."""
    from bench.common import trajectory

    return trajectory(region.points, rate_hz=n / 1.2)


def test_real_part_at_another_speed_is_driveline_real_part(params, region, extra_points):
    model = PointModel(params)
    for op in (region.points[0], region.points[7], *extra_points):
        point = model.analyse(op)
        for speed in (8.0, 35.0, 70.0, 140.0):
            assert point.real_part_at(speed) == pytest.approx(
                driveline_real_part(op, params, speed), rel=REL, abs=1e-12)


def test_critical_speed_is_the_root_of_the_reference_real_part(params, region):
    model = PointModel(params)
    for op in (region.points[0], region.points[5], region.points[-1]):
        result = warm_critical_speed(model, op)[0]
        assert result.crossing is Crossing.FOUND
        exact = brentq(lambda v, op=op: driveline_real_part(op, params, v),
                       result.speed - 2.0, result.speed + 2.0, xtol=1e-12)
        assert result.speed == pytest.approx(exact, abs=1e-5)
        # warm-started from a neighbouring root, with and without last cycle's slope
        warm, slope = warm_critical_speed(model, model.analyse(op), guess=exact + 0.3)
        assert warm.crossing is Crossing.FOUND
        assert warm.speed == pytest.approx(exact, abs=1e-5)
        assert slope is not None
        assert slope > 0.0
        again, _ = warm_critical_speed(model, model.analyse(op), guess=exact - 0.2, slope=slope)
        assert again.speed == pytest.approx(exact, abs=1e-5)
        # critical_speed.critical_speed runs this path
        assert critical_speed(op, params, guess=exact + 0.3).speed == pytest.approx(exact,
                                                                                   abs=1e-5)


def test_a_guess_far_off_falls_back_to_the_full_search(params, region):
    model = PointModel(params)
    op = region.points[5]
    cold = warm_critical_speed(model, op)[0]
    far = warm_critical_speed(model, op, guess=cold.speed + 30.0)[0]
    assert far.speed == pytest.approx(cold.speed, abs=1e-5)


def test_no_crossing_is_reported_as_the_reference_does(params, region):
    model = PointModel(params)
    loaded = OperatingPoint(speed=40.0, roll=0.0, fx=-900.0, fy=0.0, fz=-1500.0)
    assert warm_critical_speed(model, loaded)[0].crossing is Crossing.STABLE_THROUGHOUT
    narrow = warm_critical_speed(model, region.points[-1], speed_range=(60.0, 80.0))[0]
    assert narrow.crossing is Crossing.UNSTABLE_THROUGHOUT
    # an operating point the model cannot solve: no speed is solved, nothing is found
    unsolvable = warm_critical_speed(model, region.points[0].replace(fx=-1e4))[0]
    assert unsolvable.crossing is Crossing.STABLE_THROUGHOUT
    assert unsolvable.speed is None
    with pytest.raises(ValueError, match="speed range"):
        warm_critical_speed(model, region.points[0], speed_range=(50.0, 10.0))[0]


def test_real_part_sd_equals_the_reference_risk(params, region):
    # the file's sds, and one on a zero-valued parameter (stepped on its sd's scale)
    variants = [params, dataclasses.replace(params, sd={**params.sd, "tyre.e_x": 0.05})]
    for p in variants:
        model = PointModel(p)
        for op in (region.points[2], region.points[5]):
            ref = chatter_risk(op, p).real_part_sd
            assert real_part_sd(model, model.analyse(op)) == pytest.approx(ref, rel=1e-6)


def test_real_part_sd_checks_the_standard_deviations(params, region):
    point = PointModel(params).analyse(region.points[0])
    assert real_part_sd(PointModel(dataclasses.replace(params, sd={})), point) == 0.0
    for sd in ({"nope": 1.0}, {"k_c": -1.0}, {"k_c": math.inf}):
        model = PointModel(dataclasses.replace(params, sd=sd))
        with pytest.raises(ParameterError):
            real_part_sd(model, model.analyse(region.points[0]))
