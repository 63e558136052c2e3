"""The critical speed's full search on the vectorised grid against the one-speed-at-a-time one.

``AnalysedPoint.real_parts_at`` takes the 30 samples of the full search in one pass; these tests
hold it to ``AnalysedPoint.real_part_at`` sample by sample, and the search built on it to the
search as it was before (kept verbatim below as ``_scalar_full_search``).
"""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from bench.common import on_the_straight
from chatter_monitor.model.critical_speed import (
    DEFAULT_SPEED_RANGE,
    SAMPLES,
    XTOL,
    CriticalSpeed,
    Crossing,
    full_search,
    warm_critical_speed,
)
from chatter_monitor.model.errors import EquilibriumError, ModelError
from chatter_monitor.model.linearisation import LINEAR_ON_FLOATS, point_state_matrix
from chatter_monitor.model.modes import DOMINANT_DOF, eigen_decomposition, mode_candidates
from chatter_monitor.model.point_analysis import AnalysedPoint, PointModel

REL = 1e-9
ROOT_TOL = 1e-9  # m/s: the same bracket and the same scalar f give the same Brent iterates


def _scalar_full_search(f, speed_range, current_speed):
    """The full search before the grid was vectorised (verbatim): the reference."""
    lo, hi = speed_range
    real: list[float] = []
    solved: list[float] = []
    for v in np.linspace(lo, hi, SAMPLES).tolist():
        try:
            real.append(f(v))
            solved.append(v)
        except ModelError:
            continue
    changes = [i for i in range(1, len(real)) if (real[i - 1] < 0.0) != (real[i] < 0.0)]
    if changes:
        rising = [i for i in changes if real[i - 1] < 0.0]
        i = rising[0] if rising else changes[0]
        root = float(brentq(f, solved[i - 1], solved[i], xtol=XTOL))
        return CriticalSpeed(Crossing.FOUND if rising else Crossing.UNSTABLE_BELOW, root,
                             speed_range, current_speed)
    crossing = (Crossing.UNSTABLE_THROUGHOUT if real and all(r >= 0.0 for r in real)
                else Crossing.STABLE_THROUGHOUT)
    return CriticalSpeed(crossing, None, speed_range, current_speed)


def _scalar_grid(point, speeds):
    """real_part_at sample by sample; NaN where it raises (the rolling speed is not positive)."""
    out = []
    for v in speeds.tolist():
        try:
            out.append(point.real_part_at(v))
        except EquilibriumError:
            out.append(math.nan)
    return np.array(out)


def _cases(params, region, extra_points):
    """(parameters, operating point) pairs: the region, the off-region points, and variants.

    The heavy suspension damping makes the rear hop overdamped (real eigenvalues, up to six
    candidates); the huge given yaw rate makes the low speeds unsolvable (v_r <= 0).
    """
    heavy = params.replace(c_s=1250.0)
    points = [*region.points, *extra_points]
    yawing = region.points[0].replace(yaw_rate=-100.0)
    return ([(params, op) for op in points] + [(heavy, op) for op in points]
            + [(params, yawing)])


def _assert_same(mine, theirs):
    assert mine.crossing is theirs.crossing
    assert mine.speed_range == theirs.speed_range
    assert mine.current_speed == theirs.current_speed
    if theirs.speed is None:
        assert mine.speed is None
    else:
        assert mine.speed == pytest.approx(theirs.speed, abs=ROOT_TOL)


def test_grid_real_parts_equal_the_scalar_ones(params, region, extra_points):
    speeds = np.linspace(*DEFAULT_SPEED_RANGE, SAMPLES)
    unsolved = 0
    for p, op in _cases(params, region, extra_points):
        point = PointModel(p).analyse(op)
        grid, scalar = point.real_parts_at(speeds), _scalar_grid(point, speeds)
        np.testing.assert_array_equal(np.isnan(grid), np.isnan(scalar))
        unsolved += int(np.isnan(scalar).sum())
        ok = ~np.isnan(scalar)
        assert grid[ok] == pytest.approx(scalar[ok], rel=REL, abs=1e-12)
    assert unsolved > 0  # the yawing point's low speeds


