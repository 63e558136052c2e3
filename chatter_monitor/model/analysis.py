"""The path from an operating point to a report: one point, a sequence, or arrays of points.

operating point -> equilibrium -> linear model -> modes -> verdict, on the closed forms of
:mod:`.linearisation`: :func:`analyse` and :func:`analyse_sequence` through
:class:`~.point_analysis.PointModel` (the node's own, which keeps its warm starts from cycle
to cycle), :func:`analyse_points` on arrays of points. The command-line tools call these.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from chatter_monitor.model.equilibrium import Equilibria, rolling_failure, solve_equilibria
from chatter_monitor.model.linearisation import (
    LINEAR_ON_ARRAYS,
    Constants,
    Kinematic,
    constants,
    state_matrices,
)
from chatter_monitor.model.mode_shapes import stacked_modes
from chatter_monitor.model.operating_point import OperatingPoints, take_rows
from chatter_monitor.model.point_analysis import (
    CLEARLY_STABLE,
    AnalysedPoint,
    PointModel,
    PointReport,
    clearly_stable,
)
from chatter_monitor.model.routh_hurwitz import stable_beyond

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import NDArray

    from chatter_monitor.model.modes import ModeSet
    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = [
    "PointsAnalysis",
    "analyse",
    "analyse_points",
    "analyse_sequence",
    "driveline_real_parts",
    "driveline_real_parts_unless_stable",
    "kinematic_at",
    "onset_fraction",
]


def analyse(
    op: OperatingPoint, p: MotorcycleParameters, previous: ModeSet | None = None
) -> PointReport:
    """Analyse one operating point; ``previous`` makes mode labels follow a neighbour's."""
    return PointModel(p).analyse(op, previous).report


def analyse_sequence(ops: Iterable[OperatingPoint], p: MotorcycleParameters) -> list[PointReport]:
    """Analyse operating points in order, tracking the modes from one to the next."""
    model = PointModel(p)
    out: list[PointReport] = []
    previous: AnalysedPoint | None = None
    for op in ops:
        previous = model.analyse(op, previous)
        out.append(previous.report)
    return out


def onset_fraction(points: list[OperatingPoint], p: MotorcycleParameters) -> float | None:
    """Where the driveline first turns unstable, 0..1 along the points (None: it does not)."""
    real = [r.modes.driveline.real_part for r in analyse_sequence(points, p)]
    where = np.linspace(0.0, 1.0, len(real))
    for i in range(1, len(real)):
        if real[i - 1] < 0.0 <= real[i]:
            return float(where[i - 1] + (where[i] - where[i - 1]) * -real[i - 1]
                         / (real[i] - real[i - 1]))
    return None


# Arrays of operating points


@dataclass(frozen=True)
class PointsAnalysis:
    """:func:`analyse` of ``n`` points: arrays, one row per point.

    Rows that could not be analysed have ``ok`` False, a ``status`` (``invalid_input`` or
    ``solver_failed``, as the online cycle names them), a ``reasons`` entry and NaN figures.
    """

    ok: NDArray
    """(n,) bool"""
    status: NDArray
    """(n,) str: ok, invalid_input, solver_failed"""
    reasons: dict[int, str]
    """row -> why it failed"""
    eigenvalues: NDArray
    """(n, 6) complex: every eigenvalue of the state matrix"""
    mode_eigenvalues: NDArray
    """(n, 3) complex, columns in MODE_NAMES order (bounce, rear_hop, driveline)"""
    alpha0: NDArray
    sigma_x0: NDArray
    sigma_y0: NDArray
    omega0: NDArray
    """wheel spin speed (rad/s)"""
    equilibria: Equilibria = field(repr=False, compare=False)
    """the analysed rows' (``ok``) equilibria, for their real parts at other speeds"""

    @property
    def real_part(self) -> NDArray:
        """(n, 3) Re(lambda) per mode (1/s)."""
        return self.mode_eigenvalues.real

    @property
    def frequency_hz(self) -> NDArray:
        """(n, 3) damped frequency per mode (Hz)."""
        return np.abs(self.mode_eigenvalues.imag) / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> NDArray:
        """(n, 3) -Re / |lambda| per mode (1 where lambda = 0)."""
        mag = np.abs(self.mode_eigenvalues)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(mag > 0.0, -self.mode_eigenvalues.real / mag, 1.0)

    @property
    def stable(self) -> NDArray:
        """(n,) every eigenvalue in the left half-plane (False where not analysed)."""
        return self.ok & np.all(np.nan_to_num(self.eigenvalues.real, nan=1.0) < 0.0, axis=1)


