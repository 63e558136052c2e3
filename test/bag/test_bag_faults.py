"""Damaged bags, interruptions and outputs that would clobber the input.

The damaged bags are made from bags/braking_turn_chatter by tools/make_faulty_bags.py
(the ``faulty_bags`` fixture); chatter_analyze and chatter_replay run as the installed
executables. For every fault: the report says ``complete: false`` and what was skipped
(topic, time range, count), the exit status is 3, and per topic the messages analysed
plus those skipped are the messages the surviving index lists.
"""

import hashlib
import json
import os
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix
from faults_support import FAULTS, two_copies
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from bench.procs import proc_cpu_s
from chatter_monitor.bag import BagInputError, BagReader, analyse_bag
from chatter_monitor.bag.outputs import TEMP_PREFIX, ReportFiles, check_outputs

SOURCE = Path(__file__).resolve().parents[2] / "bags" / "braking_turn_chatter"
INPUT_TOPICS = {"/vehicle/speed", "/vehicle/imu", "/rear_suspension/joint_states",
                "/rear_tyre/wrench"}
EXPECTED_INDEX = {"truncated": "metadata.yaml", "truncated_bare": "none",
                  "bad_crc": "metadata.yaml", "no_metadata": "mcap summary",
                  "empty": "metadata.yaml", "unknown_topics": "metadata.yaml",
                  "partial_inputs": "metadata.yaml"}


def exe(name):
    return Path(get_package_prefix("chatter_monitor")) / "lib" / "chatter_monitor" / name


def run(name, *args, env=None, timeout=300):
    return subprocess.run([str(exe(name)), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, check=False, env=env)


def own_domain_env():
    """A DDS domain of this test run's own: the replays must not reach another test's nodes."""
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(150 + os.getpid() % 80)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


def source_counts():
    """Per topic, the messages of the undamaged bag (read with the mcap library)."""
    counts = {}
    with (SOURCE / "braking_turn_chatter.mcap").open("rb") as f:
        for _, channel, _ in make_reader(f).iter_messages(log_time_order=False):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


def source_chunks():
    """(start, end) log times of the undamaged bag's chunks, in file order (ns)."""
    with (SOURCE / "braking_turn_chatter.mcap").open("rb") as f:
        summary = make_reader(f).get_summary()
    return [(c.message_start_time, c.message_end_time)
            for c in sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)]


@pytest.fixture(scope="module")
def reports(faulty_bags, tmp_path_factory):
    """Every damaged bag through one chatter_analyze run: fault -> (exit, summary)."""
    out = tmp_path_factory.mktemp("fault_reports")
    result = run("chatter_analyze", *faulty_bags.values(), "--out", out, "--jobs", "2",
                 "--json")
    assert result.returncode == 3, result.stderr
    headlines = {h["bag"]: h for h in json.loads(result.stdout)}
    assert set(headlines) == set(FAULTS)
    return {name: (headlines[name]["exit"], json.loads((out / name / "summary.json").read_text()),
                   out / name) for name in FAULTS}


DAMAGED = tuple(f for f in FAULTS if f not in ("unknown_topics", "no_metadata"))
"""the faults that keep something the configuration asks for from being analysed"""


@pytest.mark.parametrize("fault", DAMAGED)
def test_every_damaged_bag_is_reported_partial_with_exit_3(reports, fault):
    code, s, _ = reports[fault]
    assert code == 3
    assert s["complete"] is False
    assert s["interrupted"] is False
    assert s["problems"]
    assert s["index"]["source"] == EXPECTED_INDEX[fault]


