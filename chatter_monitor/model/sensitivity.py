"""Eigenvalue sensitivity of the driveline mode to the model parameters (section 3.4).

Eq (25): d lambda / d tau = y^T (dA/dtau) x with y^T x = 1 (x, y the right and left
eigenvectors); its real part, eq (26), scaled by |tau| ranks parameters of any unit together
(Fig 7): positive means an increase destabilises. The operating point is held and the
equilibrium re-solved with the changed parameter, so dA/dtau is a central difference of the
state matrix with a relative step (the choice of step is in docs/model.md).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.linalg import lapack

from chatter_monitor.model.analysis import kinematic_at
from chatter_monitor.model.equilibrium import check_rolling, solve_equilibria, solve_point
from chatter_monitor.model.errors import EquilibriumError, ModelError, ParameterError
from chatter_monitor.model.linearisation import (
    LINEAR_ON_FLOATS,
    constants,
    point_state_matrix,
    state_matrices,
)
from chatter_monitor.model.modes import eigenvector
from chatter_monitor.model.point_analysis import PointModel
from chatter_monitor.model.tyre_inverse import Warm, warm_inverse_slips

if TYPE_CHECKING:
    from collections.abc import Callable

    from numpy.typing import NDArray

    from chatter_monitor.model.equilibrium import Equilibria
    from chatter_monitor.model.linearisation import Constants
    from chatter_monitor.model.modes import ModeSet
    from chatter_monitor.model.operating_point import OperatingPoint, OperatingPoints
    from chatter_monitor.model.parameters import MotorcycleParameters
    from chatter_monitor.model.point_analysis import AnalysedPoint

__all__ = [
    "DEFAULT_RELATIVE_STEP",
    "INPUT_NAMES",
    "INPUT_STEP",
    "TYRE_INPUTS",
    "DrivelineSensitivity",
    "ParameterSensitivity",
    "driveline_sensitivity",
    "eigenvalue_derivatives",
    "input_state_matrix",
    "input_state_matrix_derivative",
    "input_state_matrix_derivatives",
    "input_step",
    "perturbed_state_matrices",
    "perturbed_state_matrix",
    "point_sensitivities",
    "state_matrix",
    "state_matrix_derivative",
    "state_matrix_derivatives",
]

INPUT_NAMES = ("speed", "roll", "swingarm_angle", "fx", "fy", "fz")
"""The measured operating-point quantities whose uncertainty the risk can take."""
TYRE_INPUTS = frozenset({"roll", "fx", "fy", "fz"})
"""Those the tyre inverse takes: a change re-solves the slips."""
INPUT_STEP = 1e-3
"""An input's finite-difference step, as a fraction of its sd: small against the scale on
which the real part bends, large against the rounding of the state matrix."""
_MIN_INPUT_STEP = 1e-7  # of max(|q|, 1): below it rounding swamps the difference

DEFAULT_RELATIVE_STEP = 1e-5
"""Central-difference step of dA/dtau, relative to |tau| (or to ``step_scales``)."""

# y^T x / (|y| |x|) below this: lambda is (nearly) defective and eq (25) does not apply
_MIN_EIGENVECTOR_PRODUCT = 1e-10


@dataclass(frozen=True)
class ParameterSensitivity:
    """The driveline eigenvalue's sensitivity to one parameter."""

    name: str
    """parameter name, ``tyre.<name>`` for the tyre's"""
    value: float
    """the parameter's nominal value tau (SI)"""
    derivative: complex
    """d lambda / d tau of eq (25) (1/s per unit of the parameter)"""

    @property
    def real_derivative(self) -> float:
        """Re(d lambda / d tau), eq (26): d Re(lambda) / d tau (1/s per unit of tau)."""
        return float(self.derivative.real)

    @property
    def scaled(self) -> float:
        """|tau| Re(d lambda / d tau) (1/s per fractional change of tau); > 0 destabilises."""
        return abs(self.value) * float(self.derivative.real)

    @property
    def scaled_frequency(self) -> float:
        """|tau| Im(d lambda / d tau) / 2 pi: frequency change per fractional change (Hz)."""
        return abs(self.value) * float(self.derivative.imag) / (2.0 * math.pi)


