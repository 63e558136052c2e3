"""The offline fast path: the analysis vectorised over arrays of operating points.

:func:`analyse_batch` is :func:`chatter_monitor.model.analysis.analyse` (labels read
afresh from the dominant coordinate at every point, ``previous=None``) for ``n`` operating
points at once: the equilibrium with a vectorised tyre inverse, the closed-form linear model
of :mod:`.fast_kernels` on numpy arrays, one stacked ``(n, 6, 6)`` state matrix and one
batched ``numpy.linalg.eigvals`` call. The mode shapes the labels need are not taken from a
second eigen-solver run with vectors: with M diagonal, the eigenvector of eigenvalue lambda
is the null vector of the 3x3 ``lambda^2 M + lambda C + K``, which a cross product of two
of its rows gives. :func:`critical_speeds_batch` is the bracketed critical-speed search of
:mod:`.critical_speed` for all points at once (30 samples each, then a vectorised Illinois
refinement of every bracket together).

Both give the numbers of the online path (:mod:`.fast`) to rounding (the tests check them
at 1e-9); rows the vectorised code cannot settle (an overdamped pair with ambiguous labels,
a tyre inverse off the plain Newton path, a speed where the rolling speed is not positive)
are finished by the scalar code, so the answer never depends on which path took a row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from scipy.optimize import linear_sum_assignment

from chatter_monitor.model import fast, geometry
from chatter_monitor.model.critical_speed import DEFAULT_SPEED_RANGE, Crossing
from chatter_monitor.model.errors import ModelError, OperatingPointError
from chatter_monitor.model.fast_kernels import (
    ARRAY,
    Constants,
    Kinematic,
    Static,
    TyreEvaluation,
    constants,
)
from chatter_monitor.model.operating_point import OperatingPoint

if TYPE_CHECKING:
    from collections.abc import Sequence

    from numpy.typing import NDArray

    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = [
    "BatchAnalysis",
    "BatchCriticalSpeeds",
    "OperatingPoints",
    "analyse_batch",
    "critical_speeds_batch",
]

_K = ARRAY
_HALF_PI = 0.5 * math.pi
_MAX_ROLL = math.radians(70.0)  # operating_point._MAX_ROLL
_NEWTON_ITERATIONS = 8
_DOMINANT = (2, 0, 1)  # modes._DOMINANT in MODE_NAMES order
_ILLINOIS_ITERATIONS = 40
_XTOL = 1e-6  # m/s, as fast.py's Brent refinement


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


@dataclass(frozen=True)
class BatchAnalysis:
    """:func:`~.analysis.analyse` of ``n`` points: arrays, one row per point.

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
    _shapes: _ShapeSource = field(repr=False, compare=False)
    _rows: NDArray = field(repr=False, compare=False)

    @cached_property
    def mode_shapes(self) -> NDArray:
        """(n, 3, 3) complex eq (15) shapes [row, mode, dof], largest component 1."""
        shapes = self._shapes.shapes()
        if shapes.shape[0] == len(self.ok):
            return shapes
        out = np.full((len(self.ok), 3, 3), complex(math.nan, math.nan))
        out[self._rows] = shapes
        return out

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
    def driveline_real_part(self) -> NDArray:
        """(n,) the driveline real part (1/s)."""
        return self.mode_eigenvalues[:, 2].real

    @property
    def stable(self) -> NDArray:
        """(n,) every eigenvalue in the left half-plane (False where not analysed)."""
        return self.ok & np.all(np.nan_to_num(self.eigenvalues.real, nan=1.0) < 0.0, axis=1)


@dataclass(frozen=True)
class BatchCriticalSpeeds:
    """:func:`~.critical_speed.critical_speed` of ``n`` points."""

    crossing: list[Crossing]
    speed: NDArray
    """(n,) m/s; NaN unless the crossing is FOUND or UNSTABLE_BELOW"""
    current_speed: NDArray
    speed_range: tuple[float, float]
    matrices: int = 0
    """how many state matrices the search eigen-analysed"""

    @property
    def speed_margin(self) -> NDArray:
        """(n,) critical minus current speed (m/s), NaN without a critical speed."""
        return self.speed - self.current_speed


