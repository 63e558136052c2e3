"""The operating-point estimator: each input's slow part, its age, and quasistatic checks.

Low-pass cascades on the samples' own stamps, so that chatter does not leak into the
operating point (paper section 2.4); restarts on time going back or a gap, and settling:
docs/operating_point.md, docs/failures.md. No ROS here.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from chatter_monitor.model.operating_point import OperatingPoint

if TYPE_CHECKING:
    from collections.abc import Mapping, Sequence

    from numpy.typing import NDArray

__all__ = [
    "CHANNELS",
    "FILTERS",
    "REQUIRED_CHANNELS",
    "Estimate",
    "EstimatorSettings",
    "FilterDesign",
    "LowPass",
    "OperatingPointEstimator",
]

CHANNELS = ("speed", "roll", "yaw_rate", "swingarm_angle", "fx", "fy", "fz", "wheel_speed")
"""Quantities the estimator tracks (SAE, SI)."""
REQUIRED_CHANNELS = ("speed", "roll", "swingarm_angle", "fx", "fy", "fz")
"""Those without which there is no operating point."""

_VECTOR_RUN = 16  # samples at one step from which a stretch goes through lfilter
_LONGEST = 150.0  # time constants beyond which a step is as long (e^-150: no memory left)
_SETTLED = 0.01  # the part of a step still to come when a filter counts as settled


def _as_list(xs: Any) -> list[Any]:
    return xs.tolist() if isinstance(xs, np.ndarray) else list(xs)


# scales below which a channel's rate is judged against the floor, not its value
_SCALE_FLOOR = {"speed": 10.0, "roll": 0.1, "yaw_rate": 0.1, "swingarm_angle": 0.05,
                "fx": 100.0, "fy": 100.0, "fz": 100.0, "wheel_speed": 30.0}


FILTERS = ("chebyshev2", "butterworth")
"""The low-pass designs :class:`LowPass` runs (``estimator.filter``)."""


@dataclass(frozen=True)
class EstimatorSettings:
    """Filter and quasistatic-check settings."""

    cutoff_hz: float = 17.0
    """chebyshev2: the stopband's lower edge, from which the rejection is at least
    ``stopband_db``; butterworth: the -3 dB corner (Hz)"""
    order: int = 5
    """the low-pass's order: order // 2 second-order sections, and a first-order one if odd"""
    quasistatic_horizon: float = 0.5
    quasistatic_tolerance: float = 0.2
    """the ``estimator.*`` parameters above (docs/node.md); s"""
    reset_after_jump_back: float = 1.0
    """a stamp this much older than the channel's last one restarts the estimator (s)"""
    settle_time: float = 0.0
    """time a (re)started channel needs to settle (s); 0: the filters' own (:attr:`settle_s`)"""
    filter: str = "chebyshev2"
    """the design, one of FILTERS (docs/operating_point.md)"""
    stopband_db: float = 62.0
    """chebyshev2: the rejection from ``cutoff_hz`` on (dB)"""
    bounds: tuple[tuple[str, float, float], ...] = ()
    """(channel, lo, hi): the range each estimate is held within, the input gate's limits
    (a sharp low-pass overshoots a step, this one by up to 12 %: an input stepping to its
    limit must not take the operating point past it)"""

    def __post_init__(self) -> None:
        if self.filter not in FILTERS:
            raise ValueError(f"estimator filter {self.filter!r}: expected one of "
                             f"{', '.join(FILTERS)}")
        if self.order < 1 or self.cutoff_hz <= 0.0 or self.stopband_db <= 0.0:
            raise ValueError(f"estimator filter: order {self.order}, cutoff "
                             f"{self.cutoff_hz} Hz, stopband {self.stopband_db} dB; need "
                             f"order >= 1 and a positive cutoff and stopband")

    @property
    def design(self) -> FilterDesign:
        """The continuous-time low-pass these settings name (cached per settings)."""
        return filter_design(self.filter, self.order, self.cutoff_hz, self.stopband_db)

    @property
    def delay_s(self) -> float:
        """The filter's group delay at low frequency (s): how far the estimate lags a ramp."""
        return self.design.delay_s

    @property
    def settle_s(self) -> float:
        """The time a channel's filters need after a (re)start (s).

        Else the time the filter's step response takes to stay within 1 % of the step
        (:attr:`FilterDesign.settle_s`) plus the rate section's, the slope's own time
        constant (the delay) times ln 100.
        """
        if self.settle_time > 0.0:
            return self.settle_time
        return self.design.settle_s + self.delay_s * math.log(1.0 / _SETTLED)


