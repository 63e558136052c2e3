"""A braking region: a named sequence of operating points (paper section 2.4, Fig 3)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from chatter_monitor.model.errors import OperatingPointError, read_yaml
from chatter_monitor.model.operating_point import OperatingPoint, operating_point_from_mapping

__all__ = ["Region", "load_region"]


@dataclass(frozen=True)
class Region:
    """Operating points in the order the manoeuvre passes them."""

    name: str
    points: tuple[OperatingPoint, ...]


def load_region(path: str | Path) -> Region:
    """Load a region file: ``name`` and ``points``, a list of operating point mappings."""
    path = Path(path)
    data = read_yaml(path, "region", OperatingPointError)
    if not isinstance(data, Mapping) or not isinstance(data.get("points"), list):
        raise OperatingPointError(f"{path}: expected a mapping with a 'points' list")
    points = tuple(
        operating_point_from_mapping(item, where=f"{path}: points[{i}]")
        for i, item in enumerate(data["points"])
    )
    if not points:
        raise OperatingPointError(f"{path}: 'points' is empty")
    return Region(name=str(data.get("name", path.stem)), points=points)