@dataclass(frozen=True)
class DrivelineSensitivity:
    """Eq (25)-(26) sensitivities of the driveline eigenvalue at one operating point."""

    eigenvalue: complex
    """the driveline eigenvalue (Im >= 0) (1/s)"""
    parameters: dict[str, ParameterSensitivity]
    """per parameter, in ``MotorcycleParameters.scalar_names()`` order"""

    @property
    def real_part(self) -> float:
        """Re(lambda) (1/s): positive means the driveline mode grows."""
        return float(self.eigenvalue.real)

    def scaled(self) -> dict[str, float]:
        """Map name -> |tau| Re(d lambda / d tau) (1/s per unit fractional change)."""
        return {n: s.scaled for n, s in self.parameters.items()}

    def largest(self, n: int | None = None) -> list[ParameterSensitivity]:
        """The ``n`` (default all) largest scaled sensitivities by magnitude, largest first."""
        ranked = sorted(self.parameters.values(), key=lambda s: abs(s.scaled), reverse=True)
        return ranked if n is None else ranked[:n]


def state_matrix(op: OperatingPoint, p: MotorcycleParameters) -> NDArray:
    """A(p): the 6x6 state matrix at the operating point, equilibrium re-solved for ``p``."""
    return PointModel(p).analyse(op).state_matrix()


def perturbed_state_matrix(model: PointModel, point: AnalysedPoint, name: str, value: float,
                           ) -> NDArray:
    """The state matrix at ``point.op`` with one parameter set to ``value``.

    The equilibrium is re-solved with the parameter changed: the slips only for a tyre
    parameter (warm from the point's), as the others do not change them.
    """
    op = point.op
    c = _perturbed_constants(model, name, value)
    if name.startswith("tyre."):
        try:
            slips = warm_inverse_slips(c.tyre, op.fx, op.fy, op.fz, op.roll,
                                       Warm(op.fz, op.roll, point.sx, point.sy, point.te))
        except ModelError as err:
            raise EquilibriumError(f"equilibrium: {err}") from err
    else:
        # the slips, and the tyre there, do not depend on the other parameters
        slips = (point.sx, point.sy, point.te, (0.0, 0.0))
    parts = solve_point(op, c, None, slips, validated=True)
    s = parts.s
    return point_state_matrix(c, s, parts.kin)


def _perturbed_constants(model: PointModel, name: str, value: float) -> Constants:
    """The model's constants with one parameter set to ``value`` (kept for the next call)."""
    p = model.params
    c = model.perturbed_constants.get((name, value))
    if c is None:
        if name.startswith("tyre."):
            tyre = dataclasses.replace(p.tyre, **{name[5:]: value})
            c = constants(p, model.values, tyre)
        else:
            c = constants(p, {**model.values, name: value})
        model.perturbed_constants[name, value] = c
    return c


def perturbed_state_matrices(model: PointModel, eqs: Equilibria, name: str, value: float,
                             ) -> NDArray:
    """:func:`perturbed_state_matrix` of every row of ``eqs`` (analysed points), (m, 6, 6).

    The measured state held, the slips re-solved for a tyre parameter (warm from each
    row's); NaN matrices for the rows whose equilibrium then fails.
    """
    return _state_matrices_at(model, _perturbed_constants(model, name, value), eqs, eqs.ops,
                              name.startswith("tyre."))


