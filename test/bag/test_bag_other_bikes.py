"""The cases of recordings from another bike, end to end: tools/make_faulty_bags.py rebuilds
each, the installed chatter_analyze analyses it beside the intact bag, and each exit status
means one thing (0 all the configuration asks for analysed; 3 something it asks for was not,
named) while what could be read is analysed as the intact bag is.
"""

import json
import subprocess
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix

SOURCE = Path(__file__).resolve().parents[2] / "bags" / "braking_turn_chatter"
CASES = ("fz_glitch", "flipped_length", "cut_47", "unused_topic", "no_summary")


def analyse(*args):
    exe = Path(get_package_prefix("chatter_monitor")) / "lib" / "chatter_monitor"
    result = subprocess.run([str(exe / "chatter_analyze"), *map(str, args), "--json"],
                            capture_output=True, text=True, timeout=600, check=False)
    return result, {h["bag"]: h for h in json.loads(result.stdout)}


@pytest.fixture(scope="module")
def reports(faulty_bags, tmp_path_factory):
    """case -> (exit status, summary.json), the intact bag's as ``intact``."""
    folder = next(iter(faulty_bags.values())).parent  # the tool writes every case there
    out = tmp_path_factory.mktemp("other_bikes")
    result, heads = analyse(SOURCE, *(folder / c for c in CASES), "--out", out, "--jobs", "2")
    assert result.returncode == 3, result.stderr  # the worst of them
    got = {c: (heads[c]["exit"], json.loads((out / c / "summary.json").read_text()))
           for c in CASES}
    got["intact"] = (heads[SOURCE.name]["exit"],
                     json.loads((out / SOURCE.name / "summary.json").read_text()))
    result, heads = analyse(folder / "wheel_speed_missing", "--config",
                            folder / "wheel_speed_input.yaml", "--out", out / "wheel")
    got["wheel_speed_missing"] = (heads["wheel_speed_missing"]["exit"],
                                  json.loads((out / "wheel" / "summary.json").read_text()))
    return got


def prediction(summary):
    p = summary["prediction"]
    return p["onset_s"], p["min_speed_margin"]


def test_the_intact_bag_is_complete(reports):
    code, s = reports["intact"]
    assert (code, s["complete"], s["problems"]) == (0, True, [])


def test_three_absurd_tyre_forces_are_rejected_named_and_do_not_blind_the_analysis(reports):
    code, s = reports["fz_glitch"]
    assert code == 3
    assert not s["complete"]
    assert len(s["problems"]) == 1
    assert "3 messages rejected" in s["problems"][0]
    assert s["inputs"]["tyre_force"]["rejected_limits"] == 3
    # the same prediction; the warm starts after the gap may move the last bits of a root
    (onset, margin), (onset_intact, margin_intact) = prediction(s), prediction(reports["intact"][1])
    assert onset == onset_intact
    assert {k: v for k, v in margin.items() if k not in ("value", "fz")} == \
        {k: v for k, v in margin_intact.items() if k not in ("value", "fz")}
    # three load samples fewer in the operating point's low-pass (the road's ringing in
    # them, the filter's passband reaching the bounce) move its Fz, and so the margin, a
    # little: under 1 % of the load, and the smallest margin (in the limit cycle, where
    # the margin moves 0.4 m/s per N of load) under 2 % of itself
    assert margin["fz"] == pytest.approx(margin_intact["fz"], abs=1.0)
    assert margin["value"] == pytest.approx(margin_intact["value"], rel=0.02)
    assert s["observed"]["onset_s"] == reports["intact"][1]["observed"]["onset_s"]
    assert "fz" in s["observed"]["signals"]  # the Fz signal is kept, not dropped
    assert s["cycles"]["statuses"].get("solver_failed", 0) == 0


def test_a_flipped_record_length_loses_that_record_only_with_its_time(reports):
    code, s = reports["flipped_length"]
    assert code == 3
    (span,) = s["lost_storage"]
    start, end = span["time_range_s"]
    assert span["kind"] == "records"
    assert end - start < 0.1
    lost = [k for k in s["skipped"] if k["reason"].startswith("lost")]
    assert sum(k["count"] for k in lost) == 1
    intact = reports["intact"][1]
    assert abs(s["prediction"]["min_speed_margin"]["value"]
               - intact["prediction"]["min_speed_margin"]["value"]) < 0.05


def test_a_cut_bag_says_where_the_readable_part_ends(reports):
    code, s = reports["cut_47"]
    assert code == 3
    (span,) = s["lost_storage"]
    start, end = span["time_range_s"]
    assert 3.0 < start < 4.0
    assert end == reports["intact"][1]["bag"]["duration_s"]
    assert not any("?-end" in p or "? s" in p for p in s["problems"])
    assert s["analysed_until_s"] <= start


def test_an_unused_topic_is_listed_not_an_error(reports):
    code, s = reports["unused_topic"]
    assert (code, s["complete"], s["problems"]) == (0, True, [])
    assert any(k["topic"] == "/vehicle/imu_front" and k["reason"].startswith("not analysed")
               for k in s["skipped"])
    # the same prediction; the warm starts after the gap may move the last bits of a root
    (onset, margin), (onset_intact, margin_intact) = prediction(s), prediction(reports["intact"][1])
    assert onset == onset_intact
    assert {k: v for k, v in margin.items() if k not in ("value", "fz")} == \
        {k: v for k, v in margin_intact.items() if k not in ("value", "fz")}
    # three load samples fewer in the operating point's low-pass (the road's ringing in
    # them, the filter's passband reaching the bounce) move its Fz, and so the margin, a
    # little: under 1 % of the load, and the smallest margin (in the limit cycle, where
    # the margin moves 0.4 m/s per N of load) under 2 % of itself
    assert margin["fz"] == pytest.approx(margin_intact["fz"], abs=1.0)
    assert margin["value"] == pytest.approx(margin_intact["value"], rel=0.02)


def test_a_valid_mcap_without_statistics_or_summary_offsets_is_the_intact_bag(reports):
    code, s = reports["no_summary"]
    assert (code, s["complete"]) == (0, True)
    intact = reports["intact"][1]
    assert s["cycles"] == intact["cycles"]
    assert prediction(s) == prediction(intact)
    assert s["bag"]["duration_s"] == intact["bag"]["duration_s"]


def test_a_configured_input_the_bag_lacks_is_named(reports):
    code, s = reports["wheel_speed_missing"]
    assert code == 3
    assert not s["complete"]
    assert "wheel_speed" in s["inputs_missing"]
    assert "wheel_speed" in s["observed"]["skipped_signals"]
    assert any("wheel_speed" in p for p in s["problems"])
