"""The analysis cycles of a session: the rows, kept by column.

One :class:`CycleRow` per cycle is what the report reads; a 30-minute session at 50 Hz has
90 000 of them, so :class:`CycleTable` keeps them by column (about 170 bytes a cycle, against
a kilobyte as tuples of Python objects), each a :class:`FileColumn`, and gives rows back on
indexing. No ROS here.
"""

from __future__ import annotations

import math
import tempfile
from array import array
from typing import IO, TYPE_CHECKING, NamedTuple, overload

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Iterator

    from numpy.typing import NDArray

__all__ = ["CYCLE_FIELDS", "OBSERVED_FIELDS", "OP_FIELDS", "CycleRow", "CycleTable",
           "FileColumn"]

OP_FIELDS = ("speed", "roll", "yaw_rate", "swingarm_angle", "fx", "fy", "fz", "wheel_speed")
"""The estimated operating point's fields in a row (SAE, SI; NaN when unknown)."""
OBSERVED_FIELDS = ("frequency_hz", "frequency_hz_se", "damping_ratio", "damping_ratio_se",
                   "real_part", "real_part_se", "amplitude")
"""The observed driveline mode's figures (ObservedMode's fields), ``observed_<field>`` in a row."""


class CycleRow(NamedTuple):
    """One cycle (NaN where the cycle could not give a figure)."""

    t_ns: int
    level: int
    status: str
    quasistatic: bool
    speed: float
    roll: float
    yaw_rate: float
    swingarm_angle: float
    fx: float
    fy: float
    fz: float
    wheel_speed: float
    bounce_frequency_hz: float
    bounce_damping_ratio: float
    bounce_real_part: float
    rear_hop_frequency_hz: float
    rear_hop_damping_ratio: float
    rear_hop_real_part: float
    driveline_frequency_hz: float
    driveline_damping_ratio: float
    driveline_real_part: float
    critical_speed: float
    speed_margin: float
    chatter_risk: float
    crossing: str
    observed_frequency_hz: float = math.nan
    observed_frequency_hz_se: float = math.nan
    observed_damping_ratio: float = math.nan
    observed_damping_ratio_se: float = math.nan
    observed_real_part: float = math.nan
    """1/s"""
    observed_real_part_se: float = math.nan
    observed_amplitude: float = math.nan
    """the mode's ringing amplitude in the window (rad/s of wheel speed)"""
    observed_mode: str = ""
    """``ok``, or why the observed figures are NaN (the estimator's status)"""
    observed_window_end_ns: int = -1
    """the end of the window the observed figures were fitted over; -1: no window"""
    observed_chatter: bool = False
    """the verdict holds "chatter observed" this cycle"""


CYCLE_FIELDS: tuple[str, ...] = CycleRow._fields
"""The fields of :class:`CycleRow`, in order."""


class FileColumn:
    """Numbers appended in order, written to a temporary file every ``held`` of them.

    A long session's column without its whole length in memory.
    """

    def __init__(self, typecode: str, held: int = 1 << 16) -> None:
        self.dtype = np.dtype(typecode)
        self._held = array(typecode)
        self._limit = held
        self._file: IO[bytes] | None = None
        self._written = 0
        """values in the file (the first ones); the rest are held"""

    def __len__(self) -> int:
        return self._written + len(self._held)

    def append(self, value: float) -> None:
        """One value."""
        self._held.append(value)
        if len(self._held) >= self._limit:
            self._write_held()

    def extend(self, values: NDArray) -> None:
        """Values in bulk, written at once."""
        self._write_held()
        np.asarray(values, dtype=self.dtype).tofile(self._opened())
        self._written += len(values)

    def _opened(self) -> IO[bytes]:
        if self._file is None:
            self._file = tempfile.TemporaryFile()  # noqa: SIM115 (closed with the column)
        return self._file

    def _write_held(self) -> None:
        if self._held:
            self._held.tofile(self._opened())
            self._written += len(self._held)
            del self._held[:]

    def read(self, start: int = 0, stop: int | None = None) -> NDArray:
        """Values ``start:stop``, as a new array."""
        start, stop, _ = slice(start, stop).indices(len(self))
        parts = [np.zeros(0, self.dtype)]
        if stop <= start:
            return parts[0]
        if start < self._written and self._file is not None:
            self._file.flush()
            self._file.seek(start * self.dtype.itemsize)
            parts.append(np.fromfile(self._file, dtype=self.dtype,
                                     count=min(stop, self._written) - start))
        if stop > self._written:
            first = max(start, self._written) - self._written
            parts.append(np.frombuffer(self._held, dtype=self.dtype,
                                       count=max(0, stop - self._written - first),
                                       offset=first * self.dtype.itemsize))
        return np.concatenate(parts)


