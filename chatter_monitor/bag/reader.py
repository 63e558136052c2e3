"""Reading session bags: metadata, raw messages in log-time order, decoding, and damage.

A bag is a rosbag2 folder (MCAP or sqlite3 storage), such a folder without its metadata.yaml
(one ``.mcap`` and no bag in it), or a bare ``.mcap`` file (docs/sessions.md). MCAP storage is
read with the mcap library past damaged chunks (:mod:`chatter_monitor.bag.mcap_storage`);
sqlite3 and file-compressed storage with rosbags, up to the first error. Nothing raises for a
damaged bag: :attr:`BagReader.lost` and :attr:`BagReader.problems` say what was wrong.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import yaml
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.stream_reader import read_magic
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.rosbag2 import ReaderError
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, get_types_from_idl, get_types_from_msg, get_typestore

from chatter_monitor.bag.chunk_reader import chunks_of
from chatter_monitor.bag.errors import BagInputError, IncompleteBagError
from chatter_monitor.bag.mcap_storage import LostSpan, McapStorage, NotMcapError, RawMessage

if TYPE_CHECKING:
    from collections.abc import Collection, Iterable, Iterator
    from types import TracebackType

    from chatter_monitor.bag.chunk_reader import ChunkMessages

__all__ = ["INDEX_MCAP", "INDEX_METADATA", "INDEX_NONE", "BagInfo", "BagMessage", "BagReader",
           "LostSpan", "TopicInfo", "find_bags", "is_bag"]

INDEX_METADATA = "metadata.yaml"
INDEX_MCAP = "mcap summary"
INDEX_NONE = "none"

_READ_ERRORS = (ReaderError, AnyReaderError, SerdeError, struct.error, EOFError, OSError,
                KeyError, ValueError, AssertionError)
"""What rosbags' storage readers raise on a damaged or truncated file."""

BagMessage = RawMessage
"""One raw message: ``topic``, ``msgtype``, ``log_time_ns``, ``raw`` (CDR bytes, with the
encapsulation header: what rmw publishes)."""


class TopicInfo(NamedTuple):
    """One topic of the bag."""

    name: str
    msgtype: str
    count: int
    """messages on it: the index's count, else those the readable storage holds"""
    listed: int | None = None
    """messages the bag's index lists (``BagInfo.index``), None when no index survives"""
    in_metadata: int | None = None
    """metadata.yaml's count, None without metadata.yaml (or the topic is not in it)"""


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
    index: str = INDEX_METADATA
    """where the listed counts come from: metadata.yaml, mcap summary, none"""
    metadata: str = "metadata.yaml"
    """``metadata.yaml``; ``missing`` or ``unreadable`` (a damaged rosbag2 folder); ``none``
    (a bare .mcap file, which has none)"""

    @property
    def duration_s(self) -> float:
        """Time between the first and the last message (s)."""
        return max(0, self.end_ns - self.start_ns) * 1e-9

    @property
    def name(self) -> str:
        """The bag's name: its folder's, or the .mcap file's stem."""
        return self.path.stem if self.path.is_file() else self.path.name


def _is_mcap(path: Path) -> bool:
    """The file starts with the MCAP magic (read by the mcap library)."""
    try:
        with path.open("rb") as f:
            return read_magic(ReadDataStream(f))
    except (OSError, McapError, struct.error):
        return False


def _lone_mcap(folder: Path) -> Path | None:
    """The one MCAP file of a folder without metadata.yaml that holds no bag, else None."""
    try:
        entries = list(folder.iterdir())
    except OSError:
        return None
    files = [p for p in entries if p.is_file() and p.suffix == ".mcap"]
    if len(files) != 1 or any(p.is_dir() and is_bag(p) for p in entries):
        return None
    return files[0] if _is_mcap(files[0]) else None


def is_bag(path: Path) -> bool:
    """A rosbag2 folder (metadata.yaml, or without it a lone .mcap file) or a .mcap file."""
    if path.is_file():
        return path.suffix == ".mcap"
    if not path.is_dir():
        return False
    return (path / "metadata.yaml").is_file() or _lone_mcap(path) is not None


def find_bags(paths: Iterable[str | Path]) -> list[Path]:
    """Bags named on the command line (a folder of bags gives its bags); else BagInputError."""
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