def _state_matrices_at(model: PointModel, c: Constants, eqs: Equilibria, ops: OperatingPoints,
                       new_slips: bool) -> NDArray:
    """The state matrices (m, 6, 6) of ``ops`` (``eqs``'s changed) with the constants ``c``.

    ``new_slips``: the tyre inverse is re-solved, warm from each row of ``eqs`` (else its
    slips are kept); NaN matrices for the rows whose equilibrium then fails.
    """
    m = len(eqs.rows)
    out = np.full((m, 6, 6), math.nan)
    if c.k_f == 0.0:  # solve_point's roll-moment check: left to the one-point path
        return out
    sx, sy = eqs.sx, eqs.sy
    failed: list[int] = []
    if new_slips:
        sx, sy = sx.copy(), sy.copy()
        o = eqs.ops
        for k in range(m):
            te = type(eqs.te)(*(float(x[k]) if np.ndim(x) else x for x in eqs.te))
            warm = Warm(float(o.fz[k]), float(o.roll[k]), float(eqs.sx[k]), float(eqs.sy[k]),
                        te)
            try:
                sx[k], sy[k], _, _ = warm_inverse_slips(
                    c.tyre, float(ops.fx[k]), float(ops.fy[k]), float(ops.fz[k]),
                    float(ops.roll[k]), warm)
            except ModelError:
                failed.append(k)
    solved, _, _ = solve_equilibria(ops, model.params, c, (sx, sy))
    kin = kinematic_at(c, solved, solved.ops.speed)
    a, _, _, _ = state_matrices(c, solved.s, kin, (len(solved.rows),))
    with np.errstate(invalid="ignore"):
        rolling = kin.v_r > 0.0  # solve_point's check_rolling
    out[solved.rows[rolling]] = a[rolling]
    out[failed] = math.nan
    return out


def input_state_matrix(model: PointModel, point: AnalysedPoint, name: str, value: float,
                       ) -> NDArray:
    """The state matrix with the input quantity ``name`` of ``point.op`` set to ``value``.

    The equilibrium is re-solved there: the slips too (warm from the point's) for a quantity
    the tyre inverse takes (``TYRE_INPUTS``); the swingarm angle leaves them, and the speed
    only the kinematic part (as :meth:`~.point_analysis.AnalysedPoint.real_part_at`).

    Raises
    ------
    OperatingPointError, EquilibriumError
        The changed operating point is invalid or has no equilibrium.
    """
    c = model.c
    if name == "speed":
        s = point.s
        yaw = point.yaw_given if point.yaw_given is not None else (
            c.g * math.tan(point.op.roll) / value)
        kin = LINEAR_ON_FLOATS.kinematic(c, s, value, yaw, point.sx, point.sy, point.te)
        check_rolling(kin, value, yaw, s, point.sx)
        return point_state_matrix(c, s, kin)
    op = point.op.replace(**{name: value})
    if name in TYRE_INPUTS:
        try:
            slips = warm_inverse_slips(c.tyre, op.fx, op.fy, op.fz, op.roll,
                                       Warm(point.op.fz, point.op.roll, point.sx, point.sy,
                                            point.te))
        except ModelError as err:
            raise EquilibriumError(f"equilibrium: {err}") from err
    else:
        slips = (point.sx, point.sy, point.te, (0.0, 0.0))
    parts = solve_point(op, c, None, slips)
    return point_state_matrix(c, parts.s, parts.kin)


def input_step(sd: Any, value: Any) -> Any:
    """The step of an input with standard deviation ``sd`` at ``value`` (floats or arrays).

    ``INPUT_STEP`` times the sd, never below ``1e-7 max(|value|, 1)`` (a vanishing sd).
    """
    if isinstance(value, float):  # the node's path: Python floats, the same numbers
        return max(INPUT_STEP * sd, _MIN_INPUT_STEP * max(abs(value), 1.0))
    return np.maximum(INPUT_STEP * sd, _MIN_INPUT_STEP * np.maximum(np.abs(value), 1.0))


