"""The analysis cycles of a session: the rows, kept by column.

One :class:`CycleRow` per cycle is what the report reads; a 30-minute session at 50 Hz has
90 000 of them, so :class:`CycleTable` keeps them by column in typed arrays (about 200 bytes
a cycle, against a kilobyte as tuples of Python objects) and gives rows back on indexing.
No ROS here.
"""

from __future__ import annotations

from array import array
from typing import TYPE_CHECKING, NamedTuple, overload

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Iterator

    from numpy.typing import NDArray

__all__ = ["CYCLE_FIELDS", "OP_FIELDS", "CycleRow", "CycleTable"]

OP_FIELDS = ("speed", "roll", "yaw_rate", "swingarm_angle", "fx", "fy", "fz", "wheel_speed")
"""The estimated operating point's fields in a row (SAE, SI; NaN when unknown)."""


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


CYCLE_FIELDS: tuple[str, ...] = CycleRow._fields
"""The fields of :class:`CycleRow`, in order."""

_TEXT = ("status", "crossing")
_TYPECODES = {"t_ns": "q", "level": "b", "quasistatic": "b", "status": "H", "crossing": "H"}
_QUASISTATIC = CYCLE_FIELDS.index("quasistatic")
_DTYPES = {"t_ns": np.int64, "level": np.int64, "quasistatic": bool}


class CycleTable:
    """Rows of :class:`CycleRow`, stored by column; a sequence of rows to its readers."""

    def __init__(self) -> None:
        self._columns = {name: array(_TYPECODES.get(name, "d")) for name in CYCLE_FIELDS}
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
        return len(self._columns["t_ns"])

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
        values = [column[k] for column in self._order]
        for i, name in zip(self._text_at, _TEXT, strict=True):
            values[i] = self._texts[name][values[i]]
        values[_QUASISTATIC] = bool(values[_QUASISTATIC])
        return CycleRow(*values)

    def __iter__(self) -> Iterator[CycleRow]:
        return (self[i] for i in range(len(self)))

    def column(self, name: str, start: int = 0, stop: int | None = None) -> NDArray:
        """One field over the cycles ``start:stop`` as an array (float, or object for text)."""
        data = self._columns[name]
        start, stop, _ = slice(start, stop).indices(len(data))
        count = max(0, stop - start)
        codes = np.frombuffer(data, dtype=np.dtype(data.typecode), count=count,
                              offset=start * data.itemsize) if count else np.zeros(0, int)
        if name in _TEXT:
            texts = np.asarray(self._texts[name] or [""], dtype=object)
            return texts[codes] if count else np.zeros(0, dtype=object)
        return codes.astype(_DTYPES.get(name, float))