# ---------------------------------------------------------------------------------------------
# The equilibrium
# ---------------------------------------------------------------------------------------------


class _Solved(NamedTuple):
    """The equilibrium and the linear model's parts of the solvable rows."""

    rows: NDArray
    """indices into the input of the rows below"""
    ops: OperatingPoints
    alpha0: NDArray
    phi: NDArray
    sx: NDArray
    sy: NDArray
    te: TyreEvaluation
    s: Static
    r_r0: NDArray
    yaw_given: NDArray
    scale: tuple[NDArray, NDArray, NDArray]


def _validate(ops: OperatingPoints) -> NDArray:
    """Rows that pass OperatingPoint.validate (the vectorised checks)."""
    finite = np.ones(len(ops), dtype=bool)
    for name, a in zip(OperatingPoints._fields, ops, strict=True):
        finite &= np.isfinite(a) if name in ("speed", "roll", "fx", "fy", "fz",
                                             "brake_moment") else ~np.isinf(a)
    with np.errstate(invalid="ignore"):
        return (finite & (ops.speed > 0.0) & (np.abs(ops.roll) < _MAX_ROLL) & (ops.fz < 0.0)
                & ~(np.abs(ops.swingarm_angle) >= _HALF_PI) & ~(ops.wheel_speed <= 0.0))


def _inverse_batch(c: Constants, fx: NDArray, fy: NDArray, fz: NDArray, camber: NDArray,
                   ) -> tuple[NDArray, NDArray, NDArray, TyreEvaluation | None]:
    """Slips for many force pairs: plain Newton from the linear guess, vectorised.

    Returns (sigma_x, sigma_y, done, tyre): rows not done left the happy path (see
    fast._newton) and are for the scalar inverse; ``tyre`` is the tyre at the slips when
    every row finished in the same iteration without a polishing step (else None).
    """
    t = c.tyre
    co = _K.tyre_coefficients(t, fz, camber)
    f_tol = fast._INVERSE_TOL * np.maximum(co.load, 1.0)
    ftol2 = f_tol * f_tol
    round2 = ftol2 * fast._ROUNDING ** 2
    last: TyreEvaluation | None = None
    with np.errstate(all="ignore"):
        good = (co.mu_scale > 0.0) & (co.b_x > 0.0) & (co.b_y > 0.0) & (co.load > 0.0)
        kappa = fx / (co.b_x * t.c_x * co.d_x)
        cos_g = np.cos(co.theta_gamma)
        alpha = np.where(cos_g > 0.0, (fy - co.d_y * np.sin(co.theta_gamma))
                         / (co.b_y * t.c_y * co.d_y * cos_g), 0.0)
        good &= (kappa > -1.0) & (np.abs(alpha) < _HALF_PI)
        one_plus = 1.0 + kappa
        sx = np.where(good, -kappa / one_plus, 0.0)
        sy = np.where(good, -np.tan(alpha) / one_plus, 0.0)
        active = good
        done = np.zeros_like(good)
        norm2_prev = np.full(sx.shape, np.inf)
        for _ in range(_NEWTON_ITERATIONS):
            te = _K.tyre(t, co, sx, sy, full=False)
            rx, ry = te.fx - fx, te.fy - fy
            norm2 = rx * rx + ry * ry
            a11, a12, a21, a22 = te.c_sx_x, te.c_sy_x, te.c_sx_y, te.c_sy_y
            det = a11 * a22 - a12 * a21
            active = (active & (sx > -1.0) & (np.abs(te.theta_x) < _HALF_PI)
                      & (np.abs(te.theta_y) < _HALF_PI) & (det > 0.0) & (norm2 < norm2_prev))
            conv = active & (norm2 <= ftol2)
            if conv.all() and (norm2 <= round2).all():
                # every row at rounding level at once: no polishing step
                return sx, sy, conv, None
            sx_new = sx + (a12 * ry - a22 * rx) / det
            sy_new = sy + (a21 * rx - a11 * ry) / det
            # converged rows: take the polishing step where it lowers the residual
            polish = conv & (norm2 > round2) & (sx_new > -1.0)
            if polish.all():
                # every row converged at once (the usual case): polish them all together
                te_p = _K.tyre(t, co, sx_new, sy_new)
                rxp, ryp = te_p.fx - fx, te_p.fy - fy
                better = rxp * rxp + ryp * ryp < norm2
                if better.all():
                    return sx_new, sy_new, conv, te_p
                sx = np.where(better, sx_new, sx)
                sy = np.where(better, sy_new, sy)
                return sx, sy, conv, None
            if polish.any():
                i = np.flatnonzero(polish)
                te_p = _K.tyre(t, _take(co, i), sx_new[i], sy_new[i])
                rxp, ryp = te_p.fx - fx[i], te_p.fy - fy[i]
                better = i[rxp * rxp + ryp * ryp < norm2[i]]
                sx[better] = sx_new[better]
                sy[better] = sy_new[better]
            done |= conv
            active &= ~conv
            if not active.any():
                break
            if active.all():
                sx, sy, norm2_prev = sx_new, sy_new, norm2
            else:
                sx[active], sy[active] = sx_new[active], sy_new[active]
                norm2_prev[active] = norm2[active]
    return sx, sy, done, last


