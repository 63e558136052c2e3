"""A seeded road profile from an ISO 8608 displacement PSD, and a drive-torque ripple.

The profile is harmonic superposition (ISO 8608:2016 annex; Agostinacchio, Ciampa & Olita
2014, "The vibrations induced by surface irregularities in road pavements", Eur. Transp. Res.
Rev. 6; Tyan, Hong, Tu & Jeng 2009, "Generation of random road profiles", J. Adv. Eng. 4):

    h(s) = sum_i A_i cos(2 pi n_i s + phi_i),   A_i = sqrt(2 * integral of Gd over band i)

with Gd(n) = Gd(n0) (n / n0)^-w, n0 = 0.1 cycles/m, w = 2 (the standard's waviness), over the
wavenumber band [n_min, n_max] cut into log-spaced bands, each with one harmonic at a seeded
wavenumber inside it and a seeded phase. A sum of cosines is smooth and analytic, so RK45
integrates it without steps and its slope is exact; its variance is that of the PSD over the
band, exactly. The road is a function of the distance travelled, the integral of the frame's
speed, and enters eq (6) as the ground's elevation under the contact point
(:class:`~chatter_monitor.model.simulate.SimulationInputs`, ``road``).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from chatter_monitor.model.simulate import Constant, PiecewiseLinear
from chatter_monitor.sessions import yaml_fields

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ISO_8608_CLASSES",
    "N0",
    "WAVINESS",
    "DistanceTravelled",
    "RoadInput",
    "RoadProfile",
    "RoadSpec",
    "TorqueRipple",
    "TorqueRippleSpec",
    "road_inputs",
    "road_spec_from_mapping",
]

N0 = 0.1
"""ISO 8608's reference wavenumber n0 (cycles/m)"""
WAVINESS = 2.0
"""ISO 8608's waviness w: Gd(n) = Gd(n0) (n / n0)^-w"""

ISO_8608_CLASSES: Mapping[str, float] = {
    "A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6,
    "E": 4096e-6, "F": 16384e-6, "G": 65536e-6, "H": 262144e-6,
}
"""Gd(n0) of each ISO 8608 road class, the geometric mean of its range (m^3)"""

_DEFAULT_HARMONICS = 1000
_ROAD_KEYS = ("class", "gd_n0", "n_min", "n_max", "seed", "harmonics", "torque_ripple")
_RIPPLE_KEYS = ("amplitude", "frequency_hz", "band_hz", "harmonics")


@dataclass(frozen=True)
class TorqueRippleSpec:
    """A drive-torque ripple on the rear wheel: one sine, or a flat band at random phases."""

    amplitude: float
    """N m: the sine's amplitude; a band has the same power (RMS amplitude / sqrt 2)"""
    frequency_hz: float | None = None
    """the sine's frequency (Hz); None with a band"""
    band_hz: tuple[float, float] | None = None
    """(low, high) of a flat band (Hz); None with one frequency"""
    harmonics: int = 200
    """sines spread over the band"""

    def to_dict(self) -> dict[str, Any]:
        """As the manoeuvre file writes it (the session record)."""
        out: dict[str, Any] = {"amplitude": self.amplitude}
        if self.band_hz is None:
            out["frequency_hz"] = self.frequency_hz
        else:
            out["band_hz"] = list(self.band_hz)
            out["harmonics"] = self.harmonics
        return out


@dataclass(frozen=True)
class RoadSpec:
    """A manoeuvre file's ``road:`` section (docs/sessions.md)."""

    gd_n0: float
    """Gd(n0), the displacement PSD at n0 = 0.1 cycles/m (m^3)"""
    n_min: float
    """lowest wavenumber of the profile (cycles/m)"""
    n_max: float
    """highest wavenumber (cycles/m)"""
    seed: int
    """seed of the wavenumbers and phases (the road's own, not the sensor noise's)"""
    harmonics: int = _DEFAULT_HARMONICS
    """cosines in the sum"""
    road_class: str | None = None
    """the ISO 8608 class the file named, or None when it gave gd_n0"""
    torque_ripple: TorqueRippleSpec | None = None

    def psd(self, n: ArrayLike) -> NDArray:
        """Gd(n) (m^3), the one-sided displacement PSD."""
        return self.gd_n0 * (np.asarray(n, dtype=float) / N0) ** -WAVINESS

    def band_variance(self, lo: float, hi: float) -> float:
        """The integral of Gd over [lo, hi] (m^2): the profile's variance there (w = 2)."""
        return self.gd_n0 * N0**2 * (1.0 / lo - 1.0 / hi)

    def profile(self) -> RoadProfile:
        """The seeded profile (the same for the same spec)."""
        rng = np.random.default_rng([self.seed, 8608])
        edges = np.geomspace(self.n_min, self.n_max, self.harmonics + 1)
        lo, hi = edges[:-1], edges[1:]
        n = lo + (hi - lo) * rng.random(self.harmonics)
        phase = rng.uniform(0.0, 2.0 * math.pi, self.harmonics)
        variance = self.gd_n0 * N0**2 * (1.0 / lo - 1.0 / hi)  # w = 2, each band exactly
        return RoadProfile(n, np.sqrt(2.0 * variance), phase)

    def to_dict(self) -> dict[str, Any]:
        """The session record's ``road`` entry."""
        out: dict[str, Any] = {}
        if self.road_class is not None:
            out["class"] = self.road_class
        out.update({"gd_n0": self.gd_n0, "n0": N0, "waviness": WAVINESS, "n_min": self.n_min,
                    "n_max": self.n_max, "seed": self.seed, "harmonics": self.harmonics,
                    "method": "harmonic superposition, log-spaced bands, ISO 8608:2016"})
        if self.torque_ripple is not None:
            out["torque_ripple"] = self.torque_ripple.to_dict()
        return out


