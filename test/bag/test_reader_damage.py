"""Storage damage the chunk CRCs cannot catch, and cuts: what is lost, and when it was logged.

The damaged bags are made by tools/make_faulty_bags.py (its functions, on
bags/braking_turn_chatter): a message record's length flipped inside an uncompressed chunk
without CRCs (as rosbags writes them), with and without message indexes; the file cut at
47 %, and cut where the first chunk's message indexes are. What is lost is checked against
the undamaged bag read with the mcap library.
"""

import importlib.util
import struct
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap.writer import CompressionType, IndexType

from chatter_monitor.bag import AnalysisSettings, BagReader
from chatter_monitor.bag.pipeline import run_session

REPO = Path(__file__).resolve().parents[2]
SOURCE = REPO / "bags" / "braking_turn_chatter"

_spec = importlib.util.spec_from_file_location("make_faulty_bags",
                                               REPO / "tools" / "make_faulty_bags.py")
make_faulty_bags = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_faulty_bags)


@pytest.fixture(scope="module", autouse=True)
def _source():
    if not (SOURCE / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")


def source_messages():
    """(topic, log time) of every message of the undamaged bag, in log-time order."""
    with (SOURCE / "braking_turn_chatter.mcap").open("rb") as f:
        return [(c.topic, m.log_time) for _, c, m in make_reader(f).iter_messages()]


def flipped(path):
    """(topic, log time) of the message whose record length make_faulty_bags flipped."""
    t0 = source_messages()[0][1]
    at = t0 + round(make_faulty_bags.FLIP_AT_S * 1e9)
    return next((t, s) for t, s in source_messages()
                if t == make_faulty_bags.FLIP_TOPIC and s >= at)


@pytest.fixture(scope="module")
def flipped_bag(tmp_path_factory):
    path = tmp_path_factory.mktemp("flip") / "flipped_length"
    make_faulty_bags.flipped_length(SOURCE, path)
    return path


def test_a_flipped_record_length_loses_that_record_only(flipped_bag):
    topic, t_ns = flipped(flipped_bag)
    with BagReader(flipped_bag) as bag:
        got = [(m.topic, m.log_time_ns) for m in bag.messages()]
        lost = bag.lost
    want = source_messages()
    assert sorted(got) == sorted(k for k in want if k != (topic, t_ns))
    [span] = lost
    assert span.kind == "records"
    assert (span.start_ns, span.end_ns) == (t_ns, t_ns)
    assert {k: v.count for k, v in span.per_topic.items()} == {topic: 1}
    assert "damaged" in span.reason


def test_the_analysis_reports_the_lost_record_with_its_time(flipped_bag):
    topic, t_ns = flipped(flipped_bag)
    run = run_session(flipped_bag, AnalysisSettings.load())
    assert not run.complete
    [span] = run.lost
    assert span.start_ns == t_ns
    assert run.accounts[topic].lost == 1
    assert run.accounts[topic].analysed == run.accounts[topic].listed - 1
    rel = f"{(t_ns - run.info.start_ns) * 1e-9:.3f} s"
    assert any(p.startswith("lost:") and f"{rel}-{rel}" in p for p in run.problems)
    [k] = [k for k in run.skipped if k.reason.startswith("lost")]
    assert (k.topic, k.count, k.start_ns, k.end_ns) == (topic, 1, t_ns, t_ns)


def test_without_message_indexes_the_records_before_the_damage_are_read(tmp_path):
    path = tmp_path / "flipped_no_index"
    make_faulty_bags.rewrite_mcap(SOURCE, path, compression=CompressionType.NONE,
                                  enable_crcs=False, index_types=IndexType.CHUNK)
    mcap = path / f"{path.name}.mcap"
    with mcap.open("rb") as f:
        summary = make_reader(f).get_summary()
    chunk = sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)[1]
    with mcap.open("r+b") as f:  # the chunk's 100th record's length runs past its end
        f.seek(chunk.chunk_start_offset)
        data = f.read(chunk.chunk_length)
        (n,) = struct.unpack_from("<I", data, 37)
        pos = 37 + 4 + n + 8
        for _ in range(100):
            pos += 9 + struct.unpack_from("<Q", data, pos + 1)[0]
        f.seek(chunk.chunk_start_offset + pos + 1)
        f.write(struct.pack("<Q", 1 << 40))
    with BagReader(path) as bag:
        got = [m.log_time_ns for m in bag.messages()]
        [span] = bag.lost
    # (the chunks before and after it share its first and last log times)
    in_chunk = [t for t in got if chunk.message_start_time <= t < chunk.message_end_time]
    assert span.kind == "records"
    assert span.per_topic is None  # no message index says which
    assert span.start_ns == max(in_chunk)  # the last message read before the damage
    assert span.end_ns == chunk.message_end_time
    assert 0 < len([t for t in in_chunk if t > chunk.message_start_time]) <= 100
    assert max(got) == source_messages()[-1][1]  # read on past the chunk
    run = run_session(path, AnalysisSettings.load())  # metadata.yaml's counts: how many
    lost = [k for k in run.skipped if k.reason.startswith("lost")]
    assert sum(k.count for k in lost) == len(source_messages()) - len(got)
    for k in lost:  # in the damaged chunk, not from each topic's last message on
        assert span.start_ns <= k.start_ns <= k.end_ns == span.end_ns


