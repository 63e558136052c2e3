"""The input adapters in bulk, straight from CDR bytes: numpy over fixed-layout messages.

:func:`bulk_adapter` gives, for a (role, message type) of :mod:`msg_adapters.adapters`, a
:class:`BulkAdapter`: :meth:`~BulkAdapter.decode` takes a batch of raw CDR messages of one
topic (the stamps and each channel's values, by column), :meth:`~BulkAdapter.decode_one` one
message (the node's raw subscriptions). Both give the per-message adapters' values bit for
bit (the same float operations).

A batch is decoded in bulk only when its layout is provably fixed: little-endian CDR, every
message of the same length, and every length and count field (and every joint name) equal
to the first message's, whose layout is parsed field by field; each value then sits at the
same byte offset in every message. Anything else returns None and the caller decodes
message by message, where the per-message path says what is wrong.

CDR (OMG XCDR1, as rmw serialises ROS 2 messages): a 4-byte encapsulation header (0x00 0x01
for little-endian), then the fields in order, each aligned to its size relative to the end
of that header; a string is a uint32 length (including the NUL) and its bytes; a sequence a
uint32 count and its elements.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np

from msg_adapters.adapters import normalise_type_name, swingarm_angle
from msg_adapters.frames import quaternion_roll, rep103_to_sae_vector, rep103_to_sae_yaw_rate

__all__ = ["BULK_TYPES", "BulkAdapter", "BulkSamples", "MultiArrayRows", "bulk_adapter",
           "clock_ns", "float64_cdr", "float64_multiarray_rows"]

Samples = tuple[tuple[str, float], ...]

_LE = b"\x00\x01"  # CDR_LE encapsulation identifier
_ORIGIN = 4  # alignment is relative to the end of the encapsulation header
_DOUBLE = struct.Struct("<d")
_STAMP = struct.Struct("<iI")  # builtin_interfaces/Time: int32 sec, uint32 nanosec
_STAMP_BE = struct.Struct(">iI")
_BE = b"\x00\x00"  # CDR_BE encapsulation identifier


class BulkSamples(NamedTuple):
    """One batch decoded: per message, its header stamp and its samples, by column."""

    stamps: np.ndarray
    """int64 header.stamp in ns; 0 or less without a header or with a zero stamp"""
    columns: dict[str, np.ndarray]
    """channel -> its value in each message, the channels in channel_samples' order"""

    def sample(self, k: int) -> tuple[int | None, Samples]:
        """Message ``k``'s stamp (None: none) and (channel, value) pairs, as one by one."""
        stamp = int(self.stamps[k])
        return (stamp if stamp > 0 else None,
                tuple((c, float(v[k])) for c, v in self.columns.items()))


class _Layout(NamedTuple):
    """Where the fields are in every message of a batch."""

    size: int
    """bytes per message"""
    fixed: tuple[tuple[int, int], ...]
    """byte ranges (start, stop) that must equal the first message's: encapsulation,
    lengths, counts, joint names"""
    doubles: dict[str, int]
    """field -> byte offset of a float64"""
    has_header: bool


_LayoutParser = Callable[[bytes, Mapping[str, Any]], _Layout | None]
_BatchValues = Callable[[dict[str, np.ndarray], Mapping[str, Any]], dict[str, np.ndarray]]
_OneValue = Callable[[dict[str, float], Mapping[str, Any]], Samples]


