"""The report folder: summary.json, timeline.csv, figures, the results bag, the parameters."""

import csv
import itertools
import json
import math
from pathlib import Path

import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from chatter_monitor.bag import analyse_bag
from chatter_monitor.bag.report import TIMELINE_COLUMNS
from chatter_monitor.bag.results import DIAGNOSTICS_TOPIC, FIGURE_TOPICS, OBSERVED_TOPICS
from chatter_monitor.model import load_parameters

SUMMARY_KEYS = {
    "summary_version", "bag", "complete", "problems", "setup", "setup_source", "config",
    "messages", "inputs", "cycles", "prediction", "critical_speed_vs_roll", "observed",
    "comparison", "level_changes", "ground_truth", "notes", "outputs", "wall_time_s",
    "results_counts", "interrupted", "index", "skipped", "lost_storage", "inputs_missing",
    "unknown_topics", "analysed_until_s", "stopped_at_s", "observed_mode", "model_vs_observed",
}


@pytest.fixture(scope="module")
def report(chatter_bag, settings, tmp_path_factory):
    out = tmp_path_factory.mktemp("report") / "painted"
    outcome = analyse_bag(chatter_bag, out, settings)
    assert outcome.exit_code == 0, outcome.error
    return out, json.loads((out / "summary.json").read_text())


def test_summary_has_the_documented_keys_and_the_headline(report):
    _, s = report
    assert set(s) == SUMMARY_KEYS
    assert s["complete"] is True
    assert s["comparison"]["observed_onset_s"] is not None
    assert s["comparison"]["predicted_onset_s"] is not None
    assert s["comparison"]["lead_time_s"] == pytest.approx(
        s["comparison"]["observed_onset_s"] - s["comparison"]["predicted_onset_s"], abs=2e-4)
    assert s["messages"]["/rear_tyre/wrench"] == {
        "type": "geometry_msgs/msg/WrenchStamped", "use": "input tyre_force", "listed": 2000,
        "in_metadata": 2000, "read": 2000, "analysed": 2000,
        "skipped": {"lost": 0, "undecodable": 0, "not_analysed": 0, "not_read": 0},
        "skipped_total": 0, "first_s": 0.003, "last_s": 4.001}
    assert s["index"]["source"] == "metadata.yaml"
    assert s["interrupted"] is False
    assert s["skipped"] == s["lost_storage"] == s["unknown_topics"] == []
    assert s["inputs_missing"] == {}
    assert s["prediction"]["min_speed_margin"]["value"] < 0.0
    assert s["critical_speed_vs_roll"][0].keys() >= {"roll_deg", "critical_speed", "speed"}
    assert s["ground_truth"]["errors_delay_compensated"]["fields"]["speed"]["rms"] < 0.3


def test_timeline_has_one_row_per_cycle_and_the_level_changes_agree(report):
    out, s = report
    with (out / "timeline.csv").open() as f:
        rows = list(csv.DictReader(f))
    header = list(rows[0])
    assert header[: len(TIMELINE_COLUMNS)] == list(TIMELINE_COLUMNS)
    assert "observed_swingarm_angle_amplitude" in header
    assert "true_fz" in header
    assert len(rows) == s["cycles"]["count"]
    changes = [(rows[0]["time_s"], rows[0]["level"])]
    for prev, row in itertools.pairwise(rows):
        if row["level"] != prev["level"]:
            changes.append((row["time_s"], row["level"]))
    assert [(float(t), lv) for t, lv in changes] == [
        (pytest.approx(c["time_s"], abs=1e-3), c["to"]) for c in s["level_changes"]]


def test_figures_are_png(report):
    out, _s = report
    for name in ("modes.png", "critical_speed.png", "observed_chatter.png",
                 "observed_mode.png"):
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n"
        assert len(data) > 10_000


def _rosbags(path: Path):
    with AnyReader([path]) as r:
        return [(c.topic, t, r.deserialize(raw, c.msgtype)) for c, t, raw in r.messages()]


def _plain(topic, msg):
    if topic == DIAGNOSTICS_TOPIC:
        st = msg.status[0]
        level = st.level[0] if isinstance(st.level, bytes) else int(st.level)
        return (msg.header.stamp.sec, msg.header.stamp.nanosec, level, st.name, st.message,
                st.hardware_id, tuple((kv.key, kv.value) for kv in st.values))
    return ("nan",) if math.isnan(msg.data) else (msg.data,)


def test_results_bag_reads_back_the_same_with_rosbags_and_mcap_ros2(report):
    out, s = report
    a = _rosbags(out / "results")
    with (out / "results" / "results.mcap").open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        b = [(ch.topic, m.log_time, msg)
             for _, ch, m, msg in reader.iter_decoded_messages(log_time_order=True)]
    assert len(a) == len(b) > 0
    assert sorted((t, n, _plain(t, m)) for t, n, m in a) == sorted(
        (t, n, _plain(t, m)) for t, n, m in b)
    cycles = s["cycles"]["count"]
    counts = {t: sum(1 for x in a if x[0] == t)
              for t in (*FIGURE_TOPICS, *OBSERVED_TOPICS, DIAGNOSTICS_TOPIC)}
    assert all(counts[t] == cycles for t in (*FIGURE_TOPICS, *OBSERVED_TOPICS))
    assert counts == s["results_counts"]
    # a status on every level change, and at least one a second
    assert counts[DIAGNOSTICS_TOPIC] >= len(s["level_changes"])
    diag = [m for t, _, m in a if t == DIAGNOSTICS_TOPIC]
    assert {kv.key for kv in diag[-1].status[0].values} >= {
        "driveline frequency (Hz)", "operating point speed (m/s)", "speed input age (s)"}


def test_the_results_match_the_timeline(report):
    out, _ = report
    with (out / "timeline.csv").open() as f:
        rows = {int(r["t_ns"]): r for r in csv.DictReader(f)}
    for topic, t_ns, msg in _rosbags(out / "results"):
        if topic.endswith("driveline/real_part"):
            cell = rows[t_ns]["driveline_real_part"]
            assert (math.isnan(msg.data) and cell == "") or msg.data == pytest.approx(
                float(cell), rel=1e-8)


def test_the_parameter_file_written_reads_back_as_the_set_used(report, chatter_bag):
    out, s = report
    assert s["outputs"]["motorcycle_parameters"] == "motorcycle_parameters.yaml"
    p = load_parameters(out / "motorcycle_parameters.yaml")
    assert p == load_parameters(s["config"]["motorcycle_parameters"]["file"])


def test_a_second_run_into_the_same_folder_replaces_the_report(report, chatter_bag, settings):
    out, s = report
    again = analyse_bag(chatter_bag, out, settings, figures=False)
    assert again.exit_code == 0
    assert json.loads((out / "summary.json").read_text())["cycles"] == s["cycles"]
