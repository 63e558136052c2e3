"""The driveline mode as observed: an output-only estimate over a sliding window (no ROS).

Method: a multichannel (vector) autoregressive model fitted by least squares to the measured
channels, the driveline taken as the pole pair in the chatter band, standard errors by the
delta method from the parameters' covariance (Ljung, *System Identification*, 2nd ed. 1999,
ch. 4 and 9; Pintelon, Guillaume & Schoukens, MSSP 21, 2007). The samples of each channel are
averaged into bins of ``1 / sample_hz`` on the stamps' own clock, differenced (the slow
manoeuvre out) and scaled; the poles of the fitted model are the system's whatever the
excitation's colour, an unstable pole is estimated like a stable one (a growing mode gives a
negative damping ratio), and the fit needs no frequency resolution, so a window of a few tens
of cycles is enough for a lightly damped mode. docs/observed_mode.md has the assumptions.

Everything is computed at fit time from the buffered samples, so the result does not depend
on how the samples were split into :meth:`DrivelineModeEstimator.add_run` calls.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = ["DrivelineModeEstimator", "ModeEstimatorSettings", "ObservedMode"]

_NS_PER_S = 1_000_000_000
_MAX_CONDITION = 1.0e10  # condition number of Phi' Phi above which the fit is not trusted


@dataclass(frozen=True)
class ModeEstimatorSettings:
    """The estimator's settings (the node's ``observed_mode.*`` parameters, docs/node.md)."""

    window_s: float = 4.0
    """sliding window (s)"""
    band_hz: tuple[float, float] = (17.0, 22.0)
    """where the driveline mode is looked for (damped frequency, Hz)"""
    update_hz: float = 5.0
    """how often the fit is redone (Hz); a cycle between update instants reuses the last fit"""
    channels: tuple[str, ...] = ("wheel_speed", "swingarm_angle", "fz")
    """estimator channels used, the first required (the amplitude is in its unit)"""
    sample_hz: float = 100.0
    """rate the channels are averaged down to before the fit (Hz; bins on the stamps' clock)"""
    ar_order: int = 12
    """order of the multichannel autoregressive model (lags of 1 / sample_hz)"""
    min_fill: float = 0.95
    """part of the window the first channel's samples must cover (the others join where
    they cover the same part)"""
    max_gap_s: float = 0.05
    """longest run without samples in a channel that is bridged by interpolation (s)"""
    arrival_margin_s: float = 0.02
    """the window ends this long before the update instant, so that samples stamped before
    it have arrived when the instant passes (s; more than the inputs' latency)"""

    def __post_init__(self) -> None:
        # a list from a parameter file is taken as the tuple it stands for
        object.__setattr__(self, "band_hz", tuple(float(b) for b in self.band_hz))
        object.__setattr__(self, "channels", tuple(self.channels))
        lo, hi = self.band_hz
        problems = [
            f"window_s = {self.window_s!r} must be > 0" if not self.window_s > 0 else "",
            f"update_hz = {self.update_hz!r} must be > 0" if not self.update_hz > 0 else "",
            f"sample_hz = {self.sample_hz!r} must be > 0" if not self.sample_hz > 0 else "",
            (f"band_hz = {self.band_hz!r} must rise within (0, sample_hz / 2 = "
             f"{self.sample_hz / 2:g})") if not 0 < lo < hi < self.sample_hz / 2 else "",
            f"ar_order = {self.ar_order!r} must be >= 2" if self.ar_order < 2 else "",
            "channels must name at least one channel" if not self.channels else "",
            f"min_fill = {self.min_fill!r} must be in (0, 1]"
            if not 0 < self.min_fill <= 1 else "",
            f"max_gap_s = {self.max_gap_s!r} must be >= 0" if not self.max_gap_s >= 0 else "",
            f"arrival_margin_s = {self.arrival_margin_s!r} must be >= 0"
            if not self.arrival_margin_s >= 0 else "",
        ]
        problems = [p for p in problems if p]
        if problems:
            raise ValueError("ModeEstimatorSettings: " + "; ".join(problems))

    @property
    def bins(self) -> int:
        """Number of averaging bins in a full window."""
        return round(self.window_s * self.sample_hz)


@dataclass(frozen=True)
class ObservedMode:
    """One window's estimate of the driveline mode (1-sigma standard errors)."""

    frequency_hz: float
    """damped frequency |Im(lambda)| / 2 pi (Hz), the model's convention"""
    frequency_hz_se: float
    damping_ratio: float
    """-Re(lambda) / |lambda|: negative when the mode grows"""
    damping_ratio_se: float
    real_part: float
    """Re(lambda) = -zeta omega_n (1/s)"""
    real_part_se: float
    amplitude: float
    """the mode's ringing amplitude in the window, in the first channel's unit (rad/s of wheel
    speed): sqrt(2) times the RMS of that channel within ``band_hz``"""
    status: str
    """'' when usable, else why not"""
    window_end_ns: int | None
    """the end of the window fitted (an update instant on the stamps' clock)"""

    @property
    def usable(self) -> bool:
        """Whether the figures hold (``status`` is empty)."""
        return self.status == ""

    @classmethod
    def unusable(cls, status: str, window_end_ns: int | None = None) -> ObservedMode:
        """An estimate with every figure NaN and ``status`` saying why."""
        nan = math.nan
        return cls(nan, nan, nan, nan, nan, nan, nan, status, window_end_ns)


class _Samples:
    """One channel's samples, in time order, in growing arrays trimmed from the front."""

    def __init__(self) -> None:
        self.stamps = np.empty(1024, dtype=np.int64)
        self.values = np.empty(1024)
        self.lo = 0  # first kept
        self.n = 0  # one past the last

    @property
    def last_ns(self) -> int | None:
        return int(self.stamps[self.n - 1]) if self.n > self.lo else None

    def append(self, stamps: NDArray, values: NDArray, keep_after_ns: int) -> None:
        k = stamps.size
        if self.n + k > self.stamps.size:
            self.make_room(k, keep_after_ns)
        self.stamps[self.n:self.n + k] = stamps
        self.values[self.n:self.n + k] = values
        self.n += k

    def make_room(self, k: int, keep_after_ns: int) -> None:
        """Drop what is older than ``keep_after_ns``, then grow if that is not enough."""
        lo = self.lo + int(np.searchsorted(self.stamps[self.lo:self.n], keep_after_ns,
                                           side="right"))
        kept = self.n - lo
        size = self.stamps.size
        while kept + k > size // 2 and kept + k > size - 1024:
            size *= 2
        stamps, values = np.empty(size, dtype=np.int64), np.empty(size)
        stamps[:kept], values[:kept] = self.stamps[lo:self.n], self.values[lo:self.n]
        self.stamps, self.values, self.lo, self.n = stamps, values, 0, kept

    def window(self, start_ns: int, end_ns: int) -> tuple[NDArray, NDArray]:
        """Stamps and values in (start_ns, end_ns]."""
        s = self.stamps[self.lo:self.n]
        a, b = np.searchsorted(s, [start_ns, end_ns], side="right")
        return s[a:b], self.values[self.lo + a:self.lo + b]


class DrivelineModeEstimator:
    """The driveline's frequency, damping and real part from the measured channels (module doc).

    Feed each channel's samples in time order with :meth:`add_run`; :meth:`estimate` refits
    when ``now`` has passed the next update instant ``k / update_hz`` on the stamps' clock,
    over the samples stamped in (end - window, end], end = instant - ``arrival_margin_s``,
    and returns the last fit between.
    """

    def __init__(self, settings: ModeEstimatorSettings | None = None) -> None:
        self.settings = settings or ModeEstimatorSettings()
        s = self.settings
        self._period_ns = round(_NS_PER_S / s.update_hz)
        self._bin_ns = round(_NS_PER_S / s.sample_hz)
        self._window_ns = s.bins * self._bin_ns
        self._margin_ns = round(s.arrival_margin_s * _NS_PER_S)
        # kept behind the first sample of each new run: a window and then some, so that a
        # caller may feed a stretch of samples before the cycles inside it (the bag
        # analysis's blocks, however long)
        self._keep_ns = self._window_ns + self._margin_ns + 10 * self._period_ns
        self._samples: dict[str, _Samples] = {c: _Samples() for c in s.channels}
        self.dropped = 0
        """samples not taken: not finite, or not after the channel's last"""
        self.fits = 0
        """fits done since the start"""
        self._last: ObservedMode = ObservedMode.unusable("no fit yet")
        self._last_instant: int | None = None

    def reset(self) -> None:
        """Forget every sample and the last fit."""
        self._samples = {c: _Samples() for c in self.settings.channels}
        self._last = ObservedMode.unusable("no fit yet")
        self._last_instant = None

    def add_run(self, channel: str, stamps_ns: NDArray[np.int64],
                values: NDArray[np.float64]) -> None:
        """Take samples of one channel in time order; ignored for a channel not used.

        Samples not finite, or stamped at or before the channel's last, are dropped (counted
        in ``dropped``); stamps and values of different lengths are a ValueError.
        """
        buf = self._samples.get(channel)
        if buf is None:
            return
        stamps = np.asarray(stamps_ns, dtype=np.int64).ravel()
        vals = np.asarray(values, dtype=np.float64).ravel()
        if stamps.shape != vals.shape:
            raise ValueError(f"add_run({channel!r}): {stamps.size} stamps but {vals.size} "
                             "values")
        if not stamps.size:
            return
        last = buf.last_ns
        if stamps.size == 1:  # the node's path: a message at a time
            if not (math.isfinite(vals[0]) and (last is None or stamps[0] > last)):
                self.dropped += 1
                return
        else:
            floor = np.iinfo(np.int64).min
            finite = np.isfinite(vals)
            taken_max = np.maximum.accumulate(np.where(finite, stamps, floor))
            previous = np.concatenate([[floor if last is None else last], taken_max[:-1]])
            ok = finite & (stamps > np.maximum(previous, floor if last is None else last))
            if not ok.all():
                self.dropped += int(np.count_nonzero(~ok))
                stamps, vals = stamps[ok], vals[ok]
                if not stamps.size:
                    return
        buf.append(stamps, vals, int(stamps[0]) - self._keep_ns)

    def add_sample(self, channel: str, stamp_ns: int, value: float) -> None:
        """:meth:`add_run` for one sample (the node's path: a message at a time)."""
        buf = self._samples.get(channel)
        if buf is None:
            return
        n = buf.n
        if not (math.isfinite(value) and (n == buf.lo or stamp_ns > buf.stamps[n - 1])):
            self.dropped += 1
            return
        if n == buf.stamps.size:
            buf.make_room(1, stamp_ns - self._keep_ns)
            n = buf.n
        buf.stamps[n] = stamp_ns
        buf.values[n] = value
        buf.n = n + 1

    def estimate(self, now_ns: int) -> ObservedMode:
        """The fit for the latest update instant at or before ``now_ns`` (cached per instant).

        Its window ends ``arrival_margin_s`` before the instant; samples stamped after that
        end (fed early, as the bag analysis does) do not change it. A ``now_ns`` before the
        last instant (time went back) forgets every sample first, as :meth:`reset`.
        """
        instant = (int(now_ns) // self._period_ns) * self._period_ns
        if self._last_instant is not None and instant < self._last_instant:
            self.reset()  # time went back (a replay looping): those samples are another run's
        if instant != self._last_instant:
            self._last_instant = instant
            self._last = self.fit(instant - self._margin_ns)
            self.fits += 1
        return self._last

    def fit(self, end_ns: int) -> ObservedMode:
        """The fit over the samples stamped in (end_ns - window, end_ns] (no caching)."""
        try:
            return _fit(self.settings, self._bins(end_ns), end_ns)
        except _UnusableError as why:
            return ObservedMode.unusable(str(why), end_ns)

    def _bins(self, end_ns: int) -> dict[str, NDArray]:
        """Each used channel's bin means over the window (NaN where a bin has no sample)."""
        s = self.settings
        m, start = s.bins, end_ns - self._window_ns
        out = {}
        for c in s.channels:
            t, v = self._samples[c].window(start, end_ns)
            if not t.size:
                continue
            j = (t - start - 1) // self._bin_ns
            count = np.bincount(j, minlength=m)
            total = np.bincount(j, weights=v, minlength=m)
            with np.errstate(invalid="ignore", divide="ignore"):
                out[c] = total / count
        return out


class _UnusableError(Exception):
    """A window that gives no estimate; the message is the status text."""


def _filled(settings: ModeEstimatorSettings, bins: dict[str, NDArray]) -> NDArray:
    """The bins as an (m, channels) array, gaps bridged: the first channel, then the others.

    The others join where they cover the first's part of the window without a gap longer
    than ``max_gap_s``. The first channel's shortfalls are the window's status; another
    channel's only leave it out of the fit (what the others measured still counts).
    """
    first = settings.channels[0]
    if first not in bins:
        raise _UnusableError(f"no {first} samples")
    m = settings.bins
    max_gap = settings.max_gap_s * settings.sample_hz + 1e-9
    need = settings.min_fill * settings.window_s - 1e-9
    start = -1
    columns = []
    for c in settings.channels:
        if c not in bins:
            continue
        b = bins[c]
        h = np.flatnonzero(np.isfinite(b))
        if c == first:
            start = int(h[0])
            covered = (m - start) / settings.sample_hz
            if covered < need:
                raise _UnusableError(f"window not full ({covered:.1f} of "
                                     f"{settings.window_s:.1f} s)")
        elif h[0] > start + max_gap:
            continue  # starts too late
        h = h[h >= start]
        edges = np.concatenate([[start - 1], h, [m]])
        gap = int(np.max(np.diff(edges))) - 1
        if gap > max_gap:
            if c == first:
                raise _UnusableError(f"a {gap / settings.sample_hz:.2f} s gap in the {c} "
                                     "samples")
            continue
        columns.append(np.interp(np.arange(start, m), h, b[h]) if h.size < m - start
                       else b[start:])
    return np.column_stack(columns)


def _fit(settings: ModeEstimatorSettings, bins: dict[str, NDArray], end_ns: int
         ) -> ObservedMode:
    """The VAR fit of one window's bins and its driveline pole (module doc)."""
    y = _filled(settings, bins)
    dt = 1.0 / settings.sample_hz
    amplitude = _band_amplitude(y[:, 0], settings)
    d = np.diff(y, axis=0)
    d -= d.mean(axis=0)
    scale = d.std(axis=0)
    if not scale[0] > 0.0:
        raise _UnusableError(f"{settings.channels[0]} constant in the window")
    d = d[:, scale > 0.0] / scale[scale > 0.0]
    n, c = d.shape
    p = settings.ar_order
    if n - p <= 2 * c * p:
        raise _UnusableError(f"window too short for order {p} ({n} samples)")
    # y_k = sum_i A_i y_{k-i} + e_k as Y = Phi Theta + E, Theta's rows lag 1's c then lag 2's;
    # the normal equations: the data are scaled to unit variance, so Phi' Phi is well posed
    # wherever the channels are not collinear (the eigenvalue test below says when not)
    phi = np.hstack([d[p - i:n - i] for i in range(1, p + 1)])
    target = d[p:]
    gram = phi.T @ phi
    try:
        chol = np.linalg.cholesky(gram)
    except np.linalg.LinAlgError:
        raise _UnusableError("fit ill-conditioned") from None
    diag = np.diag(chol)
    if not diag.min() ** 2 > diag.max() ** 2 / _MAX_CONDITION:
        raise _UnusableError("fit ill-conditioned")
    chol_inv = np.linalg.inv(chol)
    p_cov = chol_inv.T @ chol_inv  # (Phi' Phi)^-1
    theta = p_cov @ (phi.T @ target)
    resid = target - phi @ theta
    sigma = resid.T @ resid / (target.shape[0] - c * p)
    companion = np.zeros((c * p, c * p))
    companion[:c] = theta.T
    companion[c:, :-c] = np.eye(c * (p - 1))
    z = np.linalg.eigvals(companion)
    lam = np.log(z.astype(complex)) / dt
    lo, hi = settings.band_hz
    f = lam.imag / (2.0 * math.pi)
    in_band = np.flatnonzero((f >= lo) & (f <= hi))
    if not in_band.size:
        raise _UnusableError(f"no mode in {lo:g}-{hi:g} Hz")
    lags = theta.reshape(p, c, c).transpose(0, 2, 1)  # A_1 ... A_p, (p, c, c)
    vectors = [_eigenvectors(lags, complex(z[i])) for i in in_band]
    # the in-band pole that dominates the first channel's spectrum: its residue's power in
    # that channel over its distance from the unit circle (the peak of its resonance)
    peak = []
    for i, (ul, vr) in zip(in_band, vectors, strict=True):
        residue = np.outer(vr[:c], ul[:c])
        power = (residue @ sigma @ residue.conj().T)[0, 0].real
        peak.append(power / max(abs(1.0 - abs(z[i])), 1e-12) ** 2)
    best = int(np.argmax(peak))
    i = int(in_band[best])
    ul, vr = vectors[best]
    # delta method: dz/dA[r, s] = u^H[r] v[s] (u^H v = 1); A[r, s] = Theta[s, r] for r < c
    g = np.outer(vr, ul[:c])  # dz/dTheta, (c p, c)
    dlam = 1.0 / (z[i] * dt)  # d lambda / dz
    gl = g * dlam  # d lambda / dTheta
    grads = (gl.real, gl.imag)
    cov = np.array([[float(np.sum(sigma * (a.T @ p_cov @ b))) for b in grads] for a in grads])
    sr, wi = float(lam[i].real), float(lam[i].imag)
    mag = math.hypot(sr, wi)
    j_f = np.array([0.0, 1.0 / (2.0 * math.pi)])
    j_zeta = np.array([-(wi * wi) / mag**3, sr * wi / mag**3])
    j_re = np.array([1.0, 0.0])

    def se(jac: NDArray) -> float:
        return math.sqrt(max(float(jac @ cov @ jac), 0.0))

    return ObservedMode(
        frequency_hz=wi / (2.0 * math.pi), frequency_hz_se=se(j_f),
        damping_ratio=-sr / mag, damping_ratio_se=se(j_zeta),
        real_part=sr, real_part_se=se(j_re),
        amplitude=amplitude, status="", window_end_ns=end_ns)


def _eigenvectors(lags: NDArray, z: complex) -> tuple[NDArray, NDArray]:
    """The companion matrix's left (as u^H) and right eigenvectors at its eigenvalue ``z``.

    From the null vectors of P(z) = z^p I - sum_k A_k z^(p-k) (c x c; ``lags`` is A_1 ... A_p
    as (p, c, c)): the right one is (z^(p-1) v, ..., z v, v), the left one's blocks follow
    u_(k+1)^H = z u_k^H - u_1^H A_k, i.e. z^k (u_1^H - sum_(j<=k) z^-j u_1^H A_j); scaled so
    that u^H v = 1. Cheaper than the full eigendecomposition of the companion.
    """
    p, c = lags.shape[0], lags.shape[1]
    k = np.arange(1, p + 1)
    poly = z**p * np.eye(c) - (z ** (p - k) @ lags.reshape(p, c * c)).reshape(c, c)
    u_svd, _, vh = np.linalg.svd(poly)
    v = vh[-1].conj()
    right = np.outer(z ** (p - k), v).ravel()
    first = u_svd[:, -1].conj()
    through = first @ lags[:-1]  # u_1^H A_j, j = 1 ... p - 1, (p - 1, c)
    partial = first - np.cumsum(z ** -k[:-1, None] * through, axis=0)
    left = np.concatenate([first, (z ** k[:-1, None] * partial).ravel()])
    return left / (left @ right), right


def _band_amplitude(x: NDArray, settings: ModeEstimatorSettings) -> float:
    """sqrt(2) x the RMS of ``x`` (bin means) within the band, the bins' averaging undone.

    The window's straight line is taken out first, so that the slow manoeuvre's trend does
    not leak into the band.
    """
    m = x.size
    t = np.arange(m) - (m - 1) / 2.0
    slope = float(t @ x) / float(t @ t)
    spectrum = np.fft.rfft(x - x.mean() - slope * t)
    rows, gain = _band_bins(m, settings.sample_hz, settings.band_hz)
    power = 2.0 * float(np.sum(np.abs(spectrum[rows] / gain) ** 2)) / m**2
    return math.sqrt(2.0 * power)


@functools.lru_cache(maxsize=8)
def _band_bins(m: int, sample_hz: float, band_hz: tuple[float, float]) -> tuple[slice, NDArray]:
    """The FFT bins of ``m`` samples within the band, and a bin mean's gain at each."""
    freqs = np.fft.rfftfreq(m, 1.0 / sample_hz)
    inside = np.flatnonzero((freqs >= band_hz[0]) & (freqs <= band_hz[1]))
    rows = slice(int(inside[0]), int(inside[-1]) + 1) if inside.size else slice(0, 0)
    return rows, np.sinc(freqs[rows] / sample_hz)  # a bin's mean of a sinusoid
