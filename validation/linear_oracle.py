"""The linear model at one operating point driven by coloured noise: the estimator's oracle.

Measured channels whose driveline eigenvalue is known exactly.

The state (alpha, theta, phi and rates) about the equilibrium, plus one first-order input
state: white noise through a low-pass at ``input_corner_hz`` (a road whose displacement PSD
falls as n^-2 gives tyre forces of that shape), acting as a generalised force on the swingarm
and the wheel. Discretised exactly (Van Loan) at the sensors' rate, the channels measured with
the bundled sessions' sensor noise and quantisation (chatter_monitor/sessions/sensors.py).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from chatter_monitor.model import MotorcycleParameters, OperatingPoint, analyse
from chatter_monitor.sessions.sensors import DEFAULT_SENSORS, quantise

__all__ = ["OracleRun", "simulate_linear"]


@dataclass(frozen=True)
class OracleRun:
    """Simulated channels at one operating point and the truth."""

    stamps_ns: np.ndarray
    """sample stamps (int64 ns), the same for every channel"""
    channels: dict[str, np.ndarray]
    """estimator channel -> measured values (SAE, SI)"""
    clean: dict[str, np.ndarray]
    """the same without sensor noise"""
    eigenvalue: complex
    """the linear model's driveline eigenvalue (1/s)"""

    @property
    def frequency_hz(self) -> float:
        """The true damped frequency (Hz)."""
        return self.eigenvalue.imag / (2.0 * math.pi)

    @property
    def damping_ratio(self) -> float:
        """The true damping ratio."""
        return -self.eigenvalue.real / abs(self.eigenvalue)


def _noise(name: str) -> tuple[float, float]:
    suite = DEFAULT_SENSORS
    spec = (suite.wrench.quantities[name] if name == "fz"
            else suite.suspension.quantities[name])
    return spec.noise_sd, spec.resolution


def simulate_linear(op: OperatingPoint, p: MotorcycleParameters, duration_s: float,
                    seed: int, *, noise_factor: float = 1.0, ringing_rms: float = 0.08,
                    rate_hz: float = 500.0, input_corner_hz: float = 1.0,
                    start_ns: int = 1_700_000_000 * 10**9) -> OracleRun:
    """``duration_s`` of the linear model at ``op``, the wheel speed ringing ~``ringing_rms``.

    The input is scaled so that a stable driveline's stationary wheel-speed RMS is
    ``ringing_rms`` (rad/s); an unstable one is started at rest with the same input.
    """
    report = analyse(op, p)
    lin = report.linear
    eq = report.equilibrium
    a6 = lin.A
    m_inv = 1.0 / np.diag(lin.M)
    n = 7
    a = np.zeros((n, n))
    a[:6, :6] = a6
    a[3, 6], a[4, 6] = m_inv[0] * 0.3, m_inv[1] * 1.0  # the input on the swingarm and wheel
    corner = 2.0 * math.pi * input_corner_hz
    a[6, 6] = -corner
    b = np.zeros(n)
    b[6] = corner
    dt = 1.0 / rate_hz
    # Van Loan: the exact transition and the discrete noise covariance
    vl = np.zeros((2 * n, 2 * n))
    vl[:n, :n] = -a
    vl[:n, n:] = np.outer(b, b)
    vl[n:, n:] = a.T
    e = scipy.linalg.expm(vl * dt)
    ad = e[n:, n:].T
    qd = ad @ e[:n, n:]
    qd = (qd + qd.T) / 2.0
    chol = np.linalg.cholesky(qd + 1e-30 * np.eye(n))
    lam = report.modes.driveline.eigenvalue
    fz_row = np.asarray(lin.force_rows["fz"])
    gain = 1.0
    if lam.real < 0.0:
        cov = scipy.linalg.solve_discrete_lyapunov(ad, qd)
        gain = ringing_rms / math.sqrt(cov[4, 4])
    else:
        gain = ringing_rms / 0.08 * _unit_gain_at_stable(a6, a, qd, dt)
    rng = np.random.default_rng(seed)
    steps = round(duration_s * rate_hz) + 1
    w = rng.standard_normal((steps, n)) @ chol.T * gain
    x = np.zeros((steps, n))
    if lam.real < 0.0:
        x[0] = np.linalg.cholesky(
            scipy.linalg.solve_discrete_lyapunov(ad, qd) + 1e-30 * np.eye(n)) @ \
            rng.standard_normal(n) * gain
    for k in range(1, steps):
        x[k] = ad @ x[k - 1] + w[k]
    clean = {
        "wheel_speed": eq.omega0 + x[:, 4],
        "swingarm_angle": eq.alpha0 + x[:, 0],
        "fz": op.fz + x[:, :6] @ fz_row,
    }
    measured = {}
    for name, values in clean.items():
        sd, step = _noise(name)
        r = np.random.default_rng([seed, len(name)])
        measured[name] = quantise(values + noise_factor * sd * r.standard_normal(steps), step)
    stamps = start_ns + np.round(np.arange(steps) * (1e9 / rate_hz)).astype(np.int64)
    return OracleRun(stamps, measured, clean, complex(lam))


def _unit_gain_at_stable(a6: np.ndarray, a: np.ndarray, qd: np.ndarray, dt: float) -> float:
    """The input gain for 0.08 rad/s of the copy with the growing modes mirrored stable."""
    shifted = a.copy()
    growth = 2.0 * max(np.linalg.eigvals(a6).real)
    shifted[:6, :6] -= growth * np.eye(6)
    ad_s = scipy.linalg.expm(shifted * dt)
    cov = scipy.linalg.solve_discrete_lyapunov(ad_s, qd)
    return 0.08 / math.sqrt(cov[4, 4])