def test_a_cut_at_47_percent_gives_the_lost_time_range(tmp_path):
    path = tmp_path / "cut_47"
    make_faulty_bags.cut_at(SOURCE, path, 0.47)
    run = run_session(path, AnalysisSettings.load())
    [span] = run.lost
    read = max(a.last_ns for a in run.accounts.values() if a.last_ns is not None)
    assert span.kind == "cut"
    assert span.start_ns is not None
    # the lost range starts at or before the first message not read (a cut may fall
    # between chunks: then right after the last message read)
    assert span.start_ns <= min(t for _, t in source_messages() if t > read)
    assert span.end_ns == source_messages()[-1][1]  # the end metadata.yaml gives
    [problem] = [p for p in run.problems if p.startswith("lost:")]
    assert "?" not in problem
    assert "-end" not in problem
    assert run.info.start_ns == source_messages()[0][1]
    assert run.rows[-1].t_ns <= read  # the cycles end with the messages read


@pytest.mark.parametrize("metadata", [True, False])
def test_a_cut_where_the_record_header_is_gone_starts_at_the_last_readable_stamp(
        tmp_path, metadata):
    path = make_faulty_bags._copy(SOURCE, tmp_path / "cut_in_index")
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    first = min(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
    with path.open("r+b") as f:  # in the first chunk's message indexes
        f.truncate(first.chunk_start_offset + first.chunk_length + first.message_index_length
                   // 2)
    if not metadata:
        (tmp_path / "cut_in_index" / "metadata.yaml").unlink()
    with BagReader(tmp_path / "cut_in_index") as bag:
        got = [m.log_time_ns for m in bag.messages()]
        [span] = bag.lost
    assert span.kind == "cut"
    assert span.start_ns == max(got) == first.message_end_time
    assert span.end_ns == (source_messages()[-1][1] if metadata else None)


def test_a_bag_without_statistics_counts_its_messages_from_its_message_indexes(tmp_path):
    path = make_faulty_bags.rewrite_mcap(SOURCE, tmp_path / "no_summary", metadata=False,
                                         use_statistics=False, use_summary_offsets=False)
    want = {}
    for topic, _ in source_messages():
        want[topic] = want.get(topic, 0) + 1
    with BagReader(path) as bag:
        info = bag.info
        assert not bag.problems
    assert info.index == "none"
    assert {t: i.count for t, i in info.topics.items()} == want
    assert info.message_count == sum(want.values())
    assert (info.start_ns, info.end_ns) == (source_messages()[0][1], source_messages()[-1][1])


@pytest.fixture(scope="module")
def uncompressed(tmp_path_factory):
    """The bag with uncompressed chunks without CRCs; its records' offsets in the file."""
    path = tmp_path_factory.mktemp("plain") / "plain"
    make_faulty_bags.rewrite_mcap(SOURCE, path, compression=CompressionType.NONE,
                                  enable_crcs=False, chunk_size=64 * 1024)
    mcap = path / f"{path.name}.mcap"
    data = mcap.read_bytes()
    with mcap.open("rb") as f:
        summary = make_reader(f).get_summary()
    records = []  # (file offset of the length field, topic, log time)
    for c in summary.chunk_indexes:
        (n,) = struct.unpack_from("<I", data, c.chunk_start_offset + 37)
        pos = c.chunk_start_offset + 37 + 4 + n + 8
        while pos < c.chunk_start_offset + c.chunk_length:
            (length,) = struct.unpack_from("<Q", data, pos + 1)
            if data[pos] == 0x05:
                channel, _, log = struct.unpack_from("<HIQ", data, pos + 9)
                records.append((pos + 1, summary.channels[channel].topic, log))
            pos += 9 + length
    return mcap, data, records


@settings(max_examples=12, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(which=st.integers(0, 10**9), bit=st.integers(0, 63))
def test_any_flipped_length_bit_loses_at_most_that_message(uncompressed, tmp_path, which, bit):
    mcap, data, records = uncompressed
    at, topic, t_ns = records[which % len(records)]
    damaged = bytearray(data)
    (length,) = struct.unpack_from("<Q", data, at)
    struct.pack_into("<Q", damaged, at, length ^ (1 << bit))
    folder = tmp_path / f"flip_{which}_{bit}"
    folder.mkdir()
    (folder / "flip.mcap").write_bytes(bytes(damaged))
    with BagReader(folder / "flip.mcap") as bag, BagReader(mcap) as intact:
        got = {(m.topic, m.log_time_ns, m.raw) for m in bag.messages()}
        want = {(m.topic, m.log_time_ns, m.raw) for m in intact.messages()}
        lost = bag.lost
    # every other message read as recorded; the damaged one read (its length may still
    # fit: no CRC tells) or reported lost with its log time
    assert {k for k in want if k[:2] != (topic, t_ns)} <= got
    assert len(got - want) <= 1
    if not any(k[:2] == (topic, t_ns) for k in got):
        [span] = lost
        assert span.per_topic == {topic: (1, t_ns, t_ns)}
