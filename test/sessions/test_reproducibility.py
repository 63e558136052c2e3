"""A session is a function of its manoeuvre file, setup and seed: the same inputs give the same
bytes (the .mcap and metadata.yaml), another seed gives other sensor noise on the same motion."""

from __future__ import annotations

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from sessions_support import simulate_to


def _files(bag):
    return {p.name: p.read_bytes() for p in sorted(bag.iterdir())}


def _topic_payloads(bag, topic):
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [bytes(raw) for _, _, raw in reader.messages(connections=conns)]


def test_regenerating_with_the_same_seed_gives_identical_bytes(tmp_path, short_manoeuvre,
                                                               short_bag):
    again = tmp_path / "short"  # the same folder name: the .mcap is named after it
    simulate_to(short_manoeuvre, again)
    assert _files(again) == _files(short_bag)


def test_another_seed_changes_the_sensor_noise_but_not_the_ground_truth(tmp_path,
                                                                       short_manoeuvre,
                                                                       short_bag):
    other = tmp_path / "short"
    simulate_to(short_manoeuvre, other, "--seed", "8")
    assert _files(other)["short.mcap"] != _files(short_bag)["short.mcap"]
    assert _topic_payloads(other, "/rear_tyre/wrench") != \
        _topic_payloads(short_bag, "/rear_tyre/wrench")
    assert _topic_payloads(other, "/ground_truth/joint_states") == \
        _topic_payloads(short_bag, "/ground_truth/joint_states")


def test_a_road_is_reproduced_byte_for_byte_and_its_seed_changes_the_motion(tmp_path):
    """The road section's seed sets the profile: the same seed the same bytes, another seed
    another motion (the ground truth differs), the sensor noise's seed untouched."""
    import copy

    from sessions_support import SHORT, write_manoeuvre

    bags = {}
    for label, seed in (("a", 5), ("b", 5), ("c", 6)):
        data = copy.deepcopy(SHORT)
        data.update(duration=0.4, road={"gd_n0": 4.0e-8, "n_min": 0.15, "n_max": 1.0,
                                        "seed": seed})
        out = tmp_path / label / "road"  # the same manoeuvre path and bag name for each
        simulate_to(write_manoeuvre(tmp_path / "manoeuvre", data), out)
        bags[label] = out
    assert _files(bags["a"]) == _files(bags["b"])
    assert _topic_payloads(bags["a"], "/ground_truth/joint_states") != \
        _topic_payloads(bags["c"], "/ground_truth/joint_states")