def _take(nt: Any, rows: NDArray) -> Any:
    return type(nt)(*(x[rows] if np.ndim(x) else x for x in nt))


def _solve(ops: OperatingPoints, p: MotorcycleParameters, c: Constants,
           ) -> tuple[_Solved, NDArray, dict[int, str]]:
    """The equilibrium of every row that has one; (solved, status, reasons)."""
    n = len(ops)
    status = np.full(n, "ok", dtype="<U13")
    reasons: dict[int, str] = {}
    valid = _validate(ops)
    for r in np.flatnonzero(~valid).tolist():
        try:
            ops.point(r).validate()
            why = "operating point: invalid"  # pragma: no cover - the checks are the same
        except OperatingPointError as err:
            why = str(err)
        status[r], reasons[r] = "invalid_input", why
    rows = np.arange(n)
    o = ops
    if not valid.all():
        rows = rows[valid]
        o = ops.take(rows)
    phi = o.roll
    z0 = geometry.deflection(o.fz, c)
    measured = ~np.isnan(o.swingarm_angle)
    z_f = np.empty_like(phi)
    alpha0 = o.swingarm_angle.copy()
    if not measured.all():
        z_f_load = geometry.roll_joint_height(phi, c)
        with np.errstate(invalid="ignore"):
            sin_a = geometry.sin_swingarm_angle_from_load(o.fz, phi, z_f_load, c)
        bad = ~measured & ~((sin_a > -1.0) & (sin_a < 1.0))
        for k in np.flatnonzero(bad).tolist():
            r = int(rows[k])
            try:
                geometry.swingarm_angle_from_load(float(o.fz[k]), float(phi[k]),
                                                  float(z_f_load[k]), p)
                why = "swingarm angle from eq (19) failed"  # pragma: no cover
            except OperatingPointError as err:
                why = str(err)
            status[r], reasons[r] = "invalid_input", why
        from_load = ~measured & ~bad
        alpha0[from_load] = np.arcsin(sin_a[from_load])
        z_f[~measured] = z_f_load[~measured]
        if bad.any():
            keep = ~bad
            rows, o, phi, z0 = rows[keep], o.take(keep), phi[keep], z0[keep]
            measured, alpha0, z_f = measured[keep], alpha0[keep], z_f[keep]
    z_f = np.where(measured, geometry.roll_joint_height_at(alpha0, phi, z0, c), z_f)
    # the tyre inverse: vectorised Newton, the scalar one for the rows it leaves
    sx, sy, done, te = _inverse_batch(c, o.fx, o.fy, o.fz, phi)
    if not done.all():
        te = None
        unsolved = []
        for k in np.flatnonzero(~done).tolist():
            try:
                sx[k], sy[k], _, _ = fast._inverse(
                    c, float(o.fx[k]), float(o.fy[k]), float(o.fz[k]), float(phi[k]), None)
            except ModelError as err:
                r = int(rows[k])
                status[r], reasons[r] = "solver_failed", f"equilibrium: {err}"
                unsolved.append(k)
        if unsolved:
            keep = np.ones(len(rows), dtype=bool)
            keep[unsolved] = False
            rows, o, phi, z0 = rows[keep], o.take(keep), phi[keep], z0[keep]
            alpha0, z_f, sx, sy = alpha0[keep], z_f[keep], sx[keep], sy[keep]
    if te is None:
        te = _K.tyre(c.tyre, _K.tyre_coefficients(c.tyre, o.fz, phi), sx, sy)
    r_c0 = geometry.loaded_radius(z0, phi, c)
    r_r0 = geometry.rolling_radius(z0, phi, c)
    drive_moment = r_c0 * o.fx + o.brake_moment
    delta = geometry.chain_branch(drive_moment)
    stretch = geometry.chain_stretch(drive_moment, delta, c)
    s = _K.static(c, alpha0, phi, z_f, delta, stretch, te)
    solved = _Solved(rows=rows, ops=o, alpha0=alpha0, phi=phi, sx=sx, sy=sy, te=te, s=s,
                     r_r0=r_r0, yaw_given=o.yaw_rate,
                     scale=(c.l_sa * s.ca, r_r0, s.L_R * s.cp))
    return solved, status, reasons


