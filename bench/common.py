"""What the bench parts share: settings, table rows, timing helpers, the test trajectory."""

from __future__ import annotations

import dataclasses
import math
import statistics
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:
    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = [
    "PartUnavailable",
    "Row",
    "Settings",
    "interleaved",
    "median",
    "on_the_straight",
    "percentile",
    "reference_inputs",
    "trajectory",
]


class PartUnavailable(Exception):  # noqa: N818 - it is a reason, not an error
    """A part cannot run here yet; the message says why (its figures are reported null)."""


@dataclass(frozen=True)
class Settings:
    """How long the parts measure."""

    quick: bool = False
    """a smoke run: a few repetitions of everything (figures are not meaningful)"""
    rate_hz: float = 100.0
    """the node's analysis rate the online figures are judged at"""
    node_seconds: float = 60.0
    """seconds of load on the live node (``make bench`` 60, ``make soak`` 600)"""

    def scale(self, full: int, quick: int) -> int:
        """A repetition count: ``full`` normally, ``quick`` in a smoke run."""
        return quick if self.quick else full


@dataclass(frozen=True)
class Row:
    """One table row: a figure, how to print it, and its goal."""

    key: str
    label: str
    unit: str = ""
    goal: str = ""
    """e.g. "<= 5": compared with the figure (empty: no goal)"""

    def met(self, value: Any) -> bool | None:
        """Whether ``value`` meets the goal (None without a goal or a value)."""
        if not self.goal or value is None or isinstance(value, bool | str):
            return None
        op, _, bound = self.goal.partition(" ")
        limit = float(bound)
        return {"<=": value <= limit, "<": value < limit, ">=": value >= limit,
                ">": value > limit, "==": value == limit}[op]


def median(values: Sequence[float]) -> float:
    """The median (NaN of nothing)."""
    return statistics.median(values) if values else math.nan


def percentile(values: Sequence[float] | np.ndarray, q: float) -> float:
    """The ``q`` percentile (0-100), linear between order statistics (NaN of nothing)."""
    return float(np.percentile(values, q)) if len(values) else math.nan


def interleaved(cases: dict[str, Callable[[], object]], rounds: int) -> dict[str, list[float]]:
    """Per case the seconds of one call each round, the cases in turn (the same conditions)."""
    out: dict[str, list[float]] = {k: [] for k in cases}
    clock = time.perf_counter
    for _ in range(rounds):
        for name, fn in cases.items():
            t0 = clock()
            fn()
            out[name].append(clock() - t0)
    return out


def reference_inputs() -> tuple[MotorcycleParameters, list[OperatingPoint]]:
    """The bundled reference parameters and braking region."""
    from chatter_monitor.config_paths import reference_parameters_path, reference_region_path
    from chatter_monitor.model import load_parameters, load_region

    return (load_parameters(reference_parameters_path()),
            list(load_region(reference_region_path()).points))


def trajectory(points: Sequence[OperatingPoint], rate_hz: float = 100.0,
               duration_s: float = 1.2) -> list[OperatingPoint]:
    """The operating points at ``rate_hz`` over ``duration_s``, linear between ``points``."""
    n = max(2, round(rate_hz * duration_s))
    out = []
    last = len(points) - 1
    for i in range(n):
        x = last * i / (n - 1)
        k = min(int(x), last - 1)
        t = x - k
        a, b = points[k], points[k + 1]
        fields: dict[str, float | None] = {}
        for f in dataclasses.fields(a):
            va, vb = getattr(a, f.name), getattr(b, f.name)
            fields[f.name] = None if va is None or vb is None else va + t * (vb - va)
        out.append(a.replace(**fields))
    return out


def on_the_straight(op: OperatingPoint) -> OperatingPoint:
    """``op`` upright, the rear loaded, as before the braking: stable at every speed."""
    return op.replace(roll=0.0, yaw_rate=None, fy=0.0, fx=-45.6, fz=-592.0)
