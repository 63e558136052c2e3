"""tools/make_faulty_bags.py, run as a script, rebuilds every fault case of the bag tools.

Each case is checked with the libraries that wrote it (mcap, rosbags), not with the bag
reader under test: the glitch values, the flipped length, the cut, the extra topic, the
wheel-speed parameter file and the layout without statistics.
"""

import struct
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

REPO = Path(__file__).resolve().parents[2]
SOURCE = REPO / "bags" / "braking_turn_chatter"
CASES = {"truncated", "truncated_bare", "bad_crc", "no_metadata", "empty", "unknown_topics",
         "partial_inputs", "fz_glitch", "flipped_length", "cut_47", "unused_topic",
         "wheel_speed_missing", "no_summary"}


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    if not (SOURCE / "metadata.yaml").is_file():
        pytest.skip("bundled bag missing (make bags)")
    folder = tmp_path_factory.mktemp("faulty")
    result = subprocess.run([sys.executable, str(REPO / "tools" / "make_faulty_bags.py"),
                             str(SOURCE), str(folder)], capture_output=True, text=True,
                            timeout=300, check=False)
    assert result.returncode == 0, result.stderr
    assert {Path(line).name for line in result.stdout.split()} == CASES
    return folder


def mcap(folder):
    [path] = folder.glob("*.mcap")
    return path


def topic_counts(folder):
    with AnyReader([folder], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        return {c.topic: c.msgcount for c in reader.connections}


def test_every_case_is_rebuilt(out):
    assert {p.name for p in out.iterdir() if p.is_dir()} == CASES


def test_three_wrench_messages_carry_an_absurd_fz(out):
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([out / "fz_glitch"], default_typestore=store) as reader:
        conns = [c for c in reader.connections if c.topic == "/rear_tyre/wrench"]
        fz = [(t, reader.deserialize(raw, c.msgtype).wrench.force.z)
              for c, t, raw in reader.messages(connections=conns)]
        t0 = reader.start_time
    glitched = [t for t, z in fz if z == 4.9e305]
    assert len(glitched) == 3
    assert min(glitched) >= t0 + 3.0e9
    assert all(abs(z) < 1e4 for _, z in fz if z != 4.9e305)
    assert topic_counts(out / "fz_glitch") == topic_counts(SOURCE)


def test_one_record_length_is_flipped_inside_an_uncompressed_chunk_without_crc(out):
    path = mcap(out / "flipped_length")
    flipped = []
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
        t0 = summary.statistics.message_start_time
        assert {c.compression for c in summary.chunk_indexes} == {""}
        for c in summary.chunk_indexes:
            f.seek(c.chunk_start_offset)
            data = f.read(c.chunk_length)
            assert struct.unpack_from("<I", data, 33)[0] == 0  # no CRC
            (n,) = struct.unpack_from("<I", data, 37)
            pos, end = 37 + 4 + n + 8, len(data)
            while pos < end:  # up to the first record that runs over the ones after it
                opcode, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
                if length >= 1 << 16:
                    channel, _, log = struct.unpack_from("<HIQ", data, pos + 9)
                    flipped.append((opcode, summary.channels[channel].topic, log,
                                    pos + 9 + length <= end))
                    break
                pos += 9 + length
    [(opcode, topic, log, inside)] = flipped
    assert (opcode, topic, inside) == (0x05, "/rear_tyre/wrench", True)
    assert log >= t0 + 7.30e9


def test_the_cut_is_at_47_percent(out):
    size = mcap(SOURCE).stat().st_size
    assert mcap(out / "cut_47").stat().st_size == int(size * 0.47)
    assert (out / "cut_47" / "metadata.yaml").is_file()


def test_an_unused_topic_of_an_input_type_is_added(out):
    counts = topic_counts(out / "unused_topic")
    assert counts["/vehicle/imu_front"] == counts["/vehicle/imu"]
    assert {k: v for k, v in counts.items() if k != "/vehicle/imu_front"} == topic_counts(
        SOURCE)


def test_the_wheel_speed_parameter_file_configures_an_input_the_bag_lacks(out):
    params = yaml.safe_load((out / "wheel_speed_input.yaml").read_text())
    topic = params["/**"]["ros__parameters"]["inputs"]["wheel_speed"]["topic"]
    assert topic
    assert topic not in topic_counts(out / "wheel_speed_missing")


def test_the_no_summary_case_has_no_statistics_no_summary_offsets_no_metadata_yaml(out):
    folder = out / "no_summary"
    assert not (folder / "metadata.yaml").exists()
    with mcap(folder).open("rb") as f:
        summary = make_reader(f).get_summary()
        f.seek(-8 - 8 - 8 - 4, 2)  # the footer: summary start, summary offset start, crc
        _, offsets_start = struct.unpack("<QQ", f.read(16))
    assert summary.statistics is None
    assert offsets_start == 0
    assert summary.chunk_indexes