def _kinematic(c: Constants, sv: _Solved, speed: NDArray) -> Kinematic:
    """The speed-dependent part at ``speed`` (broadcast against the rows)."""
    given = ~np.isnan(sv.yaw_given)
    two = speed.ndim == 2
    phi = sv.phi[:, None] if two else sv.phi
    yaw = c.g * np.tan(phi) / speed  # the steady turn, where no yaw rate is given
    if given.any():
        yaw = np.where(given[:, None] if two else given,
                       sv.yaw_given[:, None] if two else sv.yaw_given, yaw)
    if two:
        return _K.kinematic(c, _column(sv.s), speed, yaw, sv.sx[:, None], sv.sy[:, None],
                            _column(sv.te))
    return _K.kinematic(c, sv.s, speed, yaw, sv.sx, sv.sy, sv.te)


def _column(nt: Any) -> Any:
    return type(nt)(*(x[:, None] if np.ndim(x) else x for x in nt))


# ---------------------------------------------------------------------------------------------
# State matrices, eigenvalues, labels
# ---------------------------------------------------------------------------------------------


def _matrices(c: Constants, s: Static, k: Kinematic, shape: tuple[int, ...],
              ) -> tuple[NDArray, list[list[NDArray]], list[list[NDArray]], list[NDArray]]:
    """Stacked state matrices (m, 6, 6), m = prod(shape), and their K, C and masses (m,)."""
    def flat(x: Any) -> NDArray:
        return np.broadcast_to(np.asarray(x, dtype=float), shape).ravel()

    K = [[flat(x) for x in row] for row in (
        (s.K00 + k.tan00, s.K01, s.K02 + k.tan02),
        (s.K10 + k.tan10, s.K11, s.K12 + k.tan12),
        (s.K20 + k.tan20, 0.0, s.K22 + k.tan22))]
    C = [[flat(x) for x in row] for row in (
        (c.c_s + k.ctan00, k.ctan01, k.ctan02),
        (k.ctan10, k.ctan11, k.ctan12 + k.gyro12),
        (k.ctan20, k.ctan21, c.c_f + k.ctan22))]
    masses = [flat(c.J_alpha), flat(c.J_why), flat(s.J_phi)]
    # entry-major (6, 6, m): contiguous writes; eigvals takes the (m, 6, 6) view as it is
    buf = np.zeros((6, 6, masses[0].size))
    buf[0, 3] = buf[1, 4] = buf[2, 5] = 1.0
    for i in range(3):
        inv = -1.0 / masses[i]
        for j in range(3):
            np.multiply(K[i][j], inv, out=buf[3 + i, j])
            np.multiply(C[i][j], inv, out=buf[3 + i, 3 + j])
    return buf.transpose(2, 0, 1), K, C, masses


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

    The cross product of two independent rows of a singular 3x3 matrix spans its null
    space. Rows alpha and theta are taken; where they are nearly parallel (the cross
    product below 1e-6 of their lengths' product) the largest of the three row pairs'
    cross products is.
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


class _ShapeSource(NamedTuple):
    """What the normalised mode shapes are formed from, when asked for."""

    m: int
    groups: list[tuple[Any, NDArray, NDArray, NDArray]]
    """per group of rows: (rows, shapes and their |.|^2 (cand, dof, r), pick (mode, r))"""

    def shapes(self) -> NDArray:
        """(m, 3, 3) complex shapes [row, mode, dof], the first largest component 1."""
        if len(self.groups) == 1 and isinstance(self.groups[0][0], slice):
            return _normalised(*self.groups[0][1:])
        out = np.full((self.m, 3, 3), complex(math.nan, math.nan))
        for rows, shp, m2, pick in self.groups:
            out[rows] = _normalised(shp, m2, pick)
        return out


def _normalised(shp: NDArray, m2: NDArray, pick: NDArray) -> NDArray:
    cols = np.arange(pick.shape[1])
    sh = np.stack([shp[pick[k], :, cols] for k in range(3)], axis=1)  # (r, mode, dof)
    mm = np.stack([m2[pick[k], :, cols] for k in range(3)], axis=1)
    sh /= np.take_along_axis(sh, np.argmax(mm, axis=2)[:, :, None], axis=2)  # modes._normalise
    return sh


def _modes(a: NDArray, K: list[list[NDArray]], C: list[list[NDArray]], masses: list[NDArray],
           scale: tuple[NDArray, NDArray, NDArray]) -> tuple[NDArray, NDArray, _ShapeSource]:
    """Eigenvalues (m, 6), mode eigenvalues (m, 3) by dominance labels, and their shapes."""
    m = a.shape[0]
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
    source = _ShapeSource(m, [])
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
                         for d in _DOMINANT])  # (mode, r)
        clear = (pick[0] != pick[1]) & (pick[1] != pick[2]) & (pick[0] != pick[2])
        for j in np.flatnonzero(~clear).tolist():
            ok_c = np.flatnonzero(np.isfinite(total[:, j]))
            share = np.sqrt(m2[ok_c][:, list(_DOMINANT), j] / total[ok_c, j][:, None])
            r_idx, c_idx = linear_sum_assignment(-share.T)
            for r_i, c_i in zip(r_idx.tolist(), c_idx.tolist(), strict=True):
                pick[r_i, j] = ok_c[c_i]
        source.groups.append((rows, shp, m2, pick))
        cols = np.arange(lams.shape[1])
        chosen = np.stack([lams[pick[k], cols] for k in range(3)], axis=1)
        if mode_values is None:
            return w, chosen, source
        mode_values[rows] = chosen
    assert mode_values is not None
    return w, mode_values, source