@dataclass(frozen=True)
class Section:
    """One section of the continuous low-pass, unit gain at DC, and its exact discretisation.

    H(s) = D + (c1 s + c0) / (s^2 + a1 s + a0) (second order) or 1 / (tau s + 1) (first).
    """

    a1: float
    a0: float
    c1: float
    c0: float
    d: float
    tau: float = 0.0
    """first order: the time constant (s); 0 for a second-order section"""

    @property
    def first_order(self) -> bool:
        """Whether this is the odd order's real-pole section."""
        return self.tau > 0.0

    def discrete(self, dt: float) -> tuple[float, ...]:
        """(b0, b1, b2, a1, a2, m00, m01, m10, m11, i00, i01, i10, i11) for a step of dt (s).

        The section's state x'= A x + B u with the input held at the new sample over the
        step, x_k = Phi x_{k-1} + Gamma u_k, exactly (Phi = e^{A dt} in closed form); its
        transfer function b / a for ``lfilter``'s direct form II transposed, whose state z
        is M x (M rows C Phi and -a2 C) and x = M^-1 z, so that a state carries across a
        change of step. A step of more than ``_LONGEST`` time constants is taken as that
        many (what the state remembers of the time before is then e^-150 of it).
        """
        if self.first_order:
            dt = min(dt, _LONGEST * self.tau)
            c = math.exp(-dt / self.tau)
            return (1.0 - c, 0.0, 0.0, -c, 0.0, c, 0.0, 0.0, 0.0, 1.0 / c, 0.0, 0.0, 0.0)
        a1, a0 = self.a1, self.a0
        sigma = -0.5 * a1  # the poles sigma +- i nu (a complex pair: a1^2 < 4 a0)
        nu = math.sqrt(a0 - sigma * sigma)
        dt = min(dt, -_LONGEST / sigma)
        e = math.exp(sigma * dt)
        cos, sin = e * math.cos(nu * dt), e * math.sin(nu * dt) / nu
        # Phi = e^{sigma dt} (cos(nu dt) I + sin(nu dt) / nu (A - sigma I)), A = [[0, 1],
        # [-a0, -a1]] (controllable canonical form, B = (0, 1), C = (c0, c1))
        p00, p01 = cos - sigma * sin, sin
        p10, p11 = -a0 * sin, cos + (-a1 - sigma) * sin
        # Gamma = A^-1 (Phi - I) B, A^-1 = [[-a1 / a0, -1 / a0], [1, 0]]
        g0 = (-a1 * p01 - (p11 - 1.0)) / a0
        g1 = p01
        c0, c1, d = self.c0, self.c1, self.d
        cp0, cp1 = c0 * p00 + c1 * p10, c0 * p01 + c1 * p11  # C Phi
        cg, cpg = c0 * g0 + c1 * g1, cp0 * g0 + cp1 * g1  # C Gamma, C Phi Gamma
        da1, da2 = -(p00 + p11), p00 * p11 - p01 * p10
        b0 = d + cg
        b1 = da1 * b0 + cpg
        b2 = d * da2
        m00, m01, m10, m11 = cp0, cp1, -da2 * c0, -da2 * c1
        det = m00 * m11 - m01 * m10
        return (b0, b1, b2, da1, da2, m00, m01, m10, m11,
                m11 / det, -m01 / det, -m10 / det, m00 / det)


@dataclass(frozen=True, eq=False)
class FilterDesign:
    """A continuous-time low-pass as sections, with its delay and settling time."""

    sections: tuple[Section, ...]
    delay_s: float
    """group delay at zero frequency (s)"""
    settle_s: float
    """time the step response needs to stay within 1 % of the step (s)"""


_DESIGNS: dict[tuple[str, int, float, float], FilterDesign] = {}