def test_grid_labels_settle_the_assignment_as_the_scalar_path_does(params, extra_points,
                                                                  monkeypatch):
    # the corner exit: at some speeds two modes' dominant candidates are the same one, and
    # the scalar labels ask the assignment solver (modes._assign)
    point = PointModel(params).analyse(extra_points[1])
    speeds = np.linspace(*DEFAULT_SPEED_RANGE, SAMPLES)
    c, s = point.c, point.s
    assert point.yaw_given is not None
    contested = 0
    for v in speeds.tolist():
        kin = LINEAR_ON_FLOATS.kinematic(c, s, v, point.yaw_given, point.sx, point.sy, point.te)
        wr, wi, vr = eigen_decomposition(point_state_matrix(c, s, kin))
        shares = mode_candidates(wr, wi, vr, point.scale)[3]
        # each mode's candidate of largest share (max takes the first of equal ones)
        best = [max(range(len(shares)), key=lambda k, d=d: shares[k][d])
                for d in DOMINANT_DOF]
        contested += len(set(best)) < 3
    assert contested > 0
    scalar = _scalar_grid(point, speeds)
    # the grid settles those rows itself: no scalar evaluation
    calls = []
    original = AnalysedPoint.real_part_at

    def counting(self, speed):
        calls.append(speed)
        return original(self, speed)

    monkeypatch.setattr(AnalysedPoint, "real_part_at", counting)
    grid = point.real_parts_at(speeds)
    assert calls == []
    assert grid == pytest.approx(scalar, rel=REL, abs=1e-12)


def test_grid_keeps_the_shape_and_marks_every_unsolvable_speed(params, region):
    model = PointModel(params)
    point = model.analyse(region.points[0])
    speeds = np.linspace(10.0, 140.0, 12).reshape(3, 4)
    grid = point.real_parts_at(speeds)
    assert grid.shape == (3, 4)
    assert grid.ravel() == pytest.approx(_scalar_grid(point, speeds.ravel()), rel=REL,
                                         abs=1e-12)
    # the yaw rate so large that no speed of (5, 30) m/s rolls forward
    op = region.points[0].replace(yaw_rate=-400.0)
    stuck = model.analyse(op)
    low = np.linspace(5.0, 30.0, SAMPLES)
    assert np.isnan(stuck.real_parts_at(low)).all()
    with pytest.raises(EquilibriumError, match="rolling speed"):
        stuck.real_part_at(30.0)
    result = warm_critical_speed(model, stuck, speed_range=(5.0, 30.0))[0]
    _assert_same(result, _scalar_full_search(stuck.real_part_at, (5.0, 30.0), op.speed))
    assert result.crossing is Crossing.STABLE_THROUGHOUT


@pytest.mark.parametrize("speed_range", [DEFAULT_SPEED_RANGE, (60.0, 80.0), (5.0, 40.0)])
def test_full_search_equals_the_scalar_search(params, region, extra_points, speed_range):
    kinds = set()
    for p, op in _cases(params, region, extra_points):
        model = PointModel(p)
        point = model.analyse(op)
        theirs = _scalar_full_search(point.real_part_at, speed_range, op.speed)
        kinds.add(theirs.crossing)
        # the search the node runs without a warm start, from a point and from an op
        _assert_same(warm_critical_speed(model, point, speed_range)[0], theirs)
        _assert_same(warm_critical_speed(model, op, speed_range)[0], theirs)
        # and full_search without the grid: the scalar search as it was
        _assert_same(full_search(point.real_part_at, speed_range, op.speed), theirs)
    expected = {DEFAULT_SPEED_RANGE: {Crossing.FOUND, Crossing.STABLE_THROUGHOUT},
                (60.0, 80.0): {Crossing.UNSTABLE_THROUGHOUT}, (5.0, 40.0): set()}
    assert expected[speed_range] <= kinds