@pytest.mark.parametrize("fault", FAULTS)
def test_per_topic_analysed_plus_skipped_is_what_the_index_lists(reports, fault):
    _, s, _ = reports[fault]
    skipped_by_topic = {}
    for k in s["skipped"]:
        assert set(k) >= {"topic", "type", "reason", "count", "time_range_s"}
        if k["count"] is not None:
            skipped_by_topic[k["topic"]] = skipped_by_topic.get(k["topic"], 0) + k["count"]
    for topic, m in s["messages"].items():
        if s["index"]["source"] == "none":
            assert m["listed"] is None
            assert m["skipped"]["lost"] is None
            assert m["analysed"] + m["skipped"]["not_analysed"] == m["read"]
            continue
        assert m["analysed"] + m["skipped_total"] == m["listed"], topic
        assert sum(m["skipped"].values()) == m["skipped_total"], topic
        assert skipped_by_topic.get(topic, 0) == m["skipped_total"], topic


@pytest.mark.parametrize("fault", ["truncated", "bad_crc", "no_metadata"])
def test_the_index_lists_the_undamaged_bag_s_messages(reports, fault):
    _, s, _ = reports[fault]
    assert {t: m["listed"] for t, m in s["messages"].items()} == source_counts()


def test_a_chunk_with_a_bad_crc_is_skipped_and_the_chunks_after_it_are_read(reports):
    _, s, _ = reports["bad_crc"]
    [lost] = s["lost_storage"]
    start_ns, end_ns = source_chunks()[1]
    t0 = s["bag"]["start_time_ns"]
    assert lost["kind"] == "chunk"
    assert "checksum mismatch" in lost["reason"]
    assert lost["time_range_s"] == [round((start_ns - t0) * 1e-9, 4),
                                    round((end_ns - t0) * 1e-9, 4)]
    full = source_counts()
    read = {t: m["read"] for t, m in s["messages"].items()}
    # the lost chunk's count per topic (from its message indexes) is what was not read
    assert {t: v["count"] for t, v in lost["per_topic"].items()} == {
        t: full[t] - read[t] for t in full if full[t] != read[t]}
    assert lost["messages"] == sum(full.values()) - sum(read.values())
    for k in s["skipped"]:
        if k["reason"].startswith("lost"):
            a, b = k["time_range_s"]
            assert lost["time_range_s"][0] <= a <= b <= lost["time_range_s"][1]
    # read on past the bad chunk, to the end of the bag
    assert s["messages"]["/rear_tyre/wrench"]["last_s"] > 11.4
    assert s["cycles"]["count"] == 575
    assert s["cycles"]["levels"]["STALE"] > 100  # the inputs go stale in the gap
    assert s["comparison"]["observed_onset_after_gap_s"] is not None


def test_a_file_cut_inside_a_chunk_is_read_up_to_the_cut(reports):
    _, s, _ = reports["truncated"]
    [lost] = s["lost_storage"]
    chunks = source_chunks()
    t0 = s["bag"]["start_time_ns"]
    assert lost["kind"] == "cut"
    assert "cut short" in lost["reason"]
    assert lost["time_range_s"][0] == round((chunks[1][0] - t0) * 1e-9, 4)
    assert lost["messages"] is None  # the message indexes after the cut are gone
    assert s["analysed_until_s"] <= (chunks[0][1] - t0) * 1e-9
    for topic in INPUT_TOPICS:
        m = s["messages"][topic]
        assert 0 < m["read"] < m["listed"]
        assert m["skipped"]["lost"] == m["listed"] - m["read"]
    lost_entries = [k for k in s["skipped"] if k["reason"].startswith("lost")]
    assert {k["topic"] for k in lost_entries} == set(source_counts()) - {"/session/setup"}
    assert all(k["time_range_s"][1] == s["bag"]["duration_s"] for k in lost_entries)


def test_without_an_index_the_report_says_so_and_counts_what_it_read(reports):
    _, s, _ = reports["truncated_bare"]
    assert s["index"]["source"] == "none"
    assert any("no index survives" in p for p in s["problems"])
    assert s["messages"]["/vehicle/speed"]["read"] > 0
    assert all(k["count"] is None for k in s["skipped"] if k["reason"].startswith("lost"))
    assert s["config"]["motorcycle_parameters"]["source"] == "bag setup"  # /session/setup


