"""chatter_replay on MCAP layouts without the usual indexes, heard by an rclpy listener.

The bundled bag rewritten by the mcap library's own writer without statistics and summary
offsets, without metadata.yaml (tools/make_faulty_bags.rewrite_mcap): a valid MCAP whose
only counts are its message indexes. Every message is played, as recorded.
"""

import importlib.util
from pathlib import Path

from geometry_msgs.msg import TwistStamped
from test_replay_cli import finish, listener_factory, replay  # noqa: F401 (a fixture)

from chatter_monitor.bag import BagReader

REPO = Path(__file__).resolve().parents[2]

_spec = importlib.util.spec_from_file_location("make_faulty_bags",
                                               REPO / "tools" / "make_faulty_bags.py")
make_faulty_bags = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(make_faulty_bags)


def test_a_bag_without_statistics_or_metadata_yaml_is_played_whole(bag, tmp_path,
                                                                  listener_factory):  # noqa: F811
    path = make_faulty_bags.rewrite_mcap(bag, tmp_path / "no_summary", metadata=False,
                                         use_statistics=False, use_summary_offsets=False)
    listener = listener_factory({"/vehicle/speed": TwistStamped})
    proc = replay(path, "--rate", 10.0, "--topics", "/vehicle/speed",
                  "--wait-for", "/vehicle/speed")
    listener.spin_while(proc)
    code, _, err = finish(proc)
    assert code == 0, err
    assert "holds no messages" not in err
    assert "note: no metadata.yaml" in err
    with BagReader(bag) as reader:
        recorded = [m.raw for m in reader.messages({"/vehicle/speed"})]
    assert len(recorded) > 1000
    assert listener.got["/vehicle/speed"] == recorded