_TEXT = ("status", "crossing", "observed_mode")
_TYPECODES = {"t_ns": "q", "level": "b", "quasistatic": "b", "status": "H", "crossing": "H",
              "observed_mode": "I", "observed_window_end_ns": "q", "observed_chatter": "b"}
_BOOLEANS = tuple(CYCLE_FIELDS.index(name) for name in ("quasistatic", "observed_chatter"))
_DTYPES = {"t_ns": np.int64, "level": np.int64, "quasistatic": bool,
           "observed_window_end_ns": np.int64, "observed_chatter": bool}
_HELD = 4096
"""rows held in memory before they are written to the columns' files"""


class CycleTable:
    """Rows of :class:`CycleRow`, stored by column; a sequence of rows to its readers."""

    def __init__(self) -> None:
        self._columns = {name: FileColumn(_TYPECODES.get(name, "d"), _HELD)
                         for name in CYCLE_FIELDS}
        # the few distinct texts (statuses, crossing kinds) are stored as codes
        self._codes: dict[str, dict[str, int]] = {name: {} for name in _TEXT}
        self._texts: dict[str, list[str]] = {name: [] for name in _TEXT}
        self._order = [self._columns[name] for name in CYCLE_FIELDS]
        self._text_at = tuple(CYCLE_FIELDS.index(name) for name in _TEXT)

    def append(self, row: CycleRow) -> None:
        """Add one cycle."""
        values = list(row)
        for i, name in zip(self._text_at, _TEXT, strict=True):
            codes = self._codes[name]
            code = codes.get(values[i])
            if code is None:
                code = codes[values[i]] = len(codes)
                self._texts[name].append(values[i])
            values[i] = code
        for column, value in zip(self._order, values, strict=True):
            column.append(value)

    def __len__(self) -> int:
        return len(self._order[0])

    def __bool__(self) -> bool:
        return len(self) > 0

    @overload
    def __getitem__(self, k: int) -> CycleRow: ...
    @overload
    def __getitem__(self, k: slice) -> list[CycleRow]: ...

    def __getitem__(self, k: int | slice) -> CycleRow | list[CycleRow]:
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        n = len(self)
        if k < 0:
            k += n
        if not 0 <= k < n:
            raise IndexError(f"cycle {k} of {n}")
        values = [column.read(k, k + 1)[0].item() for column in self._order]
        for i, name in zip(self._text_at, _TEXT, strict=True):
            values[i] = self._texts[name][values[i]]
        for i in _BOOLEANS:
            values[i] = bool(values[i])
        return CycleRow(*values)

    def __iter__(self) -> Iterator[CycleRow]:
        return (self[i] for i in range(len(self)))

    def column(self, name: str, start: int = 0, stop: int | None = None) -> NDArray:
        """One field over the cycles ``start:stop`` as an array (float, or object for text)."""
        codes = self._columns[name].read(start, stop)
        if name in _TEXT:
            texts = np.asarray(self._texts[name] or [""], dtype=object)
            return texts[codes] if codes.size else np.zeros(0, dtype=object)
        return codes.astype(_DTYPES.get(name, float))