def test_a_bag_without_metadata_yaml_counts_from_the_mcap_summary(reports):
    code, s, _ = reports["no_metadata"]
    assert s["index"] == {"source": "mcap summary", "metadata": "missing",
                          "note": s["index"]["note"]}
    # its MCAP summary accounts for every message: complete, the missing file a note
    assert (code, s["complete"], s["problems"]) == (0, True, [])
    assert any("no metadata.yaml" in n for n in s["notes"])
    assert all(m["skipped"]["lost"] == 0 for m in s["messages"].values())
    assert s["setup_source"] == "metadata custom_data"  # rosbag2's copy inside the MCAP
    assert s["config"]["motorcycle_parameters"]["changes"] == {"c_s": 250.0}
    assert s["comparison"]["predicted_onset_s"] == pytest.approx(1.96, abs=0.02)


def test_an_empty_bag_gives_a_report_without_cycles(reports):
    _, s, out = reports["empty"]
    assert s["cycles"]["count"] == 0
    assert any("holds no messages" in p for p in s["problems"])
    assert set(s["inputs_missing"]) == {"speed", "roll", "suspension", "tyre_force"}
    assert (out / "timeline.csv").read_text().count("\n") == 1  # the header only
    assert not (out / "modes.png").exists()


def test_an_unknown_topic_is_reported_not_an_error(reports):
    code, s, _ = reports["unknown_topics"]
    assert code == 0
    assert s["complete"] is True
    assert s["problems"] == []
    assert s["unknown_topics"] == [{"topic": "/pit/notes", "type": "std_msgs/msg/String",
                                    "messages": 5}]
    [k] = [k for k in s["skipped"] if k["topic"] == "/pit/notes"]
    assert k["reason"] == "not analysed: a topic the analysis does not know"
    assert k["count"] == 5
    assert k["time_range_s"] == [0.0, 4.0]
    assert s["messages"]["/pit/notes"]["use"] == "unknown, not analysed"
    assert s["comparison"]["predicted_onset_s"] == pytest.approx(1.96, abs=0.02)
    assert s["comparison"]["observed_onset_s"] == pytest.approx(3.94, abs=0.05)


def test_a_bag_with_only_some_inputs_runs_without_them_and_says_which(reports):
    _, s, _ = reports["partial_inputs"]
    assert s["inputs_missing"] == {"roll": "no topic /vehicle/imu in the bag"}
    assert s["cycles"]["statuses"] == {"invalid_input": s["cycles"]["count"]}
    assert s["cycles"]["levels"]["STALE"] == s["cycles"]["count"]
    assert s["inputs"]["speed"]["received"] == 1151
    assert s["observed"]["onset_s"] is not None  # the raw signals are still there


def test_a_single_damaged_bag_exits_3_and_says_what_was_lost(faulty_bags, tmp_path):
    result = run("chatter_analyze", faulty_bags["truncated"], "--out", tmp_path / "t")
    assert result.returncode == 3
    assert "cut short" in result.stderr
    assert "INCOMPLETE" in result.stdout
    assert (tmp_path / "t" / "summary.json").is_file()


def test_the_reader_goes_past_a_bad_chunk_in_log_time_order(faulty_bags):
    with BagReader(faulty_bags["bad_crc"]) as bag:
        times = [m.log_time_ns for m in bag.messages()]
        again = sum(1 for _ in bag.messages({"/vehicle/speed"}))
        [lost] = bag.lost  # once, however often it is read
    assert times == sorted(times)
    assert times[-1] == bag.info.end_ns
    assert len(times) + sum(t.count for t in lost.per_topic.values()) == bag.info.message_count
    assert again == 1151 - lost.per_topic["/vehicle/speed"].count


# -- chatter_replay ----------------------------------------------------------------------

@pytest.mark.parametrize(("fault", "code", "said"), [
    ("bad_crc", 3, "not played: chunk at byte"),
    ("truncated", 3, "not played, of what the index lists (metadata.yaml): /vehicle/speed 792"),
    ("empty", 3, "holds no messages: nothing to play"),
    ("no_metadata", 0, "note: no metadata.yaml"),
])
def test_replay_plays_what_it_can_read_and_lists_what_it_could_not(faulty_bags, fault, code,
                                                                   said):
    result = run("chatter_replay", faulty_bags[fault], "--rate", "50", env=own_domain_env(),
                 timeout=120)
    assert result.returncode == code, result.stderr
    assert said in result.stderr


