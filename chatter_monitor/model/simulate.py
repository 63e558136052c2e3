"""Time integration of the nonlinear eqs (1)-(3), and the fit of a growing or decaying mode.

:func:`simulate` integrates x = (alpha, theta, phi, alpha', theta', phi') with ``solve_ivp``
on :func:`~.equations.accelerations` (the forces the linearisation differentiates, and the
velocity terms of J_phi(alpha) that vanish at rest), the tyre leaving the ground when z < 0,
which bounds chatter into a limit cycle. The inputs are
functions of time (:class:`SimulationInputs`; eq (2)'s spin-rate term in docs/model.md).
"""

from __future__ import annotations

import itertools
import math
import time
from bisect import bisect_right
from collections.abc import Callable
from dataclasses import dataclass, field, fields
from typing import TYPE_CHECKING, NamedTuple, TypeAlias

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import least_squares

from chatter_monitor.model import geometry
from chatter_monitor.model.equations import (
    SteadyInputs,
    accelerations,
    contact_forces,
    slips,
)
from chatter_monitor.model.errors import ModelError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from chatter_monitor.model.equilibrium import Equilibrium
    from chatter_monitor.model.parameters import MotorcycleParameters

__all__ = [
    "STATE_NAMES",
    "Constant",
    "OscillationFit",
    "PiecewiseLinear",
    "Signal",
    "SimulationInputs",
    "SimulationResult",
    "equilibrium_state",
    "fit_oscillation",
    "perturbed_state",
    "simulate",
]

STATE_NAMES = ("alpha", "theta", "phi", "alpha_d", "theta_d", "phi_d")
"""The state's components in order; ``_d`` is the time derivative."""

#: Step (s) of the central difference that gives d omega_s/dt and d Omega_fz/dt of an
#: input without a ``rate(t)`` method.
_RATE_STEP = 1e-5

Signal: TypeAlias = Callable[[float], float]
"""An input as a function of time t (s)."""


@dataclass(frozen=True, slots=True)
class Constant:
    """A constant input, value(t) = ``value``."""

    value: float

    def __call__(self, t: float) -> float:
        """The value (any t)."""
        return self.value

    def rate(self, t: float) -> float:
        """Zero."""
        return 0.0


@dataclass(frozen=True)
class PiecewiseLinear:
    """An input interpolated linearly between knots and held beyond the end knots."""

    times: tuple[float, ...]
    """knot times (s), strictly increasing"""
    values: tuple[float, ...]
    """values at the knots, as many as ``times``"""

    def __post_init__(self) -> None:
        """Check the knots and store them as float tuples."""
        times = tuple(float(t) for t in self.times)
        values = tuple(float(v) for v in self.values)
        if len(times) != len(values) or not times:
            raise ValueError(f"PiecewiseLinear: {len(times)} times and {len(values)} values; "
                             f"need as many of each, at least one")
        if any(b <= a for a, b in itertools.pairwise(times)):
            raise ValueError(f"PiecewiseLinear: times must increase strictly, got {times}")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)

    def __call__(self, t: float) -> float:
        """The interpolated value at time t (s), by bisection (O(log n) a call)."""
        times, values = self.times, self.values
        i = bisect_right(times, t)
        if i == 0:
            return values[0]
        if i == len(times):
            return values[-1]
        t0, t1 = times[i - 1], times[i]
        return values[i - 1] + (values[i] - values[i - 1]) / (t1 - t0) * (t - t0)

    def rate(self, t: float) -> float:
        """The slope of the segment holding t (the right-hand one at a knot); 0 outside."""
        i = bisect_right(self.times, t)
        if i == 0 or i == len(self.times):
            return 0.0
        t0, t1 = self.times[i - 1], self.times[i]
        return (self.values[i] - self.values[i - 1]) / (t1 - t0)


def _rate(f: Signal, t: float) -> float:
    """The rate df/dt at t: the input's own ``rate`` if it has one, else a central difference."""
    # duck typing: isinstance() against a runtime-checkable Protocol costs ~10 us a call
    rate = getattr(f, "rate", None)
    if rate is not None:
        return float(rate(t))
    return (float(f(t + _RATE_STEP)) - float(f(t - _RATE_STEP))) / (2.0 * _RATE_STEP)


