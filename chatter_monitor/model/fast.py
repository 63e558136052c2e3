"""The online fast path: one operating point to labelled modes in tens of microseconds.

The same analysis as :func:`chatter_monitor.model.analysis.analyse` (operating point ->
equilibrium -> linear model -> eigenvalues -> mode labels), and the critical speed and the
risk's standard deviation on top, computed on Python floats:

- the equilibrium in ``math`` arithmetic, the tyre inverse warm-started from the previous
  cycle's slips (a Newton step predicted from its Jacobian, plus the previous prediction's
  miss: two tyre evaluations a cycle; the reference
  :func:`~chatter_monitor.model.tyre.inverse_slips` takes over whenever the fast Newton
  leaves its happy path, so the answer and the errors are the reference's);
- the linear model from the closed-form derivatives of :mod:`.fast_kernels` (equal to the
  reference ``linearise`` to rounding), written straight into the 6x6 state matrix;
- one LAPACK ``dgeev`` call (eigenvalues and right eigenvectors) and the labels without an
  assignment solver when the choice is clear (each mode's best candidate is a different one);
- the critical speed re-evaluating only the speed-dependent part of the linear model, warm-
  started from a guess (the node's: last cycle's root moved on by its last change) by a
  Newton step on last cycle's slope, then secant steps (two evaluations a cycle at 100 Hz);
  without a warm start the 30 samples of the full search are taken in one vectorised pass
  (:meth:`FastPoint.real_parts_at`: the kinematic part on a speed array, stacked state
  matrices, one batched eigen call, the labels on arrays), and only the Brent refinement
  evaluates one speed at a time; after a cycle found no crossing (stable throughout, as on
  the straight) the stacked eigenvalues alone settle it when every mode is clearly stable
  at every sample (:meth:`FastPoint.clearly_stable_at`);
- the risk's standard deviation by eq (25) on central differences of the fast state matrix,
  as :mod:`chatter_monitor.model.sensitivity` does with the reference one.

The full :class:`~chatter_monitor.model.analysis.PointReport` (equilibrium, linear model by
source, mode set) is built only when asked for (:attr:`FastPoint.report`).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from scipy.linalg import lapack
from scipy.optimize import brentq, linear_sum_assignment

from chatter_monitor.model import geometry
from chatter_monitor.model.analysis import PointReport
from chatter_monitor.model.critical_speed import DEFAULT_SPEED_RANGE, CriticalSpeed, Crossing
from chatter_monitor.model.equations import SteadyInputs
from chatter_monitor.model.equilibrium import Equilibrium
from chatter_monitor.model.errors import EquilibriumError, ModelError, ParameterError
from chatter_monitor.model.fast_kernels import (
    ARRAY,
    SCALAR,
    Kinematic,
    Static,
    TyreEvaluation,
    constants,
    parameter_values,
)
from chatter_monitor.model.linear import LinearModel
from chatter_monitor.model.modes import MODE_NAMES, Mode, ModeSet
from chatter_monitor.model.sensitivity import DEFAULT_RELATIVE_STEP
from chatter_monitor.model.tyre import TyreGradients, inverse_slips

if TYPE_CHECKING:
    from collections.abc import Callable

    from numpy.typing import NDArray

    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = [
    "FastModel",
    "FastPoint",
    "FastReport",
    "Warm",
    "analyse",
    "critical_speed",
]

_dgeev = lapack.dgeev
_HALF_PI = 0.5 * math.pi
_MAX_ROLL = math.radians(70.0)  # operating_point._MAX_ROLL
_TWO_PI = 2.0 * math.pi
_INVERSE_TOL = 1e-9  # tyre.inverse_slips' default: |residual| <= tol * max(load, 1 N)
_NEWTON_ITERATIONS = 8
# a residual this small relative to the tolerance needs no polishing step (it would move the
# slips by ~1e-12 of themselves)
_ROUNDING = 1e-4
# the dominant coordinate of each mode, in MODE_NAMES order (modes._DOMINANT)
_DOMINANT = (2, 0, 1)
# critical speed (critical_speed.py): samples of the full search, the warm bracket
_SAMPLES = 30
_WARM_BRACKET = 2.0  # m/s
_SECANT_STEP = 0.05  # m/s: the second point of the warm secant
_SECANT_TOL = 1e-4  # m/s: the last step; the root is far closer (superlinear)
_BRENT_XTOL = 1e-6  # m/s
# the full search's shortcut (FastPoint.clearly_stable_at): how far left of the imaginary axis,
# relative to the largest eigenvalue, every eigenvalue must lie
_CLEARLY_STABLE = 1e-6
_MIN_EIGENVECTOR_PRODUCT = 1e-10  # sensitivity._MIN_EIGENVECTOR_PRODUCT
# the grid's labels (_driveline_by_dominance): every assignment of the three modes to three of
# the six eigenvalues (bounce, rear hop, driveline), and how much better than the next the
# best one's summed share must be for it to be the assignment solver's optimum too
_TRIPLES = np.array(list(itertools.permutations(range(6), 3)))
# ... as indices into a row's (coordinate, candidate) shares: bounce's coordinate is phi,
# rear hop's alpha, driveline's theta (_DOMINANT)
_TRIPLE_INDEX = (np.array(_DOMINANT)[:, None] * 6 + _TRIPLES.T)
_ASSIGNMENT_GAP = 1e-12

_K = SCALAR
_Shape = tuple[complex, complex, complex]
_Modes = tuple[tuple[complex, _Shape, float], ...]
"""Per mode in MODE_NAMES order: its eigenvalue, eq (15) shape (largest component 1) and
the shape's squared norm."""


# ---------------------------------------------------------------------------------------------
# The tyre inverse
# ---------------------------------------------------------------------------------------------


def _tyre_at(c: Any, fz: float, camber: float, sx: float, sy: float) -> TyreEvaluation:
    return _K.tyre(c.tyre, _K.tyre_coefficients(c.tyre, fz, camber), sx, sy)


class Warm(NamedTuple):
    """A previous tyre-inverse solution, to start the next one from."""

    fz: float
    camber: float
    sx: float
    sy: float
    tyre: TyreEvaluation
    """the tyre there: its gradients predict the next solution"""
    correction: tuple[float, float] = (0.0, 0.0)
    """how far that prediction missed last time (added to the next: second order)"""