# -- interruption and the outputs --------------------------------------------------------

def wait_for_temp(out_dirs, timeout=90.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if all(d.is_dir() and any(d.glob(f"{TEMP_PREFIX}*")) for d in out_dirs):
            return
        time.sleep(0.05)
    raise AssertionError("the analysis did not start")


def wait_for_work(out_dirs, cpu_s=1.0, timeout=90.0):
    """Until each analysis has spent ``cpu_s`` of CPU since it opened its outputs.

    CPU time, not wall time: on a loaded machine a fixed sleep can end before an analysis
    has read a message. The outputs' temporary folder is named after the analysing process.
    """
    wait_for_temp(out_dirs, timeout)
    pids = [int(next(d.glob(f"{TEMP_PREFIX}*")).name[len(TEMP_PREFIX):]) for d in out_dirs]
    start = {pid: proc_cpu_s(pid) for pid in pids}
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if all(proc_cpu_s(pid) - start[pid] >= cpu_s for pid in pids):
            return
        time.sleep(0.02)
    raise AssertionError("the analysis made no progress")


def check_partial(out, duration_s):
    names = {p.name for p in out.iterdir()}
    assert names == {"summary.json", "timeline.csv"}, names  # no temporary, nothing stale
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] is False
    assert s["interrupted"] is True
    assert 0.0 < s["stopped_at_s"] < duration_s
    assert "interrupted (SIGINT)" in s["problems"][-1]
    assert set(s["outputs"]) == {"summary", "timeline"}
    for topic in INPUT_TOPICS:
        m = s["messages"][topic]
        assert m["skipped"]["not_read"] > 0
        assert m["analysed"] + m["skipped_total"] == m["listed"]
    rows = (out / "timeline.csv").read_text().splitlines()
    assert len(rows) == s["cycles"]["count"] + 1  # whole: every cycle's row, the header
    return s


