"""The labelled modes of many state matrices at once (stacked ``(m, 6, 6)``).

:func:`stacked_modes` is :func:`~.modes.modal_analysis` with no previous modes, on arrays:
one batched ``numpy.linalg.eigvals``, and the shapes the labels need from the null vector of
the 3x3 ``lambda^2 M + lambda C + K`` (M diagonal), a cross product of two of its rows. Each
mode takes the candidate in which its coordinate dominates most; where two pick the same,
scipy's assignment solver decides, as for one point.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.optimize import linear_sum_assignment

from chatter_monitor.model.modes import DOMINANT_DOF

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import NDArray

__all__ = ["stacked_modes"]


# Everything below works on 1-D arrays, one per candidate eigenvalue (numpy's mixed
# float/complex broadcasting and its argmax over short axes are many times slower).


def _abs2(z: NDArray) -> NDArray:
    return (z * z.conj()).real


def _cross(u: Sequence[NDArray], v: Sequence[NDArray]) -> tuple[NDArray, NDArray, NDArray]:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _q_row(i: int, lam: NDArray, lam2: NDArray, K: list[list[NDArray]],
           C: list[list[NDArray]], masses: list[NDArray]) -> list[NDArray]:
    """Row i of lambda^2 M + lambda C + K."""
    row = []
    for j in range(3):
        q = lam * C[i][j]
        q += K[i][j]
        if i == j:
            q += lam2 * masses[i]
        row.append(q)
    return row


def _norm2(x: Sequence[NDArray]) -> NDArray:
    return _abs2(x[0]) + _abs2(x[1]) + _abs2(x[2])


def _null_vector(lam: NDArray, K: list[list[NDArray]], C: list[list[NDArray]],
                 masses: list[NDArray]) -> tuple[NDArray, NDArray, NDArray]:
    """The null vector of lambda^2 M + lambda C + K for each eigenvalue of ``lam`` (1-D).

    The cross product of rows alpha and theta; where they are nearly parallel (below 1e-6
    of their lengths' product), the largest of the three row pairs' cross products.
    """
    lam2 = lam * lam
    r0 = _q_row(0, lam, lam2, K, C, masses)
    r1 = _q_row(1, lam, lam2, K, C, masses)
    x = _cross(r0, r1)
    n01 = _norm2(x)
    weak = n01 < 1e-12 * _norm2(r0) * _norm2(r1)
    if weak.any():
        i = np.flatnonzero(weak)
        li = lam[i]
        sub = ([[v[i] for v in r] for r in K], [[v[i] for v in r] for r in C],
               [v[i] for v in masses])
        a0, a1 = [v[i] for v in r0], [v[i] for v in r1]
        a2 = _q_row(2, li, li * li, *sub)
        best, nb = [v[i] for v in x], n01[i]
        for u, v in ((a1, a2), (a2, a0)):
            y = _cross(u, v)
            ny = _norm2(y)
            take = ny > nb
            best = [np.where(take, yi, bi) for yi, bi in zip(y, best, strict=True)]
            nb = np.maximum(ny, nb)
        x = tuple(xi.copy() for xi in x)  # type: ignore[assignment]
        for xi, bi in zip(x, best, strict=True):
            xi[i] = bi
    return x


def _argmax(values: Sequence[NDArray]) -> NDArray:
    """Index of the first largest of several 1-D arrays, elementwise (np.argmax's ties)."""
    if len(values) == 3:
        a, b, c = values
        first = (a >= b) & (a >= c)
        return (~first).astype(np.intp) * (1 + (b < c))
    best = np.zeros(values[0].shape, dtype=np.intp)
    top = values[0]
    for k, v in enumerate(values[1:], start=1):
        better = v > top
        best[better] = k
        top = np.maximum(top, v)
    return best


def stacked_modes(a: NDArray, K: list[list[NDArray]], C: list[list[NDArray]], masses: list[NDArray],
           scale: tuple[NDArray, NDArray, NDArray], w: NDArray | None = None,
           ) -> tuple[NDArray, NDArray]:
    """Eigenvalues (m, 6) and the mode eigenvalues (m, 3) by dominance labels.

    ``w``: the eigenvalues of ``a`` where the caller has them already.
    """
    m = a.shape[0]
    if w is None:
        w = np.linalg.eigvals(a)
    if w.dtype != complex:
        w = w.astype(complex)
    im = w.imag
    # regular rows: three complex pairs, LAPACK's order (+imag first in each pair)
    regular = np.all(im[:, ::2] > 0.0, axis=1) & np.all(im[:, 1::2] < 0.0, axis=1)
    groups: list[tuple[Any, list[int]]]
    if regular.all():
        groups = [(slice(None), [0, 2, 4])]
        mode_values = None
    else:
        groups = [(np.flatnonzero(regular), [0, 2, 4]),
                  (np.flatnonzero(~regular), [0, 1, 2, 3, 4, 5])]
        mode_values = np.full((m, 3), complex(math.nan, math.nan))
    for rows, columns in groups:
        wr = w[rows]
        if wr.shape[0] == 0:
            continue
        kk = [[x[rows] for x in r] for r in K]
        cc = [[x[rows] for x in r] for r in C]
        mm = [x[rows] for x in masses]
        sc = [x[rows] for x in scale]
        lams = np.ascontiguousarray(wr[:, columns].T)  # (cand, r)
        shp = np.empty((len(columns), 3, lams.shape[1]), dtype=complex)
        for k, lam in enumerate(lams):
            v = _null_vector(lam, kk, cc, mm)
            for d in range(3):
                np.multiply(v[d], sc[d], out=shp[k, d])
        m2 = _abs2(shp)
        total = m2.sum(axis=1)  # (cand, r)
        if len(columns) == 6:  # only eigenvalues with Im >= 0 are candidates
            total[lams.imag < 0.0] = np.inf
        # each mode takes the candidate in which its coordinate dominates most
        pick = np.stack([_argmax([m2[k, d] / total[k] for k in range(len(columns))])
                         for d in DOMINANT_DOF])  # (mode, r)
        clear = (pick[0] != pick[1]) & (pick[1] != pick[2]) & (pick[0] != pick[2])
        for j in np.flatnonzero(~clear).tolist():
            ok_c = np.flatnonzero(np.isfinite(total[:, j]))
            share = np.sqrt(m2[ok_c][:, list(DOMINANT_DOF), j] / total[ok_c, j][:, None])
            r_idx, c_idx = linear_sum_assignment(-share.T)
            for r_i, c_i in zip(r_idx.tolist(), c_idx.tolist(), strict=True):
                pick[r_i, j] = ok_c[c_i]
        cols = np.arange(lams.shape[1])
        chosen = np.stack([lams[pick[k], cols] for k in range(3)], axis=1)
        if mode_values is None:
            return w, chosen
        mode_values[rows] = chosen
    assert mode_values is not None
    return w, mode_values

