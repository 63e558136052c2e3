"""Property tests over the whole input space: the cycle never raises, always says why."""

import math

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from chatter_monitor.estimator import Estimate
from chatter_monitor.model import OperatingPoint
from chatter_monitor.online import STATUSES, OnlineAnalyzer

FIGURES = ("frequency_hz", "damping_ratio", "real_part", "chatter_risk")

anything = st.floats(allow_nan=True, allow_infinity=True, width=64)
physical = {
    "speed": st.one_of(st.floats(-10.0, 120.0), anything),
    "roll": st.one_of(st.floats(-1.6, 1.6), anything),
    "fx": st.one_of(st.floats(-3000.0, 3000.0), anything),
    "fy": st.one_of(st.floats(-3000.0, 3000.0), anything),
    "fz": st.one_of(st.floats(-4000.0, 200.0), anything),
    "swingarm_angle": st.one_of(st.none(), st.floats(-0.5, 0.6), anything),
    "yaw_rate": st.one_of(st.none(), st.floats(-2.0, 2.0), anything),
}


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(values=st.fixed_dictionaries(physical), quasistatic=st.booleans())
def test_cycle_always_returns_a_known_status_and_explains_nan(params, values, quasistatic):
    analyzer = OnlineAnalyzer(params)
    estimate = Estimate(op=OperatingPoint(**values), ages={}, quasistatic=quasistatic,
                        fastest="roll", relative_change=0.0 if quasistatic else 1.0)
    result = analyzer.cycle(estimate)
    assert result.status in STATUSES
    if result.status != "ok":
        assert result.reason
    if result.analysed:
        for name in FIGURES:
            assert math.isfinite(getattr(result, name)), name
    else:
        assert result.status != "ok"


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scale=st.fixed_dictionaries({
    name: st.floats(0.05, 20.0) for name in ("k_c", "k_z", "c_s", "J_why", "m_wh", "k_s")}))
def test_extreme_parameters_never_raise(params, region, scale):
    p = params.replace(**{n: f * params.value(n) for n, f in scale.items()})
    analyzer = OnlineAnalyzer(p)
    for op in (region.points[0], region.points[-1]):
        result = analyzer.cycle(Estimate(op=op, ages={}, quasistatic=True, fastest=None,
                                         relative_change=0.0))
        assert result.status in STATUSES