# ---------------------------------------------------------------------------------------------
# Public functions
# ---------------------------------------------------------------------------------------------


def analyse_batch(ops: OperatingPoints | Sequence[OperatingPoint], p: MotorcycleParameters,
                  ) -> BatchAnalysis:
    """Analyse every operating point (:func:`~.analysis.analyse` with ``previous=None``).

    Parameters
    ----------
    ops
        The points, as :class:`OperatingPoints` or a sequence of :class:`OperatingPoint`.
    p
        The parameter set.
    """
    if not isinstance(ops, OperatingPoints):
        ops = OperatingPoints.from_points(list(ops))
    c = constants(p)
    n = len(ops)
    sv, status, reasons = _solve(ops, p, c)
    kin = _kinematic(c, sv, sv.ops.speed)
    with np.errstate(invalid="ignore"):
        rolling = kin.v_r > 0.0
    if not rolling.all():
        for k in np.flatnonzero(~rolling).tolist():
            r = int(sv.rows[k])
            v_cx0 = float(sv.ops.speed[k] + kin.yaw_rate[k] * sv.s.L_R[k] * sv.s.sp[k])
            status[r] = "solver_failed"
            reasons[r] = (f"equilibrium: rolling speed {float(kin.v_r[k]):.4g} m/s is not "
                          f"positive (contact point speed {v_cx0:.4g} m/s, slip "
                          f"{float(sv.sx[k]):.4g})")
        sv = _take_solved(sv, rolling)
        kin = _take(kin, rolling)
    m = len(sv.rows)
    a, K, C, masses = _matrices(c, sv.s, kin, (m,))
    w, mv, shapes = _modes(a, K, C, masses, sv.scale)
    ok = status == "ok"
    alpha0, sx, sy, omega = sv.alpha0, sv.sx, sv.sy, kin.omega
    if m < n:  # NaN rows for the points not analysed
        r = sv.rows
        out = [np.full((n, *x.shape[1:]), math.nan, dtype=x.dtype)
               for x in (w, mv, alpha0, sx, sy, omega)]
        for o_arr, x in zip(out, (w, mv, alpha0, sx, sy, omega), strict=True):
            o_arr[r] = x
        w, mv, alpha0, sx, sy, omega = out
    return BatchAnalysis(ok=ok, status=status, reasons=reasons, eigenvalues=w,
                         mode_eigenvalues=mv, alpha0=alpha0, sigma_x0=sx, sigma_y0=sy,
                         omega0=omega, _shapes=shapes, _rows=sv.rows)