class RoadProfile:
    """h(s) = sum_i A_i cos(2 pi n_i s + phi_i): the road's elevation (m, up) at distance s."""

    def __init__(self, wavenumbers: NDArray, amplitudes: NDArray, phases: NDArray) -> None:
        self.wavenumbers = np.asarray(wavenumbers, dtype=float)
        """n_i (cycles/m)"""
        self.amplitudes = np.asarray(amplitudes, dtype=float)
        """A_i (m)"""
        self.phases = np.asarray(phases, dtype=float)
        """phi_i (rad)"""
        self._k = 2.0 * math.pi * self.wavenumbers

    def elevation(self, s: float) -> float:
        """The elevation h at one distance s (m)."""
        return float(self.amplitudes @ np.cos(self._k * s + self.phases))

    def slope(self, s: float) -> float:
        """dh/ds at one distance s, exact."""
        return float(-(self.amplitudes * self._k) @ np.sin(self._k * s + self.phases))

    def elevations(self, s: ArrayLike) -> NDArray:
        """The elevation at each distance of ``s`` (m), the same sums as :meth:`elevation`."""
        return np.array([self.elevation(float(x)) for x in np.atleast_1d(s)])

    @property
    def rms(self) -> float:
        """The profile's RMS elevation (m)."""
        return float(np.sqrt(0.5 * np.sum(self.amplitudes**2)))


class DistanceTravelled:
    """s(t), the integral of a piecewise linear speed from its first knot (the session's t = 0).

    Piecewise quadratic, exact; before the first knot the first speed is held (as beyond the
    last).
    """

    def __init__(self, speed: PiecewiseLinear) -> None:
        self.speed = speed
        t, v = np.asarray(speed.times), np.asarray(speed.values)
        # the distance at each knot: trapezoids are exact for a linear speed
        self._knot_s = np.concatenate([[0.0], np.cumsum(np.diff(t) * 0.5 * (v[1:] + v[:-1]))])

    def __call__(self, t: float) -> float:
        """s(t) (m)."""
        times, values = self.speed.times, self.speed.values
        i = bisect_right(times, t)
        if i == 0:
            return values[0] * (t - times[0])
        return float(self._knot_s[i - 1]
                     + 0.5 * (values[i - 1] + self.speed(t)) * (t - times[i - 1]))


class RoadInput:
    """The road's elevation under the contact point as a function of time, h(s(t)) (m)."""

    def __init__(self, profile: RoadProfile, distance: DistanceTravelled) -> None:
        self.profile, self.distance = profile, distance

    def __call__(self, t: float) -> float:
        """The elevation h(s(t)) (m, up)."""
        return self.profile.elevation(self.distance(t))

    def rate(self, t: float) -> float:
        """dh/dt = dh/ds V(t), exact."""
        return self.profile.slope(self.distance(t)) * self.distance.speed(t)


class TorqueRipple:
    """M(t) = sum_j a_j sin(2 pi f_j t + phi_j): the drive-torque ripple on the wheel (N m)."""

    def __init__(self, spec: TorqueRippleSpec, seed: int) -> None:
        if spec.band_hz is None:
            assert spec.frequency_hz is not None
            self._w = np.array([2.0 * math.pi * spec.frequency_hz])
            self._a = np.array([spec.amplitude])
            self._phase = np.zeros(1)
        else:
            rng = np.random.default_rng([seed, 8608, 2])
            lo, hi = spec.band_hz
            m = spec.harmonics
            self._w = 2.0 * math.pi * (lo + (hi - lo) * (np.arange(m) + rng.random(m)) / m)
            self._a = np.full(m, spec.amplitude / math.sqrt(m))  # the sine's power in all
            self._phase = rng.uniform(0.0, 2.0 * math.pi, m)

    def __call__(self, t: float) -> float:
        """M(t) (N m)."""
        return float(self._a @ np.sin(self._w * t + self._phase))

    def rate(self, t: float) -> float:
        """dM/dt (N m/s)."""
        return float((self._a * self._w) @ np.cos(self._w * t + self._phase))