def analyse_points(ops: OperatingPoints | Sequence[OperatingPoint], p: MotorcycleParameters,
                   ) -> PointsAnalysis:
    """Analyse every operating point (:func:`analyse` with ``previous=None``), on arrays.

    :func:`~.equilibrium.solve_equilibria`, the closed forms on arrays and
    :func:`~.mode_shapes.stacked_modes`: the node's numbers to rounding (tested at 1e-9).
    """
    if not isinstance(ops, OperatingPoints):
        ops = OperatingPoints.from_points(list(ops))
    c = constants(p)
    n = len(ops)
    eqs, status, reasons = solve_equilibria(ops, p, c)
    kin = kinematic_at(c, eqs, eqs.ops.speed)
    with np.errstate(invalid="ignore"):
        rolling = kin.v_r > 0.0
    if not rolling.all():
        for k in np.flatnonzero(~rolling).tolist():
            r = int(eqs.rows[k])
            status[r] = "solver_failed"
            reasons[r] = rolling_failure(float(kin.v_r[k]), float(eqs.ops.speed[k]),
                                         float(kin.yaw_rate[k]), take_rows(eqs.s, k),
                                         float(eqs.sx[k]))
        eqs = eqs.take(rolling)
        kin = take_rows(kin, rolling)
    m = len(eqs.rows)
    a, K, C, masses = state_matrices(c, eqs.s, kin, (m,))
    w, mv = stacked_modes(a, K, C, masses, eqs.scale)
    ok = status == "ok"
    alpha0, sx, sy, omega = eqs.alpha0, eqs.sx, eqs.sy, kin.omega
    if m < n:  # NaN rows for the points not analysed
        r = eqs.rows
        out = [np.full((n, *x.shape[1:]), math.nan, dtype=x.dtype)
               for x in (w, mv, alpha0, sx, sy, omega)]
        for o_arr, x in zip(out, (w, mv, alpha0, sx, sy, omega), strict=True):
            o_arr[r] = x
        w, mv, alpha0, sx, sy, omega = out
    return PointsAnalysis(ok=ok, status=status, reasons=reasons, eigenvalues=w,
                         mode_eigenvalues=mv, alpha0=alpha0, sigma_x0=sx, sigma_y0=sy,
                         omega0=omega, equilibria=eqs)


def kinematic_at(c: Constants, eqs: Equilibria, speed: NDArray) -> Kinematic:
    """The linear model's speed-dependent part at ``speed`` ((m,) or (m, k) against the rows)."""
    given = ~np.isnan(eqs.yaw_given)
    two = speed.ndim == 2
    phi = eqs.phi[:, None] if two else eqs.phi
    yaw = c.g * np.tan(phi) / speed  # the steady turn, where no yaw rate is given
    if given.any():
        yaw = np.where(given[:, None] if two else given,
                       eqs.yaw_given[:, None] if two else eqs.yaw_given, yaw)
    if two:
        return LINEAR_ON_ARRAYS.kinematic(c, _column(eqs.s), speed, yaw, eqs.sx[:, None],
                                          eqs.sy[:, None], _column(eqs.te))
    return LINEAR_ON_ARRAYS.kinematic(c, eqs.s, speed, yaw, eqs.sx, eqs.sy, eqs.te)


def _column(nt: Any) -> Any:
    return type(nt)(*(x[:, None] if np.ndim(x) else x for x in nt))