def _inverse(
    c: Any, fx: float, fy: float, fz: float, camber: float, warm: Warm | None,
) -> tuple[float, float, TyreEvaluation, tuple[float, float]]:
    """The slips that give (fx, fy) at (fz, camber), the tyre there, and the prediction miss.

    Newton from ``warm`` (a previous solution, whose gradients predict a first step, plus
    the miss of the prediction before it) or from the linear guess. Every iterate must stay
    on the rising branch and inside the combined-slip envelope (det J > 0) with the residual
    falling; otherwise the reference :func:`~.tyre.inverse_slips` solves it (and raises its
    errors). The region holds one preimage, so both find the same root; it is polished one
    Newton step past the tolerance, as the reference does.
    """
    t = c.tyre
    co = _K.tyre_coefficients(t, fz, camber)
    if co.mu_scale > 0.0 and co.b_x > 0.0 and co.b_y > 0.0 and co.load > 0.0:
        f_tol = _INVERSE_TOL * max(co.load, 1.0)
        if warm is not None:
            te = warm.tyre
            # a Newton step from the previous solution, predicted from its gradients
            rx = te.fx + te.c_fz_x * (fz - warm.fz) + te.c_phi_x * (camber - warm.camber) - fx
            ry = te.fy + te.c_fz_y * (fz - warm.fz) + te.c_phi_y * (camber - warm.camber) - fy
            a11, a12, a21, a22 = te.c_sx_x, te.c_sy_x, te.c_sx_y, te.c_sy_y
            det = a11 * a22 - a12 * a21
            sx = warm.sx + (a12 * ry - a22 * rx) / det
            sy = warm.sy + (a21 * rx - a11 * ry) / det
            dx, dy = warm.correction
            solved = _newton(t, co, fx, fy, sx + dx, sy + dy, f_tol)
            if solved is None and (dx or dy):
                solved = _newton(t, co, fx, fy, sx, sy, f_tol)
        else:
            kappa = fx / (co.b_x * t.c_x * co.d_x)
            alpha = 0.0
            cos_g = math.cos(co.theta_gamma)
            if cos_g > 0.0:
                alpha = (fy - co.d_y * math.sin(co.theta_gamma)) / (co.b_y * t.c_y * co.d_y
                                                                    * cos_g)
            sx = -kappa / (1.0 + kappa) if kappa > -1.0 else math.nan
            sy = -math.tan(alpha) / (1.0 + kappa) if abs(alpha) < _HALF_PI else math.nan
            solved = _newton(t, co, fx, fy, sx, sy, f_tol)
            if solved is not None:
                return (*solved, (0.0, 0.0))
        if solved is not None:
            return (*solved, (solved[0] - sx, solved[1] - sy))
    sx, sy = inverse_slips(fx, fy, fz, camber, t)
    return sx, sy, _tyre_at(c, fz, camber, sx, sy), (0.0, 0.0)


def _newton(t: Any, co: Any, fx: float, fy: float, sx: float, sy: float, f_tol: float,
            ) -> tuple[float, float, TyreEvaluation] | None:
    """Plain Newton on the happy path; None as soon as it leaves it."""
    tyre = _K.tyre
    round_tol = f_tol * _ROUNDING
    norm2_prev = math.inf
    for _ in range(_NEWTON_ITERATIONS):
        if not 1.0 + sx > 0.0:  # also catches NaN
            return None
        te = tyre(t, co, sx, sy)
        # on the rising branch of both sines, inside the envelope (det J > 0)
        a11, a12, a21, a22 = te.c_sx_x, te.c_sy_x, te.c_sx_y, te.c_sy_y
        det = a11 * a22 - a12 * a21
        if not (det > 0.0 and -_HALF_PI < te.theta_x < _HALF_PI
                and -_HALF_PI < te.theta_y < _HALF_PI and -_HALF_PI < te.alpha_slip < _HALF_PI):
            return None
        rx, ry = te.fx - fx, te.fy - fy
        norm2 = rx * rx + ry * ry
        if not norm2 < norm2_prev:
            return None
        sx_new = sx + (a12 * ry - a22 * rx) / det
        sy_new = sy + (a21 * rx - a11 * ry) / det
        if norm2 <= f_tol * f_tol:
            if norm2 <= round_tol * round_tol:
                return sx, sy, te  # already at rounding: a polishing step moves nothing
            # tyre.inverse_slips' polishing step: kept if it lowers the residual
            if 1.0 + sx_new <= 0.0:
                return sx, sy, te
            te_new = tyre(t, co, sx_new, sy_new)
            rx_n, ry_n = te_new.fx - fx, te_new.fy - fy
            if rx_n * rx_n + ry_n * ry_n < norm2:
                return sx_new, sy_new, te_new
            return sx, sy, te
        sx, sy, norm2_prev = sx_new, sy_new, norm2
    return None


# ---------------------------------------------------------------------------------------------
# Modes
# ---------------------------------------------------------------------------------------------


def _state_entries(j_alpha: float, j_why: float, j_phi: float, c: Any, s: Static,
                   k: Kinematic) -> list[Any]:
    """The 36 entries of [[0, I], [-M^-1 K, -M^-1 C]], column by column (Fortran order).

    Plain arithmetic on ``k``'s fields: floats for one speed, arrays for many, the same
    operations either way, so a stacked matrix is the scalar one to the bit.
    """
    i0, i1, i2 = -1.0 / j_alpha, -1.0 / j_why, -1.0 / j_phi
    return [
        0.0, 0.0, 0.0, (s.K00 + k.tan00) * i0, (s.K10 + k.tan10) * i1, (s.K20 + k.tan20) * i2,
        0.0, 0.0, 0.0, s.K01 * i0, s.K11 * i1, 0.0,
        0.0, 0.0, 0.0, (s.K02 + k.tan02) * i0, (s.K12 + k.tan12) * i1, (s.K22 + k.tan22) * i2,
        1.0, 0.0, 0.0, (c.c_s + k.ctan00) * i0, k.ctan10 * i1, k.ctan20 * i2,
        0.0, 1.0, 0.0, k.ctan01 * i0, k.ctan11 * i1, k.ctan21 * i2,
        0.0, 0.0, 1.0, k.ctan02 * i0, (k.ctan12 + k.gyro12) * i1, (c.c_f + k.ctan22) * i2,
    ]


def _state_matrix(
    j_alpha: float, j_why: float, j_phi: float, c: Any, s: Static, k: Kinematic,
) -> NDArray:
    """The 6x6 [[0, I], [-M^-1 K, -M^-1 C]], Fortran order, built from its 36 entries."""
    entries = _state_entries(j_alpha, j_why, j_phi, c, s, k)
    if not math.isfinite(sum(entries)):  # NaN or inf anywhere (numpy.linalg.eig's check)
        raise np.linalg.LinAlgError("Array must not contain infs or NaNs")
    return np.array(entries).reshape(6, 6, order="F")


