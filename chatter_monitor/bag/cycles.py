"""The analysis cycles of a session: the model they call, and the rows kept by column.

:class:`BlockModel` is every call the offline cycles make into the model, in one place: the
array path for a block of operating points (:func:`analyse_points`,
:func:`critical_speeds`) and the node's one-point path (:class:`PointModel`) where a
cycle needs what the node computes from the previous one.

One :class:`CycleRow` per cycle is what the report reads; a 30-minute session at 50 Hz has
90 000 of them, so :class:`CycleTable` keeps them by column in typed arrays (about 200 bytes
a cycle, against a kilobyte as tuples of Python objects) and gives rows back on indexing.
No ROS here.
"""

from __future__ import annotations

from array import array
from typing import TYPE_CHECKING, NamedTuple, overload

import numpy as np

from chatter_monitor.model.analysis import analyse_points, driveline_real_parts
from chatter_monitor.model.critical_speed import equilibria_critical_speeds, warm_critical_speed
from chatter_monitor.model.operating_point import OperatingPoints
from chatter_monitor.model.point_analysis import PointModel
from chatter_monitor.model.risk import real_part_sd, real_part_sds

if TYPE_CHECKING:
    from collections.abc import Iterator, Sequence

    from numpy.typing import NDArray

    from chatter_monitor.model import MotorcycleParameters, OperatingPoint
    from chatter_monitor.model.critical_speed import CriticalSpeed, Crossing
    from chatter_monitor.model.equilibrium import Equilibria
    from chatter_monitor.model.point_analysis import AnalysedPoint

__all__ = ["CYCLE_FIELDS", "OP_FIELDS", "BlockModel", "CycleRow", "CycleTable"]

OP_FIELDS = ("speed", "roll", "yaw_rate", "swingarm_angle", "fx", "fy", "fz", "wheel_speed")
"""The estimated operating point's fields in a row (SAE, SI; NaN when unknown)."""


class BlockModel:
    """The model as the offline cycles call it, for one parameter set and speed range.

    Points are handed round as the array path holds them (:meth:`points`), the analysed
    ones as their equilibria (:meth:`take`); results come back as plain arrays.
    """

    def __init__(self, params: MotorcycleParameters,
                 speed_range: tuple[float, float]) -> None:
        self.params = params
        self.speed_range = speed_range
        self._model = PointModel(params)
        self._c = self._model.c

    @staticmethod
    def points(ops: Sequence[OperatingPoint]) -> OperatingPoints:
        """The operating points as arrays."""
        return OperatingPoints.from_points(list(ops))

    @staticmethod
    def take(states: Equilibria, rows: NDArray) -> Equilibria:
        """Some of the states (indices)."""
        return states.take(rows)

    def modes(self, points: OperatingPoints) -> tuple[NDArray, NDArray, Equilibria]:
        """Every point analysed at its own speed.

        Returns (solved, eigenvalues, equilibria): (n,) bool; (n, 3) complex, the bounce,
        rear hop and driveline eigenvalues (NaN where not solved); the solved points'
        equilibria, one row each in order (what :meth:`real_parts` and
        :meth:`critical_speeds` take: the speed changes only the kinematic part).
        """
        batch = analyse_points(points, self.params)
        return batch.ok, batch.mode_eigenvalues, batch.equilibria

    def real_parts(self, states: Equilibria, speed: NDArray) -> NDArray:
        """The driveline real parts of ``states`` at ``speed`` (labels read afresh).

        NaN where the rolling speed is not positive there.
        """
        return driveline_real_parts(self._c, states, np.asarray(speed, dtype=float))

    def critical_speeds(self, states: Equilibria) -> tuple[list[Crossing], NDArray]:
        """The node's full critical-speed search of every state: crossings, speeds (m/s).

        The speeds are refined to 1e-6 m/s; NaN without a root.
        """
        found = equilibria_critical_speeds(states, self.params, self.speed_range)
        return found.crossing, found.speed

    def point(self, op: OperatingPoint) -> AnalysedPoint:
        """One point on the node's path (raises as the node's cycle does)."""
        return self._model.analyse(op)

    def warm_critical_speed(self, point: AnalysedPoint, guess: float | None,
                            stable_before: bool) -> CriticalSpeed:
        """The node's critical-speed search from last cycle's root."""
        return warm_critical_speed(self._model, point, self.speed_range, guess=guess,
                                   stable_before=stable_before)[0]

    def real_part_sds(self, states: Equilibria, driveline: NDArray) -> NDArray:
        """:meth:`real_part_sd` of analysed states on arrays (NaN: ask :meth:`real_part_sd`).

        ``driveline``: their driveline eigenvalues.
        """
        return real_part_sds(self._model, states, driveline)

    def real_part_sd(self, point: AnalysedPoint) -> float:
        """The risk's standard deviation of the driveline real part, the node's."""
        return real_part_sd(self._model, point)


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