def driveline_real_parts(c: Constants, eqs: Equilibria, speed: NDArray) -> NDArray:
    """Driveline real parts at ``speed`` ((m,) or (m, k)); NaN where unsolved (v_r <= 0)."""
    return driveline_real_parts_unless_stable(c, eqs, speed, shortcut=False)[0]


def driveline_real_parts_unless_stable(c: Constants, eqs: Equilibria, speed: NDArray,
                                       shortcut: bool = True) -> tuple[NDArray, NDArray]:
    """:func:`driveline_real_parts`, but NaN for the rows (of (m, k) speeds) clearly stable.

    The node's shortcut on a grid of points; returns the real parts and those rows ((m,)
    bool). A row is judged first by Routh-Hurwitz (every root left of ``CLEARLY_STABLE``
    times the row-sum norm, :func:`~.routh_hurwitz.stable_beyond`), then by its eigenvalues.
    """
    kin = kinematic_at(c, eqs, speed)
    two = speed.ndim == 2
    s = _column(eqs.s) if two else eqs.s
    shape = speed.shape
    a, K, C, masses = state_matrices(c, s, kin, shape)
    scale = tuple(np.broadcast_to(x[:, None] if two else x, shape).ravel() for x in eqs.scale)
    with np.errstate(invalid="ignore"):
        rolling = np.broadcast_to(kin.v_r, shape) > 0.0
    if not (shortcut and two):
        _, mv = stacked_modes(a, K, C, masses, scale)  # type: ignore[arg-type]
        return np.where(rolling, mv[:, 2].real.reshape(shape), math.nan), np.zeros(0, bool)
    m, k = shape
    with np.errstate(all="ignore"):
        bound = np.maximum(1.0, np.max(
            [sum(np.abs(K[i][j]) + np.abs(C[i][j]) for j in range(3)) / masses[i]
             for i in range(3)], axis=0))
        certain = stable_beyond(np.stack(masses, axis=-1),
                                np.stack([np.stack(row, axis=-1) for row in C], axis=-2),
                                np.stack([np.stack(row, axis=-1) for row in K], axis=-2),
                                CLEARLY_STABLE * bound)
    stable = (certain.reshape(shape) | ~rolling).all(axis=1) & rolling.any(axis=1)
    real = np.full(shape, math.nan)
    rest = np.flatnonzero(~stable)  # judged by their eigenvalues, labelled if need be
    if rest.size:
        grid = (a, K, C, masses, scale)
        if rest.size < m:
            grid = _grid_rows(rest, k, *grid)
        w = np.linalg.eigvals(grid[0])
        if w.dtype != complex:
            w = w.astype(complex)
        clear = ((clearly_stable(w).reshape(rest.size, k) | ~rolling[rest]).all(axis=1)
                 & rolling[rest].any(axis=1))
        stable[rest] = clear
        keep = np.flatnonzero(~clear)
        if keep.size:
            if keep.size < rest.size:
                grid = _grid_rows(keep, k, *grid)
                w = w.reshape(rest.size, k, -1)[keep].reshape(keep.size * k, -1)
            _, mv = stacked_modes(*grid, w)  # type: ignore[arg-type]
            done = rest[keep]
            real[done] = np.where(rolling[done], mv[:, 2].real.reshape(done.size, k), math.nan)
    return real, stable


def _grid_rows(rows: NDArray, k: int, a: NDArray, K: list[list[NDArray]],
               C: list[list[NDArray]], masses: list[NDArray], scale: tuple[NDArray, ...],
               ) -> tuple[NDArray, list[list[NDArray]], list[list[NDArray]], list[NDArray],
                          tuple[NDArray, ...]]:
    """The matrices (flat, k speeds a row) of some rows of a grid, and their parts."""
    at = (rows[:, None] * k + np.arange(k)).ravel()
    return (a[at], [[x[at] for x in row] for row in K], [[x[at] for x in row] for row in C],
            [x[at] for x in masses], tuple(x[at] for x in scale))