def input_state_matrix_derivative(model: PointModel, point: AnalysedPoint, name: str,
                                  sd: float, a: NDArray | None = None) -> NDArray:
    """dA/dq (6, 6) of the input quantity ``name`` at ``point``: a forward difference.

    Its step is :func:`input_step` of the quantity's sd; ``a``: the point's state matrix,
    if at hand. One-sided, as that matrix is: with a step far below the scale on which A
    bends its O(step) error is negligible, and it costs half the central difference's
    solves.
    """
    value = getattr(point.op, name)
    step = input_step(sd, value)
    return (input_state_matrix(model, point, name, value + step)
            - (point.state_matrix() if a is None else a)) / step


def input_state_matrix_derivatives(model: PointModel, eqs: Equilibria, a: NDArray,
                                   sds: Mapping[str, float]) -> NDArray:
    """:func:`input_state_matrix_derivative` of every row of ``eqs`` (state matrices ``a``).

    ``sds``: input quantity -> its sd. Returns (m, k, 6, 6): zeros for a row without the
    quantity (no measured swingarm angle: NaN), NaN where the changed equilibrium fails.
    """
    c = model.c
    out = np.empty((len(eqs.rows), len(sds), 6, 6))
    for i, (name, sd) in enumerate(sds.items()):
        base = getattr(eqs.ops, name)
        h = input_step(sd, base)
        value = base + h
        if name == "speed":
            kin = kinematic_at(c, eqs, value)
            changed, _, _, _ = state_matrices(c, eqs.s, kin, (len(eqs.rows),))
            with np.errstate(invalid="ignore"):
                changed[~(kin.v_r > 0.0)] = math.nan  # solve_point's check_rolling
        else:
            # (not _replace: OperatingPoints' len() is its rows)
            ops = type(eqs.ops)(**{**eqs.ops._asdict(), name: value})
            changed = _state_matrices_at(model, c, eqs, ops, name in TYRE_INPUTS)
        with np.errstate(invalid="ignore"):  # NaN rows: no such quantity, zeroed next
            out[:, i] = (changed - a) / h[:, None, None]
        out[np.isnan(value), i] = 0.0
    return out


def _central_difference(f: Callable[[float], NDArray], tau: float, h: float) -> NDArray:
    """(f(tau + h) - f(tau - h)) / 2h."""
    return (f(tau + h) - f(tau - h)) / (2.0 * h)


def _step(value: float, rel_step: float, scale: float | None) -> float:
    """The finite-difference step: ``rel_step`` times |value|, or times ``scale`` at 0."""
    base = abs(value) if value != 0.0 else (scale if scale and scale > 0.0 else 1.0)
    return rel_step * base


def state_matrix_derivative(
    model: PointModel,
    point: AnalysedPoint,
    name: str,
    rel_step: float = DEFAULT_RELATIVE_STEP,
    scale: float | None = None,
) -> NDArray:
    """dA/dtau (6, 6) by a central difference at ``point``, its measured state held.

    The step is ``rel_step`` times |tau|, or times ``scale`` (default 1) where tau = 0.
    """
    tau = model.params.value(name)
    return _central_difference(lambda v: perturbed_state_matrix(model, point, name, v), tau,
                               _step(tau, rel_step, scale))


def state_matrix_derivatives(
    model: PointModel, eqs: Equilibria, names: list[str],
    rel_step: float = DEFAULT_RELATIVE_STEP, step_scales: Mapping[str, float] | None = None,
) -> NDArray:
    """:func:`state_matrix_derivative` of every row of ``eqs`` for each name: (m, k, 6, 6).

    NaN where a perturbed equilibrium fails (:func:`perturbed_state_matrices`).
    """
    scales = step_scales or {}
    out = np.empty((len(eqs.rows), len(names), 6, 6))
    for i, name in enumerate(names):
        tau = model.params.value(name)
        out[:, i] = _central_difference(
            lambda v, name=name: perturbed_state_matrices(model, eqs, name, v), tau,  # type: ignore[misc]
            _step(tau, rel_step, scales.get(name)))
    return out


