"""The analysis of arrays of points against one point at a time and the reference."""

import math

import numpy as np
import pytest

from chatter_monitor.model import MODE_NAMES, OperatingPoint, analyse, solve_equilibrium
from chatter_monitor.model.analysis import analyse_points
from chatter_monitor.model.critical_speed import Crossing, critical_speeds, warm_critical_speed
from chatter_monitor.model.errors import ModelError
from chatter_monitor.model.operating_point import OperatingPoints
from chatter_monitor.model.point_analysis import PointModel

REL = 1e-9


def _sample(region, extra, n=40, seed=7):
    """Region and extra points, and random points around the region."""
    rng = np.random.default_rng(seed)
    pts = [*region.points, *extra]
    for _ in range(n):
        op = region.points[rng.integers(len(region.points))]
        pts.append(op.replace(
            speed=op.speed * rng.uniform(0.7, 1.3), roll=op.roll * rng.uniform(0.5, 1.5),
            fx=op.fx * rng.uniform(0.0, 2.0), fy=op.fy * rng.uniform(0.5, 1.5),
            fz=op.fz * rng.uniform(0.8, 1.5),
            swingarm_angle=None if rng.uniform() < 0.2 else op.swingarm_angle,
            yaw_rate=None if rng.uniform() < 0.7 else rng.uniform(-0.1, 0.3)))
    return pts


def _assert_equal_to_online(points, p):
    batch = analyse_points(points, p)
    model = PointModel(p)
    for i, op in enumerate(points):
        if not batch.ok[i]:
            with pytest.raises(ModelError) as err:
                model.analyse(op)
            assert batch.reasons[i] == str(err.value)
            assert np.isnan(batch.mode_eigenvalues[i]).all()
            continue
        point = model.analyse(op)
        assert batch.ok[i], batch.reasons.get(i)
        assert batch.status[i] == "ok"
        for k in range(3):
            lam = point.modes[k][0]
            assert batch.mode_eigenvalues[i, k] == pytest.approx(lam, rel=REL)
            assert batch.real_part[i, k] == pytest.approx(lam.real, rel=REL)
        np.testing.assert_allclose(np.sort_complex(batch.eigenvalues[i]),
                                   np.sort_complex(point.eigenvalues_re
                                                   + 1j * point.eigenvalues_im),
                                   rtol=REL)
        assert batch.sigma_x0[i] == pytest.approx(point.sx, rel=REL)
        assert batch.sigma_y0[i] == pytest.approx(point.sy, rel=REL, abs=1e-15)
        assert batch.omega0[i] == pytest.approx(point.kin.omega, rel=REL)
        assert batch.alpha0[i] == pytest.approx(point.alpha0, rel=REL)
        assert batch.stable[i] == point.stable
    return batch


def test_batch_equals_the_online_path_on_a_sample(params, region, extra_points):
    batch = _assert_equal_to_online(_sample(region, extra_points), params)
    assert batch.ok.all()


def test_batch_equals_the_reference_analysis(params, region, extra_points):
    points = [*region.points, *extra_points]
    batch = analyse_points(points, params)
    for i, op in enumerate(points):
        ref = analyse(op, params)
        for k, name in enumerate(MODE_NAMES):
            assert batch.mode_eigenvalues[i, k] == pytest.approx(
                ref.modes.by_name(name).eigenvalue, rel=REL)
        assert batch.frequency_hz[i, 2] == pytest.approx(ref.modes.driveline.frequency_hz,
                                                         rel=REL)
        assert batch.damping_ratio[i, 2] == pytest.approx(ref.modes.driveline.damping_ratio,
                                                          rel=REL)


def test_overdamped_pairs_are_candidates_of_their_own(params, region, extra_points):
    # with this much suspension damping the rear hop is overdamped (two real eigenvalues) at
    # all but the region's last point: both kinds of row in one batch
    heavy = params.replace(c_s=1250.0)
    points = [*region.points, *extra_points]
    batch = _assert_equal_to_online(points, heavy)
    real_rows = np.any(batch.eigenvalues.imag == 0.0, axis=1)
    assert real_rows.any()
    assert not real_rows.all()
    for i, op in enumerate(points):
        ref = analyse(op, heavy)
        for k, name in enumerate(MODE_NAMES):
            assert batch.mode_eigenvalues[i, k] == pytest.approx(
                ref.modes.by_name(name).eigenvalue, rel=REL)


def test_failures_are_statuses_with_the_references_reasons(params, region):
    op = region.points[0]
    points = [op, op.replace(speed=-1.0), op.replace(fx=-1e4), op.replace(fz=3.0),
              op.replace(swingarm_angle=None, fz=-1e5), op]
    batch = analyse_points(points, params)
    assert list(batch.status) == ["ok", "invalid_input", "solver_failed", "invalid_input",
                                  "invalid_input", "ok"]
    for i in (1, 2, 3, 4):
        with pytest.raises(ModelError) as ref:
            solve_equilibrium(points[i], params)
        assert batch.reasons[i] == str(ref.value)
        assert np.isnan(batch.real_part[i]).all()
        assert not batch.stable[i]
    assert batch.mode_eigenvalues[0] == pytest.approx(batch.mode_eigenvalues[5])


def test_operating_points_round_trip(region, extra_points):
    points = [*region.points, *extra_points]
    arrays = OperatingPoints.from_points(points)
    assert len(arrays) == len(points)
    assert [arrays.point(i) for i in range(len(points))] == points
    built = OperatingPoints.from_arrays(speed=[30.0, 40.0], roll=0.1, fx=-40.0, fy=5.0,
                                        fz=-150.0)
    assert built.point(1) == OperatingPoint(speed=40.0, roll=0.1, fx=-40.0, fy=5.0, fz=-150.0)
    assert math.isnan(built.swingarm_angle[0])


def test_array_critical_speeds_equal_the_one_point_search(params, region, extra_points):
    points = [*region.points[::2], *extra_points, region.points[0].replace(fx=-1e4)]
    batch = critical_speeds(points, params)
    model = PointModel(params)
    for i, op in enumerate(points):
        ref = warm_critical_speed(model, op)[0]
        assert batch.crossing[i] is ref.crossing
        if ref.speed is None:
            assert math.isnan(batch.speed[i])
        else:
            assert batch.speed[i] == pytest.approx(ref.speed, abs=1e-5)
            assert batch.speed_margin[i] == pytest.approx(ref.speed_margin, abs=1e-5)
    narrow = critical_speeds(region.points[-1:], params, speed_range=(60.0, 80.0))
    assert narrow.crossing == [Crossing.UNSTABLE_THROUGHOUT]
    with pytest.raises(ValueError, match="speed range"):
        critical_speeds(points, params, speed_range=(5.0, 1.0))