def _zeros_poles(kind: str, order: int, w: float, stopband_db: float
                 ) -> tuple[NDArray, NDArray]:
    """The analog design's zeros and poles (rad/s), as scipy.signal's butter and cheby2 give.

    Butterworth: the poles on the circle of radius w. Inverse Chebyshev (cheb2ap): the
    Chebyshev poles of ripple parameter 1 / sqrt(10^(stopband_db / 10) - 1) inverted, and
    zeros on the imaginary axis, so that the rejection is stopband_db from w on.
    """
    m = np.arange(-order + 1, order, 2)
    if kind == "butterworth":
        return np.zeros(0, complex), -w * np.exp(1j * np.pi * m / (2 * order))
    mu = math.asinh(math.sqrt(10.0 ** (0.1 * stopband_db) - 1.0)) / order
    odd = m[m != 0]  # the middle term of an odd order has no zero
    zeros = w * np.conj(-1j / np.sin(odd * np.pi / (2.0 * order)))
    cheb = -np.exp(1j * np.pi * m / (2.0 * order))
    poles = w / (math.sinh(mu) * cheb.real + 1j * math.cosh(mu) * cheb.imag)
    return zeros, poles


def filter_design(kind: str, order: int, cutoff_hz: float, stopband_db: float
                  ) -> FilterDesign:
    """The analog low-pass as sections of unit DC gain, its delay and settling; cached.

    No scipy.signal here: the node imports it only where a stretch goes through lfilter.
    """
    key = (kind, order, cutoff_hz, stopband_db)
    if key in _DESIGNS:
        return _DESIGNS[key]
    zeros, poles = _zeros_poles(kind, order, 2.0 * math.pi * cutoff_hz, stopband_db)
    upper = sorted((p for p in poles if p.imag > 1e-9 * abs(p)), key=abs)
    zero_pairs = sorted((z for z in zeros if z.imag > 0.0), key=abs)
    sections = []
    for i, p in enumerate(upper):
        a1, a0 = -2.0 * p.real, abs(p) ** 2
        if i < len(zero_pairs):  # K (s^2 + mu^2) / (s^2 + a1 s + a0), K mu^2 = a0
            mu2 = abs(zero_pairs[i]) ** 2
            k = a0 / mu2
            sections.append(Section(a1, a0, -k * a1, k * (mu2 - a0), k))
        else:
            sections.append(Section(a1, a0, 0.0, a0, 0.0))
    real = [p for p in poles if abs(p.imag) <= 1e-9 * abs(p)]
    sections += [Section(0.0, 0.0, 0.0, 0.0, 0.0, tau=-1.0 / p.real) for p in real]
    # the group delay at 0: sum over poles of Re(-1/p), less the zeros' (on the axis: none)
    delay = float(sum((-1.0 / p).real for p in poles) - sum((-1.0 / z).real for z in zeros))
    # the step response in modal form: y(t) = H(0) + sum_i (r_i / p_i) e^(p_i t), r_i the
    # residues of H(s) = K prod(s - z) / prod(s - p) at its (distinct) poles, H(0) = 1
    gain = np.prod(-poles) / np.prod(-zeros) if zeros.size else np.prod(-poles)
    residues = np.array([gain * np.prod(p - zeros) / np.prod(p - np.delete(poles, i))
                         for i, p in enumerate(poles)])
    t = np.linspace(0.0, 40.0 * max(delay, 1.0 / abs(poles).min()), 40001)
    step = 1.0 + np.real(np.exp(np.outer(t, poles)) @ (residues / poles))
    outside = np.flatnonzero(np.abs(step - 1.0) > _SETTLED)
    settle = float(t[outside[-1] + 1]) if outside.size else 0.0
    _DESIGNS[key] = FilterDesign(tuple(sections), delay, settle)
    return _DESIGNS[key]


_Step = tuple[list[tuple[float, float, float, float, float]],
              list[tuple[float, float, float, float]], list[tuple[float, float, float, float]],
              float, float]
"""Per section (b0, b1, b2, a1, a2), M and M^-1 (row by row), and the rate section's gains."""
_STEPS: dict[tuple[FilterDesign, int], _Step] = {}
_MAX_STEPS = 512  # steps remembered (the channels of one message share theirs)
_STEP_GRID_NS = 1000
"""The sections are discretised for the step to the microsecond: stamps that jitter by a few
microseconds (a sender's clock) reuse a few coefficient sets instead of a new one a sample"""


