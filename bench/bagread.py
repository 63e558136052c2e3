"""The bag benchmark's floor: read and deserialise every message of a bag with rosbags alone.

``python -m bench.bagread BAG`` reads every message with ``AnyReader`` (the ROS 2 Jazzy
typestore as the default, as :class:`chatter_monitor.bag.reader.BagReader` opens it),
deserialises each, keeps nothing, and prints one JSON line: ``messages``, ``read_s``,
``messages_per_s``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

__all__ = ["main", "read_all"]


def read_all(path: str | Path) -> tuple[int, float]:
    """(messages, seconds) to read and deserialise every message of the bag."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    t0 = time.perf_counter()
    n = 0
    with AnyReader([Path(path)], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        deserialize = reader.deserialize
        for conn, _, raw in reader.messages():
            deserialize(raw, conn.msgtype)
            n += 1
    return n, time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    """Read the bag named in ``argv`` and print the JSON line."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m bench.bagread BAG", file=sys.stderr)
        return 2
    n, seconds = read_all(args[0])
    print(json.dumps({"messages": n, "read_s": seconds,
                      "messages_per_s": n / seconds if seconds else None}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