@dataclass(frozen=True)
class SimulationInputs:
    """The inputs of eqs (1)-(3) as functions of time t (s), as :class:`~.equations.SteadyInputs`.

    omega_s and Omega_fz enter eq (2) through their rates too, so a step in either is not
    supported.
    """

    V_fx: Signal
    """frame forward speed (m/s)"""
    V_fy: Signal
    """frame lateral speed (m/s)"""
    Omega_fz: Signal
    """frame yaw rate (rad/s)"""
    omega_s: Signal
    """wheel spin speed the drivetrain imposes through the chain (rad/s)"""
    z_f: Signal
    """height of the roll joint F above the ground (m)"""
    delta: Signal
    """chain activation: +1 engine braking, -1 drive"""
    l_fc: Signal
    """free chain length, on the same constant as geometry.chain_length (m)"""
    alpha_s0: Signal
    """suspension spring preload angle (rad)"""
    phi_f0: Signal
    """roll spring preload angle (rad)"""
    M_brake: Signal = field(default=Constant(0.0))
    """rear brake moment (N m)"""
    M_drive: Signal = field(default=Constant(0.0))
    """drive-torque ripple on the rear wheel (N m)"""
    road: Signal = field(default=Constant(0.0))
    """the road's elevation under the contact point (m, up): the ground eq (6) measures the
    tyre's deflection from, so the roll joint's height above it is z_f - road"""
    tyre_tangential: bool = True
    """False: the tyre gives its normal force alone, F_x = F_y = 0 (with the dampers at zero
    the motion conserves its energy, docs/model.md)"""

    @classmethod
    def constant(cls, u: SteadyInputs) -> SimulationInputs:
        """Inputs that hold the steady inputs ``u`` (e.g. an equilibrium's) at all times."""
        return cls(**{f.name: Constant(float(getattr(u, f.name))) for f in fields(u)})

    def at(self, t: float) -> SteadyInputs:
        """The steady inputs eqs (1)-(3) see at time t (s); z_f from the road's surface."""
        values = {f.name: float(getattr(self, f.name)(t)) for f in fields(SteadyInputs)}
        # the road raises the ground under the tyre: eq (6)'s z_f is F's height above it
        values["z_f"] -= float(self.road(t))
        return SteadyInputs(**values)

    def spin_rate_term(self, t: float, phi: float) -> float:
        """The rate d omega_s/dt - sin(phi) d Omega_fz/dt (1/s^2): eq (2) gains -J_why times it."""
        return _rate(self.omega_s, t) - math.sin(phi) * _rate(self.Omega_fz, t)

    def sampled(self, t: ArrayLike) -> SteadyInputs:
        """The steady inputs at each time of ``t``, as arrays (each input called per sample)."""
        times = np.atleast_1d(np.asarray(t, dtype=float))
        arrays = {f.name: np.array([float(getattr(self, f.name)(ti)) for ti in times])
                  for f in fields(SteadyInputs)}
        arrays["z_f"] -= np.array([float(self.road(ti)) for ti in times])
        return SteadyInputs(**arrays)  # type: ignore[arg-type]


@dataclass(frozen=True)
class SimulationResult:
    """A trajectory of eqs (1)-(3) and the ground forces on the tyre along it (SAE)."""

    t: NDArray
    """sample times (s), shape (n,)"""
    x: NDArray
    """states, shape (6, n), rows in STATE_NAMES order (rad, rad/s)"""
    fx: NDArray
    """longitudinal ground force (N), shape (n,)"""
    fy: NDArray
    """lateral ground force (N), shape (n,)"""
    fz: NDArray
    """normal ground force (N), shape (n,)"""
    sigma_x: NDArray
    """theoretical longitudinal slip, shape (n,)"""
    sigma_y: NDArray
    """theoretical lateral slip, shape (n,)"""
    z: NDArray
    """tyre deflection, eq (6) (m), negative when the tyre is off the ground; shape (n,)"""
    wheel_speed: NDArray
    """wheel spin speed relative to the frame, omega_s(t) + theta' (rad/s); shape (n,)"""
    inputs: SimulationInputs
    """the inputs the trajectory was driven by"""
    unilateral: bool
    """whether the tyre could leave the ground"""
    nfev: int
    """right-hand side evaluations"""
    wall_time: float
    """time the integration took (s)"""

    def state(self, name: str) -> NDArray:
        """One state component by name (see STATE_NAMES), shape (n,)."""
        return self.x[STATE_NAMES.index(name)]

    @property
    def alpha(self) -> NDArray:
        """Swingarm angle (rad)."""
        return self.x[0]

    @property
    def theta(self) -> NDArray:
        """Wheel angle against the imposed rotation (rad)."""
        return self.x[1]

    @property
    def phi(self) -> NDArray:
        """Roll angle (rad)."""
        return self.x[2]

    @property
    def airborne(self) -> NDArray:
        """True where the tyre is off the ground (z < 0), shape (n,)."""
        return self.z < 0.0


def equilibrium_state(eq: Equilibrium) -> NDArray:
    """The state (alpha0, 0, phi0, 0, 0, 0) of an equilibrium, shape (6,)."""
    return np.array([eq.alpha0, 0.0, eq.phi0, 0.0, 0.0, 0.0])


