"""Modes of the linear model: eigenvalues, eigenvectors, labels and tracking.

The 6x6 first-order system has three modes. They are labelled from their eigenvectors
expressed in the paper's normalised coordinates, eq (15): (l_a alpha, R_R0 theta, l_f phi),
so that the three components are comparable lengths. ``bounce`` is the roll-dominated
pseudo-mode, ``rear_hop`` the swingarm-dominated one and ``driveline`` the wheel-spin one
(paper section 3.2). Along a sequence of operating points the labels follow the modes by
eigenvector likeness and eigenvalue proximity, so they do not swap where two frequencies
come close.

Reported per mode as ``control.damp`` does: damped frequency (Hz), damping ratio, real part.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.optimize import linear_sum_assignment

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "DOF_NAMES",
    "MODE_NAMES",
    "Mode",
    "ModeSet",
    "modal_analysis",
    "track_modes",
]

MODE_NAMES = ("bounce", "rear_hop", "driveline")
DOF_NAMES = ("alpha", "theta", "phi")
# the DOF that names each mode, in MODE_NAMES order
_DOMINANT = {"bounce": 2, "rear_hop": 0, "driveline": 1}


@dataclass(frozen=True)
class Mode:
    """One mode of the linear model."""

    name: str
    eigenvalue: complex
    """the eigenvalue with non-negative imaginary part (1/s)"""
    eigenvector: NDArray
    """complex 3-vector in eq (15) coordinates, largest component 1 with zero phase"""

    @property
    def frequency_hz(self) -> float:
        """Damped frequency |Im(lambda)| / 2 pi (Hz); 0 for a real (overdamped) mode."""
        return abs(self.eigenvalue.imag) / (2.0 * math.pi)

    @property
    def real_part(self) -> float:
        """Re(lambda) (1/s): positive means the mode grows."""
        return float(self.eigenvalue.real)

    @property
    def damping_ratio(self) -> float:
        """-Re(lambda) / |lambda|: negative when unstable."""
        magnitude = abs(self.eigenvalue)
        return -self.eigenvalue.real / magnitude if magnitude > 0.0 else 1.0

    @property
    def magnitudes(self) -> dict[str, float]:
        """|eigenvector| per coordinate, keyed ``alpha``, ``theta``, ``phi``."""
        return {n: float(abs(c)) for n, c in zip(DOF_NAMES, self.eigenvector, strict=True)}


@dataclass(frozen=True)
class ModeSet:
    """The three labelled modes of one operating point."""

    bounce: Mode
    rear_hop: Mode
    driveline: Mode
    eigenvalues: NDArray
    """all six eigenvalues of the state matrix"""

    @property
    def stable(self) -> bool:
        """Asymptotically stable: every eigenvalue has a negative real part."""
        return bool(np.all(self.eigenvalues.real < 0.0))

    def __iter__(self) -> Iterable[Mode]:  # type: ignore[override]
        return iter((self.bounce, self.rear_hop, self.driveline))

    def by_name(self, name: str) -> Mode:
        """The mode called ``name``."""
        mode: Mode = getattr(self, name)
        return mode


def _normalise(v: NDArray) -> NDArray:
    """Largest component 1 with zero phase."""
    k = int(np.argmax(np.abs(v)))
    return v / v[k]


def _candidates(a: NDArray, scale: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """All six eigenvalues; per mode candidate (Im >= 0) its eigenvalue and eq (15) shape.

    Shapes (6,), (n,), (n, 3).
    """
    everything, vectors = np.linalg.eig(a)
    # a real eigenvalue of an overdamped pair is kept as its own candidate
    keep = everything.imag >= 0.0
    shapes = (scale[:, None] * vectors[:3, keep]).T
    return everything, everything[keep], np.array([_normalise(s) for s in shapes])


def modal_analysis(a: NDArray, scale: Sequence[float], previous: ModeSet | None = None) -> ModeSet:
    """Eigen-analyse the state matrix and label its modes.

    Parameters
    ----------
    a
        (6, 6) state matrix for x = (alpha, theta, phi, alpha', theta', phi').
    scale
        (l_a, R_R0, l_f): the lengths of eq (15) that make the coordinates comparable.
    previous
        The modes of a neighbouring operating point: labels then follow them (tracking)
        instead of being read afresh from the dominant coordinate.
    """
    everything, values, shapes = _candidates(a, np.asarray(scale, dtype=float))
    if previous is None:
        # each mode takes the candidate in which its coordinate dominates most
        share = np.abs(shapes) / np.linalg.norm(shapes, axis=1, keepdims=True)
        cost = -np.array([share[:, _DOMINANT[name]] for name in MODE_NAMES])
    else:
        cost = np.array([_tracking_cost(previous.by_name(name), values, shapes)
                         for name in MODE_NAMES])
    rows, cols = linear_sum_assignment(cost)
    chosen = {MODE_NAMES[r]: Mode(MODE_NAMES[r], complex(values[c]), shapes[c])
              for r, c in zip(rows, cols, strict=True)}
    return ModeSet(eigenvalues=everything, **chosen)


def _tracking_cost(prev: Mode, values: NDArray, shapes: NDArray) -> NDArray:
    """1 - MAC of the eigenvectors plus the relative eigenvalue jump."""
    mac = np.abs(shapes @ np.conj(prev.eigenvector)) ** 2 / (
        np.sum(np.abs(shapes) ** 2, axis=1) * np.sum(np.abs(prev.eigenvector) ** 2))
    jump = np.abs(values - prev.eigenvalue) / max(abs(prev.eigenvalue), 1.0)
    return (1.0 - mac) + jump


def track_modes(
    matrices: Iterable[tuple[NDArray, Sequence[float]]],
) -> list[ModeSet]:
    """Label the modes along a sequence of operating points, following each mode."""
    out: list[ModeSet] = []
    for a, scale in matrices:
        out.append(modal_analysis(a, scale, previous=out[-1] if out else None))
    return out