def _take_solved(sv: _Solved, keep: NDArray) -> _Solved:
    return _Solved(rows=sv.rows[keep], ops=sv.ops.take(keep), alpha0=sv.alpha0[keep],
                   phi=sv.phi[keep], sx=sv.sx[keep], sy=sv.sy[keep], te=_take(sv.te, keep),
                   s=_take(sv.s, keep), r_r0=sv.r_r0[keep], yaw_given=sv.yaw_given[keep],
                   scale=tuple(x[keep] for x in sv.scale))  # type: ignore[arg-type]


def _driveline(c: Constants, sv: _Solved, speed: NDArray) -> NDArray:
    """Driveline real parts at ``speed`` ((m,) or (m, k)); NaN where unsolved (v_r <= 0)."""
    kin = _kinematic(c, sv, speed)
    two = speed.ndim == 2
    s = _column(sv.s) if two else sv.s
    shape = speed.shape
    a, K, C, masses = _matrices(c, s, kin, shape)
    scale = tuple(np.broadcast_to(x[:, None] if two else x, shape).ravel() for x in sv.scale)
    _, mv, _ = _modes(a, K, C, masses, scale)  # type: ignore[arg-type]
    real = mv[:, 2].real.reshape(shape)
    with np.errstate(invalid="ignore"):
        return np.where(np.broadcast_to(kin.v_r, shape) > 0.0, real, math.nan)