def perturbed_state(
    eq: Equilibrium, amplitude: float, component: str = "theta_d"
) -> NDArray:
    """An equilibrium's state, shape (6,), with ``amplitude`` added to ``component``.

    The default, theta', excites mainly the driveline mode.
    """
    if component not in STATE_NAMES:
        raise ValueError(f"perturbed_state: component {component!r} is not one of "
                         f"{STATE_NAMES}")
    x0 = equilibrium_state(eq)
    x0[STATE_NAMES.index(component)] += amplitude
    return x0


def _right_hand_side(
    inputs: SimulationInputs, p: MotorcycleParameters, unilateral: bool
) -> Callable[[float, NDArray], NDArray]:
    """dx/dt = f(t, x) for solve_ivp."""

    def rhs(t: float, x: NDArray) -> NDArray:
        alpha, theta, phi, alpha_d, theta_d, phi_d = x
        # eqs (1)-(3) with the inputs frozen at t: generalised forces, J_phi(alpha)'s
        # velocity terms among them, over the diagonal inertia of (A13)-(A14)
        acc = accelerations((alpha, theta, phi), (alpha_d, theta_d, phi_d), inputs.at(t), p,
                            unilateral=unilateral, tangential=inputs.tyre_tangential)
        # eq (2) with time-varying omega_s and Omega_fz: -J_why (...) / J_why (module doc)
        return np.array([alpha_d, theta_d, phi_d, acc[0],
                         acc[1] - inputs.spin_rate_term(t, phi), acc[2]])

    return rhs


def simulate(
    x0: ArrayLike,
    t_span: tuple[float, float],
    inputs: SimulationInputs,
    p: MotorcycleParameters,
    *,
    t_eval: ArrayLike | None = None,
    unilateral: bool = True,
    method: str = "RK45",
    rtol: float = 1e-8,
    atol: float = 1e-10,
    max_step: float = 1e-3,
) -> SimulationResult:
    """Integrate eqs (1)-(3) from the state ``x0`` (shape (6,)) over ``t_span`` (s).

    ``t_eval``: output times (None: the integrator's steps). ``unilateral``: the tyre leaves
    the ground when z < 0, else the smooth law the linearisation uses. ``method``, ``rtol``,
    ``atol`` (rad, rad/s), ``max_step`` (s) go to ``solve_ivp`` (docs/model.md).

    Raises
    ------
    ModelError
        The integration failed (e.g. the wheel stopped: the slips are then undefined).
    """
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (6,):
        raise ValueError(f"simulate: x0 must have shape (6,), got {x0.shape}")
    rhs = _right_hand_side(inputs, p, unilateral)
    start = time.perf_counter()
    sol = solve_ivp(rhs, t_span, x0, method=method, t_eval=t_eval, rtol=rtol, atol=atol,
                    max_step=max_step)
    wall = time.perf_counter() - start
    if not sol.success:
        raise ModelError(f"simulate: integration failed at t = {sol.t[-1]:.6g} s: "
                         f"{sol.message}")
    t, x = sol.t, sol.y
    u = inputs.sampled(t)
    q, qd = (x[0], x[1], x[2]), (x[3], x[4], x[5])
    fx, fy, fz = contact_forces(q, qd, u, p, unilateral=unilateral,
                                tangential=inputs.tyre_tangential)
    sigma_x, sigma_y = slips(x[0], x[2], x[3], x[4], x[5], u, p)
    z = geometry.penetration(x[0], x[2], u.z_f, p)
    return SimulationResult(
        t=t, x=x, fx=np.asarray(fx), fy=np.asarray(fy), fz=np.asarray(fz),
        sigma_x=np.asarray(sigma_x), sigma_y=np.asarray(sigma_y), z=np.asarray(z),
        wheel_speed=np.asarray(u.omega_s) + x[4], inputs=inputs, unilateral=unilateral,
        nfev=int(sol.nfev), wall_time=wall,
    )


class OscillationFit(NamedTuple):
    """A fitted a exp(s (t - t0)) cos(2 pi f (t - t0) + phase) + offset."""

    frequency_hz: float
    """f (Hz)"""
    growth_rate: float
    """s (1/s): positive grows; the real part of the mode's eigenvalue"""
    amplitude: float
    """a at t0, in the signal's units"""
    phase: float
    """phase at t0 (rad)"""
    offset: float
    """constant offset, in the signal's units"""
    t0: float
    """reference time, the first sample's (s)"""
    rms_residual: float
    """root mean square of what the fit leaves, in the signal's units"""

    @property
    def eigenvalue(self) -> complex:
        """The fit as an eigenvalue, s + i 2 pi f (1/s), to set against a mode's."""
        return complex(self.growth_rate, 2.0 * math.pi * self.frequency_hz)

    def __call__(self, t: ArrayLike) -> NDArray:
        """The fitted curve at times t (s)."""
        tau = np.asarray(t, dtype=float) - self.t0
        return (self.amplitude * np.exp(self.growth_rate * tau)
                * np.cos(2.0 * math.pi * self.frequency_hz * tau + self.phase) + self.offset)