class _Layout(NamedTuple):
    meta: dict[str, Any] | None
    """rosbag2_bagfile_information, None without a readable metadata.yaml"""
    state: str
    files: list[Path]
    storage: str
    problems: list[str]


def _layout(path: Path) -> _Layout:
    """Where the bag's storage is and what its metadata.yaml says."""
    if path.is_file():
        return _Layout(None, "none", [path], "mcap", [])
    meta_path = path / "metadata.yaml"
    if not meta_path.is_file():
        lone = _lone_mcap(path)
        assert lone is not None  # is_bag
        return _Layout(None, "missing", [lone], "mcap", [
            f"no metadata.yaml: {lone.name} read alone (topics, types and any counts from the "
            "MCAP file itself)"])
    try:
        meta = yaml.safe_load(meta_path.read_text(encoding="utf-8"))
        info = meta["rosbag2_bagfile_information"]
        if not isinstance(info, dict):
            raise TypeError("rosbag2_bagfile_information is not a mapping")
    except (OSError, UnicodeDecodeError, yaml.YAMLError, KeyError, TypeError) as err:
        lone = sorted(path.glob("*.mcap"))
        if len(lone) != 1:
            raise BagInputError(f"{path}: cannot read metadata.yaml: {err}") from err
        return _Layout(None, "unreadable", lone, "mcap", [
            f"metadata.yaml cannot be read ({err}): {lone[0].name} read alone"])
    storage = str(info.get("storage_identifier", "") or "")
    names = [str(p) for p in (info.get("relative_file_paths") or [])]
    files = [path / n for n in names]
    problems = [f"storage file {f.name}, listed in metadata.yaml, is missing"
                for f in files if not f.is_file()]
    files = [f for f in files if f.is_file()]
    if not files:
        raise BagInputError(f"{path}: no storage file of the bag is there ("
                            + (", ".join(names) or "metadata.yaml lists none") + ")")
    return _Layout(info, "metadata.yaml", files, storage, problems)


def _meta_topics(meta: dict[str, Any]) -> dict[str, tuple[str, int]]:
    out: dict[str, tuple[str, int]] = {}
    for entry in meta.get("topics_with_message_count") or []:
        try:
            tm = entry["topic_metadata"]
            name, msgtype, n = str(tm["name"]), str(tm.get("type", "")), int(
                entry.get("message_count", 0))
        except (KeyError, TypeError, ValueError):
            continue
        have = out.get(name)
        out[name] = (msgtype, n + (have[1] if have else 0))
    return out


def _meta_times(meta: dict[str, Any]) -> tuple[int, int] | None:
    try:
        start = int(meta["starting_time"]["nanoseconds_since_epoch"])
        duration = int(meta["duration"]["nanoseconds"])
    except (KeyError, TypeError, ValueError):
        return None
    return start, start + duration


def _custom(meta: dict[str, Any] | None) -> dict[str, str]:
    custom = (meta or {}).get("custom_data") or {}
    return {str(k): str(v) for k, v in custom.items()} if isinstance(custom, dict) else {}


def _typestore(storage: McapStorage) -> tuple[Any, list[str]]:
    """A typestore from the definitions the MCAP files carry (as AnyReader builds it)."""
    typs: dict[str, Any] = {}
    notes = []
    sep = "=" * 80 + "\n"
    for f in storage.files:
        for schema in f.schemas.values():
            try:
                text = schema.data.decode()
                if schema.encoding == "ros2msg":
                    typs.update(get_types_from_msg(text, schema.name))
                elif schema.encoding == "ros2idl":
                    parts = text.split(sep)[1:] if text.startswith(f"{sep}IDL: ") else [text]
                    for part in parts:
                        idl = part.split("\n", 1)[1] if part.startswith("IDL: ") else part
                        typs.update(get_types_from_idl(idl))
            except Exception as err:  # a damaged definition: that type cannot be decoded
                notes.append(f"the definition of {schema.name} cannot be read: {err}")
    if not typs:
        return get_typestore(Stores.ROS2_JAZZY), notes
    store = get_typestore(Stores.EMPTY)
    try:
        store.register(typs)
    except Exception as err:  # conflicting definitions: fall back to Jazzy's
        notes.append(f"the bag's message definitions cannot be used ({err}): ROS 2 Jazzy's "
                     "are")
        return get_typestore(Stores.ROS2_JAZZY), notes
    return store, notes


