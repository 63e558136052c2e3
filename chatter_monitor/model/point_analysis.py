"""One operating point to labelled modes in tens of microseconds: the node's cycle.

The analysis of :func:`chatter_monitor.model.analysis.analyse` (operating point ->
equilibrium -> linear model -> eigenvalues -> mode labels) on Python floats:

- the equilibrium from the geometry of :mod:`.geometry` bound to :mod:`math`, the tyre
  inverse warm-started from the previous cycle's slips
  (:func:`~.tyre_inverse.warm_inverse_slips`);
- the linear model from the closed forms of :mod:`.linearisation`, written straight into
  the 6x6 state matrix;
- one LAPACK ``dgeev`` call (eigenvalues and right eigenvectors) and the labels of
  :func:`~.modes.label_modes`, which need no assignment solver when the choice is clear;
- the driveline real part at other speeds re-evaluating only the speed-dependent part, one
  speed (:meth:`AnalysedPoint.real_part_at`) or many in one vectorised pass
  (:meth:`AnalysedPoint.real_parts_at`), for the critical speed of :mod:`.critical_speed`.

The full :class:`~chatter_monitor.model.analysis.PointReport` (equilibrium, linear model by
source, mode set) is built only when asked for (:attr:`AnalysedPoint.report`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from chatter_monitor.model import geometry
from chatter_monitor.model.analysis import PointReport
from chatter_monitor.model.equations import SteadyInputs
from chatter_monitor.model.equilibrium import Equilibrium, rest_residuals
from chatter_monitor.model.errors import EquilibriumError, ModelError
from chatter_monitor.model.linearisation import (
    LINEAR_ON_ARRAYS,
    LINEAR_ON_FLOATS,
    Kinematic,
    LinearModel,
    Static,
    constants,
    linear_model,
    parameter_values,
    point_state_matrix,
    stacked_state_matrices,
)
from chatter_monitor.model.modes import (
    MODE_NAMES,
    LabelledModes,
    Mode,
    ModeSet,
    driveline_real_parts_by_dominance,
    eigen_decomposition,
    label_modes,
    mode_candidates,
)
from chatter_monitor.model.operating_point import is_valid
from chatter_monitor.model.tyre import TyreEvaluation, TyreGradients
from chatter_monitor.model.tyre_inverse import Warm, warm_inverse_slips

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = ["AnalysedPoint", "LazyPointReport", "PointModel"]

# the full search's shortcut (AnalysedPoint.clearly_stable_at): how far left of the imaginary
# axis, relative to the largest eigenvalue, every eigenvalue must lie
_CLEARLY_STABLE = 1e-6


class _Parts(NamedTuple):
    """The equilibrium and linear model of a point, as AnalysedPoint keeps them."""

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


class AnalysedPoint:
    """One analysed operating point: the numbers, and the full report on demand."""

    __slots__ = (
        "_report", "alpha0", "c", "correction", "delta", "eigenvalues_im", "eigenvalues_re", "kin",
        "model", "modes", "op", "r_c0", "r_r0", "s", "scale", "sx", "sy", "te", "yaw_given",
        "z0",
    )

    def __init__(self, model: PointModel, c: Any, op: OperatingPoint, parts: _Parts,
                 wr: NDArray, wi: NDArray, modes: LabelledModes) -> None:
        self.model, self.c, self.op = model, c, op
        (self.alpha0, self.z0, self.sx, self.sy, self.te, self.r_c0, self.r_r0, self.delta,
         self.s, self.kin, self.yaw_given, self.scale, self.correction) = parts
        self.eigenvalues_re, self.eigenvalues_im, self.modes = wr, wi, modes
        self._report: LazyPointReport | None = None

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
        return abs(self.modes[2][0].imag) / (2.0 * math.pi)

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
    def report(self) -> LazyPointReport:
        """The :class:`PointReport` of this point (built on first use)."""
        if self._report is None:
            self._report = LazyPointReport(self)
        return self._report

    def state_matrix(self) -> NDArray:
        """The 6x6 state matrix (a new array)."""
        c, s = self.c, self.s
        return point_state_matrix(c.J_alpha, c.J_why, s.J_phi, c, s, self.kin)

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
        kin = LINEAR_ON_FLOATS.kinematic(c, s, speed, yaw, self.sx, self.sy, self.te)
        _check_rolling(kin, speed, yaw, s, self.sx)
        wr, wi, vr = eigen_decomposition(point_state_matrix(c.J_alpha, c.J_why, s.J_phi, c, s, kin))
        return label_modes(*mode_candidates(wr, wi, vr, self.scale), None)[2][0].real

    def real_parts_at(self, speeds: NDArray) -> NDArray:
        """:meth:`real_part_at` at many speeds at once; NaN where that one raises.

        The critical speed's full search samples 30 speeds of one point, and one by one
        each costs more in Python (the kinematic part, the matrix, dgeev's wrapper, the
        labels) than in LAPACK. Here the kinematic part is evaluated on the speed array
        (plain arithmetic, elementwise: every state matrix is the scalar path's to the bit),
        the matrices go to one stacked ``numpy.linalg.eig`` call (dgeev with right vectors,
        as :func:`~.modes.eigen_decomposition`) and the labels are read on arrays by the same
        dominance rule (:func:`~.modes.driveline_real_parts_by_dominance`); a speed whose
        labels it cannot settle to rounding is redone by :meth:`real_part_at`.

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
        real, unsure = driveline_real_parts_by_dominance(w, vectors, self.scale)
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
            return LINEAR_ON_ARRAYS.kinematic(c, s, v, yaw, self.sx, self.sy, self.te)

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
        return v, rows, stacked_state_matrices(c.J_alpha, c.J_why, s.J_phi, c, s, kin, n)

    # what the lazy report is built from
    def mode_set(self) -> ModeSet:
        """The labelled modes as :class:`~.modes.ModeSet`."""
        modes = {name: Mode(name, lam, np.array(shape, dtype=complex))
                 for name, (lam, shape, _) in zip(MODE_NAMES, self.modes, strict=True)}
        return ModeSet(eigenvalues=self.eigenvalues_re + 1j * self.eigenvalues_im, **modes)

    def equilibrium(self) -> Equilibrium:
        """The :class:`~.equilibrium.Equilibrium` (preloads and all)."""
        c, s, k, te, op = self.c, self.s, self.kin, self.te, self.op
        res0, res2 = rest_residuals(c, s, te, op.brake_moment)
        delta = self.delta
        l_fc = geometry.chain_length(self.alpha0, 0.0, delta, c, math) - s.stretch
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
        """The :class:`~.linearisation.LinearModel`, by source."""
        return linear_model(self.c, self.s, self.kin)


def _check_rolling(kin: Kinematic, speed: float, yaw: float, s: Static, sx: float) -> None:
    if not kin.v_r > 0.0:
        v_cx0 = speed + yaw * s.L_R * s.sp
        raise EquilibriumError(f"equilibrium: rolling speed {kin.v_r:.4g} m/s is not positive "
                               f"(contact point speed {v_cx0:.4g} m/s, slip {sx:.4g})")


class LazyPointReport(PointReport):
    """The :class:`PointReport` of a :class:`AnalysedPoint`, each part built on first use.

    Behaves as a ``PointReport`` (the same attributes, ``stable``, ``to_dict``); it is
    built from its point, so ``dataclasses.replace`` does not apply to it.
    """

    def __init__(self, point: AnalysedPoint) -> None:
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
        return f"LazyPointReport(op={self.__dict__['_point'].op!r})"


_BUILDERS = {"equilibrium": "equilibrium", "linear": "linear", "modes": "mode_set"}


class PointModel:
    """The analysis of single operating points for one parameter set.

    Parameters
    ----------
    p
        The parameter set (its constants are computed once here).
    """

    def __init__(self, p: MotorcycleParameters) -> None:
        self.params = p
        self.values = parameter_values(p)
        self.known_names = frozenset(p.scalar_names())
        self.c = constants(p, self.values)
        # the risk's perturbed parameter sets: the same two per uncertain parameter at every
        # refresh (they depend on the parameters alone), so built once
        self.perturbed_constants: dict[tuple[str, float], Any] = {}

    def analyse(
        self, op: OperatingPoint, previous: AnalysedPoint | ModeSet | None = None,
    ) -> AnalysedPoint:
        """Analyse one operating point, as :func:`~.analysis.analyse` does.

        ``previous`` makes the labels follow its modes (tracking); a :class:`AnalysedPoint` of
        the same parameter set also warm-starts the tyre inverse.

        Raises
        ------
        OperatingPointError, EquilibriumError
            As :func:`~.equilibrium.solve_equilibrium`.
        numpy.linalg.LinAlgError
            The eigenvalue solver failed.
        """
        warm = None
        labels: LabelledModes | None = None
        if isinstance(previous, AnalysedPoint):
            labels = previous.modes
            warm = Warm(previous.op.fz, previous.op.roll, previous.sx, previous.sy, previous.te,
                        previous.correction)
        elif previous is not None:
            labels = tuple(
                (m.eigenvalue, tuple(complex(x) for x in m.eigenvector),
                 float(np.sum(np.abs(m.eigenvector) ** 2)))
                for m in previous)  # type: ignore[misc]
        return self.solve(op, self.c, warm, labels)

    def solve(self, op: OperatingPoint, c: Any,
               warm: Warm | None, labels: LabelledModes | None) -> AnalysedPoint:
        """The equilibrium (solve_equilibrium), linear model and labelled modes."""
        parts = self.linear_parts(op, c, warm, None)
        s = parts.s
        a = point_state_matrix(c.J_alpha, c.J_why, s.J_phi, c, s, parts.kin)
        wr, wi, vr = eigen_decomposition(a)
        modes = label_modes(*mode_candidates(wr, wi, vr, parts.scale), labels)
        return AnalysedPoint(self, c, op, parts, wr, wi, modes)

    def linear_parts(self, op: OperatingPoint, c: Any,
                warm: Warm | None,
                slips: tuple[float, float, TyreEvaluation, tuple[float, float]] | None,
                validated: bool = False) -> _Parts:
        """The equilibrium and the linear model's parts (solve_equilibrium, linearise)."""
        if not (validated or is_valid(op)):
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
                slips = warm_inverse_slips(c.tyre, op.fx, op.fy, op.fz, phi, warm)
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
        s = LINEAR_ON_FLOATS.static(c, alpha0, phi, z_f, delta, stretch, te)
        kin = LINEAR_ON_FLOATS.kinematic(c, s, op.speed, yaw, sx, sy, te)
        _check_rolling(kin, op.speed, yaw, s, sx)
        if c.k_f == 0.0 and abs(rest_residuals(c, s, te, op.brake_moment)[1]) > 1e-9:
            raise EquilibriumError("equilibrium: the roll moment does not balance and k_f = 0 "
                                   "leaves nothing to balance it")
        # eq (15)'s lengths: l_a, R_R0, l_f
        return _Parts(alpha0, z0, sx, sy, te, r_c0, r_r0, delta, s, kin, yaw_given,
                      (c.l_sa * s.ca, r_r0, s.L_R * s.cp), correction)


def _clearly_stable(matrices: NDArray | None) -> bool:
    """Every eigenvalue of each stacked matrix left of the axis by a margin.

    The margin is ``_CLEARLY_STABLE`` of the matrix's largest eigenvalue
    (AnalysedPoint.clearly_stable_at); False for no matrices or a non-finite one.
    """
    if matrices is None:
        return False
    try:
        w = np.linalg.eigvals(matrices)
    except np.linalg.LinAlgError:
        return False  # real_parts_at raises it, as the reference does
    return bool((w.real.max(axis=1) < -_CLEARLY_STABLE * np.abs(w).max(axis=1)).all())