def _step(design: FilterDesign, dt_ns: int) -> _Step:
    """The coefficients of every section of ``design`` for a step of dt_ns, cached."""
    key = (design, dt_ns)
    found = _STEPS.get(key)
    if found is not None:
        return found
    dt = dt_ns * 1e-9
    sections = [sec.discrete(dt) for sec in design.sections]
    rc = math.exp(-dt / design.delay_s)
    if len(_STEPS) >= _MAX_STEPS:
        _STEPS.clear()
    out: _Step = ([c[:5] for c in sections], [c[5:9] for c in sections],  # type: ignore[misc]
                  [c[9:] for c in sections], 1.0 - rc, rc)
    _STEPS[key] = out
    return out


class LowPass:
    """A low-pass of second-order (and one first-order) sections on time-stamped samples.

    Each section is discretised exactly for the sample's own step (the input held at the new
    sample, :meth:`Section.discrete`) and runs in direct form II transposed: y = z0 + b0 x,
    z0 = z1 + x b1 - y a1, z1 = x b2 - y a2, ``lfilter``'s arithmetic, so that stretches at one
    step go through ``lfilter`` bit for bit. When the step changes, each state is carried
    over as the section's continuous state (x = M^-1 z, then z = M' x). The rate is one
    first-order section more, of the filter's delay, on the output's slope.
    """

    def __init__(self, settings: EstimatorSettings) -> None:
        self._design = settings.design
        self._states: list[list[float]] | None = None  # per section (z0, z1)
        self._step: _Step | None = None  # what the states are for (None: continuous)
        self._step_ns = -1  # its step, on the microsecond grid
        self._raw_step_ns = -1  # the last sample's own step
        self._value = 0.0
        self.last_ns: int | None = None
        self.rate = 0.0  # d(output)/dt (unit/s)

    @property
    def value(self) -> float | None:
        """The filtered value, None before the first sample."""
        return None if self._states is None else self._value

    def reset(self) -> None:
        """Forget everything."""
        self._states, self.last_ns, self.rate = None, None, 0.0
        self._step, self._step_ns, self._raw_step_ns = None, -1, -1

    def _start(self, x0: float) -> None:
        """Start settled on ``x0``: each section's continuous state at rest under it."""
        # x = -A^-1 B x0: (x0 / a0, 0), or x0 for the first-order section
        self._states = [[x0, 0.0] if sec.first_order else [x0 / sec.a0, 0.0]
                        for sec in self._design.sections]
        self._value, self._step, self._step_ns, self._raw_step_ns = x0, None, -1, -1

    def _use_step(self, raw_ns: int) -> _Step:
        """The coefficients for a step of raw_ns, the states carried over to them."""
        self._raw_step_ns = raw_ns
        # on the microsecond grid, and at least one step of it (M is singular at 0)
        dt_ns = max((raw_ns + _STEP_GRID_NS // 2) // _STEP_GRID_NS, 1) * _STEP_GRID_NS
        if dt_ns == self._step_ns:
            assert self._step is not None
            return self._step
        states = self._states
        assert states is not None
        old, new = self._step, _step(self._design, dt_ns)
        to_x = None if old is None else old[2]
        for k, state in enumerate(states):
            z0, z1 = state
            if to_x is not None:  # z -> the continuous state x
                i00, i01, i10, i11 = to_x[k]
                z0, z1 = i00 * z0 + i01 * z1, i10 * z0 + i11 * z1
            m00, m01, m10, m11 = new[1][k]  # x -> z for the new step
            state[0], state[1] = m00 * z0 + m01 * z1, m10 * z0 + m11 * z1
        self._step, self._step_ns = new, dt_ns
        return new

    def update_run(self, stamps_ns: Sequence[int] | NDArray, xs: Sequence[float] | NDArray
                   ) -> tuple[NDArray, NDArray]:
        """Feed samples in order, stamps rising from the last; the value and rate after each."""
        n = len(stamps_ns)
        values, rates = np.empty(n), np.empty(n)
        start = 0
        if self._states is None or self.last_ns is None:
            self._start(float(xs[0]))  # start settled on the first sample
            self.last_ns = int(stamps_ns[0])
            values[0], rates[0] = self._value, self.rate
            start = 1
        if n - start < _VECTOR_RUN:
            self._loop(_as_list(stamps_ns[start:]), _as_list(xs[start:]), values[start:],
                       rates[start:])
            return values, rates
        t = np.asarray(stamps_ns, dtype=np.int64)
        x = np.asarray(xs, dtype=float)
        steps = np.diff(t, prepend=self.last_ns)
        # the stretches of one step: [edges[i], edges[i + 1])
        edges = [start, *(np.flatnonzero(np.diff(steps[start:])) + start + 1).tolist(), n]
        for a, b in itertools.pairwise(edges):
            if b - a < _VECTOR_RUN:
                self._loop(t[a:b].tolist(), x[a:b].tolist(), values[a:b], rates[a:b])
            else:
                self._stretch(int(steps[a]), x[a:b], values[a:b], rates[a:b])
                self.last_ns = int(t[b - 1])
        return values, rates

    def _loop(self, stamps_ns: list[int], xs: list[float], values: NDArray,
              rates: NDArray) -> None:
        states = self._states
        assert states is not None
        assert self.last_ns is not None
        last, rate, previous = self.last_ns, self.rate, self._value
        step_ns, sections, ra, rc, dt = -1, [], 0.0, 1.0, 1.0
        if self._step is not None:
            step_ns, dt = self._raw_step_ns, self._raw_step_ns * 1e-9
            coefficients, _, _, ra, rc = self._step
            sections = list(zip(states, coefficients, strict=True))
        for k, stamp_ns in enumerate(stamps_ns):
            dt_ns = stamp_ns - last
            last = stamp_ns
            if dt_ns != step_ns:  # sensors sample at fixed rates: the same dt, the same gains
                coefficients, _, _, ra, rc = self._use_step(dt_ns)
                sections = list(zip(states, coefficients, strict=True))
                step_ns, dt = dt_ns, dt_ns * 1e-9
            y = xs[k]
            for state, (b0, b1, b2, a1, a2) in sections:
                u = y
                y = state[0] + b0 * u
                state[0] = state[1] + u * b1 - y * a1
                state[1] = u * b2 - y * a2
            rate = ra * ((y - previous) / dt) + rc * rate
            values[k], rates[k] = y, rate
            previous = y
        self.last_ns, self.rate, self._value = last, rate, previous

    def _stretch(self, dt_ns: int, xs: NDArray, values: NDArray, rates: NDArray) -> None:
        """Samples at one step ``dt_ns``, each section through ``lfilter``."""
        from scipy.signal import lfilter

        states = self._states
        assert states is not None
        coefficients, _, _, ra, rc = self._use_step(dt_ns)
        previous = self._value
        y = xs
        for state, (b0, b1, b2, a1, a2) in zip(states, coefficients, strict=True):
            y, zf = lfilter([b0, b1, b2], [1.0, a1, a2], y, zi=state)
            state[0], state[1] = float(zf[0]), float(zf[1])
        slope = np.diff(y, prepend=previous) / (dt_ns * 1e-9)
        r = lfilter([ra], [1.0, -rc], slope, zi=[rc * self.rate])[0]
        self.rate = float(r[-1])
        self._value = float(y[-1])
        values[:] = y
        rates[:] = r


@dataclass(frozen=True)
class Estimate:
    """The estimator's view at one instant."""

    op: OperatingPoint | None
    """the slow operating point, None while a required channel has no data"""
    ages: dict[str, float | None]
    """seconds since each channel's last sample (None: never seen)"""
    quasistatic: bool
    fastest: str | None
    """the channel that changes fastest relative to its scale"""
    relative_change: float
    """its relative change over the horizon"""
    missing: tuple[str, ...] = field(default=())
    """required channels never seen"""
    now_ns: int | None = None
    """the clock reading the ages are taken at"""
    settling: str = ""
    """why the estimate has not settled yet ('' settled)"""


class OperatingPointEstimator:
    """Keeps the slow operating point up to date from adapter samples."""

    def __init__(self, settings: EstimatorSettings | None = None) -> None:
        self.settings = settings or EstimatorSettings()
        self._filters = {c: LowPass(self.settings) for c in CHANNELS}
        self.rejected_out_of_order = 0
        self.resets = 0  # time went back
        self.gap_restarts = 0  # a channel restarted after a gap
        self.last_reset = ""  # why it (or a channel) last restarted
        self.last_rejection = ""  # why the last rejected sample was rejected
        self._head_ns: int | None = None  # newest stamp taken since the last restart
        self._old_head_ns: int | None = None  # the newest before it
        self._clock_ns: int | None = None  # the caller's clock at the last follow_clock
        self._settle_ns = round(self.settings.settle_s * 1e9)
        self._since_ns: dict[str, int] = {}  # channel -> its first stamp since its (re)start
        self._why: dict[str, str] = {}  # channel -> what (re)started it
        self._start_why = "started"  # what the next first sample of a channel follows
        self._newest_start_ns: int | None = None  # the latest of _since_ns's values

    def reset(self) -> None:
        """Forget every channel."""
        for f in self._filters.values():
            f.reset()
        self._head_ns = self._old_head_ns = None
        self._since_ns.clear()
        self._why.clear()
        self._newest_start_ns = None

    def _restart(self, to_ns: int, why: str) -> None:
        """Time went back to ``to_ns``: forget everything, count it, remember why."""
        old = self._head_ns
        self.reset()
        self._old_head_ns, self._head_ns = old, to_ns
        self.resets += 1
        self.last_reset = why
        self._start_why = "restarted: time went back"

    def follow_clock(self, now_ns: int) -> bool:
        """Tell the estimator the caller's clock; True if it restarted on this reading.

        A clock back by more than ``reset_after_jump_back`` with the samples that far ahead
        of it (a replay's /clock looping first) restarts it, as a sample back in time would.
        """
        previous, self._clock_ns = self._clock_ns, now_ns
        jump_ns = self.settings.reset_after_jump_back * 1e9
        head = self._head_ns
        if previous is None or head is None or previous - now_ns <= jump_ns \
                or head - now_ns <= jump_ns:
            return False
        self._restart(now_ns, f"the clock went back {(previous - now_ns) * 1e-9:.3f} s, "
                              f"{(head - now_ns) * 1e-9:.3f} s before the newest sample")
        return True

    def update(self, channel: str, stamp_ns: int, value: float) -> bool:
        """Feed one sample of one channel. Returns False if it was rejected (docs/failures.md).

        A stamp back by more than ``reset_after_jump_back`` restarts the estimator, a
        slightly older, equal or left-over one is dropped (``last_rejection`` says why), and
        one more than the settling time after the channel's last restarts that channel.
        """
        f = self._filters[channel]
        if not math.isfinite(value):
            self.last_rejection = f"{channel} = {value!r}: not a finite number"
            return False
        last = f.last_ns
        jump_s = self.settings.reset_after_jump_back
        if last is None:
            old, head = self._old_head_ns, self._head_ns
            if old is not None and head is not None and \
                    (stamp_ns - head) * 1e-9 > jump_s and (stamp_ns - old) * 1e-9 <= jump_s:
                self.rejected_out_of_order += 1
                self.last_rejection = (f"{channel} stamped {(stamp_ns - head) * 1e-9:.3f} s "
                                       "ahead of the time the estimator restarted at: left "
                                       "over from before time went back")
                return False
        elif stamp_ns <= last:
            back_s = (last - stamp_ns) * 1e-9
            if back_s > jump_s:
                self._restart(stamp_ns, f"{channel} stamped {back_s:.3f} s before its last "
                                        "sample: time went back (a replay looping?)")
            else:
                self.rejected_out_of_order += 1
                self.last_rejection = (
                    f"{channel} stamp repeated (duplicate)" if back_s == 0.0 else
                    f"{channel} stamped {1e3 * back_s:.1f} ms before its last sample "
                    "(out of order)")
                return False
        elif stamp_ns - last > self._settle_ns:
            self._restart_channel(channel, stamp_ns - last)
        self._note_start(channel, stamp_ns)
        f.update_run((stamp_ns,), (value,))
        if self._head_ns is None or stamp_ns > self._head_ns:
            self._head_ns = stamp_ns
        return True

    def _restart_channel(self, channel: str, gap_ns: int) -> None:
        """A gap of ``gap_ns`` in ``channel``: its filters forget the time before it."""
        gap_s, settle_s = gap_ns * 1e-9, self._settle_ns * 1e-9
        self._filters[channel].reset()
        self.gap_restarts += 1
        self._why[channel] = f"restarted after a {gap_s:.3f} s gap"
        self.last_reset = (f"{channel}: no sample for {gap_s:.3f} s, longer than the "
                           f"{settle_s:.2f} s its filters need to settle: restarted")

    def _note_start(self, channel: str, stamp_ns: int) -> None:
        """Remember when ``channel``'s filters (re)start, if they do on this sample."""
        if self._filters[channel].last_ns is None:
            self._since_ns[channel] = stamp_ns
            self._why.setdefault(channel, self._start_why)
            if self._newest_start_ns is None or stamp_ns > self._newest_start_ns:
                self._newest_start_ns = stamp_ns

    def takes_run(self, channel: str, stamps_ns: NDArray, values: NDArray) -> bool:
        """Whether :meth:`update` would take every sample of this run, restarting nothing."""
        last = self._filters[channel].last_ns
        if not stamps_ns.size or (last is None and self._old_head_ns is not None):
            return False
        steps = np.diff(stamps_ns)
        return bool((last is None or 0 < stamps_ns[0] - last <= self._settle_ns)
                    and (steps > 0).all() and (steps <= self._settle_ns).all()
                    and np.isfinite(values).all())

    def update_run(self, channel: str, stamps_ns: NDArray,
                   values: NDArray) -> tuple[NDArray, NDArray]:
        """:meth:`update` for each sample of a run :meth:`takes_run` takes: values and rates."""
        self._note_start(channel, int(stamps_ns[0]))
        trace = self._filters[channel].update_run(stamps_ns, values)
        if self._head_ns is None or stamps_ns[-1] > self._head_ns:
            self._head_ns = int(stamps_ns[-1])
        return trace

    def held(self) -> dict[str, tuple[float | None, float, int | None]]:
        """Each channel's filtered value, rate and last stamp (:meth:`estimate`'s inputs)."""
        return {c: (f.value, f.rate, f.last_ns) for c, f in self._filters.items()}

    def estimate(self, now_ns: int,
                 held: Mapping[str, tuple[float | None, float, int | None]] | None = None
                 ) -> Estimate:
        """The operating point as of ``now_ns``, from the filters or the ``held`` state."""
        state = self.held() if held is None else held
        ages = {c: (None if last is None else (now_ns - last) * 1e-9)
                for c, (_, _, last) in state.items()}
        missing = tuple(c for c in REQUIRED_CHANNELS if state[c][0] is None)
        fastest, worst = None, 0.0
        for c, (value, rate, _) in state.items():
            if value is None:
                continue
            scale = max(abs(value), _SCALE_FLOOR[c])
            change = abs(rate) * self.settings.quasistatic_horizon / scale
            if change > worst:
                fastest, worst = c, change
        op = None
        if not missing:
            values = {c: state[c][0] for c in CHANNELS}
            for c, lo, hi in self.settings.bounds:
                value = values.get(c)
                if value is not None:
                    values[c] = min(max(value, lo), hi)
            op = OperatingPoint(**values)  # type: ignore[arg-type]
        quasistatic = worst <= self.settings.quasistatic_tolerance
        return Estimate(op=op, ages=ages, quasistatic=quasistatic, fastest=fastest,
                        relative_change=worst, missing=missing, now_ns=now_ns,
                        settling=self._settling(now_ns, state))

    def _settling(self, now_ns: int,
                  state: Mapping[str, tuple[float | None, float, int | None]]) -> str:
        """Why the estimate is not settled at ``now_ns`` ('' it is): the latest (re)start."""
        newest = self._newest_start_ns
        if newest is None or now_ns - newest >= self._settle_ns:
            return ""  # what nearly every cycle finds
        latest = max(((since, c) for c, since in self._since_ns.items()
                      if state[c][0] is not None), default=None)
        if latest is None or now_ns - latest[0] >= self._settle_ns:
            return ""
        return (f"{latest[1]} {self._why[latest[1]]}: its filters need "
                f"{self._settle_ns * 1e-9:.2f} s of data to settle")