def _fft_peak(tau: NDArray, y: NDArray, f_guess: float | None, band: float) -> float:
    """Frequency (Hz) of the largest spectral peak, within f_guess (1 +- band) if given."""
    n = y.size
    dt = (tau[-1] - tau[0]) / (n - 1)
    n_fft = 8 * int(2 ** math.ceil(math.log2(n)))  # zero padding: a finer frequency grid
    spectrum = np.abs(np.fft.rfft((y - y.mean()) * np.hanning(n), n_fft))
    freqs = np.fft.rfftfreq(n_fft, dt)
    keep = freqs > 0.0
    if f_guess is not None:
        keep &= np.abs(freqs - f_guess) <= band * f_guess
    if not np.any(keep):
        raise ValueError(f"fit_oscillation: no frequency of the sampled band lies within "
                         f"{band:.0%} of {f_guess} Hz")
    k = int(np.flatnonzero(keep)[np.argmax(spectrum[keep])])
    if 0 < k < spectrum.size - 1:  # parabolic interpolation of the peak
        a, b, c = spectrum[k - 1], spectrum[k], spectrum[k + 1]
        denom = a - 2.0 * b + c
        shift = 0.5 * (a - c) / denom if denom != 0.0 else 0.0
        return float(freqs[k] + shift * (freqs[1] - freqs[0]))
    return float(freqs[k])


def _basis(tau: NDArray, f: float, s: float) -> NDArray:
    """Columns exp(s tau) cos(w tau), exp(s tau) sin(w tau), 1: shape (n, 3)."""
    env = np.exp(s * tau)
    w = 2.0 * math.pi * f
    return np.column_stack([env * np.cos(w * tau), env * np.sin(w * tau), np.ones_like(tau)])


def fit_oscillation(
    t: ArrayLike, signal: ArrayLike, f_guess: float | None = None, *, band: float = 0.2
) -> OscillationFit:
    """Fit a exp(s tau) cos(2 pi f tau + phase) + offset, tau = t - t[0], to a signal.

    ``t`` evenly spaced (s), n >= 8. The frequency starts at the spectrum's peak (within
    ``f_guess`` (1 +- ``band``) if given), the growth rate at the log ratio of the RMS of
    the two halves, the linear coefficients at least squares; ``least_squares`` refines all
    five. Give it a window where one mode dominates (or a band-passed signal).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 2.0, 2001)
    >>> y = 0.3 * np.exp(-0.5 * t) * np.cos(2 * np.pi * 19.0 * t + 1.0) + 0.1
    >>> fit = fit_oscillation(t, y, 18.0)
    >>> round(fit.frequency_hz, 6), round(fit.growth_rate, 6)
    (19.0, -0.5)
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(signal, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 8:
        raise ValueError(f"fit_oscillation: t and signal must be 1-D of the same length >= 8, "
                         f"got shapes {t.shape} and {y.shape}")
    tau = t - t[0]
    f0 = _fft_peak(tau, y, f_guess, band)
    half = y.size // 2
    rms = [float(np.std(part)) for part in (y[:half], y[half:])]
    s0 = (math.log(rms[1] / rms[0]) / (tau[half] - tau[0] if half else 1.0)
          if min(rms) > 0.0 else 0.0)
    coef0, *_ = np.linalg.lstsq(_basis(tau, f0, s0), y, rcond=None)
    scale = max(float(np.max(np.abs(y - y.mean()))), np.finfo(float).tiny)

    def residual(params: NDArray) -> NDArray:
        f, s, c_cos, c_sin, off = params
        return (_basis(tau, f, s) @ np.array([c_cos, c_sin, off]) - y) / scale

    sol = least_squares(residual, np.concatenate([[f0, s0], coef0]), method="lm",
                        x_scale=np.array([0.1, 0.1, scale, scale, scale]))
    f, s, c_cos, c_sin, off = sol.x
    # c_cos cos(w tau) + c_sin sin(w tau) = a cos(w tau + phase)
    amplitude, phase = math.hypot(c_cos, c_sin), math.atan2(-c_sin, c_cos)
    if f < 0.0:  # cos is even: report a positive frequency
        f, phase = -f, -phase
    return OscillationFit(
        frequency_hz=float(f), growth_rate=float(s), amplitude=amplitude, phase=phase,
        offset=float(off), t0=float(t[0]),
        rms_residual=float(np.sqrt(np.mean((residual(sol.x) * scale) ** 2))),
    )
