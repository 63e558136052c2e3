"""Reading session bags with rosbags: metadata, raw messages in log-time order, decoding.

A bag is a rosbag2 folder (``metadata.yaml`` and its storage files, MCAP or sqlite3) or a
bare ``.mcap`` file. Messages stream from the storage one at a time (nothing is loaded
whole), in log-time order, as raw CDR; :meth:`BagReader.decode` deserialises one with the
typestore built from the definitions the bag carries (ROS 2 Jazzy's for bags without).
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import yaml
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_typestore

from chatter_monitor.bag.errors import BagInputError, IncompleteBagError

if TYPE_CHECKING:
    from collections.abc import Collection, Iterable, Iterator
    from types import TracebackType

__all__ = ["BagInfo", "BagMessage", "BagReader", "TopicInfo", "find_bags", "is_bag"]

_READ_ERRORS = (ReaderError, AnyReaderError, SerdeError, struct.error, EOFError, OSError,
                KeyError, ValueError, AssertionError)
"""What rosbags' storage readers raise on a damaged or truncated file."""


class TopicInfo(NamedTuple):
    """One topic as the bag's metadata lists it."""

    name: str
    msgtype: str
    count: int
    """messages on it, according to the metadata"""


@dataclass(frozen=True)
class BagInfo:
    """What the bag says about itself before it is read."""

    path: Path
    start_ns: int
    """log time of its first message (ns)"""
    end_ns: int
    """log time of its last message (ns)"""
    message_count: int
    topics: dict[str, TopicInfo]
    custom_data: dict[str, str] = field(default_factory=dict)
    """rosbag2 metadata's ``custom_data`` (empty for a bare .mcap)"""
    storage: str = ""
    """storage identifier: mcap, sqlite3"""

    @property
    def duration_s(self) -> float:
        """Time between the first and the last message (s)."""
        return max(0, self.end_ns - self.start_ns) * 1e-9

    @property
    def name(self) -> str:
        """The bag's name: its folder's, or the .mcap file's stem."""
        return self.path.stem if self.path.is_file() else self.path.name


class BagMessage(NamedTuple):
    """One raw message."""

    topic: str
    msgtype: str
    log_time_ns: int
    raw: bytes
    """CDR bytes, encapsulation header included (what rmw publishes)"""


def is_bag(path: Path) -> bool:
    """A rosbag2 folder (has metadata.yaml) or a .mcap file."""
    return (path.is_dir() and (path / "metadata.yaml").is_file()) or (
        path.is_file() and path.suffix == ".mcap")


def find_bags(paths: Iterable[str | Path]) -> list[Path]:
    """Bags named on the command line; a folder that is not a bag gives the bags in it.

    BagInputError if a path does not exist or a folder holds no bag.
    """
    out: list[Path] = []
    for raw in paths:
        path = Path(raw)
        if not path.exists():
            raise BagInputError(f"{path}: no such file or folder")
        if is_bag(path):
            out.append(path)
            continue
        if path.is_dir():
            found = sorted(p for p in path.iterdir() if is_bag(p))
            if not found:
                raise BagInputError(f"{path}: neither a bag (no metadata.yaml) nor a folder "
                                    "of bags")
            out += found
            continue
        raise BagInputError(f"{path}: not a bag (a rosbag2 folder or a .mcap file)")
    return list(dict.fromkeys(p.resolve() for p in out))


def _custom_data(path: Path) -> tuple[dict[str, str], str]:
    if not path.is_dir():
        return {}, "mcap"
    try:
        meta = yaml.safe_load((path / "metadata.yaml").read_text(encoding="utf-8"))
        info = meta["rosbag2_bagfile_information"]
    except (OSError, yaml.YAMLError, KeyError, TypeError) as err:
        raise BagInputError(f"{path}: cannot read metadata.yaml: {err}") from err
    custom = info.get("custom_data") or {}
    return ({str(k): str(v) for k, v in custom.items()} if isinstance(custom, dict) else {},
            str(info.get("storage_identifier", "")))


class BagReader:
    """An open bag; use as a context manager.

    >>> with BagReader(path) as bag:               # doctest: +SKIP
    ...     for m in bag.messages({"/vehicle/speed"}):
    ...         speed = bag.decode(m)
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not is_bag(self.path):
            raise BagInputError(f"{self.path}: not a bag (a rosbag2 folder with "
                                "metadata.yaml, or a .mcap file)")
        self._reader: AnyReader | None = None
        self.info: BagInfo

    def __enter__(self) -> BagReader:
        self.open()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def open(self) -> None:
        """Open the storage and read the metadata.

        BagInputError if it is not a readable bag; IncompleteBagError if its storage file
        is cut short (a recording that was not closed: no MCAP footer), which rosbags
        cannot open at all.
        """
        custom, storage = _custom_data(self.path)
        reader = AnyReader([self.path], default_typestore=get_typestore(Stores.ROS2_JAZZY))
        try:
            reader.open()
        except _READ_ERRORS as err:
            text = str(err)
            if "end magic" in text or isinstance(err, (EOFError, struct.error)):
                raise IncompleteBagError(f"{self.path}: the storage file is cut short ({text}): "
                                         "not closed when recorded?") from err
            raise BagInputError(f"{self.path}: cannot open the bag: {text}") from err
        self._reader = reader
        topics = {name: TopicInfo(name, t.msgtype or "", int(t.msgcount))
                  for name, t in reader.topics.items()}
        count = reader.message_count
        self.info = BagInfo(
            path=self.path,
            start_ns=int(reader.start_time) if count else 0,
            end_ns=int(reader.end_time) - 1 if count else 0,
            message_count=int(count), topics=topics, custom_data=custom,
            storage=storage)

    def close(self) -> None:
        """Close the storage (idempotent)."""
        if self._reader is not None:
            reader, self._reader = self._reader, None
            reader.close()

    def _open_reader(self) -> AnyReader:
        if self._reader is None:
            raise RuntimeError("BagReader is not open")
        return self._reader

    def messages(self, topics: Collection[str] | None = None,
                 start_ns: int | None = None) -> Iterator[BagMessage]:
        """Raw messages in log-time order, of ``topics`` (None: all), from ``start_ns`` on.

        IncompleteBagError if the storage breaks off (what came before was yielded).
        """
        reader = self._open_reader()
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        if topics is not None and not conns:
            return
        n = 0
        try:
            for conn, log_ns, raw in reader.messages(connections=conns, start=start_ns):
                n += 1
                yield BagMessage(conn.topic, conn.msgtype, int(log_ns), bytes(raw))
        except _READ_ERRORS as err:
            raise IncompleteBagError(f"{self.path}: reading stopped after {n} messages: "
                                     f"{type(err).__name__}: {err}") from err

    def decode(self, message: BagMessage) -> Any:
        """The message deserialised (rosbags dataclass; attribute access like rclpy's).

        SerdeError-like failures become IncompleteBagError naming the topic.
        """
        reader = self._open_reader()
        try:
            return reader.deserialize(message.raw, message.msgtype)
        except (AnyReaderError, SerdeError, struct.error, ValueError, IndexError) as err:
            raise IncompleteBagError(f"{self.path}: a {message.msgtype} on {message.topic} "
                                     f"at {message.log_time_ns} ns cannot be decoded: "
                                     f"{err}") from err