def test_sigint_leaves_a_partial_report_marked_partial(long_bag, tmp_path):
    out = tmp_path / "report"
    out.mkdir()
    (out / "modes.png").write_bytes(b"a previous run's figure")
    (out / "results").mkdir()
    (out / "results" / "metadata.yaml").write_text("a previous run's results bag")
    proc = subprocess.Popen([str(exe("chatter_analyze")), str(long_bag), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_for_work([out])
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "SIGINT: stopping" in stderr
    assert "INTERRUPTED" in stdout
    check_partial(out, 115.0)


def test_sigint_to_a_parallel_run_stops_every_bag_with_a_partial_report(long_bag, tmp_path):
    bags = two_copies(long_bag, tmp_path / "bags")
    out = tmp_path / "reports"
    proc = subprocess.Popen([str(exe("chatter_analyze")), str(bags), "--out", str(out),
                             "--jobs", "2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        wait_for_work([out / "a", out / "b"])
        proc.send_signal(signal.SIGINT)  # to the parent alone: it tells the workers
        _, stderr = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    for name in ("a", "b"):
        check_partial(out / name, 115.0)
    assert (out / "sessions.csv").read_text().count("\n") == 3


def test_a_run_abandoned_mid_write_leaves_the_previous_report_whole(quiet_bag, tmp_path,
                                                                     monkeypatch, settings):
    out = tmp_path / "report"
    assert analyse_bag(quiet_bag, out, settings, figures=False).exit_code == 0
    before = {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()}

    def abandon(*args, **kwargs):
        raise KeyboardInterrupt  # a second Ctrl-C while the figures are drawn

    monkeypatch.setattr("chatter_monitor.bag.figures.write_figures", abandon)
    with pytest.raises(KeyboardInterrupt):
        analyse_bag(quiet_bag, out, settings)
    assert {p.name: p.read_bytes() for p in out.iterdir() if p.is_file()} == before
    assert not list(out.glob(f"{TEMP_PREFIX}*"))


def test_report_files_appear_only_when_committed(tmp_path):
    files = ReportFiles(tmp_path / "r")
    files.path("summary.json").write_text("{}")
    files.path("timeline.csv").write_text("time_s\n")
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == [files.tmp.name]
    files.commit(["summary.json", "timeline.csv"])
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == ["summary.json",
                                                                  "timeline.csv"]


# -- outputs that would overwrite the input ------------------------------------------------

def digest(path):
    files = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
    return {str(p): hashlib.sha256(p.read_bytes()).hexdigest() for p in files}


@pytest.mark.parametrize("case", ["out_is_the_bag", "out_inside_the_bag", "bag_is_the_results",
                                  "bags_under_out", "out_is_the_mcap"])
def test_an_output_path_that_would_overwrite_the_bag_is_refused(quiet_bag, tmp_path, case):
    if case == "bag_is_the_results":
        bag = tmp_path / "report" / "results"
        shutil.copytree(quiet_bag, bag)
        args = [bag, "--out", tmp_path / "report"]
    elif case == "bags_under_out":
        bag = tmp_path / "top" / "a"
        shutil.copytree(quiet_bag, bag)
        shutil.copytree(quiet_bag, tmp_path / "top" / "b")
        args = [bag, tmp_path / "top" / "b", "--out", tmp_path / "top"]
    else:
        bag = tmp_path / "quiet"
        shutil.copytree(quiet_bag, bag)
        out = {"out_is_the_bag": bag, "out_inside_the_bag": bag / "report",
               "out_is_the_mcap": bag / "quiet.mcap"}[case]
        if case == "out_is_the_mcap":
            bag = bag / "quiet.mcap"
        args = [bag, "--out", out]
    before = digest(bag)
    result = run("chatter_analyze", *args)
    assert result.returncode == 2
    assert "input bag" in result.stderr
    assert "overwrite" in result.stderr or "into the bag" in result.stderr
    assert digest(bag) == before


def test_outputs_beside_a_bag_are_allowed(tmp_path):
    bag = tmp_path / "sessions" / "quiet"
    (bag).mkdir(parents=True)
    (bag / "metadata.yaml").write_text("")
    check_outputs([bag], [tmp_path / "sessions"])  # the parent: nothing in it is clobbered
    check_outputs([tmp_path / "x.mcap"], [tmp_path])  # beside a bare .mcap
    with pytest.raises(BagInputError, match="both be reported"):
        check_outputs([bag, tmp_path / "y"], [tmp_path / "o", tmp_path / "o"])


def test_the_help_documents_the_exit_statuses():
    text = run("chatter_analyze", "--help").stdout
    for code in ("0 ", "2 ", "3 ", "130"):
        assert code in text
    assert "complete: false" in text


@pytest.mark.parametrize("bag", ["bad_crc", "unknown_topics", "bundled"])
def test_the_reader_gives_what_rosbags_reads_and_reads_on_past_a_bad_chunk(faulty_bags, bag):
    path = SOURCE if bag == "bundled" else faulty_bags[bag]
    by_rosbags = []
    with AnyReader([path]) as rosbags_reader:
        try:
            for conn, log_ns, raw in rosbags_reader.messages():
                by_rosbags.append((conn.topic, conn.msgtype, log_ns, bytes(raw)))
        except Exception:  # rosbags stops at the damaged chunk
            assert bag == "bad_crc"
    with BagReader(path) as reader:
        got = [tuple(m) for m in reader.messages()]
        some = list(reader.messages({"/vehicle/speed", "/session/setup"}, start_ns=None))
        lost = reader.lost
    assert got[:len(by_rosbags)] == by_rosbags
    assert len(got) > len(by_rosbags) if bag == "bad_crc" else len(got) == len(by_rosbags)
    assert [tuple(m) for m in some] == [m for m in got
                                        if m[0] in {"/vehicle/speed", "/session/setup"}]
    assert len(lost) == (bag == "bad_crc")