def road_inputs(spec: RoadSpec | None, speed: PiecewiseLinear
                ) -> dict[str, RoadInput | TorqueRipple | Constant]:
    """The ``road`` and ``M_drive`` inputs of a road spec (none: a smooth circuit, no ripple)."""
    if spec is None:
        return {}
    out: dict[str, RoadInput | TorqueRipple | Constant] = {
        "road": RoadInput(spec.profile(), DistanceTravelled(speed))}
    if spec.torque_ripple is not None:
        out["M_drive"] = TorqueRipple(spec.torque_ripple, spec.seed)
    return out


def _ripple_from_mapping(where: str, raw: object) -> TorqueRippleSpec:
    key = "road.torque_ripple"
    data = yaml_fields.mapping(where, key, raw)
    yaml_fields.check_keys(where, key, data, _RIPPLE_KEYS, required=("amplitude",))
    amplitude = yaml_fields.number(where, f"{key}.amplitude", data["amplitude"], lo=0.0,
                                   hi=1e4)
    has_f, has_band = "frequency_hz" in data, "band_hz" in data
    if has_f == has_band:
        raise yaml_fields.fail(where, key, "give either frequency_hz or band_hz (not both)")
    if has_f:
        if "harmonics" in data:
            raise yaml_fields.fail(where, f"{key}.harmonics", "only with band_hz")
        f = yaml_fields.number(where, f"{key}.frequency_hz", data["frequency_hz"], lo=0.0,
                               hi=1000.0, lo_open=True)
        return TorqueRippleSpec(amplitude, frequency_hz=f)
    band = data["band_hz"]
    if not isinstance(band, list) or len(band) != 2:
        raise yaml_fields.fail(where, f"{key}.band_hz",
                               f"expected [low, high] in Hz, got {band!r:.60}")
    lo = yaml_fields.number(where, f"{key}.band_hz[0]", band[0], lo=0.0, hi=1000.0,
                            lo_open=True)
    hi = yaml_fields.number(where, f"{key}.band_hz[1]", band[1], lo=0.0, hi=1000.0,
                            lo_open=True)
    if hi <= lo:
        raise yaml_fields.fail(where, f"{key}.band_hz", f"high {hi:g} must exceed low {lo:g}")
    harmonics = yaml_fields.integer(where, f"{key}.harmonics", data.get("harmonics", 200),
                                    lo=1, hi=10_000)
    return TorqueRippleSpec(amplitude, band_hz=(lo, hi), harmonics=harmonics)


def road_spec_from_mapping(raw: object, where: str) -> RoadSpec | None:
    """A manoeuvre file's ``road:`` section validated (None when absent: a smooth circuit)."""
    if raw is None:
        return None
    data = yaml_fields.mapping(where, "road", raw)
    yaml_fields.check_keys(where, "road", data, _ROAD_KEYS, required=("n_min", "n_max"))
    if ("class" in data) == ("gd_n0" in data):
        raise yaml_fields.fail(where, "road", "give either class (ISO 8608 A-H) or gd_n0 "
                                              "(m^3), not both")
    road_class: str | None = None
    if "class" in data:
        road_class = yaml_fields.text(where, "road.class", data["class"]).strip().upper()
        if road_class not in ISO_8608_CLASSES:
            raise yaml_fields.fail(where, "road.class", f"{data['class']!r} is not an ISO "
                                                        f"8608 class (A-H)")
        gd_n0 = ISO_8608_CLASSES[road_class]
    else:
        gd_n0 = yaml_fields.number(where, "road.gd_n0", data["gd_n0"], lo=0.0, hi=1.0,
                                   lo_open=True)
    n_min = yaml_fields.number(where, "road.n_min", data["n_min"], lo=0.0, hi=100.0,
                               lo_open=True)
    n_max = yaml_fields.number(where, "road.n_max", data["n_max"], lo=0.0, hi=100.0,
                               lo_open=True)
    if n_max <= n_min:
        raise yaml_fields.fail(where, "road.n_max",
                               f"must exceed n_min ({n_max:g} <= {n_min:g} cycles/m)")
    seed = yaml_fields.integer(where, "road.seed", data.get("seed", 0))
    harmonics = yaml_fields.integer(where, "road.harmonics",
                                    data.get("harmonics", _DEFAULT_HARMONICS), lo=1,
                                    hi=100_000)
    ripple = (None if data.get("torque_ripple") is None
              else _ripple_from_mapping(where, data["torque_ripple"]))
    return RoadSpec(gd_n0=gd_n0, n_min=n_min, n_max=n_max, seed=seed, harmonics=harmonics,
                    road_class=road_class, torque_ripple=ripple)
