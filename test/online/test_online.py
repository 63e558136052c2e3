import itertools
import math

import pytest

from chatter_monitor.estimator import Estimate
from chatter_monitor.model import analyse
from chatter_monitor.model.critical_speed import critical_speed
from chatter_monitor.online import STATUSES, OnlineAnalyzer


def _estimate(op, quasistatic=True):
    return Estimate(op=op, ages={}, quasistatic=quasistatic, fastest="roll",
                    relative_change=0.0 if quasistatic else 0.9)


def test_cycle_gives_the_cores_numbers(params, region):
    analyzer = OnlineAnalyzer(params)
    for op in region.points:
        result = analyzer.cycle(_estimate(op))
        direct = analyse(op, params).modes.driveline
        assert result.status == "ok"
        assert result.real_part == pytest.approx(direct.real_part, rel=1e-9)
        assert result.frequency_hz == pytest.approx(direct.frequency_hz, rel=1e-12)
        crit = critical_speed(op, params)
        # warm-started from the previous point's critical speed: the same root
        assert result.critical_speed == pytest.approx(crit.speed, abs=2e-3)
        assert result.speed_margin == pytest.approx(crit.speed - op.speed, abs=2e-3)
        assert 0.0 <= result.chatter_risk <= 1.0


def test_risk_rises_with_the_real_part(params, region):
    analyzer = OnlineAnalyzer(params)
    risks = [analyzer.cycle(_estimate(op)).chatter_risk for op in region.points]
    assert risks[0] < 0.5 < risks[-1]


def test_every_failure_is_a_status_with_a_reason(params, region):
    analyzer = OnlineAnalyzer(params)
    op = region.points[0]
    cases = {
        "invalid_input": _estimate(op.replace(speed=-1.0)),
        "no_contact": _estimate(op.replace(fz=5.0)),
        "solver_failed": _estimate(op.replace(fx=-1e4)),
        "not_quasistatic": _estimate(op, quasistatic=False),
    }
    for status, estimate in cases.items():
        result = analyzer.cycle(estimate)
        assert result.status == status
        assert result.status in STATUSES
        assert result.reason
        if status != "not_quasistatic":
            assert math.isnan(result.real_part)
            assert not result.analysed
    missing = Estimate(op=None, ages={}, quasistatic=True, fastest=None, relative_change=0.0,
                       missing=("roll",))
    result = analyzer.cycle(missing)
    assert result.status == "invalid_input"
    assert "roll" in result.reason


def test_new_parameters_take_effect_at_the_next_cycle(params, region):
    analyzer = OnlineAnalyzer(params)
    op = region.points[-1]
    before = analyzer.cycle(_estimate(op)).real_part
    analyzer.set_parameters(params.replace(k_c=1.3 * params.k_c))
    after = analyzer.cycle(_estimate(op)).real_part
    assert after < before


def test_the_deferred_risk_refresh_gives_the_same_numbers_whoever_runs_it(params, region):
    """The node calls finish() after publishing; the bag pipeline leaves it to the next cycle."""
    eager, lazy = OnlineAnalyzer(params, risk_every=2), OnlineAnalyzer(params, risk_every=2)
    for op in region.points:
        a = eager.cycle(_estimate(op))
        eager.finish()
        b = lazy.cycle(_estimate(op))
        assert (a.chatter_risk, a.real_part, a.critical_speed) == (
            b.chatter_risk, b.real_part, b.critical_speed)


def test_the_risk_band_refreshed_after_a_cycle_counts_from_the_next(params, region):
    from chatter_monitor.model.risk import chatter_risk

    analyzer = OnlineAnalyzer(params, risk_every=1)
    points = region.points
    analyzer.cycle(_estimate(points[0]))
    for before, op in itertools.pairwise(points):
        result = analyzer.cycle(_estimate(op))
        sd = chatter_risk(before, params).real_part_sd  # the previous point's band
        want = 0.5 * math.erfc(-result.real_part / (sd * math.sqrt(2.0)))
        assert result.chatter_risk == pytest.approx(want, rel=1e-6, abs=1e-9)


def _trajectory(points, duration_s=1.2):
    """The region's points at 100 Hz, as the node passes them (linear in every field)."""
    from bench.common import trajectory

    return trajectory(points, 100.0, duration_s)


def test_the_warm_critical_speed_follows_its_trend_to_the_exact_root(params, region,
                                                                     monkeypatch):
    from scipy.optimize import brentq

    from chatter_monitor.model.point_analysis import AnalysedPoint, PointModel

    evaluations = []
    original = AnalysedPoint.real_part_at

    def counting(self, speed):
        evaluations[-1] += 1
        return original(self, speed)

    analyzer = OnlineAnalyzer(params)
    model = PointModel(params)
    for op in _trajectory(region.points):
        evaluations.append(0)
        monkeypatch.setattr(AnalysedPoint, "real_part_at", counting)
        result = analyzer.cycle(_estimate(op))
        monkeypatch.setattr(AnalysedPoint, "real_part_at", original)
        point = model.analyse(op)
        exact = brentq(point.real_part_at, result.critical_speed - 0.5,
                       result.critical_speed + 0.5, xtol=1e-12)
        assert result.critical_speed == pytest.approx(exact, abs=1e-6)
    # last cycle's root moved on by its last change: one Newton step and one secant step
    # (three evaluations when the guess is last cycle's root as it is)
    warm = evaluations[2:]
    assert sum(n == 2 for n in warm) >= 0.9 * len(warm), evaluations


def test_on_the_straight_the_search_takes_the_clearly_stable_shortcut(params, region,
                                                                      labelled_grids):
    from bench.common import on_the_straight

    labelled = labelled_grids
    analyzer = OnlineAnalyzer(params)
    straight = [on_the_straight(op) for op in _trajectory(region.points, 0.2)]
    results = [analyzer.cycle(_estimate(op)) for op in straight]
    assert {r.crossing for r in results} == {"stable_throughout"}
    assert math.isnan(results[-1].critical_speed)
    assert len(labelled) == 1  # the first cycle's full search; then eigenvalues only