def test_a_falling_crossing_and_a_grid_the_scalar_f_contradicts():
    # no fixture turns unstable-to-stable with rising speed: a real part that does
    speeds_range = (5.0, 150.0)

    def falling(v):
        return 52.0 - v

    def grid(speeds):
        return 52.0 - speeds

    theirs = _scalar_full_search(falling, speeds_range, 20.0)
    assert theirs.crossing is Crossing.UNSTABLE_BELOW
    _assert_same(full_search(falling, speeds_range, 20.0, grid), theirs)
    assert theirs.speed == pytest.approx(52.0, abs=XTOL)

    # a grid whose sign at one sample disagrees with f (as a sample within rounding of zero
    # would): brentq finds f of one sign at both ends of the grid's bracket, and the one-by-
    # one search decides, as it did before
    def rising(v):
        return v - 52.0

    samples = np.linspace(*speeds_range, SAMPLES)
    k = int(np.searchsorted(samples, 52.0))  # the first sample above the root (55 m/s)

    def contrary(speeds):
        out = speeds - 52.0
        out[k] = -1e-300  # so the grid's first rising change is 55 -> 60 m/s
        return out

    calls = []

    def counted(v):
        calls.append(v)
        return rising(v)

    theirs = _scalar_full_search(rising, speeds_range, 20.0)
    assert theirs.crossing is Crossing.FOUND
    _assert_same(full_search(counted, speeds_range, 20.0, contrary), theirs)
    assert calls[:2] == [samples[k], samples[k + 1]]  # brentq tried the grid's bracket
    assert theirs.speed == pytest.approx(52.0, abs=XTOL)


@pytest.mark.parametrize("speed_range", [DEFAULT_SPEED_RANGE, (60.0, 80.0), (5.0, 40.0)])
def test_the_clearly_stable_shortcut_gives_the_labelled_search_s_answer(
        params, region, extra_points, speed_range, labelled_grids):
    labelled = labelled_grids
    cases = _cases(params, region, extra_points)
    cases += [(p, on_the_straight(op)) for p, op in cases]
    speeds = np.linspace(*speed_range, SAMPLES)
    shortcuts = 0
    for p, op in cases:
        model = PointModel(p)
        point = model.analyse(op)
        theirs = _scalar_full_search(point.real_part_at, speed_range, op.speed)
        clearly_stable = point.real_parts_unless_stable(speeds) is None
        labelled.clear()
        mine, _ = warm_critical_speed(model, point, speed_range, stable_before=True)
        _assert_same(mine, theirs)
        if clearly_stable:
            shortcuts += 1
            assert labelled == []  # the 30 labelled eigen-analyses were not done
            real = point.real_parts_at(speeds)
            assert (real[~np.isnan(real)] < 0.0).all()
        else:
            assert labelled == [point]
    # the loaded straight is clearly stable over the whole range
    assert shortcuts >= (len(region.points) if speed_range == DEFAULT_SPEED_RANGE else 0)


def test_the_shortcut_keeps_a_margin_off_the_axis(params, region):
    # the range ends a hair below the critical speed: every sample stable, the last one by
    # next to nothing, so the shortcut stands aside and the labelled search decides
    model = PointModel(params)
    point = model.analyse(region.points[-1])
    crit = warm_critical_speed(model, point)[0]
    assert crit.crossing is Crossing.FOUND
    speed_range = (5.0, crit.speed - 1e-6)
    assert -1e-4 < point.real_part_at(speed_range[1]) < 0.0
    assert point.real_parts_unless_stable(np.linspace(*speed_range, SAMPLES)) is not None
    mine, _ = warm_critical_speed(model, point, speed_range, stable_before=True)
    _assert_same(mine, _scalar_full_search(point.real_part_at, speed_range, point.op.speed))
    assert mine.crossing is Crossing.STABLE_THROUGHOUT


@settings(max_examples=60, deadline=None)
@given(fz=st.floats(-800.0, -80.0), roll=st.floats(-0.6, 0.6), speed=st.floats(15.0, 95.0),
       fx=st.floats(-400.0, 0.0), c_s=st.floats(200.0, 1500.0))
def test_the_shortcut_never_changes_the_critical_speed(params, region, fz,
                                                        roll, speed, fx, c_s):
    p = params.replace(c_s=c_s)
    op = region.points[0].replace(fz=fz, roll=roll, speed=speed, fx=fx,
                                          yaw_rate=None)
    model = PointModel(p)
    try:
        point = model.analyse(op)
    except ModelError:
        return  # no equilibrium there: nothing to search
    plain, _ = warm_critical_speed(model, point)
    short, _ = warm_critical_speed(model, point, stable_before=True)
    assert short.crossing is plain.crossing
    assert short.speed == plain.speed  # the same Brent iterates: bit for bit