def _state_matrices(
    j_alpha: float, j_why: float, j_phi: float, c: Any, s: Static, k: Kinematic, n: int,
) -> NDArray:
    """``n`` stacked :func:`_state_matrix` ``(n, 6, 6)``: ``k`` holds arrays of ``n`` speeds.

    The same entries (:func:`_state_entries`), written column by column into one buffer
    (contiguous runs of n; the eigen solver takes the transposed view as it is).
    """
    buf = np.empty((36, n))
    for i, entry in enumerate(_state_entries(j_alpha, j_why, j_phi, c, s, k)):
        buf[i] = entry
    return buf.reshape(6, 6, n).transpose(2, 1, 0)  # (column, row, n) -> (n, row, column)


def _clearly_stable(matrices: NDArray | None) -> bool:
    """Every eigenvalue of each stacked matrix left of the axis by a margin.

    The margin is ``_CLEARLY_STABLE`` of the matrix's largest eigenvalue
    (FastPoint.clearly_stable_at); False for no matrices or a non-finite one.
    """
    if matrices is None:
        return False
    try:
        w = np.linalg.eigvals(matrices)
    except np.linalg.LinAlgError:
        return False  # real_parts_at raises it, as the reference does
    return bool((w.real.max(axis=1) < -_CLEARLY_STABLE * np.abs(w).max(axis=1)).all())


