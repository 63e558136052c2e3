"""The bundled sessions analysed offline: what the model predicts against what the data show.

Tolerances of the estimated operating point against the ground truth, compared with the
truth the estimator's low-pass delay earlier (its low-frequency group delay, 0.069 s), RMS over each
session from 1 s after the first estimate (docs/offline_analysis.md):
"""

import json

import pytest
from rosbags.highlevel import AnyReader

from chatter_monitor.estimator import EstimatorSettings

TOLERANCE_RMS = {"speed": 0.25, "roll": 0.01, "swingarm_angle": 0.002, "yaw_rate": 0.005,
                 "fx": 10.0, "fy": 10.0, "fz": 10.0}
"""m/s, rad, rad, rad/s, N"""


def summary(reports, name):
    return json.loads((reports[name] / "summary.json").read_text())


def test_on_the_chatter_session_the_prediction_comes_before_the_chatter(bundled_reports):
    s = summary(bundled_reports, "braking_turn_chatter")
    c = s["comparison"]
    assert c["predicted_onset_s"] is not None
    assert c["observed_onset_s"] is not None
    assert c["predicted_onset_s"] < c["observed_onset_s"]
    assert c["lead_time_s"] > 0.0
    assert s["prediction"]["unstable_intervals_s"][0][0] == c["predicted_onset_s"]
    # the chatter seen is the driveline mode the model predicted
    growth = s["observed"]["growth"]
    assert 17.0 < growth["frequency_hz"] < 22.0
    assert growth["frequency_hz"] == pytest.approx(
        s["prediction"]["driveline_frequency_hz_at_onset"], abs=0.5)
    assert growth["growth_rate"] > 0.0


@pytest.mark.parametrize("name", ["braking_turn_stable", "straight_braking"])
def test_on_the_stable_sessions_nothing_is_predicted_and_nothing_observed(bundled_reports,
                                                                          name):
    s = summary(bundled_reports, name)
    assert s["cycles"]["levels"]["ERROR"] == 0
    assert s["prediction"]["onset_s"] is None
    assert s["observed"]["onset_s"] is None
    assert all(sig["intervals_s"] == [] for sig in s["observed"]["signals"].values())
    assert s["comparison"]["verdict"] == "no instability predicted, no chatter observed"


@pytest.mark.parametrize("name", ["braking_turn_chatter", "braking_turn_stable",
                                  "straight_braking"])
def test_the_estimated_operating_point_follows_the_ground_truth(bundled_reports, name):
    s = summary(bundled_reports, name)
    errors = s["ground_truth"]["errors_delay_compensated"]
    assert errors["delay_s"] == pytest.approx(EstimatorSettings().delay_s, abs=1e-6)
    assert errors["cycles_compared"] > 200
    for field, tol in TOLERANCE_RMS.items():
        assert errors["fields"][field]["rms"] < tol, (field, errors["fields"][field])


def test_every_message_of_the_bundled_bags_is_read(bundled_reports):
    for name in bundled_reports:
        s = summary(bundled_reports, name)
        assert s["complete"]
        for topic, m in s["messages"].items():
            assert m["read"] == m["in_metadata"] > 0, topic
        assert s["config"]["motorcycle_parameters"]["source"] == "bag setup"


def test_the_results_bag_of_a_session_has_a_figure_per_cycle(bundled_reports):
    out = bundled_reports["braking_turn_chatter"]
    s = summary(bundled_reports, "braking_turn_chatter")
    with AnyReader([out / "results"]) as r:
        counts = {t: i.msgcount for t, i in r.topics.items()}
    assert counts["/chatter_monitor/driveline/frequency_hz"] == s["cycles"]["count"]
    assert counts == s["results_counts"]