class BagReader:
    """An open bag; use as a context manager.

    >>> with BagReader(path) as bag:               # doctest: +SKIP
    ...     for m in bag.messages({"/vehicle/speed"}):
    ...         speed = bag.decode(m)
    ...     bag.lost                                 # what could not be read
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        if not is_bag(self.path):
            raise BagInputError(f"{self.path}: not a bag (a rosbag2 folder with "
                                "metadata.yaml, or a .mcap file)")
        self._mcap: McapStorage | None = None
        self._any: AnyReader | None = None
        """rosbags: the reader of sqlite3 and file-compressed storage"""
        self._typestore: Any = None
        self._rosbags_lost: list[LostSpan] = []
        self.problems: list[str] = []
        """what is wrong with the bag as a whole (found when it is opened)"""
        self.notes: list[str] = []
        """what is worth saying about the bag and loses nothing (no metadata.yaml, no index)"""
        self.info: BagInfo

    def __enter__(self) -> BagReader:
        self.open()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()

    def open(self) -> None:
        """Open the storage and read the metadata; BagInputError if it cannot be read at all."""
        layout = _layout(self.path)
        self.problems = list(layout.problems)
        self.notes = []
        if layout.state == "missing":  # the MCAP file says what metadata.yaml would
            self.notes, self.problems = self.problems[:1], self.problems[1:]
        compressed = bool(layout.meta and layout.meta.get("compression_mode"))
        if layout.storage == "mcap" and not compressed:
            self._open_mcap(layout)
        else:
            self._open_rosbags(layout)

    def _open_mcap(self, layout: _Layout) -> None:
        try:
            storage = McapStorage(layout.files)
        except (NotMcapError, OSError) as err:
            raise BagInputError(f"{self.path}: cannot open the bag: {err}") from err
        self._mcap = storage
        self._typestore, notes = _typestore(storage)
        self.problems += notes
        from_storage = storage.topics()
        meta = layout.meta
        custom = _custom(meta)
        if meta is None and layout.state != "none":  # rosbag2's copy inside the MCAP
            for f in storage.files:
                embedded = f.metadata_records().get("rosbag2", {}).get("serialized_metadata")
                if embedded:
                    try:
                        custom = _custom(yaml.safe_load(embedded))
                    except yaml.YAMLError:
                        continue
                    if custom:
                        self.notes[0] += (" and its custom_data from the rosbag2 metadata "
                                          "embedded in it")
                    break
        have_stats = all(f.statistics is not None for f in storage.files)
        meta_topics = _meta_topics(meta) if meta is not None else {}
        index = INDEX_METADATA if meta is not None else (INDEX_MCAP if have_stats
                                                         else INDEX_NONE)
        topics: dict[str, TopicInfo] = {}
        disagree = []
        readable = self._readable_counts(storage) if index == INDEX_NONE else {}
        for name in dict.fromkeys([*meta_topics, *from_storage]):
            mtype, mcount = meta_topics.get(name, ("", None))
            stype, scount = from_storage.get(name, ("", None))
            if mcount is not None and scount is not None and mcount != scount:
                disagree.append(f"{name} {mcount} vs {scount}")
            listed = None if index == INDEX_NONE else (mcount if mcount is not None else scount)
            count = listed if listed is not None else readable.get(name, 0)
            topics[name] = TopicInfo(name, mtype or stype, count, listed, mcount)
        if disagree:
            self.problems.append("metadata.yaml and the MCAP summary disagree on the message "
                                 "counts (metadata.yaml's are used): " + ", ".join(disagree))
        if index == INDEX_NONE:  # a problem only where storage is lost (the run's problems)
            self.notes.append("no index survives (no metadata.yaml, no MCAP statistics): the "
                              "message counts are those the storage holds (its message "
                              "indexes, else its records)")
        times = _meta_times(meta) if meta is not None else None
        times = times or storage.time_range() or (0, 0)
        count = sum(t.count for t in topics.values())
        self.info = BagInfo(path=self.path, start_ns=times[0] if count else 0,
                            end_ns=times[1] if count else 0, message_count=count,
                            topics=topics, custom_data=custom, storage="mcap", index=index,
                            metadata=layout.state)

    @staticmethod
    def _readable_counts(storage: McapStorage) -> dict[str, int]:
        """Per topic, the messages the readable storage holds (``McapFile.readable_counts``)."""
        out: dict[str, int] = {}
        for f in storage.files:
            for cid, n in f.readable_counts().items():
                ch = f.channels.get(cid)
                if ch is not None:
                    out[ch.topic] = out.get(ch.topic, 0) + n
        return out

    def _open_rosbags(self, layout: _Layout) -> None:
        reader = AnyReader([self.path], default_typestore=get_typestore(Stores.ROS2_JAZZY))
        try:
            reader.open()
        except _READ_ERRORS as err:
            text = str(err)
            if "end magic" in text or isinstance(err, (EOFError, struct.error)):
                raise IncompleteBagError(f"{self.path}: the storage file is cut short ({text}): "
                                         "not closed when recorded?") from err
            raise BagInputError(f"{self.path}: cannot open the bag: {text}") from err
        self._any = reader
        meta_topics = _meta_topics(layout.meta) if layout.meta is not None else {}
        topics = {name: TopicInfo(name, t.msgtype or "", int(t.msgcount), int(t.msgcount),
                                  meta_topics.get(name, (None, None))[1])
                  for name, t in reader.topics.items()}
        count = reader.message_count
        self.info = BagInfo(
            path=self.path,
            start_ns=int(reader.start_time) if count else 0,
            end_ns=int(reader.end_time) - 1 if count else 0,
            message_count=int(count), topics=topics, custom_data=_custom(layout.meta),
            storage=layout.storage, index=INDEX_METADATA, metadata=layout.state)

    def close(self) -> None:
        """Close the storage (idempotent)."""
        if self._mcap is not None:
            storage, self._mcap = self._mcap, None
            storage.close()
        if self._any is not None:
            reader, self._any = self._any, None
            reader.close()

    @property
    def lost(self) -> list[LostSpan]:
        """What could not be read so far: damaged chunks, where a file breaks off.

        A cut's lost messages run to the end the bag's index gives (none without one).
        """
        lost = self._mcap.lost if self._mcap is not None else list(self._rosbags_lost)
        end = self.info.end_ns if self.info.index != INDEX_NONE else None
        return [s._replace(end_ns=end) if s.kind == "cut" and s.end_ns is None else s
                for s in lost]

    @property
    def unattributed(self) -> int:
        """Messages read on channels no surviving channel record names (topic unknown)."""
        return self._mcap.unattributed if self._mcap is not None else 0

    def chunks(self, topics: Collection[str]) -> Iterator[ChunkMessages] | None:
        """An intact-looking MCAP bag a chunk at a time (:func:`~.chunk_reader.chunks_of`).

        None for any other bag. A damaged chunk raises ChunkReadError: read on with messages().
        """
        return chunks_of(self._mcap, topics)

    def messages(self, topics: Collection[str] | None = None,
                 start_ns: int | None = None) -> Iterator[BagMessage]:
        """Raw messages in log-time order, of ``topics`` (None: all), from ``start_ns`` on.

        What a damaged bag loses is added to :attr:`lost`.
        """
        if self._mcap is not None:
            yield from self._mcap.messages(topics, start_ns)
            return
        reader = self._any
        if reader is None:
            raise RuntimeError("BagReader is not open")
        conns = [c for c in reader.connections if topics is None or c.topic in topics]
        if topics is not None and not conns:
            return
        n, last = 0, start_ns
        try:
            for conn, log_ns, raw in reader.messages(connections=conns, start=start_ns):
                n += 1
                last = int(log_ns)
                yield BagMessage(conn.topic, conn.msgtype, last, bytes(raw))
        except _READ_ERRORS as err:
            span = LostSpan(str(self.path), n, "cut", f"reading stopped after {n} messages: "
                            f"{type(err).__name__}: {err}", last, None, None)
            if span.reason not in {s.reason for s in self._rosbags_lost}:
                self._rosbags_lost.append(span)

    def decode(self, message: BagMessage) -> Any:
        """The message deserialised (a rosbags dataclass); IncompleteBagError if it cannot be."""
        try:
            if self._any is not None:
                return self._any.deserialize(message.raw, message.msgtype)
            return self._typestore.deserialize_cdr(message.raw, message.msgtype)
        except (AnyReaderError, SerdeError, struct.error, ValueError, IndexError, KeyError,
                TypeError, AttributeError) as err:
            raise IncompleteBagError(f"{self.path}: a {message.msgtype or 'message'} on "
                                     f"{message.topic} at {message.log_time_ns} ns cannot be "
                                     f"decoded: {err}") from err