def point_sensitivities(
    model: PointModel, point: AnalysedPoint, names: list[str],
    rel_step: float = DEFAULT_RELATIVE_STEP, step_scales: Mapping[str, float] | None = None,
) -> tuple[complex, NDArray]:
    """Eq (25) at an analysed point: its driveline eigenvalue and d lambda / d tau per name."""
    scales = step_scales or {}
    d_a = np.stack([state_matrix_derivative(model, point, n, rel_step, scales.get(n))
                    for n in names]) if names else np.zeros((0, 6, 6))
    return eigenvalue_derivatives(point.state_matrix(), d_a, point.driveline)


def eigenvalue_derivatives(
    a: NDArray, d_a: NDArray, target: complex
) -> tuple[complex, NDArray]:
    """Eq (25) for the eigenvalue of ``a`` nearest ``target``, for dA/dtau ``d_a`` (k, n, n).

    Returns the eigenvalue and the (k,) d lambda / d tau_j = y^T (dA/dtau_j) x, y^T x = 1.

    Raises
    ------
    ModelError
        The eigenvalue is (nearly) defective, so that y^T x ~ 0 and eq (25) fails.
    """
    wr, wi, vl, vr, info = lapack.dgeev(np.array(a, dtype=float, order="F"), overwrite_a=1)
    if info != 0:
        raise np.linalg.LinAlgError("Eigenvalues did not converge")
    values = wr + 1j * wi
    i = int(np.argmin(np.abs(values - target)))
    x = eigenvector(vr, wi, i)
    # dgeev's left eigenvectors satisfy vl^H a = lambda vl^H, so y = conj(vl) has
    # y^T a = lambda y^T
    y = np.conj(eigenvector(vl, wi, i))
    yx = complex(y @ x)
    if abs(yx) < _MIN_EIGENVECTOR_PRODUCT * np.linalg.norm(x) * np.linalg.norm(y):
        raise ModelError(f"sensitivity: eigenvalue {values[i]:.6g} is (nearly) defective "
                         f"(y^T x = {yx:.3g}); eq (25) does not apply")
    # eq (25), with the normalisation y^T x = 1 applied as a division
    derivatives = (np.asarray(d_a) @ x) @ y / yx
    return complex(values[i]), derivatives


def driveline_sensitivity(
    op: OperatingPoint,
    p: MotorcycleParameters,
    names: Iterable[str] | None = None,
    *,
    rel_step: float = DEFAULT_RELATIVE_STEP,
    step_scales: Mapping[str, float] | None = None,
    previous: ModeSet | None = None,
) -> DrivelineSensitivity:
    """Eq (25)-(26) sensitivities of the driveline eigenvalue at an operating point.

    ``names``: default every scalar parameter (``tyre.<name>`` for the tyre's) whose value
    is nonzero. ``step_scales``: per parameter, the step's base where its value is 0.
    ``previous``: a neighbour's modes, so that the driveline label is tracked.

    Raises
    ------
    ParameterError
        An unknown parameter name.
    ModelError
        The operating point cannot be analysed (also with a parameter changed), or the
        driveline eigenvalue is defective.
    """
    if names is None:
        names = [n for n in p.scalar_names() if p.value(n) != 0.0]
    names = list(names)
    unknown = [n for n in names if n not in p.scalar_names()]
    if unknown:
        raise ParameterError(f"sensitivity: unknown parameter(s): {', '.join(unknown)}")
    model = PointModel(p)
    eigenvalue, derivatives = point_sensitivities(
        model, model.analyse(op, previous), names, rel_step, step_scales)
    return DrivelineSensitivity(
        eigenvalue=eigenvalue,
        parameters={n: ParameterSensitivity(n, p.value(n), complex(d))
                    for n, d in zip(names, derivatives, strict=True)},
    )
