"""Reading bags: finding them, metadata, log-time order, decoding, damaged files."""

import shutil

import pytest
from synthetic_bag import write_session

from chatter_monitor.bag import BagInputError, BagReader, find_bags


def test_a_folder_of_bags_gives_each_bag_once(tmp_path, quiet_bag):
    folder = tmp_path / "sessions"
    folder.mkdir()
    shutil.copytree(quiet_bag, folder / "a")
    shutil.copytree(quiet_bag, folder / "b")
    (folder / "notes.txt").write_text("not a bag")
    assert find_bags([folder, folder / "a"]) == [(folder / "a").resolve(),
                                                  (folder / "b").resolve()]


def test_a_missing_path_or_a_folder_without_bags_is_bad_input(tmp_path):
    with pytest.raises(BagInputError, match="no such file"):
        find_bags([tmp_path / "nope"])
    with pytest.raises(BagInputError, match="neither a bag"):
        find_bags([tmp_path])


def test_metadata_topics_and_setup_custom_data(tmp_path, quiet_bag):
    with BagReader(quiet_bag) as bag:
        info = bag.info
    assert info.name == "quiet"
    assert info.storage == "mcap"
    assert info.topics["/rear_tyre/wrench"].msgtype == "geometry_msgs/msg/WrenchStamped"
    assert info.topics["/rear_tyre/wrench"].count == 1500
    assert info.duration_s == pytest.approx(3.0, abs=0.01)
    assert info.message_count == sum(t.count for t in info.topics.values())


def test_messages_stream_in_log_time_order_and_decode(quiet_bag):
    with BagReader(quiet_bag) as bag:
        last, n = 0, 0
        for m in bag.messages({"/vehicle/speed", "/rear_tyre/wrench"}):
            assert m.log_time_ns >= last
            last = m.log_time_ns
            n += 1
            if m.topic == "/vehicle/speed":
                assert bag.decode(m).twist.linear.x > 60.0
        assert n == 300 + 1500


def test_a_bare_mcap_file_is_a_bag_too(quiet_bag):
    with BagReader(quiet_bag / "quiet.mcap") as bag:
        assert bag.info.topics["/vehicle/imu"].count == 600
        assert bag.info.custom_data == {}


def test_a_storage_file_cut_short_opens_and_says_where_it_breaks_off(tmp_path):
    path = write_session(tmp_path / "cut", duration=1.0)
    mcap = path / "cut.mcap"
    size = mcap.stat().st_size
    mcap.write_bytes(mcap.read_bytes()[: size // 2])
    with BagReader(path) as bag:
        assert bag.info.index == "metadata.yaml"
        read = list(bag.messages())
        [cut] = bag.lost
    assert cut.kind == "cut"
    assert "cut short" in cut.reason
    assert cut.offset < size // 2
    assert len(read) < bag.info.message_count


def test_a_file_that_is_not_a_bag_is_bad_input(tmp_path):
    (tmp_path / "x.mcap").write_bytes(b"definitely not mcap" * 10)
    with pytest.raises(BagInputError):
        BagReader(tmp_path / "x.mcap").open()
    with pytest.raises(BagInputError, match="not a bag"):
        BagReader(tmp_path)
