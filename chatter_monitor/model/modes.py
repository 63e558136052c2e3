"""Modes of the linear model: eigenvalues, eigenvectors, labels and tracking (section 3.2).

Labelled from the eigenvectors in eq (15)'s coordinates (l_a alpha, R_R0 theta, l_f phi):
``bounce`` roll-dominated, ``rear_hop`` swingarm-dominated, ``driveline`` wheel-spin; along a
sequence the labels follow the modes (docs/model.md). Reported as ``control.damp`` does.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy.linalg import lapack
from scipy.optimize import linear_sum_assignment

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "DOF_NAMES",
    "DOMINANT_DOF",
    "MODE_NAMES",
    "LabelledModes",
    "Mode",
    "ModeSet",
    "Shape",
    "eigen_decomposition",
    "eigenvector",
    "label_modes",
    "labels_of",
    "modal_analysis",
    "mode_candidates",
    "mode_set",
]

MODE_NAMES = ("bounce", "rear_hop", "driveline")
DOF_NAMES = ("alpha", "theta", "phi")
DOMINANT_DOF = (2, 0, 1)
"""The coordinate that names each mode, in MODE_NAMES order (phi, alpha, theta)."""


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


def modal_analysis(a: NDArray, scale: Sequence[float], previous: ModeSet | None = None) -> ModeSet:
    """Eigen-analyse the (6, 6) state matrix and label its modes.

    ``scale``: eq (15)'s (l_a, R_R0, l_f). ``previous``: a neighbour's modes, which the
    labels then follow (tracking) instead of reading the dominant coordinate afresh.
    """
    wr, wi, vr = eigen_decomposition(np.array(a, dtype=float, order="F"))
    l_a, r_r, l_f = (float(x) for x in scale)
    labels = None if previous is None else labels_of(previous)
    return mode_set(wr, wi, label_modes(*mode_candidates(wr, wi, vr, (l_a, r_r, l_f)), labels))


def mode_set(wr: NDArray, wi: NDArray, modes: LabelledModes) -> ModeSet:
    """The :class:`ModeSet` of dgeev's eigenvalues and :func:`label_modes`' picks."""
    named = {name: Mode(name, lam, np.array(shape, dtype=complex))
             for name, (lam, shape, _) in zip(MODE_NAMES, modes, strict=True)}
    return ModeSet(eigenvalues=wr + 1j * wi, **named)


def labels_of(modes: ModeSet) -> LabelledModes:
    """What :func:`label_modes` follows, from a :class:`ModeSet`."""
    return tuple((m.eigenvalue, tuple(complex(x) for x in m.eigenvector),  # type: ignore[misc]
                  float(np.sum(np.abs(m.eigenvector) ** 2))) for m in modes)


# One point on Python floats: the labels, without building Mode records


_dgeev = lapack.dgeev
Shape = tuple[complex, complex, complex]
LabelledModes = tuple[tuple[complex, Shape, float], ...]
"""Per mode in MODE_NAMES order: its eigenvalue, eq (15) shape (largest component 1) and
the shape's squared norm."""


