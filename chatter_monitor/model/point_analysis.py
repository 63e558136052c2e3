"""One operating point to labelled modes in tens of microseconds, on Python floats.

The node's path: the equilibrium with the tyre inverse warm-started from the previous cycle,
the closed forms written straight into the 6x6 state matrix, one LAPACK ``dgeev`` and the
labels of :func:`~.modes.label_modes`; the real part at other speeds re-evaluates only the
speed-dependent part. The full :class:`PointReport` is built only when asked for.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from chatter_monitor.model.equilibrium import (
    Equilibrium,
    PointEquilibrium,
    check_rolling,
    equilibrium_record,
    inconsistent_measurements,
    solve_point,
)
from chatter_monitor.model.linearisation import (
    LINEAR_ON_ARRAYS,
    LINEAR_ON_FLOATS,
    Kinematic,
    LinearModel,
    constants,
    linear_model,
    parameter_values,
    point_state_matrix,
    stacked_parts,
    stacked_state_matrices,
)
from chatter_monitor.model.mode_shapes import stacked_modes
from chatter_monitor.model.modes import (
    DOF_NAMES,
    MODE_NAMES,
    LabelledModes,
    ModeSet,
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
"""The full search's shortcut (AnalysedPoint.real_parts_unless_stable): how far left of the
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
                "tyre_gradients": dataclasses.asdict(g),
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
        return point_state_matrix(c, s, self.kin)

    def real_part_at(self, speed: float) -> float:
        """The driveline real part with the speed moved, the modes labelled afresh.

        The forces fix the slips, load and camber: only the speed-dependent part is redone.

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
        wr, wi, vr = eigen_decomposition(point_state_matrix(c, s, kin))
        return label_modes(*mode_candidates(wr, wi, vr, self.scale), None)[2][0].real

    def real_parts_at(self, speeds: NDArray) -> NDArray:
        """:meth:`real_part_at` at many speeds at once; NaN where the rolling speed is not > 0.

        The kinematic part on the speed array (every matrix the scalar path's to the bit)
        and the labels of the array path, :func:`~.mode_shapes.stacked_modes`.

        Raises
        ------
        numpy.linalg.LinAlgError
            A state matrix is not finite or its eigenvalues did not converge (as
            :meth:`real_part_at` at that speed).
        """
        return self._real_parts(speeds, *self._grid_matrices(speeds), None)

    def _real_parts(self, speeds: NDArray, v: NDArray, rows: NDArray | None,
                    kin: Kinematic, matrices: NDArray | None, w: NDArray | None) -> NDArray:
        out = np.full(v.shape, math.nan)
        if matrices is not None:
            n = matrices.shape[0]
            K, C, masses = stacked_parts(self.c, self.s, kin, (n,))
            scale = tuple(np.full(n, x) for x in self.scale)
            with np.errstate(all="ignore"):  # a matrix far out of range labels as NaN, quietly
                out[slice(None) if rows is None else rows] = stacked_modes(
                    matrices, K, C, masses, scale, w)[1][:, 2].real  # type: ignore[arg-type]
        return out.reshape(np.shape(speeds))

    def real_parts_unless_stable(self, speeds: NDArray) -> NDArray | None:
        """:meth:`real_parts_at`, or None where every mode is clearly stable (the shortcut).

        Judged at every solvable speed on the eigenvalues alone (``CLEARLY_STABLE``, far above
        rounding: the labelled search would say ``stable_throughout``); never if none solves
        or a matrix is not finite.
        """
        v, rows, kin, matrices = self._grid_matrices(speeds)
        w = _eigenvalues(matrices)
        if w is not None and clearly_stable(w).all():
            return None
        return self._real_parts(speeds, v, rows, kin, matrices, w)

    def _grid_matrices(self, speeds: NDArray,
                       ) -> tuple[NDArray, NDArray | None, Kinematic, NDArray | None]:
        """The speeds (flat), the rows of the rolling ones (None: all), their kinematics, matrices.

        A speed whose rolling speed is not positive gets no matrix; None when none rolls.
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
                return v, rows, kin, None
            kin = kinematic(v[rows])
        n = v.size if rows is None else rows.size
        return v, rows, kin, stacked_state_matrices(c, s, kin, (n,))


class LazyPointReport(PointReport):
    """The :class:`PointReport` of a :class:`AnalysedPoint`, each part built on first use."""

    def __init__(self, point: AnalysedPoint) -> None:
        object.__setattr__(self, "_point", point)

    @cached_property
    def equilibrium(self) -> Equilibrium:  # type: ignore[override]
        """The equilibrium (preloads and all)."""
        point = self._point
        return equilibrium_record(point.c, point.op, point.parts)

    @cached_property
    def linear(self) -> LinearModel:  # type: ignore[override]
        """The linear model, by source."""
        return linear_model(self._point.c, self._point.s, self._point.kin)

    @cached_property
    def modes(self) -> ModeSet:  # type: ignore[override]
        """The labelled modes."""
        point = self._point
        return mode_set(point.eigenvalues_re, point.eigenvalues_im, point.modes)

    def __repr__(self) -> str:
        return f"LazyPointReport(op={self._point.op!r})"


class PointModel:
    """The analysis of single operating points for one parameter set (constants built once)."""

    def __init__(self, p: MotorcycleParameters) -> None:
        self.params = p
        self.values = parameter_values(p)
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
        parts = solve_point(op, c, warm)
        s = parts.s
        a = point_state_matrix(c, s, parts.kin)
        wr, wi, vr = eigen_decomposition(a)
        modes = label_modes(*mode_candidates(wr, wi, vr, parts.scale), labels)
        return AnalysedPoint(self, c, op, parts, wr, wi, modes)


def _eigenvalues(matrices: NDArray | None) -> NDArray | None:
    """The stacked matrices' eigenvalues (complex); None for none or a non-finite one."""
    if matrices is None:
        return None
    try:
        return np.linalg.eigvals(matrices).astype(complex, copy=False)
    except np.linalg.LinAlgError:
        return None  # real_parts_at raises it


def clearly_stable(eigenvalues: NDArray) -> NDArray:
    """Per stacked matrix ((m, 6) eigenvalues): every one left of the axis by the margin."""
    return eigenvalues.real.max(axis=1) < -CLEARLY_STABLE * np.abs(eigenvalues).max(axis=1)
