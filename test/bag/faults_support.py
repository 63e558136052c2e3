"""Support of the fault tests: the damaged bags' names, and a longer session to interrupt.

``FAULTS``: the damaged copies tools/make_faulty_bags.py makes. :func:`tile`: a bundled bag
tiled end to end, for the interruption tests.

Each copy's log times and header stamps are shifted by the source's span (rounded up to
20 ms, the sensors' common period, plus 20 ms), patched in the raw CDR (the header stamp
is the first field of every stamped message: bytes 4-12, after the encapsulation
header); the single /session/setup message is kept once. Written with rosbags' Writer.
"""

from __future__ import annotations

import shutil
import struct
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

FAULTS = ("truncated", "truncated_bare", "bad_crc", "no_metadata", "empty", "unknown_topics",
          "partial_inputs")
"""The damaged copies tools/make_faulty_bags.py makes of a bundled bag."""

_STAMPED = {"geometry_msgs/msg/TwistStamped", "sensor_msgs/msg/Imu",
            "sensor_msgs/msg/JointState", "geometry_msgs/msg/WrenchStamped"}
_STAMP = struct.Struct("<iI")
_STEP_NS = 20_000_000


def _shift(raw: bytes, shift_ns: int) -> bytes:
    sec, nsec = _STAMP.unpack_from(raw, 4)
    sec, nsec = divmod(sec * 1_000_000_000 + nsec + shift_ns, 1_000_000_000)
    return raw[:4] + _STAMP.pack(sec, nsec) + raw[12:]


def tile(source: Path, target: Path, copies: int) -> Path:
    """Write ``copies`` copies of ``source`` one after the other as the bag ``target``."""
    store = get_typestore(Stores.ROS2_JAZZY)
    with AnyReader([source], default_typestore=store) as reader:
        conns = [(c.id, c.topic, c.msgtype) for c in reader.connections]
        messages = [(c.id, int(t), bytes(raw)) for c, t, raw in reader.messages()]
    types = {cid: msgtype for cid, _, msgtype in conns}
    start, end = messages[0][1], messages[-1][1]
    period = ((end - start) // _STEP_NS + 2) * _STEP_NS
    with Writer(target, version=8, storage_plugin=StoragePlugin.MCAP) as writer:
        out = {cid: writer.add_connection(topic, msgtype, typestore=store)
               for cid, topic, msgtype in conns}
        for k in range(copies):
            shift = k * period
            for cid, t, raw in messages:
                if types[cid] == "std_msgs/msg/String":
                    if k == 0:
                        writer.write(out[cid], t, raw)
                    continue
                data = _shift(raw, shift) if shift and types[cid] in _STAMPED else raw
                writer.write(out[cid], t + shift, data)
    return target


def two_copies(bag: Path, folder: Path) -> Path:
    """``folder`` holding two copies of ``bag`` (a tiled session), ``a`` and ``b``."""
    folder.mkdir()
    for name in ("a", "b"):
        shutil.copytree(bag, folder / name)
        (folder / name / f"{bag.name}.mcap").rename(folder / name / f"{name}.mcap")
        meta = folder / name / "metadata.yaml"
        meta.write_text(meta.read_text().replace(f"{bag.name}.mcap", f"{name}.mcap"))
    return folder
