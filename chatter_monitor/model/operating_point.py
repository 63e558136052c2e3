"""The operating point: what the bike's sensors say about the quasistatic state.

SAE axes, SI units: speed, roll, optional swingarm angle (else eq (19)), the ground's force on
the rear tyre, and optionally yaw rate, lateral speed, wheel speed and rear brake moment.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from chatter_monitor.model.errors import OperatingPointError, read_yaml

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import NDArray

__all__ = [
    "MAX_ROLL",
    "OperatingPoint",
    "OperatingPoints",
    "is_valid",
    "load_operating_point",
    "operating_point_from_mapping",
    "take_rows",
]

MAX_ROLL = math.radians(70.0)
"""The largest roll angle (rad) the model describes."""
_HALF_PI = 0.5 * math.pi


@dataclass(frozen=True)
class OperatingPoint:
    """One quasistatic operating point (SAE axes, SI units)."""

    speed: float
    """V_fx: forward speed of the frame (m/s)."""
    roll: float
    """phi0: roll angle (rad), positive right side down."""
    fx: float
    """F_x0: longitudinal ground force on the rear tyre (N), negative braking."""
    fy: float
    """F_y0: lateral ground force on the rear tyre (N), positive to the right."""
    fz: float
    """F_z0: normal ground force on the rear tyre (N), negative under load."""
    swingarm_angle: float | None = None
    """alpha0 (rad), positive with the axle below the pivot; None: eq (19) from fz."""
    yaw_rate: float | None = None
    """Omega_fz (rad/s), positive turning right; None: steady turn, g tan(phi) / V_fx."""
    lateral_speed: float | None = None
    """V_fy (m/s); None: derived from the lateral slip. Given: checked against it."""
    wheel_speed: float | None = None
    """omega0, rear wheel spin speed (rad/s); None: from the slip. Given: checked."""
    brake_moment: float = 0.0
    """M_brake, rear brake moment (N m); the paper's region has none."""

    def replace(self, **changes: float | None) -> OperatingPoint:
        """A copy with some fields changed."""
        return dataclasses.replace(self, **changes)  # type: ignore[arg-type]

    def validate(self) -> None:
        """Raise OperatingPointError naming the field if a value cannot be analysed."""
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if value is not None and not math.isfinite(value):
                raise OperatingPointError(f"operating point: '{f.name}' must be finite, "
                                          f"got {value!r}")
        if self.speed <= 0.0:
            raise OperatingPointError(f"operating point: 'speed' must be positive (forward "
                                      f"motion), got {self.speed!r} m/s")
        if abs(self.roll) >= MAX_ROLL:
            raise OperatingPointError(f"operating point: 'roll' {self.roll!r} rad is beyond "
                                      f"+-70 deg, outside the model's range")
        if self.fz >= 0.0:
            raise OperatingPointError(f"operating point: 'fz' must be negative (the ground "
                                      f"pushing up, SAE z down), got {self.fz!r} N: "
                                      f"no contact")
        if self.swingarm_angle is not None and abs(self.swingarm_angle) >= _HALF_PI:
            raise OperatingPointError(f"operating point: 'swingarm_angle' "
                                      f"{self.swingarm_angle!r} rad is not a swingarm angle")
        if self.wheel_speed is not None and self.wheel_speed <= 0.0:
            raise OperatingPointError(f"operating point: 'wheel_speed' must be positive, "
                                      f"got {self.wheel_speed!r} rad/s")


def is_valid(op: OperatingPoint) -> bool:
    """:meth:`OperatingPoint.validate`'s checks, true when it would pass (it says why otherwise)."""
    isfinite = math.isfinite
    sa, yaw, vy, ws = op.swingarm_angle, op.yaw_rate, op.lateral_speed, op.wheel_speed
    return (0.0 < op.speed < math.inf and abs(op.roll) < MAX_ROLL and -math.inf < op.fz < 0.0
            and isfinite(op.fx) and isfinite(op.fy) and isfinite(op.brake_moment)
            and (sa is None or abs(sa) < _HALF_PI) and (yaw is None or isfinite(yaw))
            and (vy is None or isfinite(vy)) and (ws is None or 0.0 < ws < math.inf))