def eigen_decomposition(a: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """(wr, wi, vr) of LAPACK dgeev; ``a`` is overwritten."""
    wr, wi, _, vr, info = _dgeev(a, compute_vl=0, overwrite_a=1)
    if info != 0:
        raise np.linalg.LinAlgError("Eigenvalues did not converge")
    return wr, wi, vr


def mode_candidates(wr: NDArray, wi: NDArray, vr: NDArray, scale: tuple[float, float, float],
                ) -> tuple[list[complex], list[Shape], list[float], list[tuple[float, ...]]]:
    """Eigenvalues with Im >= 0 and their eq (15) shapes (largest component 1, modes.py).

    Also the shapes' squared norms and each coordinate's share of the norm.
    """
    re, im, (r0, r1, r2) = wr.tolist(), wi.tolist(), vr[:3].tolist()
    l0, l1, l2 = scale
    values: list[complex] = []
    shapes: list[Shape] = []
    norms: list[float] = []
    shares: list[tuple[float, ...]] = []
    for j in range(6):
        w = im[j]
        if w > 0.0:
            s0 = l0 * complex(r0[j], r0[j + 1])
            s1 = l1 * complex(r1[j], r1[j + 1])
            s2 = l2 * complex(r2[j], r2[j + 1])
        elif w == 0.0:
            s0, s1, s2 = complex(l0 * r0[j]), complex(l1 * r1[j]), complex(l2 * r2[j])
        else:
            continue
        a0, a1, a2 = abs(s0), abs(s1), abs(s2)
        # _normalise: argmax takes the first of equal magnitudes
        if a0 >= a1 and a0 >= a2:
            top, big = s0, a0
        elif a1 >= a2:
            top, big = s1, a1
        else:
            top, big = s2, a2
        m0, m1, m2 = a0 / big, a1 / big, a2 / big
        n2 = m0 * m0 + m1 * m1 + m2 * m2
        inv = 1.0 / math.sqrt(n2)
        values.append(complex(re[j], w))
        shapes.append((s0 / top, s1 / top, s2 / top))
        norms.append(n2)
        shares.append((m0 * inv, m1 * inv, m2 * inv))
    return values, shapes, norms, shares


def _assign(cost: list[list[float]]) -> list[int]:
    """The candidate of each mode minimising the summed cost (:func:`modal_analysis`).

    Each mode's cheapest candidate, when they are all different, is the optimum; otherwise
    scipy's assignment solver decides, as :func:`label_modes` does.
    """
    best = [row.index(min(row)) for row in cost]
    if len(set(best)) == len(best):
        return best
    rows, cols = linear_sum_assignment(np.array(cost))
    out = [0, 0, 0]
    for r, col in zip(rows.tolist(), cols.tolist(), strict=True):
        out[r] = col
    return out


def _tracking_costs(values: list[complex], shapes: list[Shape], norms: list[float],
                   previous: LabelledModes, shortcut: bool) -> list[list[float]]:
    """1 - MAC of the eigenvectors plus the relative eigenvalue jump (:func:`_tracking_cost`).

    With ``shortcut``, a row's costs other than its nearest candidate's are left infinite
    when every other candidate's jump alone exceeds that cost (MAC <= 1): its minimum is
    then known, and it is all the caller needs when the rows' minima differ.
    """
    cost = []
    for lam_p, (p0, p1, p2), pn in previous:
        q0, q1, q2 = p0.conjugate(), p1.conjugate(), p2.conjugate()
        inv = 1.0 / max(abs(lam_p), 1.0)
        jumps = [abs(v - lam_p) * inv for v in values]
        if shortcut:
            ordered = sorted(jumps)
            near = jumps.index(ordered[0])
            a, b, c = shapes[near]
            d = abs(a * q0 + b * q1 + c * q2)
            best = 1.0 - d * d / (norms[near] * pn) + ordered[0]
            if ordered[1] > best:
                row = [math.inf] * len(values)
                row[near] = best
                cost.append(row)
                continue
        row = []
        for (a, b, c), n, j in zip(shapes, norms, jumps, strict=True):
            d = abs(a * q0 + b * q1 + c * q2)
            row.append(1.0 - d * d / (n * pn) + j)
        cost.append(row)
    return cost


def label_modes(values: list[complex], shapes: list[Shape], norms: list[float],
           shares: list[tuple[float, ...]], previous: LabelledModes | None) -> LabelledModes:
    """Pick the bounce, rear hop and driveline candidates (:func:`modal_analysis`)."""
    if previous is None:
        # each mode takes the candidate in which its coordinate dominates most
        cost = [[-sh[d] for sh in shares] for d in DOMINANT_DOF]
    else:
        cost = _tracking_costs(values, shapes, norms, previous, shortcut=True)
        best = [row.index(min(row)) for row in cost]
        if len(set(best)) == len(best):
            return tuple((values[k], shapes[k], norms[k]) for k in best)
        cost = _tracking_costs(values, shapes, norms, previous, shortcut=False)
    chosen = _assign(cost)
    return tuple((values[k], shapes[k], norms[k]) for k in chosen)


def eigenvector(v: NDArray, wi: NDArray, i: int) -> NDArray:
    """Eigenvector ``i`` from dgeev's real packing of complex pairs."""
    if wi[i] > 0.0:
        return v[:, i] + 1j * v[:, i + 1]
    if wi[i] < 0.0:
        return v[:, i - 1] - 1j * v[:, i]
    return v[:, i].astype(complex)