def _eigen(a: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    """(wr, wi, vr) of LAPACK dgeev; ``a`` is overwritten."""
    wr, wi, _, vr, info = _dgeev(a, compute_vl=0, overwrite_a=1)
    if info != 0:
        raise np.linalg.LinAlgError("Eigenvalues did not converge")
    return wr, wi, vr


def _candidates(wr: NDArray, wi: NDArray, vr: NDArray, scale: tuple[float, float, float],
                ) -> tuple[list[complex], list[_Shape], list[float], list[tuple[float, ...]]]:
    """Eigenvalues with Im >= 0 and their eq (15) shapes (largest component 1, modes.py).

    Also the shapes' squared norms and each coordinate's share of the norm.
    """
    re, im, (r0, r1, r2) = wr.tolist(), wi.tolist(), vr[:3].tolist()
    l0, l1, l2 = scale
    values: list[complex] = []
    shapes: list[_Shape] = []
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
        # modes._normalise: argmax takes the first of equal magnitudes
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


def _driveline_by_dominance(w: NDArray, v: NDArray, scale: tuple[float, float, float],
                            ) -> tuple[NDArray, NDArray]:
    """Driveline real parts of ``n`` eigen-analyses labelled afresh, and the rows left unsure.

    ``w`` (n, 6) and ``v`` (n, 6, 6) are numpy.linalg.eig's: the same dgeev as
    :func:`_eigen`, its complex vectors assembled from the real packing as
    :func:`_candidates` does. The candidates (Im >= 0), their eq (15) shares and the
    picks are :func:`_candidates` and :func:`_label` with no previous modes, the same
    arithmetic on arrays: each mode takes the candidate in which its coordinate dominates
    most (the first of equal shares). Where two modes pick the same candidate, the
    assignment of largest summed share (scipy's optimum, when it is unique) is found by
    trying every one. A row is left to the scalar path (``unsure``) when two assignments'
    sums are within rounding of each other or a shape has no (alpha, theta, phi) part.
    """
    n = w.shape[0]
    cand = w.imag >= 0.0  # (n, 6)
    # eq (15) shapes (alpha l_a, theta R_R0, phi l_f), the largest magnitude 1, and each
    # coordinate's share of the norm: (n, coordinate, candidate), _candidates' arithmetic
    # (the sum of squares is added in coordinate order, as there)
    a = np.abs(v[:, :3, :] * np.array(scale)[:, None])
    big = a.max(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        m = a / big[:, None, :]
        inv = 1.0 / np.sqrt((m * m).sum(axis=1))
    shares = np.where(cand[:, None, :], m * inv[:, None, :], -math.inf)
    picks = shares.argmax(axis=2)  # (n, coordinate)
    p0, p1, p2 = picks[:, 0], picks[:, 1], picks[:, 2]
    # a candidate with no (alpha, theta, phi) part: the scalar path divides by zero there
    unsure = np.zeros(n, dtype=bool) if big.all() else ((big == 0.0) & cand).any(axis=1)
    shared = ((p0 == p1) | (p1 == p2) | (p0 == p2)) & ~unsure
    if shared.any():
        rows = np.flatnonzero(shared)
        r = np.arange(rows.size)
        # summed shares of every assignment (bounce, rear hop, driveline: _DOMINANT order)
        total = shares[rows].reshape(rows.size, 18)[:, _TRIPLE_INDEX].sum(axis=1)
        best = total.argmax(axis=1)  # the first of equal sums
        top = total[r, best]
        total[r, best] = -math.inf
        unsure[rows] = ~(top - total.max(axis=1) > _ASSIGNMENT_GAP)
        p1[rows] = _TRIPLES[best, 2]
    return w.real[np.arange(n), p1], unsure


def _assign(cost: list[list[float]]) -> list[int]:
    """The candidate of each mode minimising the summed cost (modes.modal_analysis).

    Each mode's cheapest candidate, when they are all different, is the optimum; otherwise
    scipy's assignment solver decides, as the reference does.
    """
    best = [row.index(min(row)) for row in cost]
    if len(set(best)) == len(best):
        return best
    rows, cols = linear_sum_assignment(np.array(cost))
    out = [0, 0, 0]
    for r, col in zip(rows.tolist(), cols.tolist(), strict=True):
        out[r] = col
    return out


def _tracking_cost(values: list[complex], shapes: list[_Shape], norms: list[float],
                   previous: _Modes, shortcut: bool) -> list[list[float]]:
    """1 - MAC of the eigenvectors plus the relative eigenvalue jump (modes._tracking_cost).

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


def _label(values: list[complex], shapes: list[_Shape], norms: list[float],
           shares: list[tuple[float, ...]], previous: _Modes | None) -> _Modes:
    """Pick the bounce, rear hop and driveline candidates (modes.modal_analysis)."""
    if previous is None:
        # each mode takes the candidate in which its coordinate dominates most
        cost = [[-sh[d] for sh in shares] for d in _DOMINANT]
    else:
        cost = _tracking_cost(values, shapes, norms, previous, shortcut=True)
        best = [row.index(min(row)) for row in cost]
        if len(set(best)) == len(best):
            return tuple((values[k], shapes[k], norms[k]) for k in best)
        cost = _tracking_cost(values, shapes, norms, previous, shortcut=False)
    chosen = _assign(cost)
    return tuple((values[k], shapes[k], norms[k]) for k in chosen)


# ---------------------------------------------------------------------------------------------
# One operating point
# ---------------------------------------------------------------------------------------------


class _Parts(NamedTuple):
    """The equilibrium and linear model of a point, as FastPoint keeps them."""

    alpha0: float
    z0: float
    sx: float
    sy: float
    te: TyreEvaluation
    r_c0: float
    r_r0: float
    delta: float
    s: Static
    kin: Kinematic
    yaw_given: float | None
    scale: tuple[float, float, float]
    correction: tuple[float, float]


class FastPoint:
    """One analysed operating point: the numbers, and the full report on demand."""

    __slots__ = (
        "_report", "alpha0", "c", "correction", "delta", "eigenvalues_im", "eigenvalues_re", "kin",
        "model", "modes", "op", "r_c0", "r_r0", "s", "scale", "sx", "sy", "te", "yaw_given",
        "z0",
    )

    def __init__(self, model: FastModel, c: Any, op: OperatingPoint, parts: _Parts,
                 wr: NDArray, wi: NDArray, modes: _Modes) -> None:
        self.model, self.c, self.op = model, c, op
        (self.alpha0, self.z0, self.sx, self.sy, self.te, self.r_c0, self.r_r0, self.delta,
         self.s, self.kin, self.yaw_given, self.scale, self.correction) = parts
        self.eigenvalues_re, self.eigenvalues_im, self.modes = wr, wi, modes
        self._report: FastReport | None = None

    # driveline figures, as modes.Mode reports them
    @property
    def driveline(self) -> complex:
        """The driveline eigenvalue (Im >= 0) (1/s)."""
        return self.modes[2][0]

    @property
    def real_part(self) -> float:
        """Driveline Re(lambda) (1/s)."""
        return self.modes[2][0].real

    @property
    def frequency_hz(self) -> float:
        """Driveline damped frequency (Hz)."""
        return abs(self.modes[2][0].imag) / _TWO_PI

    @property
    def damping_ratio(self) -> float:
        """Driveline damping ratio -Re / |lambda|."""
        lam = self.modes[2][0]
        magnitude = abs(lam)
        return -lam.real / magnitude if magnitude > 0.0 else 1.0

    @property
    def stable(self) -> bool:
        """Every eigenvalue in the left half-plane."""
        return max(self.eigenvalues_re.tolist()) < 0.0

    @property
    def report(self) -> FastReport:
        """The :class:`PointReport` of this point (built on first use)."""
        if self._report is None:
            self._report = FastReport(self)
        return self._report

    def state_matrix(self) -> NDArray:
        """The 6x6 state matrix (a new array)."""
        c, s = self.c, self.s
        return _state_matrix(c.J_alpha, c.J_why, s.J_phi, c, s, self.kin)

    def real_part_at(self, speed: float) -> float:
        """The driveline real part with the speed moved (critical_speed.driveline_real_part).

        The forces fix the slips, load and camber, so only the speed-dependent part of the
        linear model is re-evaluated; the modes are labelled afresh, as the reference does.

        Raises
        ------
        EquilibriumError
            The rolling speed is not positive at this speed.
        """
        c, s = self.c, self.s
        yaw = self.yaw_given if self.yaw_given is not None else (
            c.g * math.tan(self.op.roll) / speed)
        kin = _K.kinematic(c, s, speed, yaw, self.sx, self.sy, self.te)
        _check_rolling(kin, speed, yaw, s, self.sx)
        wr, wi, vr = _eigen(_state_matrix(c.J_alpha, c.J_why, s.J_phi, c, s, kin))
        return _label(*_candidates(wr, wi, vr, self.scale), None)[2][0].real

    def real_parts_at(self, speeds: NDArray) -> NDArray:
        """:meth:`real_part_at` at many speeds at once; NaN where that one raises.

        The critical speed's full search samples 30 speeds of one point, and one by one
        each costs more in Python (the kinematic part, the matrix, dgeev's wrapper, the
        labels) than in LAPACK. Here the kinematic part is evaluated on the speed array
        (plain arithmetic, elementwise: every state matrix is the scalar path's to the bit),
        the matrices go to one stacked ``numpy.linalg.eig`` call (dgeev with right vectors,
        as :func:`_eigen`) and the labels are read on arrays by the same dominance rule
        (:func:`_driveline_by_dominance`); a speed whose labels it cannot settle to
        rounding is redone by :meth:`real_part_at`.

        A speed whose rolling speed is not positive (where :meth:`real_part_at` raises
        EquilibriumError) gives NaN and never reaches the eigen solver.

        Raises
        ------
        numpy.linalg.LinAlgError
            A state matrix is not finite or its eigenvalues did not converge (as
            :meth:`real_part_at` at that speed).
        """
        return self._real_parts(speeds, *self._grid_matrices(speeds))

    def _real_parts(self, speeds: NDArray, v: NDArray, rows: NDArray | None,
                    matrices: NDArray | None) -> NDArray:
        out = np.full(v.shape, math.nan)
        if matrices is None:
            return out.reshape(np.shape(speeds))
        w, vectors = np.linalg.eig(matrices)
        if w.dtype != complex:  # every eigenvalue of the stack real: eig returns real arrays
            w, vectors = w.astype(complex), vectors.astype(complex)
        real, unsure = _driveline_by_dominance(w, vectors, self.scale)
        speed_of = v if rows is None else v[rows]
        for j in np.flatnonzero(unsure).tolist():
            real[j] = self.real_part_at(float(speed_of[j]))
        if rows is None:
            out[:] = real
        else:
            out[rows] = real
        return out.reshape(np.shape(speeds))

    def real_parts_unless_stable(self, speeds: NDArray) -> NDArray | None:
        """:meth:`real_parts_at`, or None where :meth:`clearly_stable_at`.

        The full search's grid after a stable cycle: the matrices are built once for both.
        """
        v, rows, matrices = self._grid_matrices(speeds)
        if _clearly_stable(matrices):
            return None
        return self._real_parts(speeds, v, rows, matrices)

    def clearly_stable_at(self, speeds: NDArray) -> bool:
        """Every mode clearly stable at every speed of ``speeds`` that can be solved.

        The full search's shortcut where the bike is far from chatter (upright, on the
        straight: the state it is in most of a lap): there :meth:`real_parts_at` labels 30
        eigen-analyses only to find every driveline real part negative. Here the stacked
        eigenvalues alone (no vectors, no labels: a third of the cost) are judged; if every
        eigenvalue of every solved speed lies left of the imaginary axis by more than
        ``_CLEARLY_STABLE`` of its matrix's largest, the driveline is stable at each of them
        whatever the labels, and the labelled search would say ``stable_throughout``: the
        margin is orders of magnitude above the rounding by which eigvals and eig (the same
        Hessenberg QR, with and without vectors) can differ. False (search in full) when
        it is not, when no speed can be solved or when a matrix is not finite.
        """
        return _clearly_stable(self._grid_matrices(speeds)[2])

    def _grid_matrices(self, speeds: NDArray) -> tuple[NDArray, NDArray | None, NDArray | None]:
        """The speeds (flat), the rows of the rolling ones (None: all) and their matrices.

        The kinematic part is evaluated on the speed array (plain arithmetic, elementwise:
        every state matrix is the scalar path's to the bit); a speed whose rolling speed is
        not positive (where :meth:`real_part_at` raises EquilibriumError) gets no matrix.
        The matrices are None when no speed rolls.
        """
        c, s = self.c, self.s
        v = np.asarray(speeds, dtype=float).ravel()
        yaw_given = self.yaw_given
        g_tan = c.g * math.tan(self.op.roll)  # real_part_at's steady-turn yaw, same rounding

        def kinematic(v: NDArray) -> Kinematic:
            yaw = yaw_given if yaw_given is not None else g_tan / v
            return ARRAY.kinematic(c, s, v, yaw, self.sx, self.sy, self.te)

        kin = kinematic(v)
        with np.errstate(invalid="ignore"):
            rolling = kin.v_r > 0.0  # _check_rolling's test (NaN fails it too)
        rows = None
        if not rolling.all():
            # rare (a given yaw rate at low speed): only the rolling speeds, so no v_r <= 0
            # (at v_r = 0, infinite entries) reaches the eigen solver
            rows = np.flatnonzero(rolling)
            if rows.size == 0:
                return v, rows, None
            kin = kinematic(v[rows])
        n = v.size if rows is None else rows.size
        return v, rows, _state_matrices(c.J_alpha, c.J_why, s.J_phi, c, s, kin, n)

    # what the lazy report is built from
    def mode_set(self) -> ModeSet:
        """The labelled modes as :class:`~.modes.ModeSet`."""
        modes = {name: Mode(name, lam, np.array(shape, dtype=complex))
                 for name, (lam, shape, _) in zip(MODE_NAMES, self.modes, strict=True)}
        return ModeSet(eigenvalues=self.eigenvalues_re + 1j * self.eigenvalues_im, **modes)

    def equilibrium(self) -> Equilibrium:
        """The :class:`~.equilibrium.Equilibrium` (preloads and all)."""
        c, s, k, te, op = self.c, self.s, self.kin, self.te, self.op
        res0, res2 = _residual(c, s, te, op.brake_moment)
        delta = self.delta
        l_fc = s.l_tc - delta * c.rpc * (self.alpha0 + math.asin(s.sin_psi)) - s.stretch
        inputs = SteadyInputs(
            V_fx=op.speed, V_fy=k.v_fy, Omega_fz=k.yaw_rate, omega_s=k.omega, z_f=s.z_f,
            delta=delta, l_fc=l_fc, alpha_s0=self.alpha0 - res0 / c.k_s,
            phi_f0=op.roll - res2 / c.k_f, M_brake=op.brake_moment)
        consistency: dict[str, float] = {}
        if op.wheel_speed is not None:
            consistency["wheel_speed"] = op.wheel_speed / k.omega - 1.0
        if op.lateral_speed is not None:
            consistency["lateral_speed"] = (op.lateral_speed - k.v_fy) / op.speed
        return Equilibrium(
            op=op, alpha0=self.alpha0, phi0=op.roll, inputs=inputs, sigma_x0=self.sx,
            sigma_y0=self.sy, omega0=k.omega, z0=self.z0, R_c0=self.r_c0, R_R0=self.r_r0,
            L_R0=s.L_R, psi0=math.asin(s.sin_psi), chain_stretch=s.stretch,
            gradients=TyreGradients(
                c_sx_x=te.c_sx_x, c_sy_x=te.c_sy_x, c_fz_x=te.c_fz_x, c_phi_x=te.c_phi_x,
                c_sx_y=te.c_sx_y, c_sy_y=te.c_sy_y, c_fz_y=te.c_fz_y, c_phi_y=te.c_phi_y),
            consistency=consistency,
        )

    def linear(self) -> LinearModel:
        """The :class:`~.linear.LinearModel`, by source as the reference keeps it."""
        c, s, k = self.c, self.s, self.kin
        a = np.array

        def kmat(e00: float = 0.0, e01: float = 0.0, e02: float = 0.0, e10: float = 0.0,
                 e11: float = 0.0, e12: float = 0.0, e20: float = 0.0, e21: float = 0.0,
                 e22: float = 0.0) -> NDArray:
            return a([[e00, e01, e02], [e10, e11, e12], [e20, e21, e22]], dtype=float)

        stiffness = {
            "suspension": kmat(e00=c.k_s, e22=c.k_f),
            "gravity": kmat(e00=s.grav00, e02=s.grav02, e20=s.grav20, e22=s.grav22),
            "normal": kmat(e00=s.norm00, e02=s.norm02, e20=s.norm20, e22=s.norm22),
            "normal_stationary": kmat(e00=s.nstat00, e02=s.nstat02, e20=s.nstat20,
                                      e22=s.nstat22),
            "chain": kmat(e00=s.chain00, e01=s.chain01, e10=s.chain10, e11=s.chain11),
            "tangential": kmat(e00=k.tan00, e02=k.tan02, e10=k.tan10, e12=k.tan12,
                               e20=k.tan20, e22=k.tan22),
            "tangential_stationary": kmat(e00=s.tstat00, e02=s.tstat02, e10=s.tstat10,
                                          e12=s.tstat12),
        }
        damping = {
            "suspension": kmat(e00=c.c_s, e22=c.c_f),
            "tangential": kmat(k.ctan00, k.ctan01, k.ctan02, k.ctan10, k.ctan11, k.ctan12,
                               k.ctan20, k.ctan21, k.ctan22),
            "gyro": kmat(e12=k.gyro12),
        }
        fz_row = (-c.k_z * s.dz_a, 0.0, -c.k_z * s.dz_p, 0.0, 0.0, 0.0)
        return LinearModel(
            M=np.diag([c.J_alpha, c.J_why, s.J_phi]),
            C=sum(damping.values(), start=np.zeros((3, 3))),
            K=sum(stiffness.values(), start=np.zeros((3, 3))),
            stiffness=stiffness, damping=damping,
            force_rows={"fx": a(k.dfx, dtype=float), "fy": a(k.dfy, dtype=float),
                        "fz": a(fz_row, dtype=float)},
        )


def _residual(c: Any, s: Static, te: TyreEvaluation, brake: float) -> tuple[float, float]:
    """Eqs (1) and (3) at rest with the springs at their preload angles: what they balance."""
    l_sa, sa, ca, sp, cp = c.l_sa, s.sa, s.ca, s.sp, s.cp
    res0 = (l_sa * ca * cp * c.m_a * c.g - l_sa * s.sin_psi * c.k_c * s.stretch
            + l_sa * ca * cp * s.fz0 + l_sa * sa * te.fx - l_sa * ca * sp * te.fy - brake)
    res2 = (-sp * (c.h_f * c.m_t + l_sa * sa * c.m_a) * c.g - s.L_R * sp * s.fz0
            - s.z_f * te.fy)
    return res0, res2


def _plainly_valid(op: OperatingPoint) -> bool:
    """OperatingPoint.validate's checks, true when it would pass (it says why otherwise)."""
    isfinite = math.isfinite
    sa, yaw, vy, ws = op.swingarm_angle, op.yaw_rate, op.lateral_speed, op.wheel_speed
    return (0.0 < op.speed < math.inf and abs(op.roll) < _MAX_ROLL and -math.inf < op.fz < 0.0
            and isfinite(op.fx) and isfinite(op.fy) and isfinite(op.brake_moment)
            and (sa is None or abs(sa) < _HALF_PI) and (yaw is None or isfinite(yaw))
            and (vy is None or isfinite(vy)) and (ws is None or 0.0 < ws < math.inf))


def _check_rolling(kin: Kinematic, speed: float, yaw: float, s: Static, sx: float) -> None:
    if not kin.v_r > 0.0:
        v_cx0 = speed + yaw * s.L_R * s.sp
        raise EquilibriumError(f"equilibrium: rolling speed {kin.v_r:.4g} m/s is not positive "
                               f"(contact point speed {v_cx0:.4g} m/s, slip {sx:.4g})")


class FastReport(PointReport):
    """The :class:`PointReport` of a :class:`FastPoint`, each part built on first use.

    Behaves as a ``PointReport`` (the same attributes, ``stable``, ``to_dict``); it is
    built from its point, so ``dataclasses.replace`` does not apply to it.
    """

    def __init__(self, point: FastPoint) -> None:
        object.__setattr__(self, "_point", point)
        object.__setattr__(self, "_parts", {})

    def _part(self, name: str) -> Any:
        parts: dict[str, Any] = self.__dict__["_parts"]
        if name not in parts:
            parts[name] = getattr(self.__dict__["_point"], _BUILDERS[name])()
        return parts[name]

    @property  # type: ignore[override]
    def equilibrium(self) -> Equilibrium:
        """The equilibrium."""
        return self._part("equilibrium")  # type: ignore[no-any-return]

    @property  # type: ignore[override]
    def linear(self) -> LinearModel:
        """The linear model."""
        return self._part("linear")  # type: ignore[no-any-return]

    @property  # type: ignore[override]
    def modes(self) -> ModeSet:
        """The labelled modes."""
        return self._part("modes")  # type: ignore[no-any-return]

    def __repr__(self) -> str:
        return f"FastReport(op={self.__dict__['_point'].op!r})"


_BUILDERS = {"equilibrium": "equilibrium", "linear": "linear", "modes": "mode_set"}


class FastModel:
    """The fast path for one parameter set.

    Parameters
    ----------
    p
        The parameter set (its constants are computed once here).
    """

    def __init__(self, p: MotorcycleParameters) -> None:
        self.params = p
        self._values = parameter_values(p)
        self._known = frozenset(p.scalar_names())
        self.c = constants(p, self._values)
        # the risk's perturbed parameter sets: the same two per uncertain parameter at every
        # refresh (they depend on the parameters alone), so built once
        self._perturbed_constants: dict[tuple[str, float], Any] = {}

    def analyse(
        self, op: OperatingPoint, previous: FastPoint | ModeSet | None = None,
    ) -> FastPoint:
        """Analyse one operating point, as :func:`~.analysis.analyse` does.

        ``previous`` makes the labels follow its modes (tracking); a :class:`FastPoint` of
        the same parameter set also warm-starts the tyre inverse.

        Raises
        ------
        OperatingPointError, EquilibriumError
            As :func:`~.equilibrium.solve_equilibrium`.
        numpy.linalg.LinAlgError
            The eigenvalue solver failed.
        """
        warm = None
        labels: _Modes | None = None
        if isinstance(previous, FastPoint):
            labels = previous.modes
            warm = Warm(previous.op.fz, previous.op.roll, previous.sx, previous.sy, previous.te,
                        previous.correction)
        elif previous is not None:
            labels = tuple(
                (m.eigenvalue, tuple(complex(x) for x in m.eigenvector),
                 float(np.sum(np.abs(m.eigenvector) ** 2)))
                for m in previous)  # type: ignore[misc]
        return self._solve(op, self.c, warm, labels)

    def _solve(self, op: OperatingPoint, c: Any,
               warm: Warm | None, labels: _Modes | None) -> FastPoint:
        """The equilibrium (solve_equilibrium), linear model and labelled modes."""
        parts = self._linear(op, c, warm, None)
        s = parts.s
        wr, wi, vr = _eigen(_state_matrix(c.J_alpha, c.J_why, s.J_phi, c, s, parts.kin))
        modes = _label(*_candidates(wr, wi, vr, parts.scale), labels)
        return FastPoint(self, c, op, parts, wr, wi, modes)

    def _linear(self, op: OperatingPoint, c: Any,
                warm: Warm | None,
                slips: tuple[float, float, TyreEvaluation, tuple[float, float]] | None,
                validated: bool = False) -> _Parts:
        """The equilibrium and the linear model's parts (solve_equilibrium, linearise)."""
        if not (validated or _plainly_valid(op)):
            op.validate()  # raises, naming the field
        phi = op.roll
        z0 = geometry.deflection(op.fz, c)
        if op.swingarm_angle is None:
            z_f = geometry.roll_joint_height(phi, c, math)
            alpha0 = geometry.swingarm_angle_from_load(op.fz, phi, z_f, c)
        else:
            alpha0 = op.swingarm_angle
            z_f = geometry.roll_joint_height_at(alpha0, phi, z0, c, math)
        if slips is None:
            try:
                slips = _inverse(c, op.fx, op.fy, op.fz, phi, warm)
            except ModelError as err:  # the reference's TyreInverseError
                raise EquilibriumError(f"equilibrium: {err}") from err
        sx, sy, te, correction = slips
        yaw_given = op.yaw_rate
        yaw = yaw_given if yaw_given is not None else c.g * math.tan(phi) / op.speed
        r_c0 = geometry.loaded_radius(z0, phi, c, math)
        r_r0 = geometry.rolling_radius(z0, phi, c, math)
        drive_moment = r_c0 * op.fx + op.brake_moment
        delta = geometry.chain_branch(drive_moment)
        stretch = geometry.chain_stretch(drive_moment, delta, c)
        s = _K.static(c, alpha0, phi, z_f, delta, stretch, te)
        kin = _K.kinematic(c, s, op.speed, yaw, sx, sy, te)
        _check_rolling(kin, op.speed, yaw, s, sx)
        if c.k_f == 0.0 and abs(_residual(c, s, te, op.brake_moment)[1]) > 1e-9:
            raise EquilibriumError("equilibrium: the roll moment does not balance and k_f = 0 "
                                   "leaves nothing to balance it")
        # eq (15)'s lengths: l_a, R_R0, l_f
        return _Parts(alpha0, z0, sx, sy, te, r_c0, r_r0, delta, s, kin, yaw_given,
                      (c.l_sa * s.ca, r_r0, s.L_R * s.cp), correction)

    # -- critical speed --------------------------------------------------------------------

    def critical_speed(
        self, point: FastPoint | OperatingPoint,
        speed_range: tuple[float, float] = DEFAULT_SPEED_RANGE, guess: float | None = None,
    ) -> CriticalSpeed:
        """:func:`~.critical_speed.critical_speed` of a point (see :func:`critical_speed`)."""
        return self.warm_critical_speed(point, speed_range, guess)[0]

    def warm_critical_speed(
        self, point: FastPoint | OperatingPoint,
        speed_range: tuple[float, float] = DEFAULT_SPEED_RANGE, guess: float | None = None,
        slope: float | None = None, *, stable_before: bool = False,
    ) -> tuple[CriticalSpeed, float | None]:
        """The critical speed, warm-started from last cycle's root and slope, and the slope.

        ``guess`` is last cycle's critical speed, ``slope`` the driveline real part's speed
        derivative there (what this returns, for the next cycle; None when the search did
        not measure it). ``stable_before``: last cycle's search found the driveline stable
        throughout, so the full search first tries the clearly-stable shortcut
        (:meth:`FastPoint.clearly_stable_at`; the answer is the same either way, only
        cheaper where it holds and dearer by one eigvals pass where it does not).
        """
        lo, hi = speed_range
        if not 0.0 < lo < hi:
            raise ValueError(f"speed range must satisfy 0 < low < high, got {speed_range!r}")
        grid: Callable[[NDArray], NDArray | None] | None = None
        solved: FastPoint | None = None
        if isinstance(point, FastPoint):
            op, solved = point.op, point
        else:
            op = point
            try:
                solved = self._solve(op, self.c, None, None)
            except ModelError as err:
                f = _failing(err)  # every speed fails, as the reference finds
        if solved is not None:
            f = solved.real_part_at
            grid = solved.real_parts_unless_stable if stable_before else solved.real_parts_at
        if guess is not None and lo < guess < hi:
            warm = _warm_crossing(f, guess, lo, hi, slope)
            if warm is not None:
                return CriticalSpeed(Crossing.FOUND, warm[0], speed_range, op.speed), warm[1]
        return _full_search(f, speed_range, op.speed, grid), None

    # -- the risk's standard deviation -----------------------------------------------------

    def real_part_sd(
        self, point: FastPoint, rel_step: float = DEFAULT_RELATIVE_STEP,
    ) -> float:
        """The driveline real part's first-order sd (risk.chatter_risk's ``real_part_sd``).

        Eq (25) on central differences of the state matrix with the equilibrium re-solved for
        each uncertain parameter (``p.sd``), as ``sensitivity.driveline_sensitivity`` does;
        the driveline is ``point``'s (its labels).

        Raises
        ------
        ParameterError
            A standard deviation is negative, non-finite or names an unknown parameter.
        ModelError
            The point cannot be analysed with a parameter changed, or the driveline
            eigenvalue is defective.
        """
        p = self.params
        known = self._known
        for name, sd in p.sd.items():
            if name not in known:
                raise ParameterError(f"risk: standard deviation for unknown parameter "
                                     f"'{name}'")
            if not (math.isfinite(sd) and sd >= 0.0):
                raise ParameterError(f"risk: standard deviation of '{name}' must be finite "
                                     f"and >= 0, got {sd!r}")
        uncertain = [(n, float(sd)) for n, sd in p.sd.items() if sd > 0.0]
        if not uncertain:
            return 0.0
        # right and left eigenvectors of the driveline eigenvalue (sensitivity.py)
        wr, wi, vl, vr, info = _dgeev(point.state_matrix(), overwrite_a=1)
        if info != 0:
            raise np.linalg.LinAlgError("Eigenvalues did not converge")
        values = wr + 1j * wi
        i = int(np.argmin(np.abs(values - point.driveline)))
        x, y = _vector(vr, wi, i), np.conj(_vector(vl, wi, i))
        yx = complex(y @ x)
        if abs(yx) < _MIN_EIGENVECTOR_PRODUCT * np.linalg.norm(x) * np.linalg.norm(y):
            raise ModelError(f"sensitivity: eigenvalue {values[i]:.6g} is (nearly) defective "
                             f"(y^T x = {yx:.3g}); eq (25) does not apply")
        slopes = []
        for name, sd in uncertain:
            tau = p.value(name)
            h = rel_step * (abs(tau) if tau != 0.0 else sd)
            slopes.append((self._perturbed(point, name, tau + h)
                           - self._perturbed(point, name, tau - h)) / (2.0 * h))
        # eq (25) for every parameter at once: y^T dA/dtau x / y^T x
        d_lambda = (np.stack(slopes) @ x) @ y / yx
        terms = d_lambda.real * np.array([sd for _, sd in uncertain])
        return math.sqrt(math.fsum((terms * terms).tolist()))

    def _perturbed(self, point: FastPoint, name: str, value: float) -> NDArray:
        """The state matrix at ``point.op`` with one parameter set to ``value``."""
        p = self.params
        op = point.op
        c = self._perturbed_constants.get((name, value))
        if c is None:
            if name.startswith("tyre."):
                tyre = dataclasses.replace(p.tyre, **{name[5:]: value})
                c = constants(p, self._values, tyre)
            else:
                c = constants(p, {**self._values, name: value})
            self._perturbed_constants[name, value] = c
        if name.startswith("tyre."):
            try:
                slips = _inverse(c, op.fx, op.fy, op.fz, op.roll,
                                 Warm(op.fz, op.roll, point.sx, point.sy, point.te))
            except ModelError as err:
                raise EquilibriumError(f"equilibrium: {err}") from err
        else:
            # the slips, and the tyre there, do not depend on the other parameters
            slips = (point.sx, point.sy, point.te, (0.0, 0.0))
        parts = self._linear(op, c, None, slips, validated=True)
        s = parts.s
        return _state_matrix(c.J_alpha, c.J_why, s.J_phi, c, s, parts.kin)


def _vector(v: NDArray, wi: NDArray, i: int) -> NDArray:
    """Eigenvector ``i`` from dgeev's real packing of complex pairs."""
    if wi[i] > 0.0:
        return v[:, i] + 1j * v[:, i + 1]
    if wi[i] < 0.0:
        return v[:, i - 1] - 1j * v[:, i]
    return v[:, i].astype(complex)


def _failing(err: ModelError) -> Callable[[float], float]:
    def f(_speed: float) -> float:
        raise err
    return f


def _warm_crossing(f: Callable[[float], float], guess: float, lo: float, hi: float,
                   slope: float | None = None) -> tuple[float, float | None] | None:
    """The crossing near ``guess`` and the real part's slope there, or None.

    A secant from last cycle's root, its first step a Newton step on last cycle's slope
    (``slope``, dRe/dV) when there is one; it must stay inside guess +- 2 m/s with a rising
    real part (stable below, unstable above): two or three evaluations. If it does not
    converge there, the bracket +- 2 m/s is tried, as critical_speed.py always did.
    """
    a, b = max(lo, guess - _WARM_BRACKET), min(hi, guess + _WARM_BRACKET)
    try:
        x0, f0 = guess, f(guess)
        if f0 == 0.0:
            return guess, slope
        step = -f0 / slope if slope is not None and slope > 0.0 else math.nan
        if not 1e-9 < abs(step) < _WARM_BRACKET:
            step = _SECANT_STEP if f0 < 0.0 else -_SECANT_STEP
        x1 = guess + step
        f1 = f(x1)
        for _ in range(8):
            if f1 == f0:
                break
            slope = (f1 - f0) / (x1 - x0)
            if not slope > 0.0:
                break
            x2 = x1 - f1 / slope
            if not a < x2 < b:
                break
            if abs(x2 - x1) < _SECANT_TOL:
                return x2, slope
            x0, f0, x1, f1 = x1, f1, x2, f(x2)
    except ModelError:
        pass
    try:
        f_a, f_b = f(a), f(b)
    except ModelError:
        return None
    if not f_a < 0.0 <= f_b:
        return None
    return float(brentq(f, a, b, xtol=_BRENT_XTOL)), None


@functools.lru_cache(maxsize=8)
def _samples(lo: float, hi: float) -> NDArray:
    """The full search's speeds over a range (read-only: one array for every search)."""
    speeds = np.linspace(lo, hi, _SAMPLES)
    speeds.flags.writeable = False
    return speeds


def _full_search(f: Callable[[float], float], speed_range: tuple[float, float],
                 current_speed: float,
                 grid: Callable[[NDArray], NDArray | None] | None = None) -> CriticalSpeed:
    """critical_speed.py's bracketed search over the range, on the fast evaluation.

    The real part at ``_SAMPLES`` speeds over the range, the speeds that cannot be solved
    skipped; the first stable-to-unstable sign change between solved samples (else the
    first unstable-to-stable one) refined by Brent's method on the scalar ``f``.

    ``grid`` (:meth:`FastPoint.real_parts_unless_stable`) takes the samples in one
    vectorised call, NaN marking the unsolved speeds, or says every mode is clearly stable
    at every one (None: stable throughout, what the labelled samples would say); without it
    ``f`` takes them one by one, skipping the speeds where it raises ModelError (the search
    as it always was, kept for the point that cannot be solved at all and as the tests'
    reference).
    """
    speeds = _samples(*speed_range)
    real: list[float] = []
    solved: list[float] = []
    if grid is None:
        for v in speeds.tolist():
            try:
                real.append(f(v))
                solved.append(v)
            except ModelError:
                continue
    else:
        values = grid(speeds)
        if values is None:
            return CriticalSpeed(Crossing.STABLE_THROUGHOUT, None, speed_range, current_speed)
        ok = ~np.isnan(values)
        real, solved = values[ok].tolist(), speeds[ok].tolist()
    changes = [i for i in range(1, len(real)) if (real[i - 1] < 0.0) != (real[i] < 0.0)]
    if changes:
        rising = [i for i in changes if real[i - 1] < 0.0]
        i = rising[0] if rising else changes[0]
        try:
            root = float(brentq(f, solved[i - 1], solved[i], xtol=_BRENT_XTOL))
        except ValueError:
            if grid is None:
                raise
            # brentq re-evaluates the ends with f: their signs disagree with the grid's (a
            # sample within rounding of zero), so the one-by-one search decides, as before
            return _full_search(f, speed_range, current_speed)
        return CriticalSpeed(Crossing.FOUND if rising else Crossing.UNSTABLE_BELOW, root,
                             speed_range, current_speed)
    crossing = (Crossing.UNSTABLE_THROUGHOUT if real and all(r >= 0.0 for r in real)
                else Crossing.STABLE_THROUGHOUT)
    return CriticalSpeed(crossing, None, speed_range, current_speed)


# ---------------------------------------------------------------------------------------------
# Module-level conveniences
# ---------------------------------------------------------------------------------------------


def analyse(op: OperatingPoint, p: MotorcycleParameters,
            previous: FastPoint | ModeSet | None = None) -> FastReport:
    """:func:`~.analysis.analyse` on the fast path (the same numbers, to rounding)."""
    return FastModel(p).analyse(op, previous).report


def critical_speed(
    op: OperatingPoint, p: MotorcycleParameters,
    speed_range: tuple[float, float] = DEFAULT_SPEED_RANGE, guess: float | None = None,
) -> CriticalSpeed:
    """:func:`~.critical_speed.critical_speed` on the fast path.

    The same search: the real part sampled at 30 speeds over the range, the first stable-to-
    unstable sign change refined by Brent's method (to 1e-6 m/s), or, with ``guess``, a
    secant from it inside guess +- 2 m/s first.
    """
    return FastModel(p).critical_speed(op, speed_range, guess)