def _align(pos: int, n: int) -> int:
    return _ORIGIN + -(-(pos - _ORIGIN) // n) * n


def _u32(raw: bytes, pos: int) -> int:
    return int(struct.unpack_from("<I", raw, pos)[0])


def _string(raw: bytes, pos: int) -> tuple[str, int]:
    """The CDR string at ``pos`` (aligned to 4) and the position after it.

    ValueError unless it is NUL-terminated UTF-8, as a deserialiser would insist: a batch
    that passes would deserialise message by message.
    """
    pos = _align(pos, 4)
    n = _u32(raw, pos)
    text = raw[pos + 4:pos + 4 + n]
    if n < 1 or len(text) != n or text[-1:] != b"\x00":
        raise ValueError("not a NUL-terminated string")
    return text[:-1].decode("utf-8"), pos + 4 + n


def _header(raw: bytes) -> tuple[int, list[tuple[int, int]]]:
    """The position after std_msgs/Header and its fixed ranges (encapsulation, frame_id)."""
    _, end = _string(raw, 12)  # after stamp.sec and stamp.nanosec
    return end, [(0, 2), (12, end)]


def _ends_at(raw: bytes, end: int) -> bool:
    """Whether the message ends where its last field does (or in the padding after it)."""
    return 0 <= len(raw) - end < 8


def _stamped_layout(names: tuple[str | None, ...]) -> _LayoutParser:
    """The layout of a header followed by the float64 fields ``names`` (None: not read)."""

    def layout(raw: bytes, options: Mapping[str, Any]) -> _Layout | None:
        pos, fixed = _header(raw)
        start = _align(pos, 8)
        if not _ends_at(raw, start + 8 * len(names)):
            return None
        doubles = {name: start + 8 * i for i, name in enumerate(names) if name is not None}
        return _Layout(len(raw), tuple(fixed), doubles, True)

    return layout


_UNREAD3 = (None, None, None)
_twist_layout = _stamped_layout(("linear_x", None, None, *_UNREAD3))  # linear, angular
_wrench_layout = _stamped_layout(("fx", "fy", "fz", *_UNREAD3))  # force, torque
# orientation (x, y, z, w), its covariance[9], angular_velocity (x, y, z), its covariance[9],
# linear_acceleration (x, y, z), its covariance[9]
_imu_layout = _stamped_layout(("qx", "qy", "qz", "qw", *(None,) * 9, None, None, "wz",
                               *(None,) * 21))


def _float64_layout(raw: bytes, options: Mapping[str, Any]) -> _Layout | None:
    start = _align(_ORIGIN, 8)
    return _Layout(len(raw), ((0, 2),), {"data": start}, False) if _ends_at(
        raw, start + 8) else None


def _joint_layout(array: str, default_joint: str) -> _LayoutParser:
    """The layout of a JointState's ``array`` (position or velocity) at the chosen joint."""

    def layout(raw: bytes, options: Mapping[str, Any]) -> _Layout | None:
        pos, fixed = _header(raw)
        pos = _align(pos, 4)
        count = _u32(raw, pos)
        names_start = pos
        pos += 4
        names: list[str] = []
        for _ in range(count):
            name, pos = _string(raw, pos)
            names.append(name)
        fixed.append((names_start, pos))  # the joint names: the same in every message
        joint = str(options.get("joint", default_joint))
        if joint not in names:
            return None  # the per-message adapter says so
        index = names.index(joint)
        value_at = 0
        for which in ("position", "velocity", "effort"):
            pos = _align(pos, 4)
            n = _u32(raw, pos)
            fixed.append((pos, pos + 4))
            pos += 4
            start = _align(pos, 8) if n else pos
            if which == array:
                if index >= n:
                    return None  # no value for the joint: the per-message adapter says so
                value_at = start + 8 * index
            pos = start + 8 * n
        if not _ends_at(raw, pos):
            # more than alignment padding after it (Fast DDS pads an empty trailing array
            # to 8): not the layout parsed
            return None
        return _Layout(len(raw), tuple(fixed), {"value": value_at}, True)

    return layout


class BulkAdapter:
    """Decodes batches of one (role, message type) from CDR (see the module docstring)."""

    def __init__(self, layout: _LayoutParser, values: _BatchValues, value: _OneValue,
                 options: Mapping[str, Any]) -> None:
        self._layout = layout
        self._values = values
        self._value = value
        self._options = dict(options)
        self._cache: tuple[_Layout, tuple[bytes, ...]] | None = None

    def _layout_of(self, first: bytes) -> _Layout | None:
        # the layout is the same batch after batch: re-parse only when the fixed bytes change
        cached = self._cache
        if cached is not None:
            lay, refs = cached
            if len(first) == lay.size:
                for (a, b), ref in zip(lay.fixed, refs, strict=True):
                    if first[a:b] != ref:
                        break
                else:
                    return lay
        try:
            lay = self._layout(first, self._options) if first[:2] == _LE else None
        except (struct.error, ValueError, IndexError):  # UnicodeDecodeError is one
            lay = None
        if lay is not None and any(off + 8 > lay.size for off in lay.doubles.values()):
            lay = None
        # the fixed bytes of the last good layout, to compare the next messages with
        self._cache = None if lay is None else (lay, tuple(first[a:b] for a, b in lay.fixed))
        return lay

    def decode(self, raws: Sequence[bytes] | np.ndarray) -> BulkSamples | None:
        """Stamps and samples of every message, or None: decode these one by one.

        ``raws``: the messages' bytes, or the rows of one (n, length) uint8 array.
        """
        if not len(raws):
            return None
        lay = self._layout_of(bytes(raws[0]))
        if lay is None:
            return None
        rows = _rows(raws, lay.size)
        if rows is None:
            return None
        for a, b in lay.fixed:
            if not (rows[:, a:b] == rows[0, a:b]).all():
                return None
        fields = {name: rows[:, off:off + 8].copy().view("<f8").ravel()
                  for name, off in lay.doubles.items()}
        stamps = np.zeros(len(raws), dtype=np.int64)
        if lay.has_header:
            sec = rows[:, 4:8].copy().view("<i4").ravel().astype(np.int64)
            nsec = rows[:, 8:12].copy().view("<u4").ravel().astype(np.int64)
            stamps = sec * 1_000_000_000 + nsec
        return BulkSamples(stamps, self._values(fields, self._options))

    def decode_one(self, raw: bytes) -> tuple[int | None, Samples] | None:
        """One message's header stamp and samples, or None: deserialise it instead."""
        lay = self._layout_of(raw)
        if lay is None:
            return None
        unpack = _DOUBLE.unpack_from
        fields = {name: unpack(raw, off)[0] for name, off in lay.doubles.items()}
        stamp = None
        if lay.has_header:
            sec, nsec = _STAMP.unpack_from(raw, 4)
            ns = sec * 1_000_000_000 + nsec
            stamp = ns if ns > 0 else None
        return stamp, self._value(fields, self._options)


# Per role, the samples from the float64 fields: of a batch (arrays, the same float
# operations element by element) and of one message (the adapters' own frames functions).

def _channel(channel: str, key: str) -> tuple[_BatchValues, _OneValue]:
    """One channel, the field ``key`` as it is."""

    def values(f: dict[str, np.ndarray], options: Mapping[str, Any]) -> dict[str, np.ndarray]:
        return {channel: f[key]}

    def value(f: dict[str, float], options: Mapping[str, Any]) -> Samples:
        return ((channel, f[key]),)

    return values, value


def _swingarm(key: str) -> tuple[_BatchValues, _OneValue]:
    """The swingarm angle from the field ``key`` (adapters.swingarm_angle)."""

    def values(f: dict[str, np.ndarray], options: Mapping[str, Any]) -> dict[str, np.ndarray]:
        return {"swingarm_angle": swingarm_angle(f[key], options)}  # type: ignore[arg-type]

    def value(f: dict[str, float], options: Mapping[str, Any]) -> Samples:
        return (("swingarm_angle", swingarm_angle(f[key], options)),)

    return values, value


def _roll_imu(f: dict[str, np.ndarray], options: Mapping[str, Any]) -> dict[str, np.ndarray]:
    # frames.quaternion_roll and rep103_to_sae_yaw_rate, element by element in the same
    # float operations (math.atan2, not numpy's: the values are bit-identical)
    x, y, z, w = f["qx"], f["qy"], f["qz"], f["qw"]
    num = (2.0 * (w * x + y * z)).tolist()
    den = (1.0 - 2.0 * (x * x + y * y)).tolist()
    roll = np.array(list(map(math.atan2, num, den)))
    return {"roll": roll, "yaw_rate": -f["wz"]}


def _roll_imu_one(f: dict[str, float], options: Mapping[str, Any]) -> Samples:
    return (("roll", quaternion_roll(f["qx"], f["qy"], f["qz"], f["qw"])),
            ("yaw_rate", rep103_to_sae_yaw_rate(f["wz"])))


def _wrench(f: dict[str, np.ndarray], options: Mapping[str, Any]) -> dict[str, np.ndarray]:
    # frames.rep103_to_sae_vector: (x, -y, -z)
    return {"fx": f["fx"], "fy": -f["fy"], "fz": -f["fz"]}


def _wrench_one(f: dict[str, float], options: Mapping[str, Any]) -> Samples:
    fx, fy, fz = rep103_to_sae_vector(f["fx"], f["fy"], f["fz"])
    return (("fx", fx), ("fy", fy), ("fz", fz))


_BULK: dict[tuple[str, str], tuple[_LayoutParser, _BatchValues, _OneValue]] = {
    ("speed", "geometry_msgs/msg/TwistStamped"): (_twist_layout,
                                                  *_channel("speed", "linear_x")),
    ("speed", "std_msgs/msg/Float64"): (_float64_layout, *_channel("speed", "data")),
    ("roll", "sensor_msgs/msg/Imu"): (_imu_layout, _roll_imu, _roll_imu_one),
    ("roll", "std_msgs/msg/Float64"): (_float64_layout, *_channel("roll", "data")),
    ("suspension", "sensor_msgs/msg/JointState"): (_joint_layout("position", "swingarm"),
                                                   *_swingarm("value")),
    ("suspension", "std_msgs/msg/Float64"): (_float64_layout, *_swingarm("data")),
    ("tyre_force", "geometry_msgs/msg/WrenchStamped"): (_wrench_layout, _wrench, _wrench_one),
    ("wheel_speed", "sensor_msgs/msg/JointState"): (_joint_layout("velocity", "rear_wheel"),
                                                    *_channel("wheel_speed", "value")),
    ("wheel_speed", "std_msgs/msg/Float64"): (_float64_layout,
                                              *_channel("wheel_speed", "data")),
}

BULK_TYPES = frozenset(_BULK)
"""(role, message type) pairs with a bulk decoder (nav_msgs/Odometry has none: by message)."""


def bulk_adapter(role: str, type_name: str,
                 options: Mapping[str, Any] | None = None) -> BulkAdapter | None:
    """The bulk decoder for ``role`` from ``type_name`` with the adapter ``options``.

    None if there is none (decode message by message).
    """
    decoder = _BULK.get((role, normalise_type_name(type_name)))
    return None if decoder is None else BulkAdapter(*decoder, options or {})


def float64_cdr(value: float) -> bytes:
    """std_msgs/Float64 as CDR (little-endian), as rmw and rosbags' serialize_cdr write it."""
    return _LE + b"\x00\x00" + _DOUBLE.pack(value)


def clock_ns(raw: bytes) -> int | None:
    """rosgraph_msgs/Clock read from its CDR bytes (either byte order): the time in ns.

    None if the bytes are not a Clock (another length or encapsulation).
    """
    if len(raw) != 4 + _STAMP.size:
        return None
    kind = raw[:2]
    if kind not in (_LE, _BE):
        return None
    sec, nanosec = (_STAMP if kind == _LE else _STAMP_BE).unpack_from(raw, 4)
    return sec * 1_000_000_000 + nanosec


class MultiArrayRows(NamedTuple):
    """A batch of std_msgs/Float64MultiArray of one layout.

    Its first dimension's label and each message's data.
    """

    label: str
    """``layout.dim[0].label`` ('' without a dimension)"""
    data: np.ndarray
    """shape (messages, values): every message's ``data``, as the bytes hold them"""


def _multiarray_data_start(raw: bytes) -> tuple[str, int, int]:
    """(dim[0].label, where data's doubles start, how many) of one Float64MultiArray."""
    pos = _align(_ORIGIN, 4)
    n_dims = _u32(raw, pos)
    pos += 4
    label = ""
    for i in range(n_dims):  # MultiArrayDimension: string label, uint32 size, uint32 stride
        text, pos = _string(raw, pos)
        if i == 0:
            label = text
        pos = _align(pos, 4) + 8
    pos = _align(pos, 4) + 4  # layout.data_offset
    pos = _align(pos, 4)
    count = _u32(raw, pos)
    start = _align(pos + 4, 8)
    if start + 8 * count != len(raw):
        raise ValueError("the data does not end the message")
    return label, start, count


def _rows(raws: Sequence[bytes] | np.ndarray, size: int) -> np.ndarray | None:
    """The messages as rows of a uint8 array; None if not every one is ``size`` long."""
    if isinstance(raws, np.ndarray):
        return raws if raws.shape[1] == size else None
    if set(map(len, raws)) != {size}:
        return None
    return np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(len(raws), size)


def float64_multiarray_rows(raws: Sequence[bytes] | np.ndarray) -> MultiArrayRows | None:
    """A batch of std_msgs/Float64MultiArray whose layout is the first one's, in bulk.

    chatter_simulate's ground truth (one 50 Hz topic, the same labels every message): the
    bytes before ``data`` equal the first message's in every message, so each message's
    values sit at the same offsets. None (decode these one by one) for anything else: no
    messages, big-endian CDR, another length, another layout, a malformed first message.
    """
    first = bytes(raws[0]) if len(raws) else b""
    if first[:2] != _LE:
        return None
    try:
        label, start, count = _multiarray_data_start(first)
    except (struct.error, ValueError, IndexError):  # UnicodeDecodeError is one
        return None
    rows = _rows(raws, len(first))
    if rows is None:
        return None
    if not (rows[:, :start] == rows[0, :start]).all():
        return None
    return MultiArrayRows(label, rows[:, start:].copy().view("<f8").reshape(len(raws), count))