class OperatingPoints(NamedTuple):
    """``n`` operating points as arrays (SAE, SI); NaN in an optional field stands for None."""

    speed: NDArray
    roll: NDArray
    fx: NDArray
    fy: NDArray
    fz: NDArray
    swingarm_angle: NDArray
    yaw_rate: NDArray
    lateral_speed: NDArray
    wheel_speed: NDArray
    brake_moment: NDArray

    @classmethod
    def from_points(cls, points: Sequence[OperatingPoint]) -> OperatingPoints:
        """Stack :class:`OperatingPoint` objects."""
        nan = math.nan
        rows = [(op.speed, op.roll, op.fx, op.fy, op.fz,
                 nan if op.swingarm_angle is None else op.swingarm_angle,
                 nan if op.yaw_rate is None else op.yaw_rate,
                 nan if op.lateral_speed is None else op.lateral_speed,
                 nan if op.wheel_speed is None else op.wheel_speed, op.brake_moment)
                for op in points]
        table = np.array(rows, dtype=float).reshape(len(rows), 10)
        return cls(*(np.ascontiguousarray(col) for col in table.T))

    @classmethod
    def from_arrays(cls, **columns: Any) -> OperatingPoints:
        """From arrays (or scalars) by field name; optional fields default to None (NaN)."""
        n = max(np.size(v) for v in columns.values())
        defaults = {"swingarm_angle": math.nan, "yaw_rate": math.nan,
                    "lateral_speed": math.nan, "wheel_speed": math.nan, "brake_moment": 0.0}
        out = {}
        for name in cls._fields:
            value = columns.get(name, defaults.get(name))
            if value is None:
                raise OperatingPointError(f"operating points: missing field '{name}'")
            out[name] = np.broadcast_to(np.asarray(value, dtype=float), (n,)).copy()
        return cls(**out)

    def __len__(self) -> int:
        return int(self.speed.shape[0])

    def point(self, i: int) -> OperatingPoint:
        """Row ``i`` as an :class:`OperatingPoint`."""
        def opt(a: NDArray) -> float | None:
            v = float(a[i])
            return None if math.isnan(v) else v
        return OperatingPoint(
            speed=float(self.speed[i]), roll=float(self.roll[i]), fx=float(self.fx[i]),
            fy=float(self.fy[i]), fz=float(self.fz[i]),
            swingarm_angle=opt(self.swingarm_angle), yaw_rate=opt(self.yaw_rate),
            lateral_speed=opt(self.lateral_speed), wheel_speed=opt(self.wheel_speed),
            brake_moment=float(self.brake_moment[i]))

    def take(self, rows: NDArray) -> OperatingPoints:
        """The rows ``rows`` (indices or a mask)."""
        return OperatingPoints(*(a[rows] for a in self))

    def valid_rows(self) -> NDArray:
        """Rows that pass :meth:`OperatingPoint.validate` (its checks on arrays)."""
        finite = np.ones(len(self), dtype=bool)
        for name, a in zip(OperatingPoints._fields, self, strict=True):
            finite &= np.isfinite(a) if name in ("speed", "roll", "fx", "fy", "fz",
                                                 "brake_moment") else ~np.isinf(a)
        with np.errstate(invalid="ignore"):
            return (finite & (self.speed > 0.0) & (np.abs(self.roll) < MAX_ROLL) & (self.fz < 0.0)
                    & ~(np.abs(self.swingarm_angle) >= _HALF_PI) & ~(self.wheel_speed <= 0.0))


def take_rows(record: Any, rows: NDArray) -> Any:
    """The rows ``rows`` of a NamedTuple of arrays (scalar fields kept as they are)."""
    return type(record)(*(x[rows] if np.ndim(x) else x for x in record))


_REQUIRED = ("speed", "roll", "fx", "fy", "fz")
_OPTIONAL = ("swingarm_angle", "yaw_rate", "lateral_speed", "wheel_speed", "brake_moment")


def operating_point_from_mapping(data: object, where: str = "<mapping>") -> OperatingPoint:
    """Build and validate an operating point from a parsed mapping."""
    if not isinstance(data, Mapping):
        raise OperatingPointError(f"{where}: expected a mapping of operating point values, "
                                  f"got {type(data).__name__}")
    missing = [k for k in _REQUIRED if k not in data]
    if missing:
        raise OperatingPointError(f"{where}: missing key(s): {', '.join(missing)}")
    unknown = [str(k) for k in data if k not in _REQUIRED + _OPTIONAL]
    if unknown:
        raise OperatingPointError(f"{where}: unknown key(s): {', '.join(unknown)} "
                                  f"(known: {', '.join(_REQUIRED + _OPTIONAL)})")
    values: dict[str, float | None] = {}
    for key, raw in data.items():
        if raw is None and key in _OPTIONAL:
            values[str(key)] = None
            continue
        if isinstance(raw, bool) or not isinstance(raw, int | float):
            raise OperatingPointError(f"{where}: key '{key}': expected a number, got {raw!r}")
        values[str(key)] = float(raw)
    op = OperatingPoint(**values)  # type: ignore[arg-type]
    try:
        op.validate()
    except OperatingPointError as err:
        raise OperatingPointError(f"{where}: {err}") from err
    return op


def load_operating_point(path: str | Path) -> OperatingPoint:
    """Load an operating point YAML file (keys as the OperatingPoint fields)."""
    path = Path(path)
    data = read_yaml(path, "operating point", OperatingPointError)
    return operating_point_from_mapping(data, where=str(path))
