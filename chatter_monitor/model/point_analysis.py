"""One operating point to labelled modes in tens of microseconds, on Python floats.

Operating point -> equilibrium -> linear model -> eigenvalues -> mode labels, for the node's
cycle and for :func:`~.analysis.analyse`:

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

The full :class:`PointReport` (equilibrium, linear model by source, mode set) is built only
when asked for (:attr:`AnalysedPoint.report`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from chatter_monitor.model.equilibrium import (
    Equilibrium,
    PointEquilibrium,
    Slips,
    check_rolling,
    equilibrium_record,
    inconsistent_measurements,
    solve_point,
)
from chatter_monitor.model.linearisation import (
    LINEAR_ON_ARRAYS,
    LINEAR_ON_FLOATS,
    Constants,
    Kinematic,
    LinearModel,
    constants,
    linear_model,
    parameter_values,
    point_state_matrix,
    stacked_state_matrices,
)
from chatter_monitor.model.modes import (
    DOF_NAMES,
    MODE_NAMES,
    LabelledModes,
    ModeSet,
    driveline_real_parts_by_dominance,
    eigen_decomposition,
    label_modes,
    labels_of,
    mode_candidates,
    mode_set,
)
from chatter_monitor.model.tyre_inverse import Warm

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from chatter_monitor.model.operating_point import OperatingPoint
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = [
    "CLEARLY_STABLE",
    "AnalysedPoint",
    "LazyPointReport",
    "PointModel",
    "PointReport",
    "clearly_stable",
]

CLEARLY_STABLE = 1e-6
"""The full search's shortcut (AnalysedPoint.clearly_stable_at): how far left of the
imaginary axis, relative to the largest eigenvalue, every eigenvalue must lie."""


@dataclass(frozen=True)
class PointReport:
    """Everything the model says about one operating point."""

    equilibrium: Equilibrium
    linear: LinearModel
    modes: ModeSet

    @property
    def stable(self) -> bool:
        """All modes decay (eigenvalues of the 6x6 system in the left half-plane)."""
        return self.modes.stable

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (SI units; angles in rad)."""
        eq = self.equilibrium
        modes = {}
        for name in MODE_NAMES:
            mode = self.modes.by_name(name)
            modes[name] = {
                "frequency_hz": mode.frequency_hz,
                "damping_ratio": mode.damping_ratio,
                "real_part": mode.real_part,
                "eigenvalue": [mode.eigenvalue.real, mode.eigenvalue.imag],
                "eigenvector": {d: mode.magnitudes[d] for d in DOF_NAMES},
            }
        g = eq.gradients
        return {
            "stable": self.stable,
            "modes": modes,
            "operating_point": dict(vars(eq.op)),
            "equilibrium": {
                "swingarm_angle": eq.alpha0,
                "roll_joint_height": eq.inputs.z_f,
                "sigma_x": eq.sigma_x0,
                "sigma_y": eq.sigma_y0,
                "wheel_speed": eq.omega0,
                "lateral_speed": eq.inputs.V_fy,
                "yaw_rate": eq.inputs.Omega_fz,
                "chain_stretch": eq.chain_stretch,
                "chain_angle": eq.psi0,
                "chain_branch": "braking" if eq.inputs.delta > 0 else "drive",
                "loaded_radius": eq.R_c0,
                "rolling_radius": eq.R_R0,
                "tyre_gradients": {k: getattr(g, k) for k in (
                    "c_sx_x", "c_sy_x", "c_fz_x", "c_phi_x",
                    "c_sx_y", "c_sy_y", "c_fz_y", "c_phi_y")},
            },
            "warnings": [
                f"measured {k} differs from the one the tyre forces imply by {v:+.1%}"
                for k, v in inconsistent_measurements(eq).items()
            ],
        }


class AnalysedPoint:
    """One analysed operating point: the numbers, and the full report on demand."""

    __slots__ = (
        "_report", "alpha0", "c", "correction", "delta", "eigenvalues_im", "eigenvalues_re", "kin",
        "model", "modes", "op", "parts", "r_c0", "r_r0", "s", "scale", "sx", "sy", "te",
        "yaw_given", "z0",
    )

    def __init__(self, model: PointModel, c: Any, op: OperatingPoint, parts: PointEquilibrium,
                 wr: NDArray, wi: NDArray, modes: LabelledModes) -> None:
        self.model, self.c, self.op, self.parts = model, c, op, parts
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
        linear model is re-evaluated; the modes are labelled afresh, as
        :func:`~.critical_speed.driveline_real_part` does.

        Raises
        ------
        EquilibriumError
            The rolling speed is not positive at this speed.
        """
        c, s = self.c, self.s
        yaw = self.yaw_given if self.yaw_given is not None else (
            c.g * math.tan(self.op.roll) / speed)
        kin = LINEAR_ON_FLOATS.kinematic(c, s, speed, yaw, self.sx, self.sy, self.te)
        check_rolling(kin, speed, yaw, s, self.sx)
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
        ``CLEARLY_STABLE`` of its matrix's largest, the driveline is stable at each of them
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
        return mode_set(self.eigenvalues_re, self.eigenvalues_im, self.modes)

    def equilibrium(self) -> Equilibrium:
        """The :class:`~.equilibrium.Equilibrium` (preloads and all)."""
        return equilibrium_record(self.c, self.op, self.parts)

    def linear(self) -> LinearModel:
        """The :class:`~.linearisation.LinearModel`, by source."""
        return linear_model(self.c, self.s, self.kin)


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
            labels = labels_of(previous)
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

    def linear_parts(self, op: OperatingPoint, c: Constants, warm: Warm | None,
                     slips: Slips | None, validated: bool = False) -> PointEquilibrium:
        """The equilibrium and the linear model's parts (:func:`~.equilibrium.solve_point`)."""
        return solve_point(op, c, warm, slips, validated)


def _clearly_stable(matrices: NDArray | None) -> bool:
    """Every eigenvalue of each stacked matrix left of the axis by a margin.

    The margin is ``CLEARLY_STABLE`` of the matrix's largest eigenvalue
    (AnalysedPoint.clearly_stable_at); False for no matrices or a non-finite one.
    """
    if matrices is None:
        return False
    try:
        w = np.linalg.eigvals(matrices)
    except np.linalg.LinAlgError:
        return False  # real_parts_at raises it
    return bool(clearly_stable(w).all())


def clearly_stable(eigenvalues: NDArray) -> NDArray:
    """Per stacked matrix ((m, 6) eigenvalues): every one left of the axis by the margin.

    The shortcut's test (AnalysedPoint.clearly_stable_at), for one point's speed grid and
    for the array search's (:func:`~.analysis.driveline_real_parts`) alike.
    """
    return eigenvalues.real.max(axis=1) < -CLEARLY_STABLE * np.abs(eigenvalues).max(axis=1)