def critical_speeds_batch(
    ops: OperatingPoints | Sequence[OperatingPoint], p: MotorcycleParameters,
    speed_range: tuple[float, float] = DEFAULT_SPEED_RANGE,
) -> BatchCriticalSpeeds:
    """The critical speed of every point (:func:`~.critical_speed.critical_speed`).

    The same search for all points together: the driveline real part at 30 speeds over the
    range ((n, 30) state matrices, one eigvals call), the first stable-to-unstable sign change
    (else the first unstable-to-stable one), refined to 1e-6 m/s by the Illinois method on
    all brackets at once. Points whose equilibrium cannot be solved are searched in vain at
    every speed, as the reference does (``stable_throughout``).
    """
    if not isinstance(ops, OperatingPoints):
        ops = OperatingPoints.from_points(list(ops))
    lo, hi = speed_range
    if not 0.0 < lo < hi:
        raise ValueError(f"speed range must satisfy 0 < low < high, got {speed_range!r}")
    c = constants(p)
    n = len(ops)
    sv, _, _ = _solve(ops, p, c)
    m = len(sv.rows)
    speeds = np.linspace(lo, hi, fast._SAMPLES)
    grid = np.broadcast_to(speeds, (m, speeds.size)).copy()
    real = _driveline(c, sv, grid)
    crossing = [Crossing.STABLE_THROUGHOUT] * n
    speed = np.full(n, math.nan)
    # per row: the bracket of the first rising (else falling) sign change among solved samples
    a_v = np.full(m, math.nan)
    b_v = np.full(m, math.nan)
    fa = np.full(m, math.nan)
    fb = np.full(m, math.nan)
    kinds: list[Crossing | None] = [None] * m
    for k in range(m):
        f = real[k]
        solved = np.flatnonzero(~np.isnan(f))
        v, fv = speeds[solved], f[solved]
        if fv.size == 0:
            kinds[k] = Crossing.STABLE_THROUGHOUT
            continue
        neg = fv < 0.0
        change = neg[:-1] != neg[1:]
        rising = change & neg[:-1]
        if rising.any():
            i = int(np.argmax(rising))
            kinds[k] = Crossing.FOUND
        elif change.any():
            i = int(np.argmax(change))
            kinds[k] = Crossing.UNSTABLE_BELOW
        else:
            kinds[k] = (Crossing.UNSTABLE_THROUGHOUT if np.all(fv >= 0.0)
                        else Crossing.STABLE_THROUGHOUT)
            continue
        a_v[k], b_v[k], fa[k], fb[k] = v[i], v[i + 1], fv[i], fv[i + 1]
    todo = np.flatnonzero(~np.isnan(a_v))
    roots, refined = _illinois(c, sv, todo, a_v[todo], b_v[todo], fa[todo], fb[todo])
    for k in range(m):
        crossing[int(sv.rows[k])] = kinds[k]  # type: ignore[assignment]
    speed[sv.rows[todo]] = roots
    return BatchCriticalSpeeds(crossing=crossing, speed=speed, current_speed=ops.speed.copy(),
                               speed_range=speed_range, matrices=grid.size + refined)


def _illinois(c: Constants, sv: _Solved, rows: NDArray, a: NDArray, b: NDArray, fa: NDArray,
              fb: NDArray) -> tuple[NDArray, int]:
    """Roots of the driveline real part in the brackets [a, b], all rows together.

    Also returns how many real parts (state matrices) it evaluated.
    """
    if rows.size == 0:
        return np.zeros(0), 0
    sub = _take_solved(sv, rows)
    side = np.zeros(rows.size, dtype=np.int8)
    x = b.copy()
    active = np.ones(rows.size, dtype=bool)
    evaluated = 0
    for _ in range(_ILLINOIS_ITERATIONS):
        idx = np.flatnonzero(active)
        if idx.size == 0:
            break
        evaluated += idx.size
        ai, bi, fai, fbi = a[idx], b[idx], fa[idx], fb[idx]
        xi = (ai * fbi - bi * fai) / (fbi - fai)
        xi = np.where((xi > ai) & (xi < bi), xi, 0.5 * (ai + bi))
        fx = _driveline(c, _take_solved(sub, idx), xi)
        # an unsolvable speed inside a bracket of solved ones: bisect towards a solved end
        fx = np.where(np.isnan(fx), fai, fx)
        x[idx] = xi
        same_a = np.sign(fx) == np.sign(fai)
        # Illinois: halve the retained end's value when the same end is kept twice
        new_a = np.where(same_a, xi, ai)
        new_b = np.where(same_a, bi, xi)
        new_fa = np.where(same_a, fx, np.where(side[idx] == -1, 0.5 * fai, fai))
        new_fb = np.where(same_a, np.where(side[idx] == 1, 0.5 * fbi, fbi), fx)
        side[idx] = np.where(same_a, 1, -1)
        a[idx], b[idx], fa[idx], fb[idx] = new_a, new_b, new_fa, new_fb
        active[idx] = ~((new_b - new_a < _XTOL) | (fx == 0.0))
    return x, evaluated
